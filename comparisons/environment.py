"""Where a run happened: CPU, versions, commit. Stored in every results row."""

from __future__ import annotations

import contextlib
import functools
import platform
from importlib import metadata

from gaitbench.logs.provenance import cpu as _cpu
from gaitbench.logs.provenance import git_commit

_PACKAGES = ("gaitbench", "casadi", "numpy", "scipy", "pandas", "cvxpy", "osqp", "clarabel")


def _commit() -> str:
    """Short HEAD commit of the running checkout (``logs.provenance.checkout``), the same
    one the logs record in full."""
    full = git_commit()
    if not full:
        return ""
    return full[:7] + ("+dirty" if full.endswith("+dirty") else "")


def versions(packages: tuple[str, ...] = _PACKAGES) -> str:
    """'python=3.11.6 casadi=3.6.5 ...' for Python and those of ``packages`` installed."""
    out = [f"python={platform.python_version()}"]
    for pkg in packages:
        with contextlib.suppress(metadata.PackageNotFoundError):
            out.append(f"{pkg}={metadata.version(pkg)}")
    return " ".join(out)


@functools.cache
def environment() -> dict[str, str]:
    """cpu, versions (``versions()``) and commit of this process."""
    import os

    return {
        "cpu": f"{_cpu()} x{os.cpu_count()}",
        "versions": versions(),
        "commit": _commit(),
    }


def stamp() -> dict[str, str]:
    """``environment()`` with the local date and time (YYYY-MM-DD HH:MM): the columns that
    say what produced a sweep or bench table."""
    import datetime as dt

    return {"date": dt.datetime.now().strftime("%Y-%m-%d %H:%M"), **environment()}
