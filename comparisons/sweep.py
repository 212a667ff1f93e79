"""``gaitbench sweep``: a grid over step length and swing time, energy and success maps.

Each cell is the base scenario with (L, T) replaced. Cells are solved in serpentine order
and each starts from an already solved neighbour on the grid (nearest first), so the sweep
follows the optimum as the end conditions change. A cell whose end state is unreachable or
whose solve fails is a row with success = False.

In parallel (--jobs N, or a Dask cluster) the step lengths are cut into N contiguous bands,
one task each; warm starts stay inside a band, so each band's first cell starts cold. With
one job there is one band: the whole grid is one serpentine.

Each finished cell is appended to ``sweep.partial.csv`` at once; ``--resume`` continues an
interrupted sweep from it (``sweep_table``: a kept cell is never solved again, and only a
sweep with the same key may be continued). The kept cells' solutions are not stored, so in
a resumed sweep the first cell solved in each band starts cold, and the others from a
neighbour solved in the same session.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np
import pandas as pd

from gaitbench.problems import Scenario

from .environment import stamp
from .errors import ResultsFileError, UsageError
from .executors import check
from .executors import stream as run_stream
from .paths import check_outputs, directory_lock, output_dir, remove_outputs
from .specs import SPECS, build_options, parse_label
from .sweep_table import (
    CELL_COLUMNS,
    HEADER,
    Cell,
    Kept,
    SweepKey,
    append,
    grid_text,
    read_kept,
    row_text,
)

MAX_COUNT = 1000
"""Most values on one axis of a sweep (a million cells in all; one cell is ~1 s)."""

OUTPUTS = ("sweep.csv", "sweep.partial.csv", "sweep_energy.png", "sweep_energy.pdf",
           "sweep_success.png", "sweep_success.pdf")
"""The files a sweep writes into its directory (the partial file while it runs)."""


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


def bands(base: Scenario, lengths, durations, label: str, obstacle: float | None,
          count: int, done: frozenset[Cell] = frozenset()) -> list[Band]:
    """The grid cut into ``count`` bands of contiguous step lengths (fewer if there are
    fewer lengths), each told which of its cells are ``done``."""
    groups = [g for g in np.array_split(np.asarray(lengths, float), max(count, 1)) if g.size]
    out = []
    for k, g in enumerate(groups):
        ls, ts = tuple(float(v) for v in g), tuple(float(v) for v in durations)
        mine = frozenset(c for c in done if c[0] in ls)
        out.append(Band(base, ls, ts, label, obstacle, k, mine))
    return out


def solve_band(band: Band, stream: TextIO | None = None,
               on_row: Callable[[dict], None] | None = None) -> list[dict]:
    """One row per cell of the band: step_length, duration, band, success (the solver's
    test), feasible (the evaluator's, ``problems.evaluator.FEASIBILITY_TOL``), status,
    energy_J (J), max_violation (unit of worst_constraint's family), worst_constraint,
    failed_checks (``results.failed_checks``: what made a motion infeasible), solve_s (s),
    iterations (the solver's, every attempt of the cell), warm_from (the cell whose
    solution it started from, ``L0.500_T0.320``; empty for a cold start), and
    message: why the cell failed (the solver's reason, or the error that left it without
    a problem, e.g. an unreachable step). The band's ``done`` cells are skipped: no row,
    and no warm start from them (their solutions are not at hand). ``on_row`` is called
    with each row as its cell is done."""
    from gaitbench.methods import solve
    from gaitbench.methods.interrupts import honour_stop
    from gaitbench.problems import Problem
    from gaitbench.problems.evaluator import worst_family

    from .results import failed_checks

    label = parse_label(band.label)
    options = build_options(label)
    lengths, durations = band.lengths, band.durations
    solved: dict[tuple[int, int], object] = {}
    rows = []
    for i, j in _order(len(lengths), len(durations)):
        L, T = lengths[i], durations[j]
        if (L, T) in band.done:
            continue
        changes = dict(name=f"{band.base.name}_L{L:.3f}_T{T:.3f}", step_length=L, duration=T)
        if band.obstacle is not None:
            changes["obstacle_height"] = band.obstacle
        near = sorted(solved, key=lambda c: abs(c[0] - i) + abs(c[1] - j))
        warm = near[0] if near else None
        row = dict(step_length=L, duration=T, band=band.index, success=False,
                   feasible=None, status="error", energy_J=math.nan, max_violation=math.nan,
                   worst_constraint="", failed_checks="", solve_s=math.nan,
                   iterations=math.nan, warm_from="", message="")
        try:
            problem = Problem(dataclasses.replace(band.base, **changes))
            res = solve(problem, label.method, options, solved.get(warm))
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
                       f"L{lengths[warm[0]]:.3f}_T{durations[warm[1]]:.3f}")
            if res.success:
                solved[(i, j)] = res
        except Exception as exc:  # an unreachable step is a cell, not a crash
            honour_stop()  # ... but an interrupt lost as an error is a stop
            row["message"] = f"{type(exc).__name__}: {exc}".splitlines()[0]
        rows.append(row)
        if stream is not None:
            print(cell_line(row), file=stream, flush=True)
        if on_row is not None:
            on_row(row)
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
              on_row: Callable[[dict], None] | None = None,
              done: frozenset[Cell] = frozenset()) -> pd.DataFrame:
    """The rows (see ``solve_band``) of the cells not in ``done``, in grid order (length,
    then duration).

    Args:
        workers: bands solved in parallel (local processes or local Dask workers).
        executor: 'local' or 'dask'.
        scheduler: address of a running Dask scheduler (None: a local cluster).
        on_row: called with each row once it is back in this process (each cell with one
            local job, each band's cells together otherwise).
        done: cells (L, T) solved by an earlier session: skipped, and a band of only such
            cells is not run.
    """
    check(workers, executor, scheduler)
    tasks = [b for b in bands(base, lengths, durations, label_text, obstacle, workers, done)
             if len(b.done) < len(b.lengths) * len(b.durations)]
    check_label(label_text)  # a bad label stops here, not in every worker
    if workers == 1 and executor == "local":
        rows = [r for band in tasks for r in solve_band(band, stream, on_row)]
    else:
        rows = []
        for band_rows in run_stream(solve_band, tasks, workers=workers, executor=executor,
                                    scheduler=scheduler):
            for r in band_rows:
                print(cell_line(r), file=stream, flush=True)
                if on_row is not None:
                    on_row(r)
            rows += band_rows
    df = pd.DataFrame(rows, columns=list(CELL_COLUMNS))
    return df.sort_values(["step_length", "duration"], kind="stable").reset_index(drop=True)


def _map(df: pd.DataFrame, column: str, title: str, cmap: str, limits=(None, None)):
    from .figures import _plt

    plt = _plt()
    # unstack keeps every cell of the grid: a failed cell is blank, not a missing column
    grid = (df.drop_duplicates(["duration", "step_length"])
            .set_index(["duration", "step_length"])[column].astype(float).unstack())
    values = grid.to_numpy(dtype=float)
    fig, ax = plt.subplots(figsize=(5, 4))
    im = ax.imshow(values, origin="lower", aspect="auto", cmap=cmap, extent=None,
                   vmin=limits[0], vmax=limits[1])
    for (i, j), v in np.ndenumerate(values):
        r, g, b, _ = im.cmap(im.norm(v)) if not np.isnan(v) else (1.0, 1.0, 1.0, 1.0)
        dark = 0.299 * r + 0.587 * g + 0.114 * b < 0.5
        if column == "ok":
            text = {1.0: "ok", 0.5: "infeasible"}.get(v, "failed")
        else:
            text = "failed" if np.isnan(v) else f"{v:.3g}"
        ax.text(j, i, text, ha="center", va="center", fontsize=8, color="w" if dark else "k")
    ax.set_xticks(range(len(grid.columns)), [f"{v:.3f}" for v in grid.columns], rotation=45)
    ax.set_yticks(range(len(grid.index)), [f"{v:.3f}" for v in grid.index])
    ax.set_xlabel("step length L (m)")
    ax.set_ylabel("swing time T (s)")
    ax.set_title(title)
    fig.colorbar(im, ax=ax)
    return fig


def sweep_key(base: Scenario, label_text: str, obstacle: float | None, lengths,
              durations) -> SweepKey:
    """The key every row of this sweep carries (``sweep_table.SweepKey``)."""
    from .code_digest import DIGEST_CHARS, label_digest
    from .code_digest import file_digest as source_digest

    label = parse_label(label_text)
    code = label_digest(label.label, SPECS | {label.label: label})
    # this module builds every cell (its name, its obstacle, its warm start, its row)
    code = hashlib.sha256(f"{code}\0{source_digest(Path(__file__))}".encode()).hexdigest()
    height = base.obstacle_height if obstacle is None else obstacle
    return SweepKey(base.name, base.digest(), label_text, code[:DIGEST_CHARS],
                    repr(float(height)), grid_text(lengths), grid_text(durations))


def sweep_command(args, stream: TextIO) -> int:
    """The ``gaitbench sweep`` command."""
    from gaitbench.problems import get_scenario

    resume = getattr(args, "resume", False)
    if resume and args.overwrite:
        raise UsageError("--resume keeps the finished cells of an interrupted sweep, "
                         "--overwrite discards them: give one of the two")
    lengths = parse_range(args.lengths, "--lengths")
    durations = parse_range(args.durations, "--durations")
    if (lengths <= 0).any() or (durations <= 0).any():
        raise UsageError("--lengths and --durations must be positive")
    base = get_scenario(args.scenario)
    if args.obstacle is not None and not (math.isfinite(args.obstacle) and args.obstacle >= 0):
        raise UsageError(f"--obstacle {args.obstacle}: need a finite height >= 0 (m)")
    check_label(args.method)
    check(args.jobs, args.executor, args.scheduler)
    key = sweep_key(base, args.method, args.obstacle, lengths, durations)
    grid = {(float(L), float(T)) for L in lengths for T in durations}
    out = output_dir(args.out, "--out")
    with directory_lock(out):  # one writing command per directory
        partial = out / "sweep.partial.csv"
        if resume:
            kept = _resumable(out, key, grid, stream)
            if kept is None:
                return _finished_code(out / "sweep.csv")
        else:
            if partial.exists() and not args.overwrite:
                raise UsageError(f"{partial} exists (an interrupted sweep's finished cells): "
                                 "pass --resume to continue it, --overwrite to start again, "
                                 "or choose another --out")
            check_outputs(out, OUTPUTS, args.overwrite)
            kept = Kept({}, False, 0, "")
        return _sweep_in(args, base, key, lengths, durations, out, stream, kept)


def _resumable(out: Path, key: SweepKey, grid: set[Cell], stream: TextIO) -> Kept | None:
    """The cells that ``--resume`` keeps, once checked; None when ``out`` holds this sweep
    finished (nothing to resume).

    Raises:
        UsageError: the files of ``out`` are another sweep's.
        ResultsFileError: a damaged table (``sweep_table.read_kept``), or a sweep.csv that
            lacks cells with no sweep.partial.csv beside it.
    """
    partial, finished = out / "sweep.partial.csv", out / "sweep.csv"
    if partial.exists():
        kept = read_kept(partial, key, grid)
        if kept.dropped:
            print(f"note: {kept.dropped}", file=stream)
        print(f"gaitbench sweep: resuming {partial}: {len(kept.lines)} of {len(grid)} cell(s) "
              f"kept, {len(grid) - len(kept.lines)} to solve", file=stream, flush=True)
        return kept
    if finished.exists():
        done = read_kept(finished, key, grid)
        if done.dropped:
            raise ResultsFileError(f"{finished}: its last line has no line end, which a "
                                   "finished sweep's table never lacks (it is written whole): "
                                   "it is damaged (--overwrite starts the sweep again)")
        if len(done.lines) < len(grid):
            raise ResultsFileError(
                f"{finished}: holds {len(done.lines)} of the {len(grid)} cells of this sweep "
                "and no sweep.partial.csv is beside it, so there is nothing to resume from "
                "(--overwrite starts the sweep again)")
        print(f"gaitbench sweep: nothing to resume: {finished} holds every cell of this sweep "
              "(files kept as they are)", file=stream)
        return None
    print(f"gaitbench sweep: nothing to resume in {out} (no sweep.partial.csv): starting the "
          "sweep", file=stream, flush=True)
    check_outputs(out, OUTPUTS, False)
    return Kept({}, False, 0, "")


def _finished_code(path: Path) -> int:
    """The exit code of the sweep in ``path``: 1 when a cell failed, as after solving."""
    success = pd.read_csv(path, dtype={"success": str}, keep_default_na=False)["success"]
    return 0 if (success == "True").all() else 1


def _sweep_in(args, base, key: SweepKey, lengths, durations, out: Path, stream: TextIO,
              kept: Kept) -> int:
    """``sweep_command`` once its directory is held and checked; ``kept``: the cells of
    an earlier session that this one continues (none unless --resume)."""
    from .figures import save

    started = stamp()  # before the first solve: a commit made while it runs is not its code
    partial = out / "sweep.partial.csv"
    lines = dict(kept.lines)
    fresh = not kept.has_header  # the first write replaces the file, header first
    if kept.dropped and kept.has_header:
        os.truncate(partial, kept.end)  # a line cut short: the next one starts after it

    def keep(row: dict) -> None:  # each finished cell on disk at once: Ctrl-C keeps it
        nonlocal fresh
        line = row_text(row, key, started)
        append(partial, (HEADER if fresh else "") + line, fresh)
        fresh = False
        lines[(row["step_length"], row["duration"])] = line

    try:
        run_sweep(base, lengths, durations, args.method, args.obstacle, stream,
                  workers=args.jobs, executor=args.executor, scheduler=args.scheduler,
                  on_row=keep, done=frozenset(kept.lines))
    except KeyboardInterrupt:
        if lines:  # this sweep's cells (an earlier sweep's partial file is not them)
            print(f"interrupted: the {len(lines)} finished cell(s) are in {partial} (the "
                  "same command with --resume continues the sweep)", file=stream)
        raise
    tmp = out / ".sweep.csv.tmp"
    # every cell once, in grid order, each line as it was written when its cell was done
    tmp.write_text(HEADER + "".join(lines[c] for c in sorted(lines)),
                   encoding="utf-8")
    remove_outputs(out, tuple(n for n in OUTPUTS if n != "sweep.partial.csv"))
    tmp.replace(out / "sweep.csv")
    partial.unlink(missing_ok=True)
    df = pd.read_csv(out / "sweep.csv", dtype={"success": str, "feasible": str})
    df = df.assign(success=df["success"] == "True", feasible=df["feasible"] == "True")
    energy = df.assign(energy_J=df["energy_J"].where(df["success"]))
    save(_map(energy, "energy_J", f"{base.name}, {args.method}: energy E (J), converged "
              "cells", "viridis"), out / "sweep_energy")
    ok = [{"ok": 1.0, "infeasible": 0.5}.get(verdict(s, f), 0.0)
          for s, f in zip(df["success"], df["feasible"], strict=True)]
    save(_map(df.assign(ok=ok), "ok", f"{base.name}, {args.method}:\nok (1) / converged "
              "but infeasible (0.5) / failed (0)", "RdYlGn", (0.0, 1.0)),
         out / "sweep_success")
    resumed = f" ({len(kept.lines)} cell(s) kept from {partial.name})" if kept.lines else ""
    print(f"wrote {out}/sweep.csv{resumed}, sweep_energy.png/pdf, sweep_success.png/pdf",
          file=stream)
    return 0 if df["success"].all() else 1
