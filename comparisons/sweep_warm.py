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
- collocation: ``w``, ``lam_x``, ``lam_g``, IPOPT's primal and dual vectors: the same NLP
  restarts from them (``SchemeInterpolant``), another mesh or obstacle height gets its
  multipliers carried over (``mesh_transfer``). The interpolant's NLP key and scheme table
  are not stored but rebuilt from the cell's problem and the label's options
  (``collocation.transcription``), as the solve that made them built them;
- pmp: ``costate_t`` (K,), ``costate_w`` (K, 2n), what ``PMPOptions(guess='costate')``
  reads (``guess='continuation'`` reads nothing of a guess).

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
from gaitbench.problems.result import Costate, Solution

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
    """What a warm start of ``result.method`` reads of ``result`` (the module docstring
    lists it), or None when the result has no solution to start from."""
    sol = result.solution
    if sol is None:
        return None
    out = {"t": np.asarray(sol.t, float), "x": np.asarray(sol.x, float),
           "Q": np.asarray(sol.Q, float)}
    vectors = [getattr(sol.torque, name, None) for name in ("w", "lam_x", "lam_g")]
    if result.method == "collocation" and all(v is not None for v in vectors):
        out.update(w=np.asarray(vectors[0], float).ravel(),
                   lam_x=np.asarray(vectors[1], float).ravel(),
                   lam_g=np.asarray(vectors[2], float).ravel())
    if result.method == "pmp" and result.costate is not None:
        out.update(costate_t=np.asarray(result.costate.t, float),
                   costate_w=np.asarray(result.costate.w, float))
    return out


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
    why = _shape_problem(arrays, method)
    if why:
        return None, f"{path} is damaged ({why})"
    return arrays, ""


def _shape_problem(arrays: Warm, method: str) -> str:
    """What is wrong with the arrays' names, types or shapes ('' when nothing)."""
    need = ["t", "x", "Q"] + (["w", "lam_x", "lam_g"] if "w" in arrays else []) \
        + (["costate_t", "costate_w"] if "costate_t" in arrays else [])
    for name in need:
        if name not in arrays:
            return f"no {name}"
        if arrays[name].dtype != np.float64:
            return f"{name} is {arrays[name].dtype}, not float64"
    t, x, Q = arrays["t"], arrays["x"], arrays["Q"]
    if t.ndim != 1 or t.size < 2 or x.ndim != 2 or Q.ndim != 2 \
            or x.shape[0] != t.size or Q.shape[0] != t.size:
        return "t, x and Q do not have one row per node"
    if "w" in arrays and not (arrays["w"].ndim == arrays["lam_x"].ndim == 1
                              and arrays["w"].size == arrays["lam_x"].size):
        return "w and lam_x differ in size"
    if "costate_t" in arrays:
        ct, cw = arrays["costate_t"], arrays["costate_w"]
        if ct.ndim != 1 or cw.ndim != 2 or cw.shape[0] != ct.size:
            return "costate_t and costate_w do not have one row per time"
    return ""


def warm_result(arrays: Warm, problem: Problem, method: str, options) -> SolveResult:
    """The result a warm start reads, rebuilt from a cell's stored data: ``problem`` is the
    cell's, ``options`` the label's (they give back the collocation NLP's key and scheme).

    Raises:
        ValueError: the arrays do not fit the NLP of ``problem`` and ``options``.
    """
    t, x, Q = arrays["t"], arrays["x"], arrays["Q"]
    if "w" in arrays:
        from gaitbench.methods.collocation import transcription
        from gaitbench.methods.collocation.interpolant import SchemeInterpolant

        tr, _ = transcription(problem, options)  # built (and cached) when the cell was solved
        L = tr.layout
        w, lam_x, lam_g = arrays["w"], arrays["lam_x"], arrays["lam_g"]
        if w.size != L.nv * L.K or lam_x.size != w.size or lam_g.size != tr.lbg.size:
            raise ValueError(f"its NLP vectors ({w.size}, {lam_x.size}, {lam_g.size}) do not "
                             f"fit the NLP ({L.nv * L.K}, {L.nv * L.K}, {tr.lbg.size})")
        torque = SchemeInterpolant(t, Q, tr.table, L.N, tr.key, w, lam_x, lam_g)
        interpolation = options.scheme
    else:
        def torque(s: float) -> np.ndarray:  # read by no warm start: the nodes, joined
            return np.array([np.interp(s, t, q) for q in Q.T])
        interpolation = "linear"
    costate = (Costate(arrays["costate_t"], arrays["costate_w"], method)
               if "costate_t" in arrays else None)
    return SolveResult(problem.name, method, True, "kept",
                       message=f"warm data of a kept cell ({WARM_DIR})",
                       solution=Solution(t, x, Q, torque, interpolation), costate=costate)
