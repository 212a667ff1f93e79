"""Threads of the BLAS under IPOPT's MUMPS: casadi's bundled OpenBLAS.

The casadi wheels link IPOPT's MUMPS to their own OpenBLAS (``libcasadi-tp-openblas``),
which starts one thread per core and uses them once MUMPS's dense fronts are large enough
(table1 from N = 400 on). On the 2-core machine that costs wall time instead of saving it
(``CollocationOptions.blas_threads``, measured in ``bench.py``), and a second busy thread per
solve doubles the load when two solves run side by side (``gaitbench run --jobs 2``).

The thread count is a property of the process, so ``set_blas_threads`` sets it for every
later IPOPT solve in this process. The library is found next to casadi's module; a casadi
build without it (another BLAS) is left alone.
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

import casadi


@functools.cache
def _openblas() -> ctypes.CDLL | None:
    """casadi's bundled OpenBLAS (loaded now if IPOPT has not loaded it yet), or None."""
    here = Path(casadi.__file__).parent
    for path in sorted(here.glob("libcasadi-tp-openblas*")):
        try:
            lib = ctypes.CDLL(str(path))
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
