"""On-disk cache of built IPOPT solvers (CasADi serialisation), across processes, for
``derivatives='casadi'``; also names the directory of the compiled point functions.

Building a solver (expanding the NLP to SX and deriving its Jacobian and Hessian) is most of
a cold solve; loading the serialised solver skips it. A file is named by a hash of the NLP's
structure key, the CasADi version and the source of the code that defines the NLP (this
package and ``gaitbench.problems``), so a change of any of them builds anew. The directory
is ``$GAITBENCH_CACHE/collocation`` or ``~/.cache/gaitbench/collocation``; set
``GAITBENCH_CACHE=off`` to disable. Never inside the source tree.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from functools import cache
from pathlib import Path

import casadi as ca


def cache_dir() -> Path | None:
    """The cache directory, or None when disabled."""
    root = os.environ.get("GAITBENCH_CACHE", "")
    if root.lower() == "off":
        return None
    base = Path(root) if root else Path.home() / ".cache" / "gaitbench"
    return base / "collocation"


@cache
def _code_hash() -> str:
    import gaitbench.problems as problems

    h = hashlib.sha256(ca.__version__.encode())
    for folder in (Path(__file__).parent, Path(problems.__file__).parent):
        for f in sorted(folder.rglob("*.py")):
            h.update(f.read_bytes())
    return h.hexdigest()


def path_for(key) -> Path | None:
    """The file of a solver with this structure key (a repr-stable tuple), or None."""
    d = cache_dir()
    if d is None:
        return None
    digest = hashlib.sha256((_code_hash() + repr(key)).encode()).hexdigest()[:32]
    return d / f"{digest}.casadi"


def load(key) -> ca.Function | None:
    """The cached solver, or None (missing, disabled or unreadable)."""
    p = path_for(key)
    if p is None or not p.exists():
        return None
    try:
        return ca.Function.load(str(p))
    except RuntimeError:
        return None


def save(key, solver: ca.Function) -> None:
    """Store a solver (atomic rename, so concurrent writers never leave a torn file)."""
    p = path_for(key)
    if p is None:
        return
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=p.parent, suffix=".tmp")
        os.close(fd)
        solver.save(tmp)
        os.replace(tmp, p)
    except (OSError, RuntimeError):
        pass
