"""Run NumPy's / SciPy's OpenBLAS single-threaded during a shooting solve.

The Newton systems here are small (a few hundred unknowns), so BLAS threads cannot help;
on a loaded machine their busy-waiting takes the cores from the integration and made a
Table I solve 5x slower (0.53 s against 0.09 s, measured). Environment variables such as
OPENBLAS_NUM_THREADS only act before NumPy is imported, so the thread count is set through
OpenBLAS's own C entry points, found in the libraries this process has loaded (Linux
/proc/self/maps), and restored afterwards. Where none is found it does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator
from pathlib import Path

_NAMES = (
    ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
    ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
    ("openblas_set_num_threads64_", "openblas_get_num_threads64_"),
    ("openblas_set_num_threads", "openblas_get_num_threads"),
)


def _controls() -> list[tuple[ctypes._CFuncPtr, ctypes._CFuncPtr]]:
    maps = Path("/proc/self/maps")
    if not maps.exists():
        return []
    paths = {line.split()[-1] for line in maps.read_text().splitlines()
             if "openblas" in line.lower() and line.split()[-1].startswith("/")}
    out = []
    for path in sorted(paths):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in _NAMES:
            if hasattr(lib, set_name) and hasattr(lib, get_name):
                out.append((getattr(lib, set_name), getattr(lib, get_name)))
                break
    return out


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Within the block every loaded OpenBLAS uses one thread."""
    controls = _controls()
    before = [get() for _, get in controls]
    for set_threads, _ in controls:
        set_threads(1)
    try:
        yield
    finally:
        for (set_threads, _), n in zip(controls, before, strict=True):
            set_threads(n)
