"""``gaitbench report``: the tables of a results directory in Markdown, LaTeX or CSV."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import TextIO

import pandas as pd

from gaitbench.problems import PAPER_SCENARIOS, get_scenario

from .errors import UsageError
from .paths import output_dir
from .render import to_latex, to_markdown
from .results import CSV_NAME, read_results
from .tables import (
    common_solved,
    energy_overview,
    environment_table,
    method_comparison,
    reproduction_table,
)

NUMBER_FORMAT = {"energies": ".1f"}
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


def build_tables(df: pd.DataFrame, date: str) -> list[tuple[str, str, pd.DataFrame]]:
    """(key, title, table) in report order: environment, energies per scenario, one
    reproduction table per scenario (paper scenarios in the paper's order, then the others
    in the order of the results), the method comparison."""
    tables = [("environment", "Environment", environment_table(df, date))]
    tables.append(("energies", "Energy E (J) per scenario: the paper's and each method's "
                   "(blank: the run failed)", energy_overview(df)))
    present = list(dict.fromkeys(df["scenario"]))
    order = [s for s in PAPER_SCENARIOS if s in present] + \
        [s for s in present if s not in PAPER_SCENARIOS]
    for scenario in order:
        caption = scenario_caption(scenario)
        tables.append((f"reproduction_{scenario}",
                       f"Reproduction: {scenario}" + (f": {caption}" if caption else ""),
                       reproduction_table(df, scenario)))
    common = common_solved(df)
    tables.append(("methods", "Method comparison (shifted geometric means, best = 1; energy "
                   f"over the {len(common)} scenario(s) solved by every method that solved "
                   "any)", method_comparison(df)))
    return tables


def render(tables: list[tuple[str, str, pd.DataFrame]], fmt: str) -> str:
    """All tables as one Markdown or LaTeX document."""
    parts = []
    for key, title, table in tables:
        default = NUMBER_FORMAT.get(key, ".4g")
        if fmt == "md":
            parts.append(f"## {title}\n\n{to_markdown(table, default)}\n")
        else:
            parts.append(f"% {title}\n"
                         f"{to_latex(table, caption=title, label=f'tab:{key}', default=default)}"
                         "\n")
    return "\n".join(parts)


def fill_from_logs(df: pd.DataFrame, directory: str | Path) -> pd.DataFrame:
    """``df`` with worst_constraint filled in from each run's log where it is missing (a
    table written before the column existed); rows without a readable log stay as they are.
    """
    from gaitbench.logs import LogError, read

    df = df.copy()
    for i, row in df.iterrows():
        if not pd.isna(row["worst_constraint"]) or pd.isna(row["log"]) or not row["log"]:
            continue
        try:
            families = read(Path(directory) / row["log"]).metadata["evaluation"]["violations"]
        except (LogError, KeyError, OSError):
            continue
        worst = max(families, key=lambda k: families[k] or 0.0, default="")
        df.loc[i, "worst_constraint"] = worst if worst and (families[worst] or 0) > 0 else ""
    return df


def report_command(directory: str, fmt: str, output: str | None, out: TextIO) -> int:
    """The ``gaitbench report`` command.

    Raises:
        FileNotFoundError: no such directory.
        UsageError: the directory has no results.
    """
    df = read_results(directory)
    if df.empty:
        raise UsageError(f"{directory}: no {CSV_NAME} with results (run 'gaitbench run' first)")
    path = Path(directory) / CSV_NAME
    date = dt.datetime.fromtimestamp(path.stat().st_mtime).strftime("%Y-%m-%d %H:%M")
    tables = build_tables(fill_from_logs(df, directory), date)
    if fmt == "csv":
        if output:
            target = output_dir(output, "--output")
            for key, _, table in tables:
                table.to_csv(target / f"{key}.csv")
            print(f"wrote {len(tables)} CSV tables to {target}", file=out)
        else:
            for key, _, table in tables:
                print(f"# {key}", file=out)
                print(table.to_csv(), file=out)
        return 0
    text = render(tables, fmt)
    if output:
        Path(output).write_text(text)
        print(f"wrote {output}", file=out)
    else:
        print(text, file=out)
    return 0
