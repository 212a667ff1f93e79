"""Compile a CasADi Function to C once and cache the shared library on disk.

The shooting map evaluates one RK4 step with its variational equations ~10^5 instructions
per step; compiled, a Newton iteration takes milliseconds instead of ~0.1 s, but gcc needs
tens of seconds for it, so the library is kept, keyed by a hash of the generated C source.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from gaitbench.problems.errors import GaitbenchError


class CompileError(GaitbenchError, RuntimeError):
    """The C compiler is missing or failed on generated code."""


def cache_dir() -> Path:
    """Where compiled functions live ($GAITBENCH_CACHE or ~/.cache/gaitbench/pmp)."""
    root = os.environ.get("GAITBENCH_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "gaitbench"
    return base / "pmp"


def compiled(fun: ca.Function, extra: dict | None = None) -> ca.Function:
    """The same Function, loaded from a cached compiled library (built if missing).

    Args:
        fun: an SX/MX Function to compile.
        extra: {'cflags': [...]} to override the gcc flags (default -O1).

    Raises:
        CompileError: no gcc, compilation failed, or the cache cannot be written.
    """
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        raise CompileError("PMPOptions.jit=True needs gcc or cc on PATH")
    flags = list((extra or {}).get("cflags", ["-O1"]))
    with tempfile.TemporaryDirectory() as tmp:
        name = fun.name()
        cfile = Path(tmp) / f"{name}.c"
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
        gen.add(fun)
        gen.generate(tmp + os.sep)
        code = cfile.read_bytes()
        digest = hashlib.sha256(code + " ".join(flags).encode()).hexdigest()[:16]
        out = cache_dir() / f"{name}_{digest}.so"
        if not out.exists():
            part = out.with_suffix(f".{os.getpid()}.tmp")
            try:  # an unwritable cache (read-only home, a file in its place): interpreted
                out.parent.mkdir(parents=True, exist_ok=True)
                cmd = [cc, *flags, "-shared", "-fPIC", str(cfile), "-o", str(part), "-lm"]
                proc = subprocess.run(cmd, capture_output=True, text=True)
                if proc.returncode:
                    raise CompileError(f"compiling {name} failed: {proc.stderr[-2000:]}")
                part.replace(out)
            except OSError as exc:
                raise CompileError(f"cannot store {name} in the cache {out.parent} "
                                   f"($GAITBENCH_CACHE): {exc.strerror or exc}") from None
    return ca.external(name, str(out))
