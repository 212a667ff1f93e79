"""``gaitbench plot``: figures (PNG and PDF) from a results directory and its MCAP logs.

Per scenario, the methods overlaid: the step as a stick diagram (cf. the paper's Figs. 6,
9, 12, 13, 16, 19), torques against time (Figs. 7, 10, ...), stance-foot normal forces N_A
and N_B (Figs. 8, 11, ...), costates or multiplier estimates where logged; for the suite:
cost against runtime. Every curve is read from the MCAP logs the results table points to.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np
import pandas as pd

from .errors import UsageError
from .paths import not_its_log, note_other_files, output_dir, row_log
from .results import fill_from_logs, read_results
from .tables import canonical_order

STICK_FRAMES = 7
"""Postures drawn per stick diagram."""


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: Path) -> list[Path]:
    """Write ``fig`` as path.png and path.pdf; close it.

    Raises:
        UsageError: a file cannot be written (a read-only directory, a full disk, a
            directory in the file's place), naming it.
    """
    out = [path.with_suffix(".png"), path.with_suffix(".pdf")]
    target = path.parent
    try:
        target.mkdir(parents=True, exist_ok=True)
        for target in out:
            fig.savefig(target, dpi=150, bbox_inches="tight")
    except OSError as exc:
        raise UsageError(f"{target}: cannot write ({exc.strerror or exc})") from None
    finally:
        _plt().close(fig)
    return out


@dataclass(frozen=True)
class Run:
    """One run's log and verdict, as the figures draw it."""

    log: object
    """The ``RunLog``."""
    success: bool
    """The row's success flag (failed runs are drawn dashed)."""
    status: str
    """The row's status."""
    failed_checks: str = ""
    """The row's failed_checks: what made a converged run's motion infeasible ('' if
    nothing did)."""

    @property
    def style(self) -> dict:
        """Line style: solid when successful and feasible, dotted when converged to an
        infeasible motion, dashed and lighter when failed."""
        if not self.success:
            return {"ls": "--", "alpha": 0.6}
        return {"ls": ":" if self.failed_checks else "-", "alpha": 1.0}


def _logs(directory: Path, rows: pd.DataFrame, stream: TextIO | None = None
          ) -> dict[str, Run]:
    """The runs of ``rows`` by method, read from their logs; a row whose log file is gone is
    left out and said so on ``stream`` (a damaged log raises ``LogError``)."""
    from gaitbench.logs import read

    out = {}
    for _, r in rows.iterrows():
        path = row_log(directory, r)
        if path is None:
            continue
        if path.exists():
            ok = bool(r["success"]) if not pd.isna(r["success"]) else False
            checks = r.get("failed_checks")
            log = read(path)
            why = not_its_log(log.metadata, r["scenario"], r.get("code_digest"))
            if why:
                if stream is not None:
                    print(f"{r['scenario']}: {r['method']} left out of the figures: {why} "
                          f"({path})", file=stream)
                continue
            out[r["method"]] = Run(log, ok, "" if pd.isna(r["status"]) else r["status"],
                                   "" if pd.isna(checks) else str(checks))
        elif stream is not None:
            print(f"{r['scenario']}: {r['method']} left out of the figures: its log {path} is "
                  "missing", file=stream)
    return out


def _legend(method: str, run: Run) -> str:
    if not run.success:
        return f"{method} (failed: {run.status})"
    if run.failed_checks:
        return f"{method} (infeasible: {run.failed_checks.split('; ')[0]})"
    return method


def _cols(df: pd.DataFrame, prefix: str) -> list[str]:
    return sorted((c for c in df.columns if c.startswith(prefix + "_") and c[len(prefix) + 1:]
                   .isdigit()), key=lambda c: int(c.rsplit("_", 1)[1]))


def obstacle_curve(run: Run) -> tuple[np.ndarray, np.ndarray] | None:
    """(x, phi(x)) of the obstacle curve (eq. 24) of the scenario file attached to the log;
    None without an obstacle or when the file cannot be rebuilt."""
    import tempfile

    from gaitbench.problems import Problem, load_scenario

    try:
        (name, data), = run.log.attachments.items()
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / name
            path.write_bytes(data)
            problem = Problem(load_scenario(path))
    except Exception:  # a log without a usable scenario file: the figure goes without it
        return None
    if problem.scenario.obstacle_height <= 0.0:
        return None
    x = problem.obstacle_start + np.linspace(0.0, problem.obstacle_span, 81)
    return x, np.array([float(problem.phi(v)) for v in x])


def stick_diagram(logs: dict[str, Run], scenario: str):
    """Postures of the step per method, from /biped/state and the model's points; the
    stance foot (heel A, toe B on the ground) and the obstacle curve (eq. 24) are drawn.
    The trunk is a segment from the hip through its centre of mass G2 to twice that
    distance (the same as the Foxglove scene); a converged run that the evaluator finds
    infeasible says so in its title with its worst constraint family."""
    from gaitbench.problems.evaluator import infeasibilities
    from gaitbench.problems.model import full_model

    plt = _plt()
    model = full_model()
    obstacle = obstacle_curve(next(iter(logs.values())))
    fig, axes = plt.subplots(1, len(logs), figsize=(3.6 * len(logs), 4.2), squeeze=False,
                             sharey=True)
    for ax, (method, run) in zip(axes[0], logs.items(), strict=True):
        st = run.log.topics.get("/biped/state")
        if st is None or st.empty:
            ax.set_title(f"{method}\n(no motion logged)", fontsize=9)
            continue
        q = st[_cols(st, "q")].to_numpy()
        ankle = (0.0, model.ankle_height)
        ax.fill([model.heel_x, model.toe_x, ankle[0]], [0.0, 0.0, ankle[1]], color="0.8",
                ec="k", lw=1, zorder=3)
        for k, i in enumerate(np.linspace(0, len(q) - 1, STICK_FRAMES).round().astype(int)):
            O, G, C, D, _ = (np.array(v) for v in model.points(q[i]))
            color = plt.cm.viridis(k / max(STICK_FRAMES - 1, 1))
            ax.plot(O[0, :3], O[1, :3], "-", color=color, lw=1.5)
            ax.plot(O[0, 3:], O[1, 3:], "-", color=color, lw=1.5)
            top = O[:, 2] + 2.0 * (G[:, 2] - O[:, 2])  # as logs/scene.py draws it
            ax.plot([O[0, 2], top[0]], [O[1, 2], top[1]], "-", color=color, lw=2.5)
            ax.plot([O[0, 5], C[0, 0], D[0, 0], O[0, 5]], [O[1, 5], C[1, 0], D[1, 0], O[1, 5]],
                    "-", color=color, lw=1)
        ax.axhline(0.0, color="k", lw=0.8)
        if obstacle is not None:
            ax.fill_between(*obstacle, color="C1", alpha=0.4, lw=0, zorder=0)
            ax.plot(*obstacle, color="C1", lw=1, label="obstacle (eq. 24)")
        ax.set_aspect("equal")
        ev = run.log.metadata.get("evaluation", {})
        energy = ev.get("energy_J")
        tail = f"E = {energy:.1f} J" if isinstance(energy, float) else ""
        families = ev.get("violations")
        if run.success and isinstance(families, dict):
            failed = infeasibilities(families, ev.get("dyn_consistency"))
            if failed:
                name, value, _ = max(failed, key=lambda x: x[1] / x[2])
                tail += f", infeasible ({name} {value:.2g})"
        if not run.success:
            tail = f"FAILED: {run.status}" + (f", {tail}" if tail else "")
        ax.set_title(f"{method}\n{textwrap.fill(tail, TITLE_WIDTH)}", fontsize=9,
                     color="k" if run.success else "C3")
        ax.set_xlabel("x (m)")
    axes[0, 0].set_ylabel("y (m)")
    fig.suptitle(f"{scenario}: swing step, {STICK_FRAMES} postures from toe-off (dark) to "
                 "heel-touch (light)")
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    return fig


MARKERS = ("o", "s", "^", "v", "D", "x", "P", "*")

TITLE_WIDTH = 34
"""Characters per line of a stick panel's title: longer verdicts wrap instead of running
into the next panel's."""
"""One marker per method in the overlays, placed at staggered times: curves that coincide
(collocation-paper and pmp agree to ~1e-5) still show every method."""


def _overlay(logs: dict[str, Run], topic: str, panels: list[tuple[str, str]],
             ylabel: str, title: str, zero: bool = False,
             limits: dict[str, float] | None = None):
    """One panel per (column, panel title), every method overlaid.

    The y range follows the successful runs when there are any (a diverged failed run
    would flatten them) and the bounds +-limits[column] (drawn grey dashed); failed runs
    are dashed, and a panel says so when one leaves its axes. Lines are drawn from thick
    (first method) to thin, each with its own ``MARKERS`` at staggered times, so that
    methods whose curves coincide (collocation-paper and pmp) stay visible.
    """
    plt = _plt()
    frames = {m: (run, run.log.topics.get(topic)) for m, run in logs.items()}
    frames = {m: (r, f) for m, (r, f) in frames.items() if f is not None and not f.empty}
    if not frames or not panels:
        return None
    cols = min(len(panels), 3)
    rows = -(-len(panels) // cols)
    legend_in = 0.3 + 0.22 * (-(-len(frames) // 3))  # the legend's height below the panels
    height = 2.8 * rows + 0.5 + legend_in
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, height), squeeze=False)
    n_lines = len(frames)
    for ax, (name, panel) in zip(axes.flat, panels, strict=False):
        good, bad = [], []
        for k, (method, (run, f)) in enumerate(frames.items()):
            if name in f:
                lw = 1.0 + 1.6 * (n_lines - 1 - k) / max(n_lines - 1, 1)
                every = max(len(f) // 8, 1)
                ax.plot(f["t"], f[name], label=_legend(method, run), lw=lw,
                        color=f"C{list(logs).index(method) % 10}",
                        marker=MARKERS[k % len(MARKERS)], ms=4,
                        markevery=(k * every // max(n_lines, 1), every), **run.style)
                (good if run.success else bad).append(f[name].to_numpy(dtype=float))
        bound = (limits or {}).get(name)
        if bound is not None:
            for sign in (1.0, -1.0):
                ax.axhline(sign * bound, color="0.5", lw=0.8, ls="--")
        if good and (bad or bound is not None):
            lo = min(np.nanmin(g) for g in good)
            hi = max(np.nanmax(g) for g in good)
            if zero:
                lo, hi = min(lo, 0.0), max(hi, 0.0)
            if bound is not None:
                lo, hi = min(lo, -bound), max(hi, bound)
            pad = 0.1 * (hi - lo) or 1.0
            ax.set_ylim(lo - pad, hi + pad)
            if any(np.nanmin(b) < lo - pad or np.nanmax(b) > hi + pad for b in bad):
                ax.text(0.02, 0.97, "a failed run leaves the axes", transform=ax.transAxes,
                        ha="left", va="top", fontsize=7, color="C3")
        if zero:
            ax.axhline(0.0, color="k", lw=0.6, ls=":")
        ax.set_title(panel, fontsize=9)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylabel)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 3), fontsize=8,
               frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(title)
    fig.tight_layout(rect=(0, legend_in / height, 1, 1))
    return fig


def _active(logs: dict[str, Run]) -> list[int]:
    """Active joints (1-based) of the scenario, from the first log's run record."""
    run = next(iter(logs.values()))
    return [int(j) for j in run.log.run.get("active_joints", range(1, 7))]


def torque_panels(logs: dict[str, Run]) -> list[tuple[str, str]]:
    """(tau_j column, title) per joint; locked joints show their holding torque."""
    active = _active(logs)
    return [(f"tau_{j}", f"Q{j} (joint {j})" if j in active
             else f"joint {j}: locked, holding torque") for j in range(1, 7)]


def torque_limits(logs: dict[str, Run]) -> dict[str, float]:
    """tau_j column -> Q_j^max (N m) of the active joints, from the first log's scenario
    record (none when it has no torque_max)."""
    run = next(iter(logs.values()))
    qmax = run.log.metadata.get("scenario", {}).get("torque_max")
    if not isinstance(qmax, list | tuple) or len(qmax) != 6:
        return {}
    return {f"tau_{j}": float(qmax[j - 1]) for j in _active(logs)}


def costate_panels(logs: dict[str, Run]) -> list[tuple[str, str]]:
    """(w_i column, title): w_1..w_n conjugate to the angles q_a, w_n+1..w_2n to the
    momenta p_a (eq. 37; the control law (39) reads the latter)."""
    from gaitbench.logs.inspect import costate_columns

    active = _active(logs)
    names = costate_columns(active)
    kinds = ["angle"] * len(active) + ["momentum"] * len(active)
    return [(f"w_{i + 1}", f"{name} ({kind} of joint {name[3:]})")
            for i, (name, kind) in enumerate(zip(names, kinds, strict=True))]


def cost_vs_runtime(df: pd.DataFrame):
    """Evaluated cost against the method's runtime, one marker per run: filled when it
    converged to a feasible motion, a cross when converged to an infeasible one, hollow
    when it failed. None when no run has a runtime and a cost to place (every run failed
    before its method started): the log axis has nothing to span."""
    drawn = (df["total_s"] > 0) & np.isfinite(df["total_s"]) & np.isfinite(df["cost"])
    if not drawn.any():
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 4))
    for method, g in df.groupby("method", sort=False):
        ok = g["success"].fillna(False).astype(bool)
        feasible = g["feasible"].fillna(True).astype(bool) if "feasible" in g else ok | True
        line = ax.scatter(g.loc[ok & feasible, "total_s"], g.loc[ok & feasible, "cost"],
                          label=method)
        color = line.get_facecolor()
        ax.scatter(g.loc[ok & ~feasible, "total_s"], g.loc[ok & ~feasible, "cost"],
                   marker="x", color=color)
        ax.scatter(g.loc[~ok, "total_s"], g.loc[~ok, "cost"], facecolors="none",
                   edgecolors=color)
    ax.set_xscale("log")
    ax.set_xlabel("the method's runtime total_s (s)")
    ax.set_ylabel("cost J (eq. 31, adimensional)")
    ax.legend(fontsize=7)
    ax.set_title("cost against runtime, every run of the suite\n(filled: feasible, x: "
                 "converged but infeasible, hollow: failed)", fontsize=9)
    return fig


def plot_command(directory: str, out: str | None, stream: TextIO) -> int:
    """The ``gaitbench plot`` command; returns 0 when figures were written."""
    d = Path(directory)
    df = read_results(d)
    if df.empty:
        raise UsageError(f"{directory}: no results.csv with results (run 'gaitbench run' first)")
    df = fill_from_logs(canonical_order(df), d)  # an older table's verdicts from its logs
    try:  # every log read before any figure is written: a damaged one stops the command
        # with the earlier figures whole, not half of them replaced (crash audit)
        runs = {scenario: _logs(d, rows, stream)
                for scenario, rows in df.groupby("scenario", sort=False)}
    except ImportError as exc:
        raise UsageError(f"plot needs gaitbench.logs ({exc})") from None
    target = output_dir(out, "--out") if out else output_dir(d / "figures", "figure directory")
    written: list[Path] = []
    for scenario, logs in runs.items():
        if not logs:
            print(f"{scenario}: no readable logs, skipped", file=stream)
            continue
        figs = {
            "stick": stick_diagram(logs, scenario),
            "torques": _overlay(logs, "/biped/torque", torque_panels(logs), "torque (N m)",
                                f"{scenario}: joint torques against time (grey dashed: "
                                "+-Q_max)", limits=torque_limits(logs)),
            "contact": _overlay(logs, "/biped/contact",
                                [("N_A", "N_A: heel A of the stance foot"),
                                 ("N_B", "N_B: toe B of the stance foot")],
                                "normal force (N)",
                                f"{scenario}: stance-foot normal forces (eq. 27; N >= 0 is "
                                "eq. 29)", zero=True),
            "costates": _overlay(logs, "/biped/costate", costate_panels(logs),
                                 "w (scaled, eq. 14)",
                                 f"{scenario}: PMP costates and collocation multiplier "
                                 "estimates"),
        }
        for name, fig in figs.items():
            if fig is not None:
                written += save(fig, target / f"{scenario}_{name}")
    fig = cost_vs_runtime(df)
    if fig is None:
        print("cost_vs_runtime: no run has a runtime and a cost, skipped", file=stream)
    else:
        written += save(fig, target / "cost_vs_runtime")
    print(f"wrote {len(written)} files to {target}", file=stream)
    note_other_files(target, written, stream, (".png", ".pdf"))
    return 0
