"""The report's tables as DataFrames: one source for Markdown, LaTeX and CSV.

Suite summaries follow qpbenchmark: a shifted geometric mean per method,
sgm(x; s) = (prod (x_i + s))^(1/n) - s, divided by the best method's, so the best is 1.0.
A failed run counts as the largest value any method reached on that metric in the suite
(qpbenchmark counts the time limit), so failing is never cheaper than succeeding; a method
with no successful run gets no ratio at all (it would otherwise tie with the method that
set the largest value).

Two verdicts are kept apart everywhere: ``success`` (the solver's own convergence test) and
``feasible`` (the common evaluator's: every constraint within
``problems.evaluator.FEASIBILITY_TOL`` on the fine grid and the dynamic consistency
within ``DYNAMICS_TOL``). A method that converges on the
paper's penalised problem can be infeasible (its foot pulls on the ground), and a coarse
mesh can converge on its nodes and violate a constraint between them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from gaitbench.problems import PAPER_SCENARIOS

from .specs import SPECS

SHIFTS = {"setup_s": 0.1, "solve_s": 0.1, "iterations": 10.0}
"""Shift s per metric: 0.1 s for times, 10 iterations (small values do not dominate)."""


def shifted_geometric_mean(values, shift: float) -> float:
    """sgm(x; s) = exp(mean(log(x + s))) - s; NaN for an empty input."""
    x = np.asarray(values, dtype=float)
    if x.size == 0 or np.isnan(x).all():
        return float("nan")
    return float(np.exp(np.mean(np.log(x + shift))) - shift)


def canonical_order(df: pd.DataFrame) -> pd.DataFrame:
    """The rows of ``df`` in a fixed order, whatever order the runs finished in: paper
    scenarios in the paper's order, then the others in the order of the results; within
    a scenario the methods in the order of ``specs.SPECS`` (a label with overrides after
    its plain label, by text; unknown labels last, by text). So the report's rows and
    columns and the figures' curves and colours do not move between two runs of one
    suite on several workers."""
    present = list(dict.fromkeys(df["scenario"]))
    scenarios = [s for s in PAPER_SCENARIOS if s in present] + \
        [s for s in present if s not in PAPER_SCENARIOS]
    known = list(SPECS)

    def method_key(label: str) -> tuple[int, bool, str]:
        base = label.partition(":")[0]
        return (known.index(base) if base in known else len(known), label != base, label)

    methods = sorted(dict.fromkeys(df["method"]), key=method_key)
    key = (df["scenario"].map(scenarios.index) * len(methods)
           + df["method"].map(methods.index))
    return df.iloc[key.argsort(kind="stable")].reset_index(drop=True)


def _status(r: pd.Series, ok: bool) -> str:
    """A reproduction row's status cell: the solver's status of a failed run, the failed
    checks of a converged infeasible one (blank in tables from before ``failed_checks``)."""
    if not ok:
        return "" if pd.isna(r["status"]) else str(r["status"])
    checks = r.get("failed_checks")
    return "" if checks is None or pd.isna(checks) else str(checks)


def reproduction_table(df: pd.DataFrame, scenario: str) -> pd.DataFrame:
    """The paper's published values beside ours per method for one scenario.

    Rows: 'paper', then each method. Columns: success (solver converged), feasible
    (evaluator's verdict), energy_J (J; a failed run's is that of its last iterate),
    dE_pct (relative difference to the paper's energy, %; successful runs only),
    mean_speed_kmh, single_support_pct, max_violation with worst_constraint (its
    constraint family, whose unit max_violation has), total_s (the method's wall time,
    setup and solve, s; the evaluator's check is not included),
    status (the solver's status where it did not succeed; where it converged to a motion
    the evaluator finds infeasible, the checks that motion failed, ``failed_checks``).
    """
    rows = df[df["scenario"] == scenario]
    if rows.empty:
        return pd.DataFrame()
    first = rows.iloc[0]
    paper_E = float(first["paper_energy_J"])
    out = [{"method": "paper", "success": pd.NA, "feasible": pd.NA, "energy_J": paper_E,
            "dE_pct": np.nan, "mean_speed_kmh": float(first["paper_mean_speed_kmh"]),
            "single_support_pct": float(first["paper_single_support_pct"]),
            "max_violation": np.nan, "worst_constraint": "", "total_s": np.nan,
            "status": ""}]
    for _, r in rows.iterrows():
        E = float(r["energy_J"])
        ok = bool(r["success"]) if not pd.isna(r["success"]) else False
        out.append({"method": r["method"], "success": ok,
                    "feasible": pd.NA if pd.isna(r["feasible"]) else bool(r["feasible"]),
                    "energy_J": E,
                    "dE_pct": 100.0 * (E - paper_E) / paper_E if ok else np.nan,
                    "mean_speed_kmh": float(r["mean_speed_kmh"]),
                    "single_support_pct": float(r["single_support_pct"]),
                    "max_violation": float(r["max_violation"]),
                    "worst_constraint": "" if pd.isna(r["worst_constraint"])
                    else str(r["worst_constraint"]),
                    "total_s": float(r["total_s"]),
                    "status": _status(r, ok)})
    table = pd.DataFrame(out).set_index("method")
    table["success"] = table["success"].astype("boolean")
    table["feasible"] = table["feasible"].astype("boolean")
    return table


RATIO_NAMES = {"setup_s": "setup_ratio", "solve_s": "solve_ratio",
               "iterations": "iterations_ratio"}
"""Column of ``method_comparison`` for each shifted-geometric-mean metric: a ratio to the
best method, not seconds or iterations."""


def method_comparison(df: pd.DataFrame) -> pd.DataFrame:
    """Per method: runs, success_pct, feasible_pct, energy_ratio, max_violation,
    dyn_consistency, setup_ratio, solve_ratio, iterations_ratio.

    success_pct: runs whose solver converged; feasible_pct: successful runs the evaluator
    also finds feasible, as a share of all runs. energy_ratio is the geometric mean over
    ``common_solved`` (the scenarios every method with a feasible run solved to a feasible
    motion: a motion that breaks a constraint may cost less), divided by the best method's
    (NaN for a method with no feasible run). setup_ratio, solve_ratio and
    iterations_ratio are shifted geometric means over every scenario (``SHIFTS``; failures
    at the suite's largest value) divided by the best method's (NaN for a method with no
    successful run). max_violation (mixed units: each run's worst family) and
    dyn_consistency (m) are the largest over the method's successful runs, not means.
    """
    methods = list(dict.fromkeys(df["method"]))
    ok = df["success"].fillna(False).astype(bool)
    good = ok & df["feasible"].fillna(False).astype(bool)
    table = pd.DataFrame(index=pd.Index(methods, name="method"))
    table["runs"] = [int((df["method"] == m).sum()) for m in methods]
    table["success_pct"] = [100.0 * ok[df["method"] == m].mean() for m in methods]
    table["feasible_pct"] = [100.0 * good[df["method"] == m].mean() for m in methods]

    common = common_solved(df)
    energy = pd.Series({m: shifted_geometric_mean(common[m], 0.0)
                        if len(common) and m in common else np.nan for m in methods})
    table["energy_ratio"] = energy / energy.min()
    for col in ("max_violation", "dyn_consistency"):
        table[col] = [df.loc[ok & (df["method"] == m), col].max() for m in methods]
    solved_any = {m: bool(ok[df["method"] == m].any()) for m in methods}
    for col, shift in SHIFTS.items():
        worst = df[col].astype(float).max()
        vals = df[col].astype(float).where(ok, worst)
        sgm = pd.Series({m: shifted_geometric_mean(vals[df["method"] == m], shift)
                         if solved_any[m] else np.nan for m in methods})
        table[RATIO_NAMES[col]] = sgm / sgm.min()
    return table


def common_solved(df: pd.DataFrame) -> pd.DataFrame:
    """Energies (J) of the scenarios (rows) that every method (columns) with at least one
    feasible run solved to a feasible motion (converged, and feasible by the evaluator): a
    method that fails everywhere does not empty the comparison, and an infeasible motion's
    energy is not compared with a feasible one's."""
    ok = df["success"].fillna(False).astype(bool) & df["feasible"].fillna(False).astype(bool)
    solved = df[ok].pivot_table(index="scenario", columns="method", values="energy_J",
                                aggfunc="first")
    methods = [m for m in dict.fromkeys(df["method"]) if m in solved.columns]
    return solved.reindex(columns=methods).dropna()


def _converged(df: pd.DataFrame, column: str) -> dict[str, pd.Series]:
    """Per method (in the results' order): ``column`` of its converged runs, indexed by
    scenario (a scenario the method failed is missing)."""
    ok = df["success"].fillna(False).astype(bool)
    return {m: df[ok & (df["method"] == m)].set_index("scenario")[column]
            for m in dict.fromkeys(df["method"])}


def feasibility_overview(df: pd.DataFrame) -> pd.DataFrame:
    """Per scenario (rows) and method (columns): the evaluator's feasibility verdict on
    the runs that succeeded (NA where the run failed or has no verdict), to read beside
    ``energy_overview``."""
    scenarios = list(dict.fromkeys(df["scenario"]))
    table = pd.DataFrame(index=pd.Index(scenarios, name="scenario"))
    for m, vals in _converged(df, "feasible").items():
        table[m] = pd.array([vals.get(s, pd.NA) for s in scenarios], dtype="boolean")
    return table


def energy_overview(df: pd.DataFrame) -> pd.DataFrame:
    """Energy E (J) per scenario (rows, in the results' order): the paper's, then each
    method's where it succeeded (NaN where it failed)."""
    scenarios = list(dict.fromkeys(df["scenario"]))
    table = pd.DataFrame(index=pd.Index(scenarios, name="scenario"))
    table["paper"] = [float(df.loc[df["scenario"] == s, "paper_energy_J"].iloc[0])
                      for s in scenarios]
    for m, vals in _converged(df, "energy_J").items():
        table[m] = [float(vals.get(s, np.nan)) for s in scenarios]
    return table


def environment_table(df: pd.DataFrame, date: str) -> pd.DataFrame:
    """CPU, versions, commits and date of the runs (one row per distinct value)."""
    items = []
    for key in ("cpu", "versions", "commit"):
        values = sorted(set(df[key].dropna().astype(str))) if key in df else []
        text = "; ".join(values) if values else "unknown"
        lacking = int(df[key].isna().sum()) if key in df else len(df)
        if key == "commit" and lacking:  # each log's run record says why it has none
            text = (f"{text}; " if values else "") + (
                f"{lacking} run(s) without one (the log's git_commit_source says why)")
        items.append((key, text))
    items.append(("date", date))
    items.append(("runs", str(len(df))))
    return pd.DataFrame(items, columns=["item", "value"]).set_index("item")


def cost_gap(df: pd.DataFrame, reference: str) -> pd.DataFrame:
    """Per scenario (rows): the cost J (eq. 31, the evaluator's) of the ``reference``
    method's run, then each other method's relative difference (J - J_ref) / J_ref in %
    (negative: cheaper than the reference). NaN where either run did not converge. The
    last column, infeasible, names the converged runs (the reference's included) whose
    motion the evaluator finds infeasible: a motion that breaks a constraint may cost less.

    Raises:
        KeyError: no run of ``reference`` in ``df`` (the message lists the methods).
    """
    scenarios = list(dict.fromkeys(df["scenario"]))
    costs = {m: np.array([float(vals.get(s, np.nan)) for s in scenarios])
             for m, vals in _converged(df, "cost").items()}
    if reference not in costs:
        raise KeyError(f"no run of method {reference!r}; methods here: {list(costs)}")
    ref = costs.pop(reference)
    table = pd.DataFrame({f"J {reference}": ref}, index=pd.Index(scenarios, name="scenario"))
    for m, J in costs.items():
        table[f"{m} (%)"] = 100.0 * (J - ref) / ref
    bad = df[df["success"].fillna(False).astype(bool)
             & df["feasible"].fillna(True).astype(bool).eq(False)]
    table["infeasible"] = [", ".join(bad.loc[bad["scenario"] == s, "method"]) for s in scenarios]
    return table
