"""Where a run happened: CPU, versions, commit. Stored in every results row."""

from __future__ import annotations

import contextlib
import functools
import platform
import subprocess
from importlib import metadata
from pathlib import Path

from gaitbench.logs.provenance import cpu as _cpu

_PACKAGES = ("gaitbench", "casadi", "numpy", "scipy", "pandas", "cvxpy", "osqp", "clarabel")


def _git(root: Path, *args: str) -> str:
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True,
                          timeout=5, check=True).stdout.strip()


def _checkout() -> Path | None:
    """The gaitbench git checkout: the package's own folder (editable install), else the
    working directory when it is a gaitbench checkout (``pip install .`` then run)."""
    for root in (Path(__file__).resolve().parent.parent, Path.cwd()):
        pyproject = root / "pyproject.toml"
        if pyproject.is_file() and 'name = "gaitbench"' in pyproject.read_text():
            return root
    return None


def _commit() -> str:
    root = _checkout()
    if root is None:
        return ""
    try:
        out = _git(root, "rev-parse", "--short", "HEAD")
        dirty = _git(root, "status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return ""
    return out + ("+dirty" if dirty else "")


@functools.cache
def environment() -> dict[str, str]:
    """cpu, versions ('python=3.11.6 casadi=3.6.5 ...') and commit of this process."""
    import os

    versions = [f"python={platform.python_version()}"]
    for pkg in _PACKAGES:
        with contextlib.suppress(metadata.PackageNotFoundError):
            versions.append(f"{pkg}={metadata.version(pkg)}")
    return {
        "cpu": f"{_cpu()} x{os.cpu_count()}",
        "versions": " ".join(versions),
        "commit": _commit(),
    }
