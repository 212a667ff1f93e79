"""Where a run came from: package versions, git commit, CPU."""

from __future__ import annotations

import functools
import platform
import re
import subprocess
from importlib import metadata
from pathlib import Path


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def ipopt_version() -> str | None:
    """Version of the IPOPT library bundled with CasADi, read from its file name."""
    try:
        import casadi
    except ImportError:
        return None
    versions = []
    for lib in Path(casadi.__file__).parent.glob("libipopt*"):
        m = re.search(r"ipopt[^0-9]*?(\d+\.\d+\.\d+)", lib.name)
        if m:
            versions.append(m.group(1))
    return max(versions, key=lambda v: tuple(int(x) for x in v.split(".")), default=None)


def cpu() -> str:
    """CPU model name (Linux /proc/cpuinfo), else what ``platform`` knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def checkout() -> tuple[Path, str] | None:
    """(root, source) of the gaitbench git checkout this process runs: the package's own
    folder (an editable install, source 'package'), else the working directory when it is a
    gaitbench checkout (``pip install .`` then run from it, source 'working directory': the
    installed copy is then assumed to be that checkout's); None when neither is."""
    for root, source in ((Path(__file__).resolve().parent.parent, "package"),
                         (Path.cwd(), "working directory")):
        pyproject = root / "pyproject.toml"
        try:
            if pyproject.is_file() and 'name = "gaitbench"' in pyproject.read_text():
                return root, source
        except OSError:
            continue
    return None


@functools.cache
def git_commit() -> str | None:
    """HEAD commit of ``checkout()``, '+dirty' if it has local changes to tracked files;
    None outside a git checkout."""
    found = checkout()
    if found is None:
        return None
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=found[0], capture_output=True,
                              text=True, timeout=5)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=found[0], capture_output=True, text=True, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


@functools.cache
def provenance() -> dict[str, str | int | None]:
    """Versions and machine of this process, for the ``run`` metadata record."""
    import os

    return {
        "gaitbench_version": _version("gaitbench"),
        "git_commit": git_commit(),
        "git_commit_source": checkout()[1] if git_commit() else None,
        "python_version": platform.python_version(),
        "casadi_version": _version("casadi"),
        "ipopt_version": ipopt_version(),
        "cvxpy_version": _version("cvxpy"),
        "osqp_version": _version("osqp"),
        "clarabel_version": _version("clarabel"),
        "mcap_version": _version("mcap"),
        "cpu": cpu(),
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
    }
