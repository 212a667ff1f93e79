"""``gaitbench report``: the tables of a results directory in Markdown, LaTeX or CSV."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import TextIO

import pandas as pd

from gaitbench.problems import PAPER_SCENARIOS, get_scenario

from .errors import UsageError
from .paths import check_not_data, note_other_files, output_dir
from .render import LATEX_PACKAGES, to_latex, to_markdown
from .results import CSV_NAME, fill_from_logs, read_results
from .tables import (
    SHIFTS,
    canonical_order,
    common_solved,
    cost_gap,
    energy_overview,
    environment_table,
    feasibility_overview,
    method_comparison,
    reproduction_table,
)

NUMBER_FORMAT = {"energies": ".1f", "cost_gap": ".5g"}
"""Format of the numbers of a table whose columns are methods (not in render.FORMATS)."""


def scenario_caption(name: str) -> str:
    """The paper's table and data of a paper scenario ('' for other scenarios)."""
    if name not in PAPER_SCENARIOS:
        return ""
    sc = get_scenario(name)
    joints = ",".join(str(j + 1) for j in sc.active)
    dq1 = f"{sc.dq1[0]:g}" if sc.dq1[0] == sc.dq1[1] else f"{sc.dq1[0]:g} / {sc.dq1[1]:g}"
    text = (f"paper Table {sc.paper.table} (Figs. {sc.paper.figures}): L = {sc.step_length:g} "
            f"m, T = {sc.duration:g} s, dq1 = {dq1} rad/s, active joints {joints}")
    if sc.obstacle_height:
        text += f", obstacle {sc.obstacle_height:g} m"
    return text


def build_tables(df: pd.DataFrame, date: str, reference: str | None = None
                 ) -> list[tuple[str, str, pd.DataFrame]]:
    """(key, title, table) in report order: environment, energies per scenario, the cost
    gap to ``reference`` (a method label; only when given), one reproduction table per
    scenario, the method comparison; scenarios and methods in ``canonical_order``.

    Raises:
        UsageError: ``reference`` has no run in ``df``.
    """
    df = canonical_order(df)
    tables = [("environment", "Environment", environment_table(df, date))]
    tables.append(("energies", "Energy E (J) per scenario: the paper's and each method's "
                   "(blank: the run failed; see the next table for which are feasible)",
                   energy_overview(df)))
    tables.append(("feasible", "Feasible: the evaluator's verdict on each converged run "
                   "(every constraint on the fine grid within FEASIBILITY_TOL: 1e-6 end "
                   "state, 1e-3 rad joints, 1 mm clearance, 0.1 % torque box, 8.6 N contact;"
                   " and the re-simulated heel within 1 mm of its target; blank: the run "
                   "failed)", feasibility_overview(df)))
    if reference is not None:
        try:
            gap = cost_gap(df, reference)
        except KeyError as exc:
            raise UsageError(f"--reference: {exc.args[0]}") from None
        tables.append(("cost_gap", f"Cost J of {reference} and each method's (J - J_ref) / "
                       "J_ref (%), each method's own optimum of its own formulation; blank: a "
                       "run failed; infeasible: the converged runs whose motion breaks a "
                       "constraint (it may cost less for that)", gap))
    for scenario in dict.fromkeys(df["scenario"]):
        caption = scenario_caption(scenario)
        tables.append((f"reproduction_{scenario}",
                       f"Reproduction: {scenario}" + (f": {caption}" if caption else ""),
                       reproduction_table(df, scenario)))
    common = common_solved(df)
    shifts = ", ".join(f"{k} {v:g}" for k, v in SHIFTS.items())
    tables.append(("methods", "Method comparison: *_ratio columns are shifted geometric "
                   f"means divided by the best method's (best = 1; shifts {shifts}; a failed "
                   "run counts as the suite's largest value); energy_ratio over the "
                   f"{len(common)} scenario(s) that every method with a feasible run solved "
                   "to a feasible motion; "
                   "max_violation and dyn_consistency are the largest over the method's "
                   "converged runs", method_comparison(df)))
    tables.append(("columns", "Columns and units", columns_table()))
    return tables


COLUMN_UNITS = {
    "success": "the solver's own convergence test (yes / no)",
    "feasible": "the evaluator's verdict: every constraint family within FEASIBILITY_TOL "
                "on the fine grid and dyn_consistency within 1 mm (yes / no)",
    "energy_J": "E = integral of sum |dq_i Q_i| dt (J); a failed run's is its last iterate's",
    "dE_pct": "(E - E_paper) / E_paper (%), converged runs only",
    "mean_speed_kmh": "mean hip speed over the swing (km/h), computed from the motion; "
                      "the scenario's mean speed places q1 at both ends, so it matches "
                      "the paper's by construction (docs/choices.md)",
    "single_support_pct": "hip travel over the step length (%), computed from the motion; "
                          "it is v T / L of the paper's mean speed v, which the paper's P "
                          "matches to its rounding except in Table I (73.5 against 73)",
    "max_violation": "largest violation on the fine grid, in the unit of worst_constraint: "
                     "end_state rad or rad/s, joint_bounds rad, clearance m, torque_box "
                     "fraction of Q_max, contact_A / contact_B N",
    "dyn_consistency": "re-simulated final heel position minus its target (m)",
    "total_s": "the method's wall time, setup and solve (s); the evaluator's check after it "
               "is not included (results.csv's evaluate_s)",
    "status": "the solver's status where it did not converge; where it converged to an "
              "infeasible motion, the checks that motion failed (value > tolerance)",
    "success_pct, feasible_pct": "share of the method's runs (%)",
    "*_ratio": "shifted geometric mean / best method's (adimensional)",
}
"""The report's legend (results.COLUMNS documents results.csv the same way)."""


def columns_table() -> pd.DataFrame:
    """The legend of the report's columns."""
    return pd.DataFrame({"meaning and unit": list(COLUMN_UNITS.values())},
                        index=pd.Index(list(COLUMN_UNITS), name="column"))


def render(tables: list[tuple[str, str, pd.DataFrame]], fmt: str) -> str:
    """All tables as one Markdown or LaTeX document."""
    parts = [] if fmt == "md" else [
        f"% gaitbench report: LaTeX tables; the preamble needs "
        f"\\usepackage{{{','.join(LATEX_PACKAGES)}}}\n"]
    for key, title, table in tables:
        default = NUMBER_FORMAT.get(key, ".4g")
        if fmt == "md":
            parts.append(f"## {title}\n\n{to_markdown(table, default)}\n")
        else:
            parts.append(f"% {title}\n"
                         f"{to_latex(table, caption=title, label=f'tab:{key}', default=default)}"
                         "\n")
    return "\n".join(parts)


def runs_date(df: pd.DataFrame, path: Path) -> str:
    """When the runs of ``df`` finished (UTC, from its finished_utc column: one time, or
    the first and last), else when ``path`` was last written (a table from before that
    column; a copy of the directory has a new one, so it says which it is)."""
    done = df["finished_utc"].dropna() if "finished_utc" in df else pd.Series([], dtype=str)
    if len(done):
        first, last = str(done.min()), str(done.max())
        return f"{first} UTC" if first == last else f"{first} to {last} UTC (runs finished)"
    mtime = dt.datetime.fromtimestamp(path.stat().st_mtime, dt.UTC)
    return f"{mtime:%Y-%m-%d %H:%M} UTC ({CSV_NAME} last written; no run times in it)"


def report_command(directory: str, fmt: str, output: str | None, out: TextIO,
                   reference: str | None = None) -> int:
    """The ``gaitbench report`` command (``reference``: the method label of the cost-gap
    table, ``--reference``).

    Raises:
        FileNotFoundError: no such directory.
        UsageError: the directory has no results.
    """
    df = read_results(directory)
    if df.empty:
        raise UsageError(f"{directory}: no {CSV_NAME} with results (run 'gaitbench run' first)")
    date = runs_date(df, Path(directory) / CSV_NAME)
    tables = build_tables(fill_from_logs(df, directory), date, reference)
    if fmt == "csv":
        if output:
            target = output_dir(output, "--output")
            for key, _, _ in tables:
                check_not_data(target / f"{key}.csv", "--output")
            for key, _, table in tables:
                try:
                    table.to_csv(target / f"{key}.csv")
                except OSError as exc:
                    raise UsageError(f"--output {target}: cannot write {key}.csv "
                                     f"({exc.strerror})") from None
            print(f"wrote {len(tables)} CSV tables to {target}", file=out)
            note_other_files(target, [target / f"{key}.csv" for key, _, _ in tables], out,
                             (".csv",))
        else:
            for key, _, table in tables:
                print(f"# {key}", file=out)
                print(table.to_csv(), file=out)
        return 0
    if output and Path(output).is_dir():
        raise UsageError(f"--output {output}: is a directory; {fmt} goes to one file "
                         "(a directory is for --format csv)")
    text = render(tables, fmt)
    if output:
        check_not_data(Path(output), "--output")
        try:
            Path(output).write_text(text)
        except OSError as exc:
            raise UsageError(f"--output {output}: cannot write ({exc.strerror})") from None
        print(f"wrote {output}", file=out)
    else:
        print(text, file=out)
    return 0
