"""``gaitbench plot``: figures (PNG and PDF) from a results directory and its MCAP logs.

Per scenario, the methods overlaid: the step as a stick diagram (cf. the paper's Figs. 6,
9, 12, 13, 16, 19), torques against time (Figs. 7, 10, ...), stance-foot normal forces N_A
and N_B (Figs. 8, 11, ...), costates or multiplier estimates where logged; for the suite:
cost against runtime. Every curve is read from the MCAP logs the results table points to.
"""

from __future__ import annotations

from pathlib import Path
from typing import TextIO

import numpy as np
import pandas as pd

from .errors import UsageError
from .results import read_results

STICK_FRAMES = 7
"""Postures drawn per stick diagram."""


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: Path) -> list[Path]:
    """Write ``fig`` as path.png and path.pdf; close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    out = [path.with_suffix(".png"), path.with_suffix(".pdf")]
    for p in out:
        fig.savefig(p, dpi=150, bbox_inches="tight")
    _plt().close(fig)
    return out


def _logs(directory: Path, rows: pd.DataFrame) -> dict[str, object]:
    from gaitbench.logs import read

    out = {}
    for _, r in rows.iterrows():
        if pd.isna(r["log"]) or not r["log"]:
            continue
        path = Path(r["log"]) if Path(r["log"]).is_absolute() else directory / r["log"]
        if path.exists():
            out[r["method"]] = read(path)
    return out


def _cols(df: pd.DataFrame, prefix: str) -> list[str]:
    return sorted((c for c in df.columns if c.startswith(prefix + "_") and c[len(prefix) + 1:]
                   .isdigit()), key=lambda c: int(c.rsplit("_", 1)[1]))


def stick_diagram(logs: dict, scenario: str):
    """Postures of the step per method, from /biped/state and the model's points."""
    from gaitbench.problems.model import full_model

    plt = _plt()
    model = full_model()
    fig, axes = plt.subplots(1, len(logs), figsize=(4 * len(logs), 4), squeeze=False,
                             sharey=True)
    for ax, (method, log) in zip(axes[0], logs.items(), strict=True):
        st = log.topics.get("/biped/state")
        if st is None or st.empty:
            continue
        q = st[_cols(st, "q")].to_numpy()
        for k, i in enumerate(np.linspace(0, len(q) - 1, STICK_FRAMES).round().astype(int)):
            O, G, C, D, _ = (np.array(v) for v in model.points(q[i]))
            color = plt.cm.viridis(k / max(STICK_FRAMES - 1, 1))
            ax.plot(O[0, :3], O[1, :3], "-", color=color, lw=1.5)
            ax.plot(O[0, 3:], O[1, 3:], "-", color=color, lw=1.5)
            ax.plot([O[0, 2], G[0, 2]], [O[1, 2], G[1, 2]], "-", color=color, lw=2.5)
            ax.plot([O[0, 5], C[0, 0], D[0, 0], O[0, 5]], [O[1, 5], C[1, 0], D[1, 0], O[1, 5]],
                    "-", color=color, lw=1)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_aspect("equal")
        ax.set_title(method, fontsize=9)
        ax.set_xlabel("x (m)")
    axes[0, 0].set_ylabel("y (m)")
    fig.suptitle(f"{scenario}: swing step (toe-off dark to heel-touch light)")
    return fig


def _overlay(logs: dict, topic: str, columns: list[str] | None, prefix: str | None,
             ylabel: str, title: str):
    plt = _plt()
    frames = {m: log.topics.get(topic) for m, log in logs.items()}
    frames = {m: f for m, f in frames.items() if f is not None and not f.empty}
    if not frames:
        return None
    names = columns or _cols(next(iter(frames.values())), prefix)
    cols = min(len(names), 3)
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 2.8 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names, strict=False):
        for method, f in frames.items():
            if name in f:
                ax.plot(f["t"], f[name], label=method, lw=1.2)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylabel)
    for ax in list(axes.flat)[len(names):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def cost_vs_runtime(df: pd.DataFrame):
    """Evaluated cost against total runtime, one marker per run, filled when successful."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 4))
    for method, g in df.groupby("method", sort=False):
        ok = g["success"].fillna(False).astype(bool)
        line = ax.scatter(g.loc[ok, "total_s"], g.loc[ok, "cost"], label=method)
        ax.scatter(g.loc[~ok, "total_s"], g.loc[~ok, "cost"], facecolors="none",
                   edgecolors=line.get_facecolor())
    ax.set_xscale("log")
    ax.set_xlabel("total runtime (s)")
    ax.set_ylabel("cost J (eq. 31)")
    ax.legend(fontsize=7)
    ax.set_title("cost against runtime (hollow: failed)")
    return fig


def plot_command(directory: str, out: str | None, stream: TextIO) -> int:
    """The ``gaitbench plot`` command; returns 0 when figures were written."""
    d = Path(directory)
    df = read_results(d)
    if df.empty:
        raise UsageError(f"{directory}: no results.csv with results (run 'gaitbench run' first)")
    target = Path(out) if out else d / "figures"
    written: list[Path] = []
    for scenario, rows in df.groupby("scenario", sort=False):
        try:
            logs = _logs(d, rows)
        except ImportError as exc:
            raise UsageError(f"plot needs gaitbench.logs ({exc})") from None
        if not logs:
            print(f"{scenario}: no readable logs, skipped", file=stream)
            continue
        figs = {
            "stick": stick_diagram(logs, scenario),
            "torques": _overlay(logs, "/biped/torque", None, "tau", "Q (N m)",
                                f"{scenario}: actuating torques"),
            "contact": _overlay(logs, "/biped/contact", ["N_A", "N_B"], None, "N",
                                f"{scenario}: stance-foot normal forces"),
            "costates": _overlay(logs, "/biped/costate", None, "w", "w",
                                 f"{scenario}: costates / multiplier estimates"),
        }
        for name, fig in figs.items():
            if fig is not None:
                written += save(fig, target / f"{scenario}_{name}")
    written += save(cost_vs_runtime(df), target / "cost_vs_runtime")
    print(f"wrote {len(written)} files to {target}", file=stream)
    return 0
