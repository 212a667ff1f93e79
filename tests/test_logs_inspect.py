"""``gaitbench inspect``: summary, CSV export, quick-look plot, non-zero exit on bad files."""

from __future__ import annotations

import argparse
import io
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_logs import guess_result

from gaitbench.logs import TOPICS, read, write_log
from gaitbench.logs.encoding import schema
from gaitbench.logs.inspect import add_arguments, costate_columns, main, run_inspect
from gaitbench.problems import SolveResult


@pytest.fixture
def logs(table1, tmp_path):
    good = write_log(tmp_path / "good.mcap", table1, guess_result(table1))
    failed = write_log(tmp_path / "failed.mcap", table1, SolveResult(
        "table1", "guess", False, "error", "ValueError: bad mesh"))
    return good, failed


def test_summary_names_scenario_method_status_duration_and_topics(logs):
    good, failed = logs
    out, err = io.StringIO(), io.StringIO()
    assert run_inspect([str(good), str(failed)], out=out, err=err) == 0
    text = out.getvalue()
    assert err.getvalue() == ""
    assert "scenario   table1" in text and "method     guess" in text
    assert "status     converged  [success]" in text
    assert "status     error  [FAILED]" in text and "ValueError: bad mesh" in text
    T = read(good).duration
    assert f"motion     {T:.6g} s" in text and "motion     none recorded" in text
    assert "/biped/state             11 msgs" in text
    assert "iterations 0 .. 1" in text
    assert "run.git_commit" in text and "attachment 'table1.toml'" in text


def test_bad_files_give_a_message_and_a_non_zero_exit(logs, tmp_path):
    good, _ = logs
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(good.read_bytes()[:1000])
    out, err = io.StringIO(), io.StringIO()
    assert run_inspect([str(cut), str(good)], out=out, err=err) == 2
    assert "cut.mcap" in err.getvalue() and "truncated" in err.getvalue()
    assert err.getvalue().startswith("gaitbench: error: ")  # as every command says it
    magic = tmp_path / "magic.mcap"  # the opening magic only: said, not 'Invalid argument'
    magic.write_bytes(good.read_bytes()[:8])
    assert run_inspect([str(magic)], out=out, err=err) == 2
    assert "magic.mcap: truncated MCAP file (8 bytes" in err.getvalue()
    assert "good.mcap" in out.getvalue()


def test_export_writes_each_topic_as_csv_and_plot_a_png(logs, tmp_path):
    good, _ = logs
    folder = tmp_path / "csv"
    assert main([str(good), "--export", "csv", str(folder), "--plot"]) == 0
    exported = folder / "good"
    names = sorted(p.name for p in exported.iterdir())
    assert "biped_state.csv" in names and "tf.csv" in names and "metadata.json" in names
    log = read(good)
    back = pd.read_csv(exported / "biped_state.csv")
    np.testing.assert_allclose(back.to_numpy(), log.topics["/biped/state"].to_numpy(),
                               rtol=1e-15)
    png = good.with_suffix(".png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_export_or_plot_that_cannot_be_written_is_a_message_not_a_traceback(logs,
                                                                              tmp_path):
    """A read-only place for --export csv or --plot ended inspect with an OSError
    traceback, exit 1, and no summary of the files after it (fresh-eyes audit)."""
    good, failed = logs
    folder = tmp_path / "csv"
    (folder / "good").mkdir(parents=True)
    (folder / "good" / "biped_state.csv").mkdir()  # unwritable, even for root
    out, err = io.StringIO(), io.StringIO()
    assert run_inspect([str(good), str(failed)], export_csv=str(folder), out=out,
                       err=err) == 2
    assert f"gaitbench: error: {folder / 'good' / 'biped_state.csv'}: cannot write" in \
        err.getvalue()
    assert "failed.mcap" in out.getvalue()  # the next file is still summarised
    good.with_suffix(".png").mkdir()
    out, err = io.StringIO(), io.StringIO()
    assert run_inspect([str(good)], plot=True, out=out, err=err) == 2
    assert f"{good.with_suffix('.png')}: cannot write" in err.getvalue()


def test_two_logs_of_one_name_are_not_exported_into_one_folder(logs, tmp_path):
    """Both went to DIR/<log name>/, the second over the first, and exit 0 (fresh-eyes
    audit): now refused before anything is written."""
    good, _ = logs
    twin = tmp_path / "elsewhere" / good.name
    twin.parent.mkdir()
    twin.write_bytes(good.read_bytes())
    folder = tmp_path / "csv"
    out, err = io.StringIO(), io.StringIO()
    assert run_inspect([str(good), str(twin)], export_csv=str(folder), out=out,
                       err=err) == 2
    assert f"{good} and {twin} would be exported to the same folder" in err.getvalue()
    assert not folder.exists() and out.getvalue() == ""


def test_add_arguments_gives_the_names_the_gaitbench_command_reads():
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["a.mcap", "b.mcap", "--export", "csv", "out", "--plot"])
    assert (args.files, args.export_csv, args.plot) == (["a.mcap", "b.mcap"], "out", True)
    args = parser.parse_args(["a.mcap"])
    assert (args.export_csv, args.plot) == (None, False)
    with pytest.raises(SystemExit):
        parser.parse_args(["a.mcap", "--export", "xlsx", "out"])


def test_export_is_self_contained_costates_by_coordinate_units_scenario_schemas(table1,
                                                                                 tmp_path):
    r = guess_result(table1)
    K, n = len(r.costate.t), table1.n
    w = np.arange(K * 2 * n, dtype=float).reshape(K, 2 * n) / 7.0  # w_i distinct per column
    r = replace(r, costate=replace(r.costate, w=w))
    path = write_log(tmp_path / "w.mcap", table1, r)
    assert main([str(path), "--export", "csv", str(tmp_path / "csv")]) == 0
    out = tmp_path / "csv" / "w"
    active = [j + 1 for j in table1.model.active]
    assert active == [1, 3, 4, 5]
    cs = pd.read_csv(out / "biped_costate.csv")
    # The figures' names: w_q<j> conjugate to joint j's angle, w_p<j> to its momentum.
    assert list(cs.columns) == ["t", "w_q1", "w_q3", "w_q4", "w_q5",
                                "w_p1", "w_p3", "w_p4", "w_p5"]
    assert costate_columns(active) == list(cs.columns[1:])
    np.testing.assert_array_equal(cs[["w_q3", "w_p3"]].to_numpy(), w[:, [1, n + 1]])
    log = read(path)
    # The values are exactly those of the log (only the costate header changes).
    for topic in ("/biped/state", "/biped/torque", "/biped/contact", "/biped/costate",
                  "/solver/iteration"):
        back = pd.read_csv(out / (topic.strip("/").replace("/", "_") + ".csv"))
        np.testing.assert_array_equal(back.to_numpy(dtype=float),
                                      log.topics[topic].to_numpy(dtype=float))
    # units.csv: one row per column of every CSV, the units of the schemas.
    units = pd.read_csv(out / "units.csv", keep_default_na=False)
    for csv_file in sorted(out.glob("*.csv")):
        if csv_file.name != "units.csv":
            cols = list(pd.read_csv(csv_file, nrows=0).columns)
            assert list(units.loc[units.file == csv_file.name, "column"]) == cols
    unit = {(f, c): u for f, c, u in units[["file", "column", "unit"]].itertuples(index=False)}
    assert unit["biped_state.csv", "t"] == "s" and unit["biped_state.csv", "q_3"] == "rad"
    assert unit["biped_state.csv", "dq_1"] == "rad/s"
    assert unit["biped_state.csv", "p_6"] == "kg m^2/s"
    assert unit["biped_torque.csv", "tau_4"] == "N m"
    assert unit["biped_contact.csv", "N_B"] == "N" and unit["tf.csv", "log_time_ns"] == "ns"
    assert unit["biped_costate.csv", "w_q3"] == "1"
    desc = units.set_index(["file", "column"]).loc[("biped_costate.csv", "w_q3"), "description"]
    assert "angle of joint 3" in desc and "(w_2)" in desc
    # The attached scenario file under its own name, the schemas the log was written with.
    assert (out / "table1.toml").read_bytes() == log.attachments["table1.toml"]
    assert (out / "table1.toml").read_bytes() == Path(table1.scenario.source).read_bytes()
    assert {p.stem for p in (out / "schemas").iterdir()} == set(TOPICS.values())
    for name in TOPICS.values():
        assert (out / "schemas" / f"{name}.json").read_bytes() == log.schemas[name]
    assert json.loads(log.schemas["gaitbench.Costate"]) == schema("gaitbench.Costate")


def test_summary_says_when_the_iterations_stat_and_the_logged_iterations_differ(table1,
                                                                              tmp_path):
    r = guess_result(table1)  # two history rows
    other = write_log(tmp_path / "other.mcap", table1,
                      replace(r, stats={**r.stats, "iterations": 61}))
    same = write_log(tmp_path / "same.mcap", table1,
                     replace(r, stats={**r.stats, "iterations": 2}))
    out = io.StringIO()
    assert run_inspect([str(other), str(same)], out=out) == 0
    first, second = out.getvalue().split("\n\n")
    assert "iterations = 61 (2 logged on /solver/iteration)   setup" in first
    assert "iterations = 2   setup" in second and "logged on" not in second


def test_summary_gives_the_evaluators_feasibility_apart_from_the_solver_status(table1,
                                                                             tmp_path):
    """The neutral guess 'converges' here, but its motion violates constraints: the summary
    says which families are over FEASIBILITY_TOL; a run without evaluation says so."""
    from gaitbench.problems.evaluator import evaluate, infeasibilities

    r = guess_result(table1)
    r = replace(r, evaluation=evaluate(table1, r.solution))
    over = [name for name, _, _ in infeasibilities(r.evaluation.violations,
                                                   r.evaluation.dyn_consistency)]
    assert over
    path = write_log(tmp_path / "judged.mcap", table1, r)
    bare = write_log(tmp_path / "bare.mcap", table1, guess_result(table1))
    out = io.StringIO()
    assert run_inspect([str(path), str(bare)], out=out) == 0
    judged, plain = out.getvalue().split("\n\n")
    line = next(ln for ln in judged.splitlines() if ln.startswith("  feasible"))
    assert line.startswith("  feasible   infeasible: ")
    assert all(f"{k} " in line for k in over)
    assert "  feasible   no evaluation" in plain
