"""``gaitbench report DIR --recheck``: every row of DIR/results.csv against the log it names,
and that log rechecked from its own samples (``gaitbench.logs.recheck``).

A row is rebuilt from its log the way the runner built it from the run's ``SolveResult``:
``results.make_row`` is given the log's records in place of the result (``logged_row``),
so every column is derived by the runner's own code. Then each column of the row is
compared with the rebuilt one exactly: results.csv floats round-trip bit for bit (pandas
writes the shortest repr, ``read_results`` parses it back), and nothing is rounded on
write except the two columns not checked below. Where each checked column comes from:

- run record (``logs.writer.run_record``): scenario; solver (its ``method``, the registry
  name); status; success; message (``results._first`` of the full message: its first
  line, cut at 300 characters); cpu ('CPU xCOUNT' of ``cpu`` and ``cpu_count``); versions
  (python and each package's ``*_version``, in ``environment.versions``' order); commit
  (``git_commit``'s first 7 characters, '+dirty' kept).
- method, the suite label: the log does not hold it, so it is confirmed through what it
  determines: the registry method it names (``specs.parse_label``; a label this code no
  longer knows is taken at its word) must be the run record's ``method``, and
  code_digest, a digest of the label's options and code, must be the stats record's;
  run_id must be ``results.run_id`` of the log's scenario and the row's label.
- options record (what the method ran with): formulation, scheme, N (the label's own
  where the options lack them, as ``make_row`` does).
- scenario record (the resolved scenario the run solved): scenario_hash (the record
  rebuilt by ``logs.recheck.scenario_from_record``, its ``Scenario.digest``);
  paper_energy_J, paper_mean_speed_kmh, paper_single_support_pct (its ``paper`` table).
- stats record: setup_s, solve_s, total_s, evaluate_s, iterations, guess_from,
  code_digest; cost from its ``objective`` when the run has no evaluation.
- evaluation record (the common evaluator's verdict): energy_J, cost, cost_penalized,
  max_violation, dyn_consistency, min_N_A, min_N_B, mean_speed_kmh, single_support_pct;
  peak_torque (the largest |value| of its per-joint ``peak_torque``); worst_constraint
  (``evaluator.worst_family`` of its ``violations``); failed_checks
  (``results.failed_checks`` of ``violations`` and ``dyn_consistency``) and feasible
  (no failed check).

JSON has no nan nor inf, so the log writes both as null: a null matches any non-finite
row value (nan, inf, -inf), and in failed_checks the words 'nan', 'inf' and '-inf' are
one word; worst_constraint is accepted under either reading of the nulls (nan is no
violation, inf the largest). A column the log has no record for (a log without a
scenario record, say) is named as not confirmed on the row's line, not as a difference;
a column missing from the table itself (an older table) is named in the summary.

Not checked: ``log`` (the path the row is found by) and ``finished_utc`` (when the row was
made, in minutes, after the log was written: the run record's ``written_at`` can fall in
the minute before), and columns that are not in ``results.COLUMNS``.

The log itself is rechecked with ``logs.recheck.recheck``: 'agrees', 'N disagree: names',
or 'nothing to recheck: why' for a log with no motion or no evaluation (a run that failed
before it had one; not a disagreement). 'agrees' says in brackets what it could not
recheck: a coarse dynamic consistency, torques between nodes not rebuilt (a method's
closure, a log from before the ``interpolant`` record).

Then DIR/results.parquet, when there is one, must hold the same table as results.csv
(``parquet_recheck``: columns, rows, dtypes and values, floats bit for bit), on a line of
its own before the summary. Exit codes of ``table_recheck_command``: 0 when every row is
its log's, every log agrees and the parquet (if any) is the CSV's table; 1 when a value
differs, a log disagrees or the parquet differs; 2 when a row has no readable log (none
named, missing or damaged: the ``LogError`` text), a log with motion cannot be
rechecked, or the parquet cannot be read.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any, TextIO

import pandas as pd

from gaitbench.logs import LogError, RunLog
from gaitbench.logs.recheck import RecheckError, load, recheck, scenario_from_record
from gaitbench.methods.registry import MethodError
from gaitbench.problems.evaluator import worst_family

from .environment import _PACKAGES
from .errors import UsageError
from .executors import check, stream
from .parquet_recheck import ParquetCheck, check_parquet
from .paths import not_its_log, row_log
from .results import COLUMNS, CSV_NAME, frame, make_row, read_results
from .specs import MethodLabel, parse_label

NOT_CHECKED: dict[str, str] = {
    "log": "the path the row's log is found by",
    "finished_utc": "when the row was made, after its log was written (minutes)",
}
"""The table's columns that no log confirms, and why (``gaitbench report --help``)."""

CHECKED = tuple(c for c in COLUMNS if c not in NOT_CHECKED)
"""The columns compared with the log, in the table's order."""

EXIT_OK, EXIT_DIFFERS, EXIT_UNREADABLE = 0, 1, 2

_NONFINITE = re.compile(r"(?<![\w.])-?(?:nan|inf)(?![\w.])")


@dataclass(frozen=True)
class RowCheck:
    """One row of a results table against its log."""

    run_id: str
    """The row's run id."""
    differences: tuple[tuple[str, str, str], ...] = ()
    """(column, the row's value, the log's value) for every column that differs."""
    unconfirmed: tuple[str, ...] = ()
    """Columns the log has no record of (so neither agrees nor differs)."""
    whose: str = ""
    """Why the log is another run's, when its scenario or code digest says so
    (``paths.not_its_log``), else ''."""
    log_error: str = ""
    """Why the row has no readable log ('' when it has one)."""
    verdict: str = ""
    """The log recheck's verdict: 'agrees', 'N disagree: ...', 'nothing to recheck: ...'
    or 'cannot recheck: ...' ('' without a readable log)."""
    disagree: bool = False
    """True when the recheck found a quantity that disagrees."""
    recheck_failed: bool = False
    """True when a log with motion could not be rechecked."""

    @property
    def exit_code(self) -> int:
        """0, 1 or 2 for this row alone (module docstring)."""
        if self.log_error or self.recheck_failed:
            return EXIT_UNREADABLE
        return EXIT_DIFFERS if self.differences or self.disagree else EXIT_OK

    def line(self) -> str:
        """The row's line of the report."""
        if self.log_error:
            return f"{self.run_id}: no readable log: {self.log_error}"
        if self.differences:
            part = ("row != log" + (f" ({self.whose})" if self.whose else "") + ": "
                    + "; ".join(f"{c} row {a}, log {b}"
                              for c, a, b in self.differences))
        else:
            part = "row = log"
        if self.unconfirmed:
            part += f" (not in the log: {', '.join(self.unconfirmed)})"
        return f"{self.run_id}: {part}; recheck: {self.verdict}"


def _na(v: Any) -> bool:
    return v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v))


def _show(v: Any) -> str:
    if _na(v):
        return "empty" if not isinstance(v, float) else "nan"
    if isinstance(v, float):
        return repr(float(v))
    if isinstance(v, str):
        return repr(v if len(v) <= 80 else v[:77] + "...")
    return str(v)


def _label(text: str, solver: Any) -> tuple[MethodLabel, bool]:
    """(the row's label, whether this code knows it); an unknown label is taken as a
    label of the log's registry method with no options of its own."""
    try:
        return parse_label(text), True
    except MethodError:
        return MethodLabel(text, str(solver or ""), {}), False


def _env(run: dict[str, Any]) -> dict[str, str]:
    """The cpu, versions and commit cells (``environment.environment``) of a run record."""
    versions = [f"python={run.get('python_version')}"]
    versions += [f"{pkg}={run[f'{pkg}_version']}" for pkg in _PACKAGES
                 if run.get(f"{pkg}_version")]
    full = run.get("git_commit") or ""
    commit = full[:7] + ("+dirty" if full.endswith("+dirty") else "") if full else ""
    return {"cpu": f"{run.get('cpu')} x{run.get('cpu_count')}", "versions": " ".join(versions),
            "commit": commit}


def logged_row(log: RunLog, label_text: str) -> tuple[dict[str, Any], set[str]]:
    """The row ``results.make_row`` makes of the log's records for the label
    ``label_text``, and the columns the log has no record for.

    Returns:
        (row, unconfirmed columns); the row's log and finished_utc are not the log's.
    """
    md = log.metadata
    run, stats = md["run"], md.get("stats")
    missing: set[str] = set()
    if stats is None:
        missing |= {"setup_s", "solve_s", "total_s", "evaluate_s", "iterations",
                    "guess_from", "code_digest"}
    label, _ = _label(label_text, run.get("method"))
    record = md.get("evaluation") or None
    evaluation = None
    if record is not None:
        fields = {"violations": {}, "dyn_consistency": None, "peak_torque": ()} | record
        evaluation = SimpleNamespace(**fields)
    result = SimpleNamespace(status=run.get("status"), success=run.get("success"),
                             message=run.get("message"), options=md.get("options") or {},
                             stats=stats or {}, evaluation=evaluation)
    scenario = md.get("scenario")
    paper = None
    if scenario is None:
        missing |= {"scenario_hash", "paper_energy_J", "paper_mean_speed_kmh",
                    "paper_single_support_pct"}
    else:
        ref = scenario.get("paper") or {}
        paper = SimpleNamespace(**{k: math.nan if ref.get(k) is None else ref[k]
                                   for k in ("energy_J", "mean_speed_kmh",
                                             "single_support_pct")})
    row = make_row(run.get("scenario"), label, result, paper=paper, env=_env(run))
    row["solver"] = run.get("method")  # make_row's is the label's; the log's is the run's
    if scenario is not None:
        try:
            row["scenario_hash"] = scenario_from_record(scenario, str(log.path)).digest()
        except RecheckError as exc:
            row["scenario_hash"] = f"(its scenario record does not rebuild: {exc})"
    row["code_digest"] = (stats or {}).get("code_digest")
    return row, missing


def _typed(row: dict[str, Any]) -> dict[str, Any]:
    """``row`` with each value cast as results.csv's column types cast it."""
    return frame([row]).iloc[0].to_dict()


def _same(column: str, mine: Any, logged: Any) -> bool:
    """Whether a row's value is the log's (module docstring: nulls, non-finite words)."""
    if COLUMNS[column] == "float64":
        a = math.nan if _na(mine) else float(mine)
        b = math.nan if _na(logged) else float(logged)
        return not math.isfinite(a) if math.isnan(b) else a == b
    if _na(mine) or _na(logged):
        if COLUMNS[column] == "string":  # an empty cell reads back as no value
            return ("" if _na(mine) else str(mine)) == ("" if _na(logged) else str(logged))
        return _na(mine) and _na(logged)
    if column == "failed_checks":
        return _NONFINITE.sub("nan", str(mine)) == _NONFINITE.sub("nan", str(logged))
    return mine == logged


def compare(row: dict[str, Any], log: RunLog, columns: tuple[str, ...]) -> RowCheck:
    """The row's columns of ``columns`` against those rebuilt from ``log``
    (``logged_row``); the recheck's verdict is left empty."""
    label_text = "" if _na(row.get("method")) else str(row["method"])
    built, missing = logged_row(log, label_text)
    mine, theirs = _typed(row), _typed(built)
    run = log.metadata["run"]
    label, known = _label(label_text, run.get("method"))
    diffs = []
    for col in columns:
        if col in missing or col in NOT_CHECKED:
            continue
        a, b = mine[col], theirs[col]
        if col == "method":
            if known and label.method != run.get("method"):
                diffs.append((col, f"{_show(a)} (a label of {label.method})",
                              f"a run of {run.get('method')}"))
            continue
        if col == "worst_constraint" and not _same(col, a, b):
            violations = (log.metadata.get("evaluation") or {}).get("violations") or {}
            b_inf = worst_family({k: math.inf if v is None else v
                                  for k, v in violations.items()})
            if _same(col, a, b_inf):
                continue
        if not _same(col, a, b):
            diffs.append((col, _show(a), _show(b)))
    whose = not_its_log(log.metadata, row.get("scenario"), row.get("code_digest"))
    return RowCheck(str(row["run_id"]), tuple(diffs),
                    tuple(c for c in columns if c in missing), whose=whose if diffs else "")


def _verdict(log: RunLog) -> tuple[str, bool, bool]:
    """(verdict, disagrees, could not recheck) of ``logs.recheck.recheck``."""
    try:
        rc = recheck(log)
    except RecheckError as exc:
        text = str(exc)
        if "nothing to recheck: " in text:
            return "nothing to recheck: " + text.split("nothing to recheck: ", 1)[1], \
                False, False
        return f"cannot recheck: {text}", False, True
    bad = rc.disagreements
    if bad:
        names = ", ".join(q.split(" (")[0] for q in bad)
        return f"{len(bad)} disagree: {names}", True, False
    coarse = [f"{c.quantity.split(' (')[0]} re-checked only to {c.tolerance:.2g} m"
              for c in rc.checks if c.coarse]  # recheck.COARSE_FRACTION: says little
    notes = [f"coarse: {'; '.join(coarse)}"] if coarse else []
    if not rc.torques_rebuilt:
        notes.append("torques between nodes not rebuilt")  # inspect --recheck says why
    return "agrees" + (f" ({'; '.join(notes)})" if notes else ""), False, False


def check_row(directory: str | Path, row: dict[str, Any], columns: tuple[str, ...]
              ) -> RowCheck:
    """One row against its log, and the log rechecked (module docstring)."""
    rid = str(row["run_id"])
    path = row_log(directory, row)
    if path is None:
        why = [str(row[k]) for k in ("status", "message") if not _na(row.get(k))]
        return RowCheck(rid, log_error="the row names none"
                        + (f" (its run: {': '.join(why)})" if why else ""))
    try:
        log = load(path)
    except LogError as exc:
        return RowCheck(rid, log_error=str(exc).strip().splitlines()[0])
    checked = compare(row, log, columns)
    verdict, disagree, failed = _verdict(log)
    return RowCheck(checked.run_id, checked.differences, checked.unconfirmed, checked.whose,
                    verdict=verdict, disagree=disagree, recheck_failed=failed)


def _check_item(item: tuple[int, str, dict[str, Any], tuple[str, ...]]
                ) -> tuple[int, RowCheck]:
    index, directory, row, columns = item
    return index, check_row(directory, row, columns)


def _header(path: Path) -> list[str]:
    with open(path, encoding="utf-8", newline="") as stream_:
        return next(csv.reader(stream_))


def summary(checks: list[RowCheck], path: Path, absent: list[str],
            parquet: ParquetCheck | None = None) -> str:
    """The last line: counts of rows and of verdicts, and results.parquet's verdict."""
    nolog = sum(bool(c.log_error) for c in checks)
    differ = sum(bool(c.differences) for c in checks if not c.log_error)
    same = len(checks) - nolog - differ
    agree = sum(c.verdict.startswith("agrees") for c in checks)
    disagree = sum(c.disagree for c in checks)
    nothing = sum(c.verdict.startswith("nothing to recheck") for c in checks)
    failed = sum(c.recheck_failed for c in checks)
    text = (f"gaitbench report --recheck: {path}: {len(checks)} row(s): {same} row = log, "
            f"{differ} differ from their log, {nolog} without a readable log; logs: "
            f"{agree} agree, {disagree} disagree, {nothing} nothing to recheck"
            + (f", {failed} cannot be rechecked" if failed else ""))
    if absent:
        text += f"; not in this table, so not checked: {', '.join(absent)}"
    if parquet is not None and parquet.present:
        text += "; results.parquet: " + (
            "cannot be read" if parquet.error else
            "differs from results.csv" if parquet.differences else "the same table")
    return text


def table_recheck_command(directory: str | Path, out: TextIO, jobs: int = 1) -> int:
    """The ``gaitbench report DIR --recheck`` command: one line per row of
    DIR/results.csv, in the table's order, a line on DIR/results.parquet, then a summary
    line.

    Args:
        directory: the results directory.
        out: where the lines go.
        jobs: local worker processes rechecking logs side by side (the output's order
            is the table's either way).

    Returns:
        The exit code (module docstring).

    Raises:
        FileNotFoundError: no such directory.
        ResultsFileError: a damaged results.csv.
        UsageError: no results.csv with rows, or ``jobs`` < 1.
    """
    check(jobs, "local", None)
    directory = Path(directory)
    df = read_results(directory)
    path = directory / CSV_NAME
    if df.empty:
        raise UsageError(f"{directory}: no {CSV_NAME} with results to recheck (run "
                         "'gaitbench run' first)")
    header = _header(path)
    absent = [c for c in CHECKED if c not in header]
    columns = tuple(c for c in CHECKED if c in header)
    rows = [{k: (None if _na(v) else v) for k, v in r.items()}
            for r in df.to_dict(orient="records")]
    items = [(i, str(directory), row, columns) for i, row in enumerate(rows)]
    done: dict[int, RowCheck] = {}
    shown = 0
    for index, result in stream(_check_item, items, workers=jobs):
        done[index] = result
        while shown in done:  # completion order in, table order out
            print(done[shown].line(), file=out, flush=True)
            shown += 1
    checks = [done[i] for i in range(len(items))]
    parquet = check_parquet(directory, df, header)
    print(parquet.line(), file=out, flush=True)
    print(summary(checks, path, absent, parquet), file=out, flush=True)
    return max(parquet.exit_code, *(c.exit_code for c in checks))
