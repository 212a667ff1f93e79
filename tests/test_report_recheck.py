"""``gaitbench report DIR --recheck``: every row of a results table against the log it
names, and that log rechecked from its own samples. One real directory is made once (the
smoke suite's run and one failed run of a stand-in method, whose log has no motion) and
each test tampers with a copy of it."""

from __future__ import annotations

import importlib.util
import json
import math
import shutil
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pytest
from logcopy import copy_log

from gaitbench.comparisons import specs
from gaitbench.comparisons.cli import main
from gaitbench.comparisons.results import COLUMNS, read_results, write_results
from gaitbench.comparisons.table_recheck import CHECKED, NOT_CHECKED, _same, compare
from gaitbench.logs.recheck import load
from gaitbench.methods import available, registry

pytestmark = pytest.mark.skipif("collocation" not in available(),
                                reason="collocation method not registered")

SOLVED = "table1__collocation-hard-hs_N_20"
FAILED = "table1__stand-in-fails"
PARQUET = "results.parquet"


@dataclass(frozen=True)
class NoOptions:
    """The stand-in method's options: none."""


def _fails(problem, options, guess):
    raise RuntimeError("stand-in: no motion")


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> Path:
    """results.csv and logs of the smoke suite's run (table1 x collocation-hard-hs:N=20)
    and of a run whose method raised (its log records no motion)."""
    out = tmp_path_factory.mktemp("table_recheck") / "runs"
    assert main(["run", "smoke", "--out", str(out), "--quiet"]) == 0
    with pytest.MonkeyPatch.context() as mp:
        registry.available()  # the real packages first, so they do not re-register later
        mp.setitem(registry._REGISTRY, "scp", registry.MethodSpec("scp", NoOptions, _fails))
        mp.setitem(specs.SPECS, "stand-in-fails", specs.MethodLabel("stand-in-fails", "scp"))
        assert main(["run", "table1", "--methods", "stand-in-fails", "--out", str(out),
                     "--quiet"]) == 1
    assert set(read_results(out)["run_id"]) == {SOLVED, FAILED}
    return out


@pytest.fixture
def copy(runs, tmp_path) -> Path:
    """A copy of ``runs`` to tamper with."""
    return Path(shutil.copytree(runs, tmp_path / "runs"))


def recheck(directory, *extra, capsys):
    """(exit code, {run_id: its line}, summary line, stderr) of the command."""
    code = main(["report", str(directory), "--recheck", *extra])
    cap = capsys.readouterr()
    lines = cap.out.splitlines()
    assert "Traceback" not in cap.err
    rows = {line.split(": ", 1)[0]: line for line in lines[:-1]}
    return code, rows, (lines[-1] if lines else ""), cap.err


HAS_PARQUET = importlib.util.find_spec("pyarrow") is not None
"""Whether the run writes results.parquet (pyarrow, the 'parquet' and 'test' extras)."""


def test_an_untouched_directory_is_its_logs_and_every_log_agrees(runs, capsys):
    code, rows, summary, err = recheck(runs, capsys=capsys)
    assert code == 0 and err == ""
    assert list(rows) == [SOLVED, FAILED, PARQUET]  # the table's order, then the parquet
    assert rows[SOLVED] == f"{SOLVED}: row = log; recheck: agrees"
    assert rows[FAILED].startswith(
        f"{FAILED}: row = log; recheck: nothing to recheck: the log records no motion "
        "(run status 'error': RuntimeError: stand-in: no motion")
    assert summary.endswith("2 row(s): 2 row = log, 0 differ from their log, 0 without a "
                            "readable log; logs: 1 agree, 0 disagree, 1 nothing to recheck"
                            + ("; results.parquet: the same table" if HAS_PARQUET else ""))
    assert rows[PARQUET] == (
        f"{PARQUET}: the same table as results.csv (2 rows, {len(COLUMNS)} columns; floats "
        "bit for bit)" if HAS_PARQUET else
        f"{PARQUET}: none (nothing to compare with results.csv)")


def test_two_jobs_print_the_same_lines_in_the_tables_order(runs, capsys):
    one = recheck(runs, capsys=capsys)
    two = recheck(runs, "--jobs", "2", capsys=capsys)
    assert two == one and list(two[1]) == [SOLVED, FAILED, PARQUET]


def test_an_energy_changed_by_a_billionth_is_named_with_both_values(copy, capsys):
    df = read_results(copy)
    i = df.index[df["run_id"] == SOLVED][0]
    logged = float(df.loc[i, "energy_J"])
    df.loc[i, "energy_J"] = logged * (1 + 1e-9)
    write_results(copy, df)
    code, rows, summary, _ = recheck(copy, capsys=capsys)
    assert code == 1
    assert rows[SOLVED] == (f"{SOLVED}: row != log: energy_J row {logged * (1 + 1e-9)!r}, "
                            f"log {logged!r}; recheck: agrees")
    assert rows[FAILED].startswith(f"{FAILED}: row = log;")
    assert "1 row = log, 1 differ from their log" in summary


def test_a_row_whose_log_was_replaced_by_another_runs_is_named(copy, capsys):
    shutil.copyfile(copy / "logs" / f"{SOLVED}.mcap", copy / "logs" / f"{FAILED}.mcap")
    code, rows, _, _ = recheck(copy, capsys=capsys)
    assert code == 1
    line = rows[FAILED]
    assert line.startswith(f"{FAILED}: row != log (its log holds another method's or other "
                           "options' run (code digest differs)): ")
    for column in ("solver row 'scp', log 'collocation'", "status row 'error', log "
                   "'Solve_Succeeded'", "success row False, log True", "code_digest",
                   "energy_J row nan, log "):
        assert column in line, column
    assert line.endswith("; recheck: agrees")  # a sound log, only not this row's
    assert rows[SOLVED] == f"{SOLVED}: row = log; recheck: agrees"


def _torques_scaled(src: Path, dst: Path, factor: float) -> None:
    """``src`` rewritten to ``dst`` with every logged torque sample times ``factor`` and
    everything else (records, nodes, evaluation) as it was."""
    def scaled(topic: str, data: bytes) -> bytes:
        if topic != "/biped/torque":
            return data
        msg = json.loads(data)
        msg["tau"] = [None if v is None else v * factor for v in msg["tau"]]
        return json.dumps(msg).encode()

    copy_log(src, dst, transform=scaled)


def test_a_log_whose_evaluation_disagrees_with_its_samples_is_named(copy, capsys):
    path = copy / "logs" / f"{SOLVED}.mcap"
    _torques_scaled(path, copy / "tampered.mcap", 1.001)
    shutil.move(copy / "tampered.mcap", path)
    code, rows, summary, _ = recheck(copy, capsys=capsys)
    assert code == 1
    head, verdict = rows[SOLVED].split("; recheck: ")
    assert head == f"{SOLVED}: row = log"  # the records still say what the row says
    count, names = verdict.split(" disagree: ")
    assert {"energy_J", "peak_torque"} <= set(names.split(", ")) and int(count) >= 2
    assert "1 agree, 1 disagree, 1 nothing to recheck" not in summary
    assert "0 agree, 1 disagree, 1 nothing to recheck" in summary


def test_a_log_from_before_the_interpolant_record_agrees_and_says_what_it_did_not_check(
        copy, capsys):
    path = copy / "logs" / f"{SOLVED}.mcap"
    copy_log(path, copy / "old.mcap", data_crcs=True, drop_records=("interpolant",))
    shutil.move(copy / "old.mcap", path)
    code, rows, _, _ = recheck(copy, capsys=capsys)
    assert code == 0
    assert rows[SOLVED] == (f"{SOLVED}: row = log; recheck: agrees (torques between nodes "
                            "not rebuilt)")


def test_a_missing_or_damaged_log_is_named_with_the_log_error(copy, capsys):
    (copy / "logs" / f"{SOLVED}.mcap").unlink()
    damaged = copy / "logs" / f"{FAILED}.mcap"
    damaged.write_bytes(damaged.read_bytes()[:100])
    code, rows, summary, err = recheck(copy, capsys=capsys)
    assert code == 2 and err == ""
    assert rows[SOLVED].startswith(f"{SOLVED}: no readable log: {copy}/logs/{SOLVED}.mcap: "
                                   "cannot read log file (No such file or directory)")
    assert rows[FAILED].startswith(f"{FAILED}: no readable log: {damaged}: truncated MCAP")
    assert "0 row = log, 0 differ from their log, 2 without a readable log" in summary


def test_a_row_that_names_no_log_is_named(copy, capsys):
    df = read_results(copy)
    df.loc[df["run_id"] == FAILED, "log"] = ""
    write_results(copy, df)
    code, rows, _, _ = recheck(copy, capsys=capsys)
    assert code == 2
    assert rows[FAILED] == (f"{FAILED}: no readable log: the row names none (its run: "
                            "error: RuntimeError: stand-in: no motion)")
    assert rows[SOLVED] == f"{SOLVED}: row = log; recheck: agrees"


def test_a_directory_without_a_readable_table_is_one_error_line(tmp_path, copy, capsys):
    assert main(["report", str(tmp_path / "none"), "--recheck"]) == 2
    assert capsys.readouterr().err.startswith("gaitbench: error: ")
    (tmp_path / "empty").mkdir()
    assert main(["report", str(tmp_path / "empty"), "--recheck"]) == 2
    err = capsys.readouterr().err
    assert err == (f"gaitbench: error: {tmp_path / 'empty'}: no results.csv with results to "
                   "recheck (run 'gaitbench run' first)\n")
    table = copy / "results.csv"
    table.write_text(table.read_text().replace(",Solve_Succeeded,True,", ",Solve_Succeeded,"
                                               "maybe,"))
    assert main(["report", str(copy), "--recheck"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"gaitbench: error: {table}: row {SOLVED}: column success = "
                          "'maybe' is not a boolean value") and err.count("\n") == 1


def test_options_that_make_tables_are_refused_with_recheck(runs, capsys):
    assert main(["report", str(runs), "--recheck", "--format", "latex"]) == 2
    assert "not with --format" in capsys.readouterr().err
    assert main(["report", str(runs), "--jobs", "2"]) == 2
    assert "--jobs is for --recheck" in capsys.readouterr().err


def _other(value, dtype):
    """A value of column type ``dtype`` that is not ``value``."""
    missing = value is None or value is pd.NA or (isinstance(value, float)
                                                  and math.isnan(value))
    if dtype == "float64":
        return 1.0 if missing else float(value) * (1 + 1e-12) + (1e-300 if value == 0 else 0)
    if dtype == "Int64":
        return 1 if missing else int(value) + 1
    if dtype == "boolean":
        return True if missing else not value
    return "x" if missing else f"{value}x"


@pytest.mark.parametrize("run", [SOLVED, FAILED])
def test_every_checked_column_changed_alone_is_named(runs, run):
    df = read_results(runs)
    row = df[df["run_id"] == run].iloc[0].to_dict()
    log = load(runs / row["log"])
    assert compare(row, log, CHECKED).differences == ()
    for column in CHECKED:
        changed = compare({**row, column: _other(row[column], COLUMNS[column])}, log, CHECKED)
        named = [c for c, _, _ in changed.differences]
        # the log holds no label: another one is caught by the run id it gives (and by
        # its code digest, which hashes its options, were the digest changed with it)
        assert named == (["run_id"] if column == "method" else [column]), column


def test_nulls_in_a_log_match_the_rows_non_finite_values():
    # JSON has no nan or inf: the log writes both as null, read back as nan
    assert _same("dyn_consistency", math.inf, math.nan)
    assert _same("dyn_consistency", math.nan, math.nan)
    assert not _same("dyn_consistency", 1e-3, math.nan)
    assert not _same("dyn_consistency", math.inf, 1.0)
    assert _same("failed_checks", "dyn_consistency inf > 0.001",
                 "dyn_consistency nan > 0.001")
    assert not _same("failed_checks", "dyn_consistency inf > 0.001",
                     "dyn_consistency 2 > 0.001")
    assert _same("message", None, "") and not _same("N", None, 20)


def test_every_column_is_checked_or_said_not_to_be(capsys):
    assert set(CHECKED) | set(NOT_CHECKED) == set(COLUMNS)
    with pytest.raises(SystemExit):
        main(["report", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "Not checked: log (the path the log is found by) and finished_utc" in text


# -- results.parquet against results.csv

needs_pyarrow = pytest.mark.skipif(not HAS_PARQUET, reason="pyarrow (the 'parquet' extra)")


def _parquet(directory):
    return pd.read_parquet(directory / PARQUET)


@needs_pyarrow
def test_a_parquet_float_one_bit_off_is_named_with_both_values(copy, capsys):
    import numpy as np

    df = _parquet(copy)
    i = int(np.flatnonzero(df["run_id"] == SOLVED)[0])
    energy = float(df.loc[i, "energy_J"])
    df.loc[i, "energy_J"] = np.nextafter(energy, np.inf)
    df.to_parquet(copy / PARQUET, index=False)
    code, rows, summary, _ = recheck(copy, capsys=capsys)
    assert code == 1
    assert rows[SOLVED] == f"{SOLVED}: row = log; recheck: agrees"  # the CSV is untouched
    assert rows[PARQUET] == (
        f"{PARQUET}: differs from results.csv in 1 way(s): {SOLVED} energy_J: csv "
        f"{energy!r}, parquet {float(np.nextafter(energy, np.inf))!r}")
    assert summary.endswith("; results.parquet: differs from results.csv")


@needs_pyarrow
def test_a_parquet_with_a_row_dropped_a_dtype_changed_and_a_text_changed_is_named(
        copy, capsys):
    df = _parquet(copy)
    df = df[df["run_id"] != FAILED].copy()
    df["N"] = df["N"].astype("float64")  # the values still equal, the type is not the table's
    df["scheme"] = df["scheme"].str.upper()
    df.to_parquet(copy / PARQUET, index=False)
    code, rows, _, _ = recheck(copy, capsys=capsys)
    assert code == 1
    line = rows[PARQUET]
    assert line.startswith(f"{PARQUET}: differs from results.csv in 3 way(s): ")
    assert "column N: dtype float64 in the parquet, Int64 in the table" in line
    assert f"rows not in the parquet: {FAILED}" in line
    assert f"{SOLVED} scheme: csv 'hermite-simpson', parquet 'HERMITE-SIMPSON'" in line


@needs_pyarrow
def test_a_parquet_empty_string_is_the_csvs_empty_cell_and_nan_only_nan(copy):
    from gaitbench.comparisons.parquet_recheck import check_parquet, same_cell
    from gaitbench.comparisons.table_recheck import _header

    assert same_cell("message", "", None) and same_cell("message", pd.NA, "")
    assert same_cell("energy_J", math.nan, math.nan)
    assert not same_cell("energy_J", math.nan, 0.0) and not same_cell("energy_J", 0.0, -0.0)
    assert same_cell("N", pd.NA, None) and not same_cell("N", pd.NA, 0)
    df = _parquet(copy)
    df["message"] = df["message"].fillna("")
    df.to_parquet(copy / PARQUET, index=False)
    csv_table = read_results(copy)
    check = check_parquet(copy, csv_table, _header(copy / "results.csv"))
    assert check.present and check.differences == () and check.exit_code == 0


def test_a_damaged_parquet_exits_2_and_none_is_said(copy, capsys):
    (copy / PARQUET).write_bytes(b"PAR1 not really")
    code, rows, summary, _ = recheck(copy, capsys=capsys)
    assert code == 2
    assert rows[PARQUET].startswith(f"{PARQUET}: cannot be read: ")
    assert summary.endswith("; results.parquet: cannot be read")
    (copy / PARQUET).unlink()
    code, rows, summary, _ = recheck(copy, capsys=capsys)
    assert code == 0 and rows[PARQUET] == f"{PARQUET}: none (nothing to compare with "\
        "results.csv)"
    assert "results.parquet" not in summary
