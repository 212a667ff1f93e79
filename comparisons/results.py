"""The results table: one row per run, long format, fixed column types.

``DIR/results.csv`` (and ``results.parquet`` when pyarrow is installed) is rewritten whole
after every finished run through a temporary file and ``os.replace``, so an interrupted
suite leaves the table of every finished run intact. Every number in a row comes from the
run's ``SolveResult``; the ``log`` column names the MCAP log that holds it.
"""

from __future__ import annotations

import csv
import datetime as dt
import hashlib
import io
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from gaitbench.problems.evaluator import infeasibilities, worst_family

from .errors import ResultsFileError
from .paths import row_log

COLUMNS: dict[str, str] = {
    "run_id": "string",
    "scenario": "string",
    "scenario_hash": "string",
    "method": "string",
    "solver": "string",
    "formulation": "string",
    "scheme": "string",
    "N": "Int64",
    "status": "string",
    "success": "boolean",
    "feasible": "boolean",
    "energy_J": "float64",
    "paper_energy_J": "float64",
    "mean_speed_kmh": "float64",
    "paper_mean_speed_kmh": "float64",
    "single_support_pct": "float64",
    "paper_single_support_pct": "float64",
    "cost": "float64",
    "cost_penalized": "float64",
    "max_violation": "float64",
    "worst_constraint": "string",
    "failed_checks": "string",
    "dyn_consistency": "float64",
    "min_N_A": "float64",
    "min_N_B": "float64",
    "peak_torque": "float64",
    "setup_s": "float64",
    "solve_s": "float64",
    "total_s": "float64",
    "evaluate_s": "float64",
    "iterations": "Int64",
    "log": "string",
    "guess_from": "string",
    "message": "string",
    "cpu": "string",
    "versions": "string",
    "commit": "string",
    "code_digest": "string",
    "finished_utc": "string",
}
"""Column -> pandas dtype. scenario_hash is ``Scenario.digest()`` of the scenario run (empty
when it could not be read); method is the suite label, solver the registry name;
peak_torque is the largest over the active joints (N m); worst_constraint is the
evaluator's constraint family of max_violation ('' when every constraint is met; the families
have different units, so it need not be a failing one); failed_checks lists every check that
made the motion infeasible, 'name value > tolerance' joined by '; ' ('' when feasible,
empty without an evaluation or in a table written before 2026-12-21); message is
the first line of a failure's reason (cut at 300 characters, marked by '...');
guess_from names the run whose result was this run's guess and whether it was solved in
the same job or read back from its log (its time is not in this row's); feasible
is the evaluator's verdict on the motion (every constraint family within
``problems.evaluator.FEASIBILITY_TOL`` on the fine grid and dyn_consistency within
``DYNAMICS_TOL``, 1 mm; empty without an evaluation),
separate from success (the solver's own convergence test); code_digest is
``comparisons.code_digest.label_digest`` of the code and package versions that computed the
row (a rerun does a run again when it differs); finished_utc is when the row was made, the
run just done (UTC, YYYY-MM-DD HH:MM; empty in a table written before 2026-12-21).

Units: energy_J J; mean_speed_kmh km/h; single_support_pct %; cost, cost_penalized
adimensional (eqs. 30-32); max_violation in the unit of worst_constraint's family (end_state
rad or rad/s, joint_bounds rad, clearance m, torque_box fraction of Q_max, contact_A /
contact_B N); dyn_consistency m; min_N_A, min_N_B N (heel and toe normal force, not the
mesh size N); peak_torque N m; setup_s, solve_s, total_s, evaluate_s s (total_s: the method's
wall time, its setup and solve, from its start to its result; evaluate_s: the common
evaluator's check of that result after it, re-simulation included; neither counts writing
the log); iterations: the method's own
(IPOPT, SCP or Newton iterations)."""

CSV_NAME, PARQUET_NAME = "results.csv", "results.parquet"

REQUIRED = ("run_id", "scenario", "method", "status", "success")
"""Columns every results table has had, each filled on every row (the others may be
missing from a table written before they existed, or empty where they do not apply)."""


MAX_RUN_ID = 160
"""Longest run id: with '.mcap' it names the log file (file systems allow 255 bytes); a
longer one keeps its start and ends in a hash of the whole scenario and label."""


def run_id(scenario: str, label: str) -> str:
    """Key of a run in a results directory (also the stem of its log file)."""
    def safe(text: str) -> str:
        return "".join(c if c.isalnum() or c in "-_." else "_" for c in text)

    key = f"{safe(scenario)}__{safe(label)}"
    if len(key) <= MAX_RUN_ID:
        return key
    tag = hashlib.sha256(f"{scenario}\0{label}".encode()).hexdigest()[:12]
    return f"{key[:MAX_RUN_ID - 13]}-{tag}"


def _num(value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return math.nan
    return v


def failed_checks(violations: dict[str, float], dyn_consistency: float) -> str:
    """The ``failed_checks`` cell: every check of ``problems.evaluator.infeasibilities``
    the motion fails, 'name value > tolerance' joined by '; ' ('' when it is feasible)."""
    return "; ".join(f"{name} {v:.3g} > {tol:.3g}"
                     for name, v, tol in infeasibilities(violations, dyn_consistency))


def make_row(
    scenario: str, label, result=None, *, paper=None, log: str = "", status: str = "",
    message: str = "", env: dict[str, str] | None = None,
) -> dict[str, Any]:
    """One results row.

    Args:
        scenario: scenario name.
        label: the ``MethodLabel`` run.
        result: its ``SolveResult`` (None when the run failed before the method ran).
        paper: the scenario's ``PaperReference`` (published values).
        log: path of the run's MCAP log.
        status, message: used when ``result`` is None (e.g. 'error' and the reason).
        env: ``environment()``.
    """
    row: dict[str, Any] = {c: None for c in COLUMNS}
    row["finished_utc"] = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M")
    row.update(
        run_id=run_id(scenario, label.label), scenario=scenario, method=label.label,
        solver=label.method, formulation=label.formulation, scheme=label.scheme,
        N=label.options.get("N"), log=log, **(env or {}),
    )
    if paper is not None:
        row.update(paper_energy_J=paper.energy_J, paper_mean_speed_kmh=paper.mean_speed_kmh,
                   paper_single_support_pct=paper.single_support_pct)
    if result is None:
        row.update(status=status or "error", success=False, message=_first(message))
        return row
    opts = result.options or {}
    row.update(
        status=result.status, success=bool(result.success), message=_first(result.message),
        guess_from=str((result.stats or {}).get("guess_from", "")),
        formulation=str(opts.get("formulation", row["formulation"]) or ""),
        scheme=str(opts.get("scheme", row["scheme"]) or ""),
        N=opts.get("N", row["N"]),
    )
    st = result.stats or {}
    for key in ("setup_s", "solve_s", "total_s", "evaluate_s"):
        row[key] = _num(st.get(key))
    it = st.get("iterations")
    row["iterations"] = int(it) if isinstance(it, int | np.integer | float) and math.isfinite(it) \
        else None
    ev = result.evaluation
    if ev is not None:
        for key in ("energy_J", "cost", "cost_penalized", "max_violation", "dyn_consistency",
                    "min_N_A", "min_N_B", "mean_speed_kmh", "single_support_pct"):
            row[key] = _num(getattr(ev, key, math.nan))
        row["worst_constraint"] = worst_family(ev.violations or {})
        row["failed_checks"] = failed_checks(ev.violations or {}, ev.dyn_consistency)
        row["feasible"] = not row["failed_checks"]
        peaks = [abs(_num(v)) for v in (ev.peak_torque or ())]
        row["peak_torque"] = max(peaks) if peaks else math.nan
    elif "objective" in st:
        row["cost"] = _num(st["objective"])
    return row


MESSAGE_CHARS = 300
"""Longest message kept in a row (the full text is in the run's log)."""


def _first(text: str | None) -> str:
    """The first line of ``text``, cut at MESSAGE_CHARS with '...' marking the cut."""
    line = (text or "").strip().splitlines()[0] if (text or "").strip() else ""
    return line if len(line) <= MESSAGE_CHARS else line[: MESSAGE_CHARS - 3] + "..."


def frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """Rows as a DataFrame with exactly ``COLUMNS`` in order and their dtypes."""
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    return typed(df)


def typed(df: pd.DataFrame) -> pd.DataFrame:
    """``df`` with the missing columns added and every column cast to its fixed dtype."""
    df = df.copy()
    for col, dtype in COLUMNS.items():
        if col not in df:
            df[col] = None
        if dtype == "float64":
            df[col] = pd.to_numeric(df[col], errors="coerce").astype("float64")
        elif dtype == "Int64":  # a count (N, iterations): inf, 1e30, 18.5 or -5 is no value,
            num = pd.to_numeric(df[col], errors="coerce").astype("float64")  # read_results says
            whole = ((num >= 0) & (num < 2.0**53) & ((num - num.round()).abs() < 1e-9))
            df[col] = num.where(whole).round().astype("Int64")
        elif dtype == "boolean":
            df[col] = df[col].map(_bool).astype("boolean")
        else:
            df[col] = df[col].astype("string")
    extra = [c for c in df.columns if c not in COLUMNS]
    return df[list(COLUMNS) + extra]


def _bool(v):
    if isinstance(v, str):
        return {"true": True, "false": False}.get(v.strip().lower())
    if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA:
        return None
    return bool(v)


def read_results(directory: str | Path) -> pd.DataFrame:
    """The results table of a directory (empty with the fixed columns if there is none).

    The file is checked before it is used, since ``gaitbench run`` rewrites it whole and
    would otherwise carry damage forward as blanks: every row must have the header's
    number of fields, and every non-empty value must parse as its column's type.

    Raises:
        FileNotFoundError: ``directory`` does not exist.
        ResultsFileError: the file is empty, not UTF-8 text, lacks run_id, has a row cut
            short or a value of the wrong type (named by file, row and column), lacks a
            ``REQUIRED`` column or a value in one (or has one padded with spaces), or holds
            a run_id or a scenario x method twice.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"{directory}: no such results directory")
    path = directory / CSV_NAME
    if not path.exists():
        return frame([])
    if not path.is_file():
        raise ResultsFileError(f"{path}: not a file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise ResultsFileError(f"{path}: not a text (UTF-8) CSV file (byte {exc.start})"
                               ) from None
    records = list(csv.reader(io.StringIO(text)))
    if not records or not records[0]:
        raise ResultsFileError(f"{path}: empty file (no header row)")
    header = records[0]
    if "run_id" not in header:
        raise ResultsFileError(f"{path}: no run_id column (header: {header[:4]}...)")
    for i, rec in enumerate(records[1:], start=2):
        if rec and len(rec) != len(header):
            raise ResultsFileError(
                f"{path}: line {i} has {len(rec)} fields, the header {len(header)} (cut "
                "short or damaged); fix or remove that row")
    raw = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False, na_values=[""])
    df = typed(raw)
    for col, dtype in COLUMNS.items():
        if dtype == "string" or col not in raw:
            continue
        bad = raw[col].notna() & df[col].isna() & ~raw[col].isin(["nan", "NaN", "<NA>"])
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            raise ResultsFileError(
                f"{path}: row {raw['run_id'].iloc[i]!s}: column {col} = {raw[col].iloc[i]!r} "
                f"is not a {dtype} value")
    missing = [c for c in REQUIRED if c not in raw]
    if missing:
        raise ResultsFileError(f"{path}: no {', '.join(missing)} column(s); every results "
                               "table has them")
    for col in REQUIRED:
        text = df[col].astype("string")
        empty = df[col].isna() | (text.str.strip() == "").fillna(False)
        if empty.any():
            i = int(np.flatnonzero(empty.to_numpy())[0])
            raise ResultsFileError(f"{path}: line {i + 2}: column {col} is empty")
        padded = (text != text.str.strip()).fillna(False)
        if padded.any():
            i = int(np.flatnonzero(padded.to_numpy())[0])
            raise ResultsFileError(f"{path}: line {i + 2}: column {col} = {text.iloc[i]!r} "
                                   "has spaces around it")
    dup = df["run_id"].duplicated()
    if dup.any():
        raise ResultsFileError(f"{path}: run_id {df['run_id'][dup].iloc[0]!s} is on two rows; "
                               "remove one")
    pair = df.duplicated(["scenario", "method"])
    if pair.any():
        i = int(np.flatnonzero(pair.to_numpy())[0])
        raise ResultsFileError(
            f"{path}: line {i + 2}: scenario {df['scenario'].iloc[i]!s} x method "
            f"{df['method'].iloc[i]!s} is on two rows (run_id {df['run_id'].iloc[i]!s}); "
            "remove one")
    return df


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def unfinished(directory: Path) -> list[Path]:
    """The temporary files of results tables whose writer died before renaming them
    (``_atomic``); only call it where no writer is running."""
    return sorted(p for name in (CSV_NAME, PARQUET_NAME)
                  for p in Path(directory).glob(f".{name}.*.tmp"))


def _atomic(path: Path, write) -> None:
    """Write through a temporary file and ``os.replace``; the file gets the mode a plain
    ``open`` would give it (mkstemp's is 0600)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_results(directory: str | Path, df: pd.DataFrame) -> Path:
    """Write ``df`` as DIR/results.csv (and .parquet if pyarrow is present), atomically."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    df = typed(df)
    path = directory / CSV_NAME
    _atomic(path, lambda tmp: df.to_csv(tmp, index=False))
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return path
    _atomic(directory / PARQUET_NAME, lambda tmp: df.to_parquet(tmp, index=False))
    return path


def upsert(df: pd.DataFrame, rows: list[dict[str, Any]]) -> pd.DataFrame:
    """``df`` with ``rows`` added; a row replaces an earlier one of the same run_id."""
    new = frame(rows)
    keep = df[~df["run_id"].isin(new["run_id"])]
    if keep.empty:
        return new
    return typed(pd.concat([keep, new], ignore_index=True))


def fill_from_logs(df: pd.DataFrame, directory: str | Path) -> pd.DataFrame:
    """``df`` with worst_constraint, feasible and failed_checks filled in from each run's
    log where they are missing (a table written before the columns existed); rows without
    a readable log stay as they are."""
    from gaitbench.logs import LogError, read

    df = df.copy()
    # a feasible row failed no check: its empty cell reads back as NA, with no log needed
    known_ok = df["feasible"].fillna(False).astype(bool) & df["failed_checks"].isna()
    df.loc[known_ok, "failed_checks"] = ""
    for i, row in df.iterrows():
        missing = (pd.isna(row["worst_constraint"]) or pd.isna(row["feasible"])
                   or pd.isna(row["failed_checks"]))
        path = row_log(directory, row)
        if not missing or path is None:
            continue
        try:
            record = read(path).metadata["evaluation"]
            families = record["violations"]
        except (LogError, KeyError, OSError, TypeError):
            continue
        if not isinstance(families, dict):
            continue
        if pd.isna(row["worst_constraint"]):
            df.loc[i, "worst_constraint"] = worst_family(families)
        checks = failed_checks(families, record.get("dyn_consistency"))
        if pd.isna(row["feasible"]):
            df.loc[i, "feasible"] = not checks
        if pd.isna(row["failed_checks"]):
            df.loc[i, "failed_checks"] = checks
    return df
