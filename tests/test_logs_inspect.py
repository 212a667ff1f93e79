"""``gaitbench inspect``: summary, CSV export, quick-look plot, non-zero exit on bad files."""

from __future__ import annotations

import argparse
import io

import numpy as np
import pandas as pd
import pytest
from test_logs import guess_result

from gaitbench.logs import read, write_log
from gaitbench.logs.inspect import add_arguments, main, run_inspect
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
    assert run_inspect([str(cut), str(good)], out=out, err=err) == 1
    assert "cut.mcap" in err.getvalue() and "truncated" in err.getvalue()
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


def test_add_arguments_gives_the_names_the_gaitbench_command_reads():
    parser = argparse.ArgumentParser()
    add_arguments(parser)
    args = parser.parse_args(["a.mcap", "b.mcap", "--export", "csv", "out", "--plot"])
    assert (args.files, args.export_csv, args.plot) == (["a.mcap", "b.mcap"], "out", True)
    args = parser.parse_args(["a.mcap"])
    assert (args.export_csv, args.plot) == (None, False)
    with pytest.raises(SystemExit):
        parser.parse_args(["a.mcap", "--export", "xlsx", "out"])
