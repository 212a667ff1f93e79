"""What the paper says its motions look like, checked on ours.

    gaitbench features RUN_DIR [--format markdown|csv]

Section 5 describes each optimal motion in words (the sign of a torque, where the weight
goes, what the swing foot does first). Each such statement is coded here as one measure
on the motion a run's MCAP log records (the evaluator's fine grid) and a test with a
threshold fixed before any of our motions was measured against it (one exception, said
below):

- "positive" over the swing: the quantity > 0 on at least 95 % of the samples; normal
  forces that "remain positive": none below minus the evaluator's contact tolerance
  (``FEASIBILITY_TOL``, 1 % of the weight). This one was first >= 0 and was changed after
  the first use showed the hard methods' between-node -0.0 to -0.3 N counted as failures,
  an error the evaluator itself does not resolve;
- "just before the final time": the peak of |Q| lies in the last quarter of the swing;
- "at the beginning": the mean over the first 10 % of the swing;
- "nearly immobilized at mid-transfer": |dq1(T/2)| at most a quarter of the mean end rate;
- a weight "transfer from heel to forefoot": the toe's share N_B / (N_A + N_B) of the
  normal force below one half at toe-off and above it at heel-touch; "does not occur":
  the share on the same side of one half at both ends;
- a "noticeably marked" foot rotation: q6 ranges over at least 10 deg.

Every run with a log is measured, failed ones too (their motion is the solver's last
iterate; the table says which runs failed).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np
import pandas as pd

from gaitbench.logs.reader import read
from gaitbench.problems.evaluator import FEASIBILITY_TOL
from gaitbench.problems.model import full_model

from .errors import UsageError
from .paths import not_its_log, row_log
from .results import fill_from_logs, read_results
from .tables import canonical_order


@dataclass(frozen=True)
class Motion:
    """One run's fine-grid samples, as read from its log."""

    t: np.ndarray
    """Time (s), K samples."""
    q: np.ndarray
    """Joint angles (K, 6), rad."""
    dq: np.ndarray
    """Joint rates (K, 6), rad/s."""
    tau: np.ndarray
    """Joint torques (K, 6), N m (locked joints: the holding torque)."""
    N_A: np.ndarray
    """Heel normal force of the stance foot (K,), N."""
    N_B: np.ndarray
    """Toe normal force (K,), N."""
    clearance: float = math.nan
    """How far the swing foot's sole points enter the ground or obstacle at worst (m, > 0
    inside), the evaluator's verdict recorded in the log (NaN when it has none)."""

    @property
    def toe_share(self) -> np.ndarray:
        """N_B / (N_A + N_B): the toe's share of the stance foot's normal force."""
        return self.N_B / (self.N_A + self.N_B)

    def swing_toe(self) -> np.ndarray:
        """Position (K, 2) of the swing toe D in the model frame (m)."""
        f = full_model()
        return np.array([np.array(f.points(q)[3]).ravel() for q in self.q])


def motion_from_log(path_or_log) -> Motion | None:
    """The motion of one log (a path, or a ``RunLog`` already read), or None when it holds
    no state samples."""
    log = read(path_or_log) if isinstance(path_or_log, str | Path) else path_or_log
    st, tq, ct = (log.topics.get(k) for k in ("/biped/state", "/biped/torque",
                                               "/biped/contact"))
    if st is None or st.empty or tq is None or ct is None:
        return None

    def cols(df, prefix):
        return df[[f"{prefix}_{i}" for i in range(1, 7)]].to_numpy(float)

    verdict = (log.metadata.get("evaluation") or {}).get("violations") or {}
    return Motion(st["t"].to_numpy(float), cols(st, "q"), cols(st, "dq"), cols(tq, "tau"),
                  ct["N_A"].to_numpy(float), ct["N_B"].to_numpy(float),
                  float(verdict.get("clearance", math.nan)))


POSITIVE_SHARE = 0.95
"""'Positive' over the swing: on at least this share of the samples."""
LATE = 0.75
"""'Just before the final time': the peak at t >= LATE T."""
EARLY = 0.10
"""'At the beginning': the mean over t <= EARLY T."""
STILL = 0.25
"""'Nearly immobilized': |dq1(T/2)| <= STILL x the mean of |dq1| at the ends."""
MARKED_DEG = 10.0
"""A 'noticeably marked' rotation of the swing foot: q6 ranges over at least this."""


def _positive(x: np.ndarray) -> tuple[str, bool]:
    share = float(np.mean(x > 0))
    return f"{100 * share:.0f} % > 0 [{x.min():.0f}, {x.max():.0f}]", share >= POSITIVE_SHARE


def _late_peak(m: Motion, joints: tuple[int, ...]) -> tuple[str, bool]:
    T = m.t[-1]
    at = [float(m.t[np.argmax(np.abs(m.tau[:, j]))] / T) for j in joints]
    return "peak at t/T " + ", ".join(f"{a:.2f}" for a in at), all(a >= LATE for a in at)


def _contact(m: Motion) -> tuple[str, bool]:
    low = float(min(m.N_A.min(), m.N_B.min()))
    return f"min {low:.1f} N", low >= -FEASIBILITY_TOL["contact_A"]


def _avoided(m: Motion) -> tuple[str, bool]:
    """The collision zone avoided: the clearance (25) within its tolerance, and the
    contact held too, as the statement says."""
    text, held = _contact(m)
    inside = m.clearance
    ok = bool(math.isfinite(inside) and inside <= FEASIBILITY_TOL["clearance"])
    return f"{1e3 * inside:.2f} mm into the zone at worst, {text}", ok and held


def _early_toe(m: Motion) -> tuple[str, bool]:
    D = m.swing_toe()
    v = np.gradient(D, m.t, axis=0)[m.t <= EARLY * m.t[-1]].mean(axis=0)
    return f"v_D ({v[0]:+.2f}, {v[1]:+.2f}) m/s", bool(v[0] < 0 and v[1] > 0)


def _still_mid(m: Motion) -> tuple[str, bool]:
    mid = abs(float(np.interp(m.t[-1] / 2, m.t, m.dq[:, 0])))
    ends = 0.5 * (abs(m.dq[0, 0]) + abs(m.dq[-1, 0]))
    return f"|dq1(T/2)| {mid:.2f} of {ends:.2f} rad/s", mid <= STILL * ends


def _transfer(m: Motion) -> tuple[str, bool]:
    s = m.toe_share
    return f"toe share {s[0]:.2f} -> {s[-1]:.2f}", bool(s[0] < 0.5 < s[-1])


def _no_transfer(m: Motion) -> tuple[str, bool]:
    s = m.toe_share
    return f"toe share {s[0]:.2f} -> {s[-1]:.2f}", bool((s[0] < 0.5) == (s[-1] < 0.5))


def _foot_rotation(m: Motion) -> tuple[str, bool]:
    r = math.degrees(float(np.ptp(m.q[:, 5])))
    return f"q6 range {r:.0f} deg", r >= MARKED_DEG


@dataclass(frozen=True)
class Feature:
    """One statement of the paper about one scenario's motion, and its measure."""

    scenario: str
    """Scenario name."""
    where: str
    """Section and figure of the statement."""
    says: str
    """The paper's words (abridged)."""
    measure: Callable[[Motion], tuple[str, bool]]
    """Motion -> (what was measured, whether the statement holds)."""


FEATURES = (
    Feature("table1", "5.1.1, Fig. 7", "the stance-ankle torque is positive (it slows the motion)",
            lambda m: _positive(m.tau[:, 0])),
    Feature("table1", "5.1.1, Fig. 8", "the normal reactions remain positive", _contact),
    Feature("table2", "5.1.1, Fig. 10",
            "great efforts at hip and knee of the swing leg just before the final time",
            lambda m: _late_peak(m, (3, 4))),
    Feature("obstacle", "5.1.2, Fig. 12", "the collision zone is avoided (contact too)",
            _avoided),
    Feature("table3_heel_up", "5.1.3, Fig. 13",
            "the swing foot moves backwards and upwards at the beginning", _early_toe),
    Feature("table3_heel_up", "5.1.3, Fig. 13",
            "the stance leg is nearly immobilized at mid-transfer", _still_mid),
    Feature("table3_heel_up", "5.1.3, Fig. 15", "the ground reactions remain positive",
            _contact),
    Feature("table4_swing_ankle", "5.2.1, Fig. 16", "the rotation of the foot is marked",
            _foot_rotation),
    Feature("table4_swing_ankle", "5.2.1, Fig. 18",
            "a transfer of the weight from heel to forefoot", _transfer),
    Feature("table4_swing_ankle", "5.2.1, Fig. 17",
            "a strongly increasing torque at the swing ankle (towards heel-touch)",
            lambda m: _late_peak(m, (5,))),
    Feature("table5_flexed_knee", "5.2.2, Fig. 21", "the weight transfer does not occur",
            _no_transfer),
    Feature("table5_flexed_knee", "5.2.2, Fig. 20",
            "the stance-ankle torque keeps positive moderate values",
            lambda m: _positive(m.tau[:, 0])),
)
"""The statements checked, in the paper's order."""


def feature_table(directory: str | Path, stream: TextIO | None = None) -> pd.DataFrame:
    """One row per (statement, run with a log) of the results directory: scenario, where,
    says, method, success, feasible, measured, holds. A row whose log file is gone is left
    out and said so on ``stream``; a damaged log raises ``LogError``."""
    directory = Path(directory)
    # the methods in the report's order; an older table's verdicts from its logs
    df = canonical_order(fill_from_logs(read_results(directory), directory))
    motions: dict[int, Motion | None] = {}
    rows = []
    for f in FEATURES:
        for i, r in df[df["scenario"] == f.scenario].iterrows():
            if i not in motions:
                motions[i] = _motion_of_row(directory, r, stream)
            m = motions[i]
            if m is None:
                continue
            measured, holds = f.measure(m)
            rows.append({"scenario": f.scenario, "where": f.where, "says": f.says,
                         "method": r["method"], "success": bool(r["success"]),
                         "feasible": None if pd.isna(r["feasible"]) else bool(r["feasible"]),
                         "measured": measured,
                         "holds": holds})
    return pd.DataFrame(rows)


def _motion_of_row(directory: Path, row, stream: TextIO | None) -> Motion | None:
    path = row_log(directory, row)
    if path is None:
        return None
    if not path.exists():
        if stream is not None:
            print(f"{row['scenario']}: {row['method']} left out: its log {path} is missing",
                  file=stream)
        return None
    log = read(path)
    why = not_its_log(log.metadata, row["scenario"], row.get("code_digest"))
    if why:
        if stream is not None:
            print(f"{row['scenario']}: {row['method']} left out: {why} ({path})", file=stream)
        return None
    return motion_from_log(log)


def features_command(directory: str, fmt: str, out: TextIO, err: TextIO) -> int:
    """``gaitbench features``: the table on ``out`` (Markdown or CSV); exit code 0, or 1
    when no run of a scenario the paper describes has a log.

    Raises:
        UsageError: the directory has no results (as ``report`` and ``plot``)."""
    if read_results(directory).empty:
        raise UsageError(f"{directory}: no results.csv with results (run 'gaitbench run' first)")
    table = feature_table(directory, err)
    if table.empty:
        print(f"{directory}: no run of a scenario the paper describes has a log", file=err)
        return 1
    out.write(table.to_csv(index=False) if fmt == "csv" else markdown(table))
    return 0


def markdown(table: pd.DataFrame) -> str:
    """The table as Markdown, one block per scenario; 'yes'/'no' per run, failed runs
    marked '(failed)', converged runs whose motion the evaluator finds infeasible
    '(infeasible)' (a statement may hold on a motion that breaks a constraint)."""
    out = []
    for (scen, where, says), g in table.groupby(["scenario", "where", "says"], sort=False):
        out.append(f"**{scen}**, {where}: \"{says}\"\n")
        out.append("| method | holds | measured |\n|---|---|---|")
        for _, r in g.iterrows():
            tag = (" (failed)" if not r["success"] else
                   " (infeasible)" if r["feasible"] is False else "")
            out.append(f"| {r['method']}{tag} | {'yes' if r['holds'] else 'no'} | "
                       f"{r['measured']} |")
        out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """``python -m gaitbench.comparisons.features``: the same as ``gaitbench features``."""
    from .cli import main as cli_main

    return cli_main(["features", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
