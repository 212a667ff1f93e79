"""``gaitbench sweep``: a grid over step length and swing time, energy and success maps.

Each cell is the base scenario with (L, T) replaced. Cells are solved in serpentine order
and each starts from an already solved neighbour on the grid (nearest first), so the sweep
follows the optimum as the end conditions change. A cell whose end state is unreachable or
whose solve fails is a row with success = False.

In parallel (--jobs N, or a Dask cluster) the step lengths are cut into N contiguous bands,
one task each; warm starts stay inside a band, so each band's first cell starts cold. With
one job there is one band: the whole grid is one serpentine.
"""

from __future__ import annotations

import dataclasses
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
from .errors import UsageError
from .executors import check
from .executors import stream as run_stream
from .paths import check_outputs, directory_lock, output_dir, remove_outputs
from .specs import build_options, parse_label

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


def bands(base: Scenario, lengths, durations, label: str, obstacle: float | None,
          count: int) -> list[Band]:
    """The grid cut into ``count`` bands of contiguous step lengths (fewer if there are
    fewer lengths)."""
    groups = [g for g in np.array_split(np.asarray(lengths, float), max(count, 1)) if g.size]
    return [Band(base, tuple(float(v) for v in g), tuple(float(v) for v in durations), label,
                 obstacle, k) for k, g in enumerate(groups)]


def solve_band(band: Band, stream: TextIO | None = None,
               on_row: Callable[[dict], None] | None = None) -> list[dict]:
    """One row per cell of the band: step_length, duration, band, success (the solver's
    test), feasible (the evaluator's, ``problems.evaluator.FEASIBILITY_TOL``), status,
    energy_J (J), max_violation (unit of worst_constraint's family), worst_constraint,
    failed_checks (``results.failed_checks``: what made a motion infeasible), solve_s (s),
    iterations (the solver's, every attempt of the cell), warm_from, and
    message: why the cell failed (the solver's reason, or the error that left it without
    a problem, e.g. an unreachable step). ``on_row`` is called with each row as its cell
    is done."""
    from gaitbench.methods import solve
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
              on_row: Callable[[dict], None] | None = None) -> pd.DataFrame:
    """The sweep's rows (see ``solve_band``), in grid order (length, then duration).

    Args:
        workers: bands solved in parallel (local processes or local Dask workers).
        executor: 'local' or 'dask'.
        scheduler: address of a running Dask scheduler (None: a local cluster).
        on_row: called with each row once it is back in this process (each cell with one
            local job, each band's cells together otherwise).
    """
    check(workers, executor, scheduler)
    tasks = bands(base, lengths, durations, label_text, obstacle, workers)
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
    df = pd.DataFrame(rows)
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


def with_provenance(df: pd.DataFrame, scenario: str, label: str,
                    started: dict[str, str]) -> pd.DataFrame:
    """``df`` with the base scenario, the method label (with its overrides) and
    ``started``, the ``environment.stamp()`` (date, cpu, versions, commit) taken when the
    sweep began (a commit made while it runs is not the code it ran), as columns, so that
    a sweep.csv names what produced it."""
    return df.assign(scenario=scenario, method=label, **started)


def sweep_command(args, stream: TextIO) -> int:
    """The ``gaitbench sweep`` command."""
    from gaitbench.problems import get_scenario

    lengths = parse_range(args.lengths, "--lengths")
    durations = parse_range(args.durations, "--durations")
    if (lengths <= 0).any() or (durations <= 0).any():
        raise UsageError("--lengths and --durations must be positive")
    base = get_scenario(args.scenario)
    if args.obstacle is not None and not (math.isfinite(args.obstacle) and args.obstacle >= 0):
        raise UsageError(f"--obstacle {args.obstacle}: need a finite height >= 0 (m)")
    check_label(args.method)
    check(args.jobs, args.executor, args.scheduler)
    out = output_dir(args.out, "--out")
    with directory_lock(out):  # one writing command per directory
        check_outputs(out, OUTPUTS, args.overwrite)
        return _sweep_in(args, base, lengths, durations, out, stream)


def _sweep_in(args, base, lengths, durations, out: Path, stream: TextIO) -> int:
    """``sweep_command`` once its directory is held and checked."""
    from .figures import save

    started = stamp()
    partial = out / "sweep.partial.csv"
    kept: list[dict] = []

    def keep(row: dict) -> None:  # each finished cell on disk at once: Ctrl-C keeps it
        kept.append(row)
        text = with_provenance(pd.DataFrame([row]), base.name, args.method, started).to_csv(
            header=len(kept) == 1, index=False)
        # one write(2) per cell, so that a kill cannot leave half a line (pandas writes in
        # pieces)
        flags = os.O_WRONLY | os.O_CREAT | (os.O_APPEND if len(kept) > 1 else os.O_TRUNC)
        fd = os.open(partial, flags, 0o666)
        try:
            data = text.encode("utf-8")
            while data:  # a regular file takes it whole; loop only for a short write
                data = data[os.write(fd, data):]
        finally:
            os.close(fd)

    try:
        df = run_sweep(base, lengths, durations, args.method, args.obstacle, stream,
                       workers=args.jobs, executor=args.executor, scheduler=args.scheduler,
                       on_row=keep)
    except KeyboardInterrupt:
        if kept:  # this sweep's cells (an earlier sweep's partial file is not them)
            print(f"interrupted: the {len(kept)} finished cell(s) are in {partial}",
                  file=stream)
        raise
    df = with_provenance(df, base.name, args.method, started)
    tmp = out / ".sweep.csv.tmp"
    df.to_csv(tmp, index=False)
    remove_outputs(out, tuple(n for n in OUTPUTS if n != "sweep.partial.csv"))
    tmp.replace(out / "sweep.csv")
    partial.unlink(missing_ok=True)
    energy = df.assign(energy_J=df["energy_J"].where(df["success"]))
    save(_map(energy, "energy_J", f"{base.name}, {args.method}: energy E (J), converged "
              "cells", "viridis"), out / "sweep_energy")
    ok = [{"ok": 1.0, "infeasible": 0.5}.get(verdict(s, f), 0.0)
          for s, f in zip(df["success"], df["feasible"], strict=True)]
    save(_map(df.assign(ok=ok), "ok", f"{base.name}, {args.method}:\nok (1) / converged "
              "but infeasible (0.5) / failed (0)", "RdYlGn", (0.0, 1.0)),
         out / "sweep_success")
    print(f"wrote {out}/sweep.csv, sweep_energy.png/pdf, sweep_success.png/pdf", file=stream)
    return 0 if df["success"].all() else 1
