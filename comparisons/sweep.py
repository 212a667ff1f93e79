"""``gaitbench sweep``: a grid over step length and swing time, energy and success maps.

Each cell is the base scenario with (L, T) replaced. Cells are solved in serpentine order
and each starts from an already solved neighbour on the grid (nearest first), so the sweep
follows the optimum as the end conditions change. A cell whose end state is unreachable or
whose solve fails is a row with success = False.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TextIO

import numpy as np
import pandas as pd

from .errors import UsageError
from .specs import build_options, parse_label


def parse_range(text: str, what: str) -> np.ndarray:
    """START:STOP:COUNT -> COUNT evenly spaced values (a single number is one value)."""
    try:
        parts = [float(v) for v in text.split(":")]
    except ValueError:
        raise UsageError(f"{what}: {text!r} is not START:STOP:COUNT") from None
    if len(parts) == 1:
        return np.array(parts)
    if len(parts) != 3 or parts[2] < 1 or parts[2] != int(parts[2]):
        raise UsageError(f"{what}: {text!r} is not START:STOP:COUNT with COUNT >= 1")
    return np.linspace(parts[0], parts[1], int(parts[2]))


def _order(nl: int, nt: int) -> list[tuple[int, int]]:
    return [(i, j if i % 2 == 0 else nt - 1 - j) for i in range(nl) for j in range(nt)]


def run_sweep(base, lengths, durations, label_text: str, obstacle: float | None,
              stream: TextIO) -> pd.DataFrame:
    """One row per (L, T): success, status, energy_J, max_violation, solve_s, warm_from."""
    from gaitbench.methods import solve
    from gaitbench.problems import Problem

    label = parse_label(label_text)
    options = build_options(label)
    solved: dict[tuple[int, int], object] = {}
    rows = []
    for i, j in _order(len(lengths), len(durations)):
        L, T = float(lengths[i]), float(durations[j])
        changes = dict(name=f"{base.name}_L{L:.3f}_T{T:.3f}", step_length=L, duration=T)
        if obstacle is not None:
            changes["obstacle_height"] = obstacle
        near = sorted(solved, key=lambda c: abs(c[0] - i) + abs(c[1] - j))
        warm = near[0] if near else None
        row = dict(step_length=L, duration=T, success=False, status="error", energy_J=math.nan,
                   max_violation=math.nan, solve_s=math.nan, warm_from="", message="")
        try:
            problem = Problem(dataclasses.replace(base, **changes))
            res = solve(problem, label.method, options, solved.get(warm))
            ev = res.evaluation
            row.update(success=bool(res.success), status=res.status,
                       energy_J=ev.energy_J if ev else math.nan,
                       max_violation=ev.max_violation if ev else math.nan,
                       solve_s=res.stats.get("solve_s", math.nan),
                       warm_from="" if warm is None else
                       f"L{lengths[warm[0]]:.3f}_T{durations[warm[1]]:.3f}")
            if res.success:
                solved[(i, j)] = res
        except Exception as exc:  # an unreachable step is a cell, not a crash
            row["message"] = f"{type(exc).__name__}: {exc}".splitlines()[0]
        rows.append(row)
        print(f"L={L:.3f} T={T:.3f} {'ok' if row['success'] else 'FAIL':<4} "
              f"E={row['energy_J']:.2f} J {row['status']}", file=stream, flush=True)
    return pd.DataFrame(rows)


def _map(df: pd.DataFrame, column: str, title: str, cmap: str):
    from .figures import _plt

    plt = _plt()
    grid = df.pivot_table(index="duration", columns="step_length", values=column,
                          aggfunc="first")
    fig, ax = plt.subplots(figsize=(5, 4))
    im = ax.imshow(grid.to_numpy(dtype=float), origin="lower", aspect="auto", cmap=cmap,
                   extent=None)
    ax.set_xticks(range(len(grid.columns)), [f"{v:.3f}" for v in grid.columns], rotation=45)
    ax.set_yticks(range(len(grid.index)), [f"{v:.3f}" for v in grid.index])
    ax.set_xlabel("step length L (m)")
    ax.set_ylabel("swing time T (s)")
    ax.set_title(title)
    fig.colorbar(im, ax=ax)
    return fig


def sweep_command(args, stream: TextIO) -> int:
    """The ``gaitbench sweep`` command."""
    from gaitbench.problems import get_scenario

    from .figures import save

    lengths = parse_range(args.lengths, "--lengths")
    durations = parse_range(args.durations, "--durations")
    if (lengths <= 0).any() or (durations <= 0).any():
        raise UsageError("--lengths and --durations must be positive")
    base = get_scenario(args.scenario)
    df = run_sweep(base, lengths, durations, args.method, args.obstacle, stream)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    df.to_csv(out / "sweep.csv", index=False)
    energy = df.assign(energy_J=df["energy_J"].where(df["success"]))
    save(_map(energy, "energy_J", f"{base.name}: energy E (J), solved cells", "viridis"),
         out / "sweep_energy")
    save(_map(df.assign(ok=df["success"].astype(float)), "ok", "success (1) / failure (0)",
              "RdYlGn"), out / "sweep_success")
    print(f"wrote {out}/sweep.csv, sweep_energy.png/pdf, sweep_success.png/pdf", file=stream)
    return 0 if df["success"].all() else 1
