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


_TEX_CHARS = str.maketrans({
    "\\": r"\textbackslash{}", "_": r"\_", "%": r"\%", "&": r"\&", "#": r"\#", "$": r"\$",
    "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
    "|": r"\textbar{}", "<": r"\textless{}", ">": r"\textgreater{}",
})
"""Characters that LaTeX reads as commands, or (|, <, >) prints as other glyphs in its
default OT1 font encoding: a '>' in a status would come out as an inverted question mark."""


def _tex(text: str) -> str:
    return text.translate(_TEX_CHARS)


LATEX_PACKAGES = ("booktabs", "array", "graphicx")
"""What the LaTeX tables need in the preamble: booktabs rules, array's column types for the
wrapped text columns, graphicx's resizebox for shrinking a table wider than the line."""

PROSE_CHARS = 30
"""A text column whose longest cell is longer than this is set as a paragraph column
(wrapped, ragged right) instead of one line per cell."""


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _column_specs(texts: dict[str, list[str]]) -> list[str]:
    """One tabular column type per data column: numbers and short texts on one line
    (right- and left-aligned), long texts wrapped in a paragraph column; the prose columns
    share 60 % of the line beside one or two other columns, 25 % beside more."""
    prose = [c for c, cells in texts.items()
             if any(not _is_number(t) for t in cells if t)
             and max((len(t) for t in cells), default=0) > PROSE_CHARS]
    share = 0.6 if len(texts) <= 2 else 0.25
    specs = []
    for c, cells in texts.items():
        if c in prose:
            width = share / len(prose)
            specs.append(rf">{{\raggedright\arraybackslash}}p{{{width:.2g}\linewidth}}")
        elif all(_is_number(t) for t in cells if t):
            specs.append("r")
        else:
            specs.append("l")
    return specs


def to_latex(df: pd.DataFrame, caption: str = "", label: str = "",
             default: str = ".4g") -> str:
    """A booktabs table; the best value of each column in BEST is bold; ``default`` as in
    ``cell``. Long text columns wrap (``PROSE_CHARS``), and a table wider than the line is
    shrunk to it; the preamble needs ``LATEX_PACKAGES``."""
    best = best_rows(df)
    rows = list(df.iterrows())
    texts = {c: [cell(row[c], c, default) for _, row in rows] for c in df.columns}
    specs = dict(zip(df.columns, _column_specs(texts), strict=True))
    cols = "l" + "".join(specs.values())
    head = [_tex(df.index.name or "")] + [LATEX_NAMES.get(c, _tex(str(c))) for c in df.columns]
    lines = [r"\begin{table}[htbp]", r"\centering"]
    if caption:
        lines.append(rf"\caption{{{_tex(caption)}}}")
    if label:
        lines.append(rf"\label{{{label}}}")
    # set in a box first, shrunk to the line only when wider than it (box 0: a scratch
    # register, local to the table's group)
    lines += [rf"\sbox0{{\begin{{tabular}}{{{cols}}}", r"\toprule",
              " & ".join(head) + r" \\", r"\midrule"]
    for k, (idx, _) in enumerate(rows):
        first = _tex(str(idx))
        # after \\ (and booktabs' rules) a leading * or [ would be read as their option
        cells = ["{}" + first if first[:1] in ("*", "[") else first]
        for c in df.columns:
            text = _tex(texts[c][k])
            if specs[c].startswith(">"):  # a wrapped column may break a long status at _
                text = text.replace(r"\_", r"\_\allowbreak{}")
            if text and idx in best.get(c, ()):
                text = rf"\textbf{{{text}}}"
            cells.append(text)
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}}%",
              r"\ifdim\wd0>\linewidth\resizebox{\linewidth}{!}{\usebox0}\else\usebox0\fi",
              r"\end{table}"]
    return "\n".join(lines)
