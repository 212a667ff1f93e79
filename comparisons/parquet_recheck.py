"""``gaitbench report DIR --recheck``'s check of DIR/results.parquet: the same table as
DIR/results.csv (``results.write_results`` writes both from one frame).

What "the same" means, and what was decided:

- Columns: the same names in the same order as results.csv's header.
- Rows: the same run ids (the table's key; the CSV has each once, ``read_results``), in
  the same order; a run id missing from either file, or twice in the parquet, is named.
- Types: each column of ``results.COLUMNS`` must have its fixed dtype in the parquet
  (string, Int64, boolean, float64, as ``results.typed`` casts it; a string column may be
  stored by Python or by pyarrow), since that is what the writer writes; another dtype
  is named once per column, and its values are still compared after the same cast.
  A column outside ``COLUMNS`` is compared by the text of its values (the CSV holds
  nothing else).
- Values: floats exactly, bit for bit (the CSV's shortest repr round-trips; 0.0 and -0.0
  differ); a missing value (NaN, NA) matches a missing value only; in a string column
  an empty string matches a missing one, the CSV writing both as an empty cell.

``ParquetCheck.exit_code``: 0 without a parquet or with the same table, 1 when it
differs, 2 when it cannot be read (damaged, or pyarrow missing).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from .results import COLUMNS, PARQUET_NAME, typed

MAX_SHOWN = 10
"""Differences written out on the report's line (the count says how many there are)."""


@dataclass(frozen=True)
class ParquetCheck:
    """results.parquet against results.csv."""

    path: Path
    """The parquet file."""
    present: bool
    """False when the directory has none (nothing to compare)."""
    differences: tuple[str, ...] = ()
    """Each way the parquet's table differs from the CSV's, in words."""
    error: str = ""
    """Why the parquet cannot be read ('' when it can)."""
    shape: tuple[int, int] = (0, 0)
    """(rows, columns) of the CSV's table."""

    @property
    def exit_code(self) -> int:
        """0, 1 or 2 (module docstring)."""
        if self.error:
            return 2
        return 1 if self.differences else 0

    def line(self) -> str:
        """The report's line."""
        name = self.path.name
        if not self.present:
            return f"{name}: none (nothing to compare with results.csv)"
        if self.error:
            return f"{name}: cannot be read: {self.error}"
        if not self.differences:
            rows, cols = self.shape
            return (f"{name}: the same table as results.csv ({rows} rows, {cols} columns; "
                    "floats bit for bit)")
        shown = "; ".join(self.differences[:MAX_SHOWN])
        more = len(self.differences) - MAX_SHOWN
        return (f"{name}: differs from results.csv in {len(self.differences)} way(s): "
                f"{shown}" + (f"; and {more} more" if more > 0 else ""))


def _na(v: Any) -> bool:
    return v is None or v is pd.NA or v is pd.NaT or (isinstance(v, float) and math.isnan(v))


def _float_same(a: Any, b: Any) -> bool:
    if _na(a) or _na(b):
        return _na(a) and _na(b)
    a, b = float(a), float(b)
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


def same_cell(column: str, a: Any, b: Any) -> bool:
    """Whether the CSV's value ``a`` and the parquet's ``b`` of ``column`` (both cast by
    ``results.typed``) are the same (module docstring)."""
    dtype = COLUMNS.get(column, "text")
    if dtype == "float64":
        return _float_same(a, b)
    if dtype in ("string", "text"):
        return ("" if _na(a) else str(a)) == ("" if _na(b) else str(b))
    if _na(a) or _na(b):
        return _na(a) and _na(b)
    return a == b


def _dtype_ok(column: str, dtype) -> bool:
    want = COLUMNS[column]
    if want == "string":
        return isinstance(dtype, pd.StringDtype)
    return str(dtype) == want


def _show(v: Any) -> str:
    if _na(v):
        return "empty"
    return repr(float(v)) if isinstance(v, float) else repr(v) if isinstance(v, str) else str(v)


def _read(path: Path) -> pd.DataFrame:
    try:
        return pd.read_parquet(path)
    except ImportError as exc:
        raise ValueError(f"no parquet reader here ({exc}); install pyarrow "
                         "(the 'parquet' extra)") from None


def check_parquet(directory: str | Path, csv_table: pd.DataFrame, header: list[str]
                  ) -> ParquetCheck:
    """DIR/results.parquet against the CSV's table.

    Args:
        directory: the results directory.
        csv_table: results.csv as ``results.read_results`` reads it.
        header: results.csv's header, in the file's order.
    """
    path = Path(directory) / PARQUET_NAME
    if not path.exists():
        return ParquetCheck(path, False)
    try:
        raw = _read(path)
    except (OSError, ValueError) as exc:  # pyarrow's ArrowInvalid is a ValueError
        return ParquetCheck(path, True, error=str(exc).strip().splitlines()[0] or
                            type(exc).__name__)
    shape = (len(csv_table), len(header))
    diffs: list[str] = []
    columns = [str(c) for c in raw.columns]
    if columns != header:
        only_csv = [c for c in header if c not in columns]
        only_pq = [c for c in columns if c not in header]
        diffs.append("columns: " + "; ".join(
            part for part in (
                f"not in the parquet: {', '.join(only_csv)}" if only_csv else "",
                f"not in results.csv: {', '.join(only_pq)}" if only_pq else "",
                "in another order" if not only_csv and not only_pq else "") if part))
    for col in columns:
        if col in COLUMNS and col in header and not _dtype_ok(col, raw[col].dtype):
            diffs.append(f"column {col}: dtype {raw[col].dtype} in the parquet, "
                         f"{COLUMNS[col]} in the table")
    if "run_id" not in raw.columns:
        diffs.append("no run_id column in the parquet: its rows cannot be matched")
        return ParquetCheck(path, True, tuple(diffs), shape=shape)
    pq = typed(raw)
    ids_csv = [str(r) for r in csv_table["run_id"]]
    ids_pq = ["" if _na(r) else str(r) for r in pq["run_id"]]
    twice = sorted({r for r in ids_pq if ids_pq.count(r) > 1})
    if twice:
        diffs.append(f"run_id {', '.join(twice)} on two rows of the parquet")
    only_csv = [r for r in ids_csv if r not in ids_pq]
    only_pq = [r for r in ids_pq if r not in ids_csv]
    if only_csv:
        diffs.append(f"rows not in the parquet: {', '.join(only_csv)}")
    if only_pq:
        diffs.append(f"rows not in results.csv: {', '.join(only_pq)}")
    common = [r for r in ids_csv if r in ids_pq]
    if [r for r in ids_pq if r in common] != common:
        diffs.append("rows in another order")
    by_pq = {r: i for i, r in enumerate(ids_pq)}
    compared = [c for c in header if c in columns]
    for i, rid in enumerate(ids_csv):
        if rid not in by_pq:
            continue
        a_row, b_row = csv_table.iloc[i], pq.iloc[by_pq[rid]]
        for col in compared:
            a, b = a_row[col], b_row[col]
            if not same_cell(col, a, b):
                diffs.append(f"{rid} {col}: csv {_show(a)}, parquet {_show(b)}")
    return ParquetCheck(path, True, tuple(diffs), shape=shape)
