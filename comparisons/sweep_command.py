"""``gaitbench sweep``'s command: its directory, resuming, the kept cells' warm data, the
table and the maps. The cells themselves (grid, bands, warm starts, rows) are ``sweep``'s,
and the warm data's format ``sweep_warm``'s: only those two modules' code is in a sweep's
key, so a change here leaves an open sweep resumable."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TextIO

import numpy as np
import pandas as pd

from . import sweep_warm
from .environment import stamp
from .errors import ResultsFileError, UsageError
from .executors import check
from .paths import check_outputs, directory_lock, output_dir, remove_outputs
from .specs import parse_label
from .sweep import Band, cell_name, check_label, parse_range, pending, run_sweep, sweep_key, verdict
from .sweep_table import HEADER, Cell, Kept, SweepKey, append, read_kept, row_text
from .sweep_warm import WARM_DIR, Warm

OUTPUTS = ("sweep.csv", "sweep.partial.csv", WARM_DIR, "sweep_energy.png", "sweep_energy.pdf",
           "sweep_success.png", "sweep_success.pdf")
"""The files a sweep writes into its directory (the partial file and the warm data's
directory while it runs)."""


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


NOTES_SHOWN = 10
"""Kept cells named one by one when their warm data cannot be used (the rest counted)."""


def _kept_warm(directory: Path, key: SweepKey, method: str, kept: Kept, tasks: list[Band],
               stream: TextIO) -> dict[Cell, Warm]:
    """The warm data of the kept converged cells of the bands to run (``tasks``), each
    checked (``sweep_warm.load``); the ones that cannot be used are named on ``stream``:
    their rows are kept, they only start no neighbour."""
    wanted = sorted(c for band in tasks for c in band.done & kept.converged)
    if not wanted:
        return {}
    warm, lost = {}, []
    for cell in wanted:
        data, why = sweep_warm.load(directory, cell, key, method)
        if data is None:
            lost.append((cell, why))
        else:
            warm[cell] = data
    print(f"gaitbench sweep: warm starts from {len(warm)} of the {len(wanted)} kept converged "
          f"cell(s) beside the cells to solve ({directory})", file=stream, flush=True)
    for (L, T), why in lost[:NOTES_SHOWN]:
        print(f"note: kept cell {cell_name(L, T)} cannot be a warm start (its row is kept): "
              f"{why}", file=stream)
    if len(lost) > NOTES_SHOWN:
        print(f"note: and {len(lost) - NOTES_SHOWN} more kept cell(s) cannot be warm starts",
              file=stream)
    return warm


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
    partial, warm_dir = out / "sweep.partial.csv", out / WARM_DIR
    method = parse_label(args.method).method
    lines = dict(kept.lines)
    fresh = not kept.has_header  # the first write replaces the file, header first
    if kept.dropped and kept.has_header:
        os.truncate(partial, kept.end)  # a line cut short: the next one starts after it
    done = frozenset(kept.lines)
    warm = _kept_warm(warm_dir, key, method, kept, pending(
        base, lengths, durations, args.method, args.obstacle, args.jobs, done), stream)

    unstored: list[Cell] = []

    def keep(row: dict, data: Warm | None) -> None:  # each finished cell on disk at once
        nonlocal fresh
        cell = (row["step_length"], row["duration"])
        # the entry before the line: a kept converged cell has its warm data, unless they
        # could not be stored (a resume then starts its neighbours elsewhere, and says so)
        try:
            if fresh:  # an earlier sweep's warm data go with its partial file
                sweep_warm.remove(warm_dir)
            if data is not None:
                sweep_warm.write(warm_dir, cell, key, method, data)
            else:
                sweep_warm.discard(warm_dir, cell)
        except OSError as exc:  # a full disk, no permission, a file in the directory's place
            if not unstored:
                print(f"note: cannot store the warm data of {cell_name(*cell)} in "
                      f"{warm_dir} ({exc.strerror or exc}); the sweep goes on, its cells' "
                      "rows are kept, and a resume starts no cell from one whose warm data "
                      "are missing", file=stream, flush=True)
            unstored.append(cell)
        line = row_text(row, key, started)
        append(partial, (HEADER if fresh else "") + line, fresh)
        fresh = False
        lines[cell] = line

    try:
        run_sweep(base, lengths, durations, args.method, args.obstacle, stream,
                  workers=args.jobs, executor=args.executor, scheduler=args.scheduler,
                  on_row=keep, done=done, warm=warm)
    except KeyboardInterrupt:
        if lines:  # this sweep's cells (an earlier sweep's partial file is not them)
            print(f"interrupted: the {len(lines)} finished cell(s) are in {partial}, the "
                  f"converged ones' warm data in {warm_dir} (the same command with --resume "
                  "continues the sweep)", file=stream)
        raise
    tmp = out / ".sweep.csv.tmp"
    # every cell once, in grid order, each line as it was written when its cell was done
    tmp.write_text(HEADER + "".join(lines[c] for c in sorted(lines)),
                   encoding="utf-8")
    remove_outputs(out, tuple(n for n in OUTPUTS if n not in ("sweep.partial.csv", WARM_DIR)))
    tmp.replace(out / "sweep.csv")
    # no later command reads the warm data (a finished sweep is not continued: its key
    # holds the grid), and they are large; gone before the partial file, whose presence
    # is what says the sweep is unfinished
    sweep_warm.remove(warm_dir)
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
