"""Where a run happened: CPU, versions, commit. Stored in every results row."""

from __future__ import annotations

import contextlib
import functools
import platform
import subprocess
from importlib import metadata
from pathlib import Path

_PACKAGES = ("gaitbench", "casadi", "numpy", "scipy", "cvxpy", "osqp")


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _commit() -> str:
    root = Path(__file__).resolve().parent.parent
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
            capture_output=True, text=True, timeout=5, check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5,
        ).stdout.strip()
        return out + ("+dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return ""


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
