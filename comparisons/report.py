"""``gaitbench report``: the tables of a results directory in Markdown, LaTeX or CSV."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import TextIO

import pandas as pd

from .errors import UsageError
from .render import to_latex, to_markdown
from .results import CSV_NAME, read_results
from .tables import environment_table, method_comparison, reproduction_table


def build_tables(df: pd.DataFrame, date: str) -> list[tuple[str, str, pd.DataFrame]]:
    """(key, title, table) in report order: environment, one reproduction table per
    scenario (in the order of the results), the method comparison."""
    tables = [("environment", "Environment", environment_table(df, date))]
    for scenario in dict.fromkeys(df["scenario"]):
        tables.append((f"reproduction_{scenario}", f"Reproduction: {scenario}",
                       reproduction_table(df, scenario)))
    tables.append(("methods", "Method comparison (shifted geometric means, best = 1)",
                   method_comparison(df)))
    return tables


def render(tables: list[tuple[str, str, pd.DataFrame]], fmt: str) -> str:
    """All tables as one Markdown or LaTeX document."""
    parts = []
    for key, title, table in tables:
        if fmt == "md":
            parts.append(f"## {title}\n\n{to_markdown(table)}\n")
        else:
            parts.append(f"% {title}\n{to_latex(table, caption=title, label=f'tab:{key}')}\n")
    return "\n".join(parts)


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
    tables = build_tables(df, date)
    if fmt == "csv":
        if output:
            target = Path(output)
            target.mkdir(parents=True, exist_ok=True)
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
