"""A sweep's warm data on disk: what a warm start reads of each converged cell, so that a
resumed sweep starts each cell from the same neighbour, with the same numbers, as the
uninterrupted sweep would have.

Layout: the directory ``sweep.warm/`` beside ``sweep.partial.csv`` holds one file per
converged cell, ``L<L>_T<T>.npz`` (the cell's grid values as Python writes them, e.g.
``L0.45_T0.32.npz``): a compressed NumPy archive of plain arrays, read with
``allow_pickle=False`` (no pickled object is ever loaded from a results directory):

- ``meta``: one JSON text: ``format`` (``FORMAT``), ``key`` (the sweep's ``SweepKey``
  columns: an entry of another sweep is never used), ``cell`` ([L, T]), ``method`` (the
  registry name that solved it) and ``sha256`` (of every other array: a damaged entry is
  never used);
- ``t`` (K,), ``x`` (K, 2n), ``Q`` (K, n): the solution, which every method's warm start
  re-samples;
- the method's own arrays (``MethodSpec.warm_pack``; the method rebuilds its result from
  them, ``warm_unpack``): for collocation ``w``, ``lam_x``, ``lam_g``, IPOPT's primal and
  dual vectors (``methods/collocation/warm.py``: the same NLP restarts from them, another
  mesh or obstacle height gets its multipliers carried over; the NLP's key is rebuilt,
  not stored); for pmp ``costate_t`` (K,), ``costate_w`` (K, 2n), what
  ``PMPOptions(guess='costate')`` reads.

No other part of a result (evaluation, stats, history) is read by a warm start, so none
is stored. Size: table1, collocation-hard-hs N = 100, 91 KB per cell (124 KB
uncompressed: w and the multipliers are 80 % of it).

An entry is written under a temporary name and renamed into place (``write``) before its
cell's line goes into the partial file, so a kill leaves a complete entry or none, and a
kept converged cell without one only if its file was lost or damaged since.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
from pathlib import Path

import numpy as np

from gaitbench.problems import Problem, SolveResult

from .sweep_table import Cell, SweepKey

WARM_DIR = "sweep.warm"
"""The directory of the warm data, beside sweep.partial.csv."""
FORMAT = 1
"""Version of the entries' layout (``meta['format']``)."""

Warm = dict[str, np.ndarray]
"""One cell's warm data: the arrays of its entry, ``meta`` left out."""


def entry_name(cell: Cell) -> str:
    """The file name of a cell's entry."""
    return f"L{float(cell[0])!r}_T{float(cell[1])!r}.npz"


def warm_arrays(result: SolveResult) -> Warm | None:
    """What a warm start of ``result.method`` reads of ``result`` (``methods.warm_arrays``:
    the solution and the method's own arrays), or None when the result has no solution."""
    from gaitbench.methods.registry import warm_arrays as of

    return of(result)


def _digest(arrays: Warm) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}\0{a.dtype.str}\0{a.shape}\0".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write(directory: Path, cell: Cell, key: SweepKey, method: str, arrays: Warm) -> None:
    """Store a cell's warm data whole: to a temporary file, renamed into place (a kill
    leaves the complete entry or none, and at most a temporary file, which no read takes)."""
    directory.mkdir(exist_ok=True)
    meta = {"format": FORMAT, "key": key.columns(), "cell": [float(cell[0]), float(cell[1])],
            "method": method, "sha256": _digest(arrays)}
    path = directory / entry_name(cell)
    tmp = directory / f".{path.name}.tmp"
    try:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, meta=np.array(json.dumps(meta, sort_keys=True)), **arrays)
        os.replace(tmp, path)
    except BaseException:  # an interrupt or a full disk: no half entry under its name
        tmp.unlink(missing_ok=True)
        raise


def discard(directory: Path, cell: Cell) -> None:
    """Remove a cell's entry, if any (its cell was solved again and did not converge)."""
    with contextlib.suppress(FileNotFoundError, NotADirectoryError):
        (directory / entry_name(cell)).unlink()


def remove(directory: Path) -> None:
    """Remove the warm data altogether (a finished sweep, or one started again)."""
    if directory.is_dir() and not directory.is_symlink():
        shutil.rmtree(directory)
    elif directory.exists() or directory.is_symlink():
        directory.unlink()


def load(directory: Path, cell: Cell, key: SweepKey, method: str) -> tuple[Warm | None, str]:
    """A kept cell's warm data, checked: (arrays, '') or (None, why it cannot be used:
    the entry is missing, damaged, another sweep's or another cell's). Never raises for
    what the file holds."""
    path = directory / entry_name(cell)
    if directory.exists() and not directory.is_dir():
        return None, f"{directory} is not a directory"
    if not path.exists():
        return None, f"{path} is missing"
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
        meta = json.loads(str(arrays.pop("meta")[()]))
        if not isinstance(meta, dict):
            raise ValueError("meta is not a JSON object")
    except Exception as exc:  # cut short, overwritten, not an archive: any is damage
        why = f"{type(exc).__name__}: {exc}".splitlines()[0]
        return None, f"{path} is damaged ({why})"
    if meta.get("format") != FORMAT:
        return None, f"{path} is of another format ({meta.get('format')!r}, this gaitbench " \
                     f"reads {FORMAT})"
    theirs = meta.get("key") if isinstance(meta.get("key"), dict) else {}
    for column, mine in key.columns().items():
        if theirs.get(column) != mine:
            return None, (f"{path} is another sweep's (its {column} is {theirs.get(column)!r}, "
                          f"this sweep's {mine!r})")
    if meta.get("cell") != [float(cell[0]), float(cell[1])]:
        return None, f"{path} holds another cell ({meta.get('cell')!r})"
    if meta.get("method") != method:
        return None, f"{path} was solved by {meta.get('method')!r}, not {method!r}"
    if meta.get("sha256") != _digest(arrays):
        return None, f"{path} is damaged (its arrays do not match their checksum)"
    why = _shape_problem(arrays)
    if why:
        return None, f"{path} is damaged ({why})"
    return arrays, ""


def _shape_problem(arrays: Warm) -> str:
    """What is wrong with the arrays' types or the solution's shapes ('' when nothing; the
    method's own arrays are checked when they are rebuilt, ``warm_result``)."""
    for name in ("t", "x", "Q"):
        if name not in arrays:
            return f"no {name}"
    for name, a in arrays.items():
        if a.dtype != np.float64:
            return f"{name} is {a.dtype}, not float64"
    t, x, Q = arrays["t"], arrays["x"], arrays["Q"]
    if t.ndim != 1 or t.size < 2 or x.ndim != 2 or Q.ndim != 2 \
            or x.shape[0] != t.size or Q.shape[0] != t.size:
        return "t, x and Q do not have one row per node"
    return ""


def warm_result(arrays: Warm, problem: Problem, method: str, options) -> SolveResult:
    """The result a warm start reads, rebuilt from a cell's stored data
    (``methods.warm_result``): ``problem`` is the cell's, ``options`` the label's (they give
    back, e.g., the collocation NLP's key and scheme).

    Raises:
        ValueError: the arrays do not fit the method's NLP of ``problem`` and ``options``.
    """
    from gaitbench.methods.registry import warm_result as rebuilt

    return rebuilt(problem, method, options, arrays)
