"""``gaitbench sweep``: a grid over step length and swing time, energy and success maps.

Each cell is the base scenario with (L, T) replaced. Cells are solved in serpentine order
and each starts from an already solved neighbour on the grid (nearest first), so the sweep
follows the optimum as the end conditions change. A cell whose end state is unreachable or
whose solve fails is a row with success = False.

In parallel (--jobs N, or a Dask cluster) the step lengths are cut into N contiguous bands,
one task each; warm starts stay inside a band, so each band's first cell starts cold. With
one job there is one band: the whole grid is one serpentine.

The command around the cells (its directory, --resume, the table and the maps) is
``sweep_command``. Each finished cell is appended to ``sweep.partial.csv`` at once, and a
converged cell's warm data (what a warm start reads of its solution) are stored just before
it in ``sweep.warm/`` (``sweep_warm``); ``--resume`` continues an interrupted sweep from them
(``sweep_table``: a kept cell is never solved again, and only a sweep with the same key may
be continued). A kept cell whose warm data load is a warm-start source as if it had been
solved in this session, so a resumed sweep solves every cell from the same neighbour and
gives the same table as an uninterrupted one (with the same --jobs); a kept cell whose warm
data are missing or damaged keeps its row but starts no neighbour (the resume says which).
The warm data are removed once ``sweep.csv`` is written: no later command reads them (a
sweep's key holds its grid, so a finished sweep is never continued), and they take ~100 KB
a cell (``sweep_warm``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np
import pandas as pd

from gaitbench.problems import Scenario, SolveResult

from . import sweep_warm
from .errors import UsageError
from .executors import check
from .executors import stream as run_stream
from .specs import SPECS, build_options, parse_label
from .sweep_table import (
    CELL_COLUMNS,
    Cell,
    SweepKey,
    grid_text,
)
from .sweep_warm import Warm

MAX_COUNT = 1000
"""Most values on one axis of a sweep (a million cells in all; one cell is ~1 s)."""

def parse_range(text: str, what: str) -> np.ndarray:
    """START:STOP:COUNT -> COUNT evenly spaced values (a single number is one value)."""
    try:
        parts = [float(v) for v in text.split(":")]
    except ValueError:
        raise UsageError(f"{what}: {text!r} is not START:STOP:COUNT") from None
    if not all(math.isfinite(v) for v in parts):
        raise UsageError(f"{what}: {text!r} has a value that is not a finite number")
    if len(parts) == 1:
        return np.array(parts)
    if len(parts) != 3 or parts[2] < 1 or parts[2] != int(parts[2]):
        raise UsageError(f"{what}: {text!r} is not START:STOP:COUNT with COUNT >= 1")
    if parts[2] > MAX_COUNT:
        raise UsageError(f"{what}: {text!r}: COUNT {parts[2]:g} is more than {MAX_COUNT} "
                         "values on one axis")
    return np.linspace(parts[0], parts[1], int(parts[2]))


def _order(nl: int, nt: int) -> list[tuple[int, int]]:
    return [(i, j if i % 2 == 0 else nt - 1 - j) for i in range(nl) for j in range(nt)]


@dataclass(frozen=True)
class Band:
    """A task of the sweep: some step lengths x every swing time, solved in order."""

    base: Scenario
    """The scenario whose step length and swing time are replaced."""
    lengths: tuple[float, ...]
    """Step lengths of this band (m), in grid order."""
    durations: tuple[float, ...]
    """Swing times (s), in grid order."""
    label: str
    """Method label (with overrides)."""
    obstacle: float | None
    """Obstacle height (m), None for the scenario's."""
    index: int = 0
    """Band number (a column of the rows)."""
    done: frozenset[Cell] = frozenset()
    """Cells (L, T) an earlier session of the sweep solved: not solved again."""
    warm: dict[Cell, Warm] = dataclasses.field(default_factory=dict)
    """The warm data of those of the ``done`` cells that may start a neighbour
    (``sweep_warm``)."""


def bands(base: Scenario, lengths, durations, label: str, obstacle: float | None,
          count: int, done: frozenset[Cell] = frozenset(),
          warm: dict[Cell, Warm] | None = None) -> list[Band]:
    """The grid cut into ``count`` bands of contiguous step lengths (fewer if there are
    fewer lengths), each told which of its cells are ``done`` and given their ``warm``
    data."""
    groups = [g for g in np.array_split(np.asarray(lengths, float), max(count, 1)) if g.size]
    out = []
    for k, g in enumerate(groups):
        ls, ts = tuple(float(v) for v in g), tuple(float(v) for v in durations)
        mine = frozenset(c for c in done if c[0] in ls)
        data = {c: a for c, a in (warm or {}).items() if c in mine}
        out.append(Band(base, ls, ts, label, obstacle, k, mine, data))
    return out


def pending(base: Scenario, lengths, durations, label: str, obstacle: float | None,
            count: int, done: frozenset[Cell] = frozenset(),
            warm: dict[Cell, Warm] | None = None) -> list[Band]:
    """The ``bands`` that have a cell to solve (a band of only ``done`` cells is not run)."""
    return [b for b in bands(base, lengths, durations, label, obstacle, count, done, warm)
            if len(b.done) < len(b.lengths) * len(b.durations)]


def cell_name(L: float, T: float) -> str:
    """How a row's ``warm_from`` and the notes name a cell: ``L0.500_T0.320``."""
    return f"L{L:.3f}_T{T:.3f}"


def _scenario(band: Band, L: float, T: float) -> Scenario:
    """The cell (L, T) of ``band``: its base scenario with the step, swing time and name
    (and the sweep's obstacle) replaced."""
    changes = dict(name=f"{band.base.name}_L{L:.3f}_T{T:.3f}", step_length=L, duration=T)
    if band.obstacle is not None:
        changes["obstacle_height"] = band.obstacle
    return dataclasses.replace(band.base, **changes)


def _nearest(band: Band, method: str, options, solved: dict, near: list, stream):
    """(cell, result) of the first of ``near`` that can start a solve, (None, None) when
    none can. A kept cell's result is rebuilt from its warm data when first taken; one that
    cannot be (data that load but do not fit its NLP) is no source from then on, as if it
    had never been one, and ``stream`` is told."""
    from gaitbench.methods.interrupts import honour_stop
    from gaitbench.problems import Problem

    for c in near:
        got = solved[c]
        if isinstance(got, SolveResult):
            return c, got
        L, T = band.lengths[c[0]], band.durations[c[1]]
        try:
            got = sweep_warm.warm_result(got, Problem(_scenario(band, L, T)), method, options)
        except Exception as exc:
            honour_stop()  # an interrupt lost as an error is a stop
            del solved[c]
            if stream is not None:
                print(f"note: kept cell {cell_name(L, T)} cannot be a warm start: "
                      f"{type(exc).__name__}: {exc}".splitlines()[0], file=stream)
            continue
        solved[c] = got
        return c, got
    return None, None


def solve_band(band: Band, stream: TextIO | None = None,
               on_row: Callable[[dict, Warm | None], None] | None = None
               ) -> list[tuple[dict, Warm | None]]:
    """One row per cell of the band: step_length, duration, band, success (the solver's
    test), feasible (the evaluator's, ``problems.evaluator.FEASIBILITY_TOL``), status,
    energy_J (J), max_violation (unit of worst_constraint's family), worst_constraint,
    failed_checks (``results.failed_checks``: what made a motion infeasible), solve_s (s),
    iterations (the solver's, every attempt of the cell), warm_from (the cell whose
    solution it started from, ``L0.500_T0.320``; empty for a cold start), and
    message: why the cell failed (the solver's reason, or the error that left it without
    a problem, e.g. an unreachable step). Each row comes with its cell's warm data
    (``sweep_warm.warm_arrays``) when it converged, else None. The band's ``done`` cells
    are skipped (no row); those with ``warm`` data start their neighbours as if solved
    here, in the order they would have been. ``on_row`` is called with each row and its
    warm data as its cell is done."""
    from gaitbench.methods import solve
    from gaitbench.methods.interrupts import honour_stop
    from gaitbench.problems import Problem
    from gaitbench.problems.evaluator import worst_family

    from .results import failed_checks

    label = parse_label(band.label)
    options = build_options(label)
    lengths, durations = band.lengths, band.durations
    # solved cells by grid index, in the order they were solved (ties of distance go to
    # the earlier): results, or a kept cell's warm data until it is first taken
    solved: dict[tuple[int, int], SolveResult | Warm] = {}
    rows: list[tuple[dict, Warm | None]] = []
    for i, j in _order(len(lengths), len(durations)):
        L, T = lengths[i], durations[j]
        if (L, T) in band.done:
            if (L, T) in band.warm:
                solved[(i, j)] = band.warm[(L, T)]
            continue
        near = sorted(solved, key=lambda c: abs(c[0] - i) + abs(c[1] - j))
        warm, guess = _nearest(band, label.method, options, solved, near, stream)
        data = None
        row = dict(step_length=L, duration=T, band=band.index, success=False,
                   feasible=None, status="error", energy_J=math.nan, max_violation=math.nan,
                   worst_constraint="", failed_checks="", solve_s=math.nan,
                   iterations=math.nan, warm_from="", message="")
        try:
            problem = Problem(_scenario(band, L, T))
            res = solve(problem, label.method, options, guess)
            ev = res.evaluation
            checks = failed_checks(ev.violations or {}, ev.dyn_consistency) if ev else ""
            row.update(success=bool(res.success), status=res.status,
                       feasible=not checks if ev else None, failed_checks=checks,
                       energy_J=ev.energy_J if ev else math.nan,
                       max_violation=ev.max_violation if ev else math.nan,
                       worst_constraint=worst_family(ev.violations) if ev else "",
                       solve_s=res.stats.get("solve_s", math.nan),
                       iterations=res.stats.get("iterations", math.nan),
                       message="" if res.success else res.message,
                       warm_from="" if warm is None else
                       cell_name(lengths[warm[0]], durations[warm[1]]))
            if res.success:
                solved[(i, j)] = res
                data = sweep_warm.warm_arrays(res)
        except Exception as exc:  # an unreachable step is a cell, not a crash
            honour_stop()  # ... but an interrupt lost as an error is a stop
            row["message"] = f"{type(exc).__name__}: {exc}".splitlines()[0]
        rows.append((row, data))
        if stream is not None:
            print(cell_line(row), file=stream, flush=True)
        if on_row is not None:
            on_row(row, data)
    return rows


def verdict(success, feasible) -> str:
    """'ok' (converged and feasible), 'infeasible' (converged, a constraint violated on the
    fine grid beyond tolerance) or 'failed'."""
    if not success:
        return "failed"
    return "ok" if feasible else "infeasible"


def cell_line(row: dict) -> str:
    """One status line per cell."""
    why = f" ({row['failed_checks']})" if row.get("success") and row.get("failed_checks") \
        else ""
    return (f"L={row['step_length']:.3f} T={row['duration']:.3f} "
            f"{verdict(row['success'], row['feasible']):<10} E={row['energy_J']:.2f} J "
            f"{row['status']}{why}")


def check_label(label_text: str) -> None:
    """Refuse a method label a sweep cannot run: unknown, bad overrides, or one that starts
    from another label's result (a sweep runs one method per cell).

    Raises:
        MethodError, UsageError: naming the label.
    """
    label = parse_label(label_text)
    build_options(label)
    if label.guess_from:
        raise UsageError(
            f"--method {label_text}: it starts from the result of {label.guess_from!r}, which "
            "a sweep does not run (each cell starts from a solved neighbour, the first cold); "
            "sweep a method that starts cold, e.g. pmp-continuation or a collocation label")


def run_sweep(base, lengths, durations, label_text: str, obstacle: float | None,
              stream: TextIO, *, workers: int = 1, executor: str = "local",
              scheduler: str | None = None,
              on_row: Callable[[dict, Warm | None], None] | None = None,
              done: frozenset[Cell] = frozenset(),
              warm: dict[Cell, Warm] | None = None) -> pd.DataFrame:
    """The rows (see ``solve_band``) of the cells not in ``done``, in grid order (length,
    then duration).

    Args:
        workers: bands solved in parallel (local processes or local Dask workers).
        executor: 'local' or 'dask'.
        scheduler: address of a running Dask scheduler (None: a local cluster).
        on_row: called with each row and its warm data (``solve_band``) once it is back in
            this process (each cell with one local job, each band's cells together
            otherwise).
        done: cells (L, T) solved by an earlier session: skipped, and a band of only such
            cells is not run.
        warm: the warm data of some of the ``done`` cells (``sweep_warm.load``): they start
            their neighbours as if solved in this session.
    """
    check(workers, executor, scheduler)
    tasks = pending(base, lengths, durations, label_text, obstacle, workers, done, warm)
    check_label(label_text)  # a bad label stops here, not in every worker
    if workers == 1 and executor == "local":
        rows = [r for band in tasks for r, _ in solve_band(band, stream, on_row)]
    else:
        rows = []
        for band_rows in run_stream(solve_band, tasks, workers=workers, executor=executor,
                                    scheduler=scheduler):
            for r, data in band_rows:
                print(cell_line(r), file=stream, flush=True)
                if on_row is not None:
                    on_row(r, data)
                rows.append(r)
    df = pd.DataFrame(rows, columns=list(CELL_COLUMNS))
    return df.sort_values(["step_length", "duration"], kind="stable").reset_index(drop=True)


def sweep_key(base: Scenario, label_text: str, obstacle: float | None, lengths,
              durations) -> SweepKey:
    """The key every row of this sweep carries (``sweep_table.SweepKey``)."""
    from .code_digest import DIGEST_CHARS, label_digest
    from .code_digest import file_digest as source_digest

    label = parse_label(label_text)
    code = label_digest(label.label, SPECS | {label.label: label})
    # this module builds every cell (its name, its obstacle, its warm start, its row), and
    # sweep_warm the warm starts of a resumed sweep from its stored data
    sources = "\0".join(source_digest(Path(f)) for f in (__file__, sweep_warm.__file__))
    code = hashlib.sha256(f"{code}\0{sources}".encode()).hexdigest()
    height = base.obstacle_height if obstacle is None else obstacle
    return SweepKey(base.name, base.digest(), label_text, code[:DIGEST_CHARS],
                    repr(float(height)), grid_text(lengths), grid_text(durations))
