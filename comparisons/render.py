"""Markdown and LaTeX (booktabs, best value bold) renderings of report DataFrames."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

FORMATS = {
    "energy_J": ".1f", "dE_pct": "+.1f", "mean_speed_kmh": ".2f", "single_support_pct": ".1f",
    "max_violation": ".1e", "dyn_consistency": ".1e", "success_pct": ".0f",
    "feasible_pct": ".0f", "energy_ratio": ".3f", "setup_ratio": ".3f", "solve_ratio": ".3f",
    "iterations_ratio": ".3f", "runs": "d", "total_s": ".1f", "paper": ".1f",
}
"""Number format per column; other numbers use .4g."""

BEST = {
    "dE_pct": "absmin", "dyn_consistency": "min", "success_pct": "max",
    "feasible_pct": "max", "energy_ratio": "min", "setup_ratio": "min", "solve_ratio": "min",
    "iterations_ratio": "min",
}
"""Which value of a column is best (bold in LaTeX). The 'paper' row never competes, nor
does a row whose run failed (success 'no'), a row whose motion the evaluator finds
infeasible (feasible 'no': its low energy may come from a violated constraint), or a method
with no successful run (success_pct 0), except in success_pct and feasible_pct themselves.
Values tie when they print the same. max_violation is not ranked: each row's is in the unit
of its own worst constraint family."""

LATEX_NAMES = {
    "energy_J": "$E$ (J)", "dE_pct": r"$\Delta E$ (\%)", "mean_speed_kmh": r"$\bar v$ (km/h)",
    "single_support_pct": r"$P$ (\%)", "max_violation": "max viol.",
    "dyn_consistency": "dyn. cons. (m)", "success_pct": r"success (\%)",
    "energy_ratio": "energy", "setup_ratio": "setup", "solve_ratio": "solve",
    "iterations_ratio": "iter.", "feasible_pct": r"feasible (\%)", "status": "status",
    "total_s": "time (s)", "worst_constraint": "worst",
}


def cell(value, column: str, default: str = ".4g") -> str:
    """One value as text ('' for missing, yes/no for booleans); ``default`` formats the
    numbers of columns without an entry in FORMATS."""
    if value is None or value is pd.NA:
        return ""
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer) and FORMATS.get(column, "d") == "d":
        return str(int(value))
    if isinstance(value, float | np.floating):
        if math.isnan(value):
            return ""
        fmt = FORMATS.get(column, default)
        return str(round(float(value))) if fmt == "d" else format(float(value), fmt)
    return str(value)


def best_rows(df: pd.DataFrame) -> dict[str, set]:
    """Column -> index labels holding its best value (ties all count)."""
    out: dict[str, set] = {}
    rows = df.drop(index=[i for i in df.index if i == "paper"])
    failed = pd.Series(False, index=rows.index)
    if "success" in rows:
        failed |= rows["success"].astype("boolean").fillna(False).eq(False)
    if "feasible" in rows:
        failed |= rows["feasible"].astype("boolean").fillna(False).eq(False)
    if "success_pct" in rows:
        failed |= pd.to_numeric(rows["success_pct"], errors="coerce").fillna(0).eq(0)
    for col, rule in BEST.items():
        if col not in rows:
            continue
        vals = pd.to_numeric(rows[col], errors="coerce").astype(float)
        if col not in ("success_pct", "feasible_pct"):
            vals = vals.where(~failed)
        if rule == "absmin":
            vals = vals.abs()
        if vals.notna().sum() < 2:
            continue
        target = vals.max() if rule == "max" else vals.min()
        shown = cell(float(target), col)
        out[col] = {i for i, v in vals.items() if pd.notna(v) and cell(float(v), col) == shown}
    return out


def to_markdown(df: pd.DataFrame, default: str = ".4g") -> str:
    """A GitHub-flavoured Markdown table (index as the first column); ``default`` as in
    ``cell``."""
    head = [df.index.name or ""] + [str(c) for c in df.columns]
    align = ["---:" if pd.api.types.is_numeric_dtype(df[c]) and not
             pd.api.types.is_bool_dtype(df[c]) else "---" for c in df.columns]
    lines = ["| " + " | ".join(_md(h) for h in head) + " |",
             "|" + "|".join(["---", *align]) + "|"]
    for idx, row in df.iterrows():
        cells = [str(idx)] + [cell(row[c], c, default) for c in df.columns]
        lines.append("| " + " | ".join(_md(c) for c in cells) + " |")
    return "\n".join(lines)


def _md(text: str) -> str:
    """A Markdown table cell: '|' escaped so that it does not split the cell."""
    return text.replace("|", r"\|")


def _tex(text: str) -> str:
    for a, b in (("\\", r"\textbackslash{}"), ("_", r"\_"), ("%", r"\%"), ("&", r"\&"),
                 ("#", r"\#")):
        text = text.replace(a, b)
    return text


def to_latex(df: pd.DataFrame, caption: str = "", label: str = "",
             default: str = ".4g") -> str:
    """A booktabs table; the best value of each column in BEST is bold; ``default`` as in
    ``cell``."""
    best = best_rows(df)
    cols = "l" + "r" * len(df.columns)
    head = [_tex(df.index.name or "")] + [LATEX_NAMES.get(c, _tex(str(c))) for c in df.columns]
    lines = [r"\begin{table}[htbp]", r"\centering"]
    if caption:
        lines.append(rf"\caption{{{_tex(caption)}}}")
    if label:
        lines.append(rf"\label{{{label}}}")
    lines += [rf"\begin{{tabular}}{{{cols}}}", r"\toprule", " & ".join(head) + r" \\",
              r"\midrule"]
    for idx, row in df.iterrows():
        cells = [_tex(str(idx))]
        for c in df.columns:
            text = _tex(cell(row[c], c, default))
            if text and idx in best.get(c, ()):
                text = rf"\textbf{{{text}}}"
            cells.append(text)
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines)
