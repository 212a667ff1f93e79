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


_SUBPACKAGES = ("problems", "methods", "comparisons", "logs")
"""The checkout's folders that ``pyproject.toml`` installs as ``gaitbench.<name>``."""


def _code_files(base: Path) -> dict[Path, bytes]:
    """{path relative to base: bytes} of the installed kinds of file (sources, scenario
    files, schemas) under base's subpackage folders, caches left out."""
    out = {}
    for sub in _SUBPACKAGES:
        for ext in ("*.py", "*.toml", "*.json"):
            for f in (base / sub).rglob(ext):
                if "__pycache__" not in f.parts:
                    out[f.relative_to(base)] = f.read_bytes()
    return out


def installed_copy_matches(checkout_root: Path) -> bool:
    """Whether the gaitbench package this process imports holds the same files as the
    checkout at checkout_root: every source, scenario and schema file equal, none missing
    either way."""
    try:
        return _code_files(Path(__file__).resolve().parent.parent) == _code_files(checkout_root)
    except OSError:
        return False


@functools.cache
def checkout() -> tuple[Path, str] | None:
    """(root, source) of the gaitbench git checkout this process runs: the package's own
    folder (an editable install, source 'package'), else the working directory when it is a
    gaitbench checkout whose files the installed copy holds unchanged (``pip install .``
    then run from it, source 'working directory'); None when neither is (so a copy
    installed from another commit than the working directory's is not labelled with it)."""
    for root, source in ((Path(__file__).resolve().parent.parent, "package"),
                         (Path.cwd(), "working directory")):
        if _is_checkout(root) and (source == "package" or installed_copy_matches(root)):
            return root, source
    return None


def _is_checkout(root: Path) -> bool:
    """Whether ``root`` holds gaitbench's pyproject.toml."""
    pyproject = root / "pyproject.toml"
    try:
        return pyproject.is_file() and 'name = "gaitbench"' in pyproject.read_text()
    except OSError:
        return False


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


def _no_commit_reason() -> str:
    """Why ``git_commit()`` is None."""
    if checkout() is not None:
        return "none: the checkout is not a git repository (or git is not available)"
    if _is_checkout(Path.cwd()):
        return "none: the installed copy differs from the working directory's checkout"
    return ("none: an installed copy, run outside a gaitbench checkout (run from the "
            "checkout it was installed from to record its commit)")


@functools.cache
def provenance() -> dict[str, str | int | None]:
    """Versions and machine of this process, for the ``run`` metadata record."""
    import os

    return {
        "gaitbench_version": _version("gaitbench"),
        "git_commit": git_commit(),
        "git_commit_source": checkout()[1] if git_commit() else _no_commit_reason(),
        "python_version": platform.python_version(),
        "casadi_version": _version("casadi"),
        "ipopt_version": ipopt_version(),
        "cvxpy_version": _version("cvxpy"),
        "osqp_version": _version("osqp"),
        "clarabel_version": _version("clarabel"),
        "mcap_version": _version("mcap"),
        "numpy_version": _version("numpy"),
        "scipy_version": _version("scipy"),
        "pandas_version": _version("pandas"),
        "cpu": cpu(),
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
    }
