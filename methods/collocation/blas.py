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
thread count is now set through MUMPS's own library handle, which resolves to the copy it
links (``/proc/self/maps`` finds the library).
Measured (Table I hard Hermite-Simpson N = 1000 cold, 2-core AMD EPYC guest, 2026-12-21):
with the setting lost, a second OpenBLAS thread spun in ``sched_yield`` through the solve,
2.4 s of system time in 4.3 s of IPOPT's CPU time.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
from pathlib import Path

import casadi

_STEM = "libcasadi-tp-openblas"


def _mapped(stem: str) -> list[str]:
    """Paths of the mapped libraries whose file name starts with ``stem`` (Linux; [] where
    ``/proc/self/maps`` does not exist)."""
    maps = Path("/proc/self/maps")
    if not maps.exists():
        return []
    paths = []
    for line in maps.read_text().splitlines():
        fields = line.split()
        path = fields[-1] if len(fields) >= 6 else ""
        if Path(path).name.startswith(stem) and path not in paths:
            paths.append(path)
    return paths


def mapped_copies() -> list[str]:
    """Paths of the copies of casadi's OpenBLAS this process has mapped."""
    return _mapped(_STEM)


@functools.cache
def _openblas() -> ctypes.CDLL | None:
    """A handle whose ``openblas_*`` symbols are those of the copy MUMPS calls, or None.

    It is MUMPS's own library: a symbol looked up through a library's handle resolves in
    that library's dependencies, so whatever other copy is mapped, the lookup finds the
    one MUMPS links. Without ``/proc/self/maps``, the first bundled copy (the behaviour
    before 2026-12-21)."""
    if not _mapped("libcoinmumps"):
        # maps MUMPS and its OpenBLAS (no solve has yet); without the IPOPT plugin the
        # solve itself will say so
        with contextlib.suppress(RuntimeError):
            casadi.load_nlpsol("ipopt")
    here = Path(casadi.__file__).parent
    candidates = _mapped("libcoinmumps") or [str(p) for p in sorted(here.glob(_STEM + "*"))]
    for path in candidates:
        try:
            lib = ctypes.CDLL(path)  # a mapped library's path: its existing handle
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
