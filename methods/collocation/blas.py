"""Threads of the BLAS under IPOPT's MUMPS: casadi's bundled OpenBLAS.

The casadi wheels link IPOPT's MUMPS to their own OpenBLAS (``libcasadi-tp-openblas``),
which starts one thread per core and uses them once MUMPS's dense fronts are large enough
(table1 from N = 400 on). On the 2-core machine that costs wall time instead of saving it
(``CollocationOptions.blas_threads``, measured in ``bench.py``), and a second busy thread per
solve doubles the load when two solves run side by side (``gaitbench run --jobs 2``).

The thread count is a property of the process, so ``set_blas_threads`` sets it for every
later IPOPT solve in this process. A casadi build without the library (another BLAS) is
left alone.

Which copy: the wheel ships the library three times, as separate files (wheels hold no
symbolic links): ``libcasadi-tp-openblas.so``, ``.so.0`` and ``.so.0.3``. MUMPS links the
one named by its soname, ``.so.0``. Until 2026-12-21 this module loaded the first name in
sorted order, ``.so``: when that happened before IPOPT's plugin was loaded, the dynamic
linker resolved MUMPS's ``.so.0`` to it by soname and the setting reached MUMPS; when IPOPT
had been loaded first, it loaded a second, unused copy and MUMPS kept OpenBLAS's default
of one thread per core. IPOPT is loaded first whenever something solved with it before
the first collocation solve of the process: another method's cold start (the neutral
guess solves a small NLP with IPOPT since commit ``8ed075b``; SCP's, for one), or
``CollocationOptions`` with raw ``ipopt`` options (checked by building a solver). So the
plugin is loaded first here and the copy it mapped is the one set (``/proc/self/maps``).
Measured (Table I hard Hermite-Simpson N = 1000 cold, 2-core AMD EPYC guest, 2026-12-21):
with the setting lost, a second OpenBLAS thread spun in ``sched_yield`` through the solve,
2.4 s of system time in 4.3 s of IPOPT's CPU time.
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

import casadi

_STEM = "libcasadi-tp-openblas"


def mapped_copies() -> list[str]:
    """Paths of the copies of casadi's OpenBLAS this process has mapped (Linux; [] where
    ``/proc/self/maps`` does not exist)."""
    maps = Path("/proc/self/maps")
    if not maps.exists():
        return []
    paths = []
    for line in maps.read_text().splitlines():
        path = line.split()[-1] if len(line.split()) >= 6 else ""
        if Path(path).name.startswith(_STEM) and path not in paths:
            paths.append(path)
    return paths


@functools.cache
def _openblas() -> ctypes.CDLL | None:
    """The copy of casadi's bundled OpenBLAS that IPOPT's MUMPS calls, or None."""
    if not mapped_copies():
        casadi.load_nlpsol("ipopt")  # maps MUMPS's copy (no solve has loaded it yet)
    here = Path(casadi.__file__).parent
    candidates = mapped_copies() or [str(p) for p in sorted(here.glob(_STEM + "*"))]
    for path in candidates:
        try:
            lib = ctypes.CDLL(path)  # the mapped copy's own handle: same path, same object
        except OSError:
            continue
        if hasattr(lib, "openblas_set_num_threads"):
            return lib
    return None


def set_blas_threads(n: int) -> bool:
    """Let casadi's OpenBLAS use ``n`` threads from now on in this process.

    Returns:
        False when casadi has no bundled OpenBLAS (nothing was changed), else True.
    """
    lib = _openblas()
    if lib is None:
        return False
    lib.openblas_set_num_threads(ctypes.c_int(int(n)))
    return True


def blas_threads() -> int | None:
    """The thread count casadi's OpenBLAS uses now (None without it)."""
    lib = _openblas()
    return None if lib is None else int(lib.openblas_get_num_threads())
