"""gaitbench run: rows per run, failures as rows, resume, --jobs 2 and Dask agree with --jobs 1.

The runner is exercised with two tiny methods registered for the test: 'fake-guess' returns
the problem's neutral guess (judged by the real evaluator) and 'fake-crash' raises. So these
tests check the suite machinery, not any solver.
"""

from __future__ import annotations

import io
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gaitbench.comparisons import specs
from gaitbench.comparisons.cli import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_USAGE, main
from gaitbench.comparisons.results import COLUMNS, read_results
from gaitbench.comparisons.suites import SUITES, select
from gaitbench.logs import read
from gaitbench.methods import registry
from gaitbench.problems import Solution, SolveResult, get_scenario, load_scenario, paper_problem

CALLS: list[tuple[str, str, str | None]] = []
"""(scenario, method, scenario of the guess) per call of a fake method in this process."""
GUESSES: list[SolveResult] = []
"""The guesses fake methods received (when not None)."""
INTERRUPT_ON: set[str] = set()
"""Scenarios on which a fake method raises KeyboardInterrupt (a user's Ctrl-C). Not an
option: a label whose options change is a different run (its code digest changes)."""


@dataclass(frozen=True)
class FakeOptions:
    """Options of the fake methods."""

    N: int = 11
    """Nodes of the neutral guess."""


def _guess(problem, options, guess):
    if problem.name in INTERRUPT_ON:
        raise KeyboardInterrupt
    CALLS.append((problem.name, "fake-guess", guess.scenario if guess else None))
    if guess is not None:
        GUESSES.append(guess)
    x, Q = problem.initial_guess(options.N)
    t = np.linspace(0.0, problem.duration, options.N)
    sol = Solution(t, x, Q, lambda s: np.array([np.interp(s, t, q) for q in Q.T]))
    return SolveResult(problem.name, "fake-guess", True, "converged", options={"N": options.N},
                       solution=sol, stats={"iterations": 3, "setup_s": 0.5, "solve_s": 1.0,
                                            "total_s": 1.5})


def _crash(problem, options, guess):
    raise RuntimeError("solver exploded")


@pytest.fixture
def fake(monkeypatch):
    CALLS.clear()
    monkeypatch.setitem(registry._REGISTRY, "fake-guess",
                        registry.MethodSpec("fake-guess", FakeOptions, _guess))
    monkeypatch.setitem(registry._REGISTRY, "fake-crash",
                        registry.MethodSpec("fake-crash", FakeOptions, _crash))
    for lab in (specs.MethodLabel("fake", "fake-guess", {"N": 11}),
                specs.MethodLabel("fake-chained", "fake-guess", {"N": 7}, guess_from="fake"),
                specs.MethodLabel("fake-crash", "fake-crash")):
        monkeypatch.setitem(specs.SPECS, lab.label, lab)


def _unreachable(tmp_path: Path) -> Path:
    """A well-formed scenario whose 2 m step no leg can reach: fails when the problem is built."""
    text = Path(get_scenario("table1").source).read_text()
    path = tmp_path / "too_long.toml"
    path.write_text(text.replace('name = "table1"', 'name = "too_long"')
                    .replace("length_m = 0.51", "length_m = 2.0"))
    return path


def _stable(df: pd.DataFrame) -> pd.DataFrame:
    """Rows without the columns that depend on timing or the directory."""
    return (df.drop(columns=["log", "total_s", "evaluate_s", "setup_s", "solve_s", "finished_utc"])
            .sort_values("run_id")
            .reset_index(drop=True))


def test_each_run_is_a_row_and_a_failure_is_a_row(fake, tmp_path, capsys):
    out = tmp_path / "r"
    code = main(["run", "table1", str(_unreachable(tmp_path)), "--methods", "fake,fake-crash",
                 "--out", str(out)])
    assert code == EXIT_FAILED
    df = read_results(out).set_index("run_id")
    assert list(read_results(out).columns[: len(COLUMNS)]) == list(COLUMNS)
    assert len(df) == 4
    ok = df.loc["table1__fake"]
    assert ok["success"] and ok["status"] == "converged" and ok["iterations"] == 3
    # total_s is the method's own time; the evaluator's check after it is timed apart
    assert ok["total_s"] == 1.5 and 0 < ok["evaluate_s"] < 60
    assert re.fullmatch(r"20\d\d-\d\d-\d\d \d\d:\d\d", ok["finished_utc"])  # the report's date
    assert read(out / ok["log"]).metadata["stats"]["evaluate_s"] == ok["evaluate_s"]
    assert ok["paper_energy_J"] == get_scenario("table1").paper.energy_J
    assert np.isfinite(ok["energy_J"]) and ok["energy_J"] > 0
    crash = df.loc["table1__fake-crash"]
    assert not crash["success"] and "solver exploded" in crash["message"]
    for label in ("fake", "fake-crash"):
        row = df.loc[f"too_long__{label}"]
        assert not row["success"] and row["status"] == "error" and "BoundaryError" in row["message"]
    lines = capsys.readouterr().out.splitlines()
    assert sum(line.startswith("[") for line in lines) == 4


def test_resume_after_an_interrupted_run(fake, tmp_path, capsys):
    out = tmp_path / "r"
    args = ["run", "table1", "table2", "--methods", "fake", "--out", str(out)]
    INTERRUPT_ON.add("table2")
    try:
        assert main(args) == EXIT_INTERRUPTED
    finally:
        INTERRUPT_ON.clear()
    assert list(read_results(out)["run_id"]) == ["table1__fake"]
    first = read_results(out)
    CALLS.clear()
    assert main(args) == 0
    assert [c[0] for c in CALLS] == ["table2"]  # table1 was finished: not run again
    df = read_results(out).set_index("run_id")
    assert sorted(df.index) == ["table1__fake", "table2__fake"]
    pd.testing.assert_series_equal(df.loc["table1__fake"], first.set_index("run_id").iloc[0])
    CALLS.clear()
    assert main(args) == 0 and CALLS == []
    assert "0 to run, 2 already finished" in capsys.readouterr().out


def test_an_edited_scenario_file_is_run_again_not_taken_as_finished(fake, tmp_path, capsys):
    path = tmp_path / "user.toml"
    text = Path(get_scenario("table1").source).read_text()
    path.write_text(text.replace('name = "table1"', 'name = "user"'))
    out = tmp_path / "r"
    args = ["run", str(path), "--methods", "fake", "--out", str(out)]
    assert main(args) == 0
    before = read_results(out).set_index("run_id").loc["user__fake"]
    CALLS.clear()
    path.write_text(text.replace('name = "table1"', 'name = "user"')
                    .replace("torque_max_Nm = [150,", "torque_max_Nm = [160,"))
    assert main(args) == 0
    assert CALLS == [("user", "fake-guess", None)]
    assert "user__fake: running again: its scenario has changed" in capsys.readouterr().out
    after = read_results(out).set_index("run_id").loc["user__fake"]
    assert after["scenario_hash"] == get_scenario(str(path)).digest() != before["scenario_hash"]
    CALLS.clear()
    assert main(args) == 0 and CALLS == []  # and now it is finished


def test_a_dry_run_says_what_would_run_and_why_and_runs_and_writes_nothing(fake, tmp_path,
                                                                         capsys):
    out = tmp_path / "r"
    args = ["run", "table1", "table2", "--methods", "fake-chained", "--out", str(out)]
    assert main([*args, "--dry-run"]) == 0
    text = capsys.readouterr().out
    # the guess's runs are rows too (test_the_chained_method_gets_its_guess_from_its_label_first)
    assert "4 to run, 0 already finished" in text
    assert all(f"would run {s}__{m}\n" in text for s in ("table1", "table2")
               for m in ("fake", "fake-chained"))
    assert CALLS == [] and not out.exists()
    assert main(args) == 0
    (out / "logs" / "table2__fake-chained.mcap").unlink()
    before = (out / "results.csv").read_bytes()
    CALLS.clear()
    capsys.readouterr()
    assert main([*args, "--dry-run"]) == 0
    text = capsys.readouterr().out
    assert "table2__fake-chained: running again: its log cannot be read" in text
    assert "would run table2__fake-chained" in text and "would run table1" not in text
    assert "would run table2__fake\n" not in text  # its finished row and log stand
    assert CALLS == [] and (out / "results.csv").read_bytes() == before


@pytest.mark.parametrize(("recorded", "why"), [
    ("0123456789ab", "the code or package versions it depends on have changed since "
                     "(it was run at commit abc1234)"),
    ("", "it has no code digest (an older results table)"),
])
def test_a_run_made_by_other_code_is_run_again_not_taken_as_finished(fake, tmp_path, capsys,
                                                                     recorded, why):
    out = tmp_path / "r"
    args = ["run", "table1", "table2", "--methods", "fake", "--out", str(out)]
    assert main(args) == 0
    df = read_results(out)
    now = df.set_index("run_id").loc["table1__fake", "code_digest"]
    assert isinstance(now, str) and len(now) == 12
    # table1's row as another version of the code (or an older table) left it
    csv_path = out / "results.csv"
    raw = pd.read_csv(csv_path, dtype=str, keep_default_na=False)
    mine = raw["run_id"] == "table1__fake"
    raw.loc[mine, "code_digest"], raw.loc[mine, "commit"] = recorded, "abc1234"
    raw.to_csv(csv_path, index=False)
    CALLS.clear()
    capsys.readouterr()
    assert main(args) == 0
    assert CALLS == [("table1", "fake-guess", None)]  # table2's row still stands
    assert f"table1__fake: running again: {why}" in capsys.readouterr().out
    assert read_results(out).set_index("run_id").loc["table1__fake", "code_digest"] == now
    CALLS.clear()
    assert main(args) == 0 and CALLS == []


@pytest.mark.parametrize("damage", ["delete", "truncate", "index"])
def test_a_finished_run_whose_log_is_gone_or_damaged_is_run_again(fake, tmp_path, capsys,
                                                                  damage):
    """"index": a message index entry pointing at another channel's message, which Foxglove
    would show and our linear reader did not notice (the run was kept before 2026-12-25)."""
    out = tmp_path / "r"
    args = ["run", "table1", "--methods", "fake", "--out", str(out)]
    assert main(args) == 0
    log = out / read_results(out).set_index("run_id").loc["table1__fake", "log"]
    if damage == "delete":
        log.unlink()
    elif damage == "truncate":
        log.write_bytes(log.read_bytes()[:1000])
    else:
        from test_logs_index import garble_an_index_entry

        garble_an_index_entry(log, log)
    CALLS.clear()
    assert main(args) == 0
    assert CALLS == [("table1", "fake-guess", None)]
    assert "table1__fake: running again: its log cannot be read" in capsys.readouterr().out
    read(log)  # written again, whole


def _cut_last_row(text: str) -> str:
    return text[: text.rstrip("\n").rfind(",")]


def _bad_success(text: str) -> str:
    return text.replace(",True,", ",maybe,", 1)


def _without_column(name: str):
    def drop(text: str) -> str:
        frame_ = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
        return frame_.drop(columns=[name]).to_csv(index=False)
    return drop


def _empty_method(text: str) -> str:
    frame_ = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    frame_.loc[1, "method"] = ""
    return frame_.to_csv(index=False)


def _set(column: str, value: str):
    def put(text: str) -> str:
        frame_ = pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
        frame_.loc[0, column] = value
        return frame_.to_csv(index=False)
    return put


def _twice(text: str) -> str:
    lines = text.rstrip("\n").split("\n")
    return "\n".join([*lines, lines[-1]]) + "\n"


@pytest.mark.parametrize(("damage", "expected"), [
    (_cut_last_row, r"line 3 has \d+ fields, the header \d+"),
    (_bad_success, r"row table1__fake: column success = 'maybe' is not a boolean"),
    (lambda text: "", "empty file"),
    # these passed the check and then crashed report/plot/features with a traceback, or
    # made run count a converged run as failed (success)
    (_without_column("method"), "no method column"),
    (_without_column("scenario"), "no scenario column"),
    (_without_column("success"), "no success column"),
    (_empty_method, "line 3: column method is empty"),
    (_twice, "run_id table2__fake is on two rows"),
    (lambda text: text.replace("table1__fake,table1,", "table1__fake,table2,", 1),
     r"line 3: scenario table2 x method fake is on two rows"),
    (lambda text: text.replace("table1__fake,", "   ,", 1), "line 2: column run_id is empty"),
    (lambda text: text.replace("table1__fake,table1,", "table1__fake,table1 ,", 1),
     "line 2: column scenario = 'table1 ' has spaces around it"),
    # a count that is no count crashed every reader (OverflowError, TypeError) or was
    # rounded silently (crash audit, 2026-12-21)
    (_set("iterations", "inf"), r"column iterations = 'inf' is not a Int64 value"),
    (_set("N", "1e30"), r"column N = '1e30' is not a Int64 value"),
    (_set("iterations", "18.5"), r"column iterations = '18.5' is not a Int64 value"),
    (_set("iterations", "-5"), r"column iterations = '-5' is not a Int64 value"),
])
def test_a_damaged_results_table_is_refused_and_left_as_it_is(fake, tmp_path, capsys, damage,
                                                              expected):
    out = tmp_path / "r"
    args = ["run", "table1", "table2", "--methods", "fake", "--out", str(out)]
    assert main(args) == 0
    csv_path = out / "results.csv"
    csv_path.write_text(damage(csv_path.read_text()))
    damaged = csv_path.read_bytes()
    capsys.readouterr()
    for argv in (["report", str(out)], args):
        assert main(argv) == EXIT_USAGE
        err = capsys.readouterr().err
        assert re.search(expected, err) and str(csv_path) in err
    assert csv_path.read_bytes() == damaged


def test_the_chained_method_gets_its_guess_from_its_label_first(fake, tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "table1", "--methods", "fake-chained", "--out", str(out)]) == 0
    # fake runs first and is the guess of fake-chained; it was solved, so it is a row too
    assert CALLS == [("table1", "fake-guess", None), ("table1", "fake-guess", "table1")]
    assert sorted(read_results(out)["run_id"]) == ["table1__fake", "table1__fake-chained"]
    assert "takes its guess from 'fake'; added" in capsys.readouterr().err
    rows = read_results(out).set_index("run_id")
    assert rows.loc["table1__fake-chained", "guess_from"] == (
        "fake: solved in this job, before this run")
    assert pd.isna(rows.loc["table1__fake", "guess_from"])  # takes no guess
    log = read(out / rows.loc["table1__fake-chained", "log"])
    assert log.metadata["stats"]["guess_from"] == rows.loc["table1__fake-chained", "guess_from"]


def test_a_finished_guess_run_is_read_back_from_its_log_not_solved_again(fake, tmp_path):
    out = tmp_path / "r"
    assert main(["run", "table1", "--methods", "fake", "--out", str(out)]) == 0
    log = read(out / read_results(out).set_index("run_id").loc["table1__fake", "log"])
    CALLS.clear()
    GUESSES.clear()
    assert main(["run", "table1", "--methods", "fake,fake-chained", "--out", str(out)]) == 0
    assert CALLS == [("table1", "fake-guess", "table1")]  # only fake-chained was solved
    (guess,) = GUESSES
    assert "read back from table1__fake.mcap" in guess.message
    row = read_results(out).set_index("run_id").loc["table1__fake-chained"]
    assert row["guess_from"] == "fake: read back from logs/table1__fake.mcap"
    # the guess is the logged motion: x = (q_a, p_a), Q = tau_a of the logged topics
    active = list(paper_problem("table1").model.active)
    state, torque = log.topics["/biped/state"], log.topics["/biped/torque"]
    np.testing.assert_array_equal(guess.solution.t, state["t"])
    np.testing.assert_array_equal(guess.solution.x[:, : len(active)],
                                  state[[f"q_{j + 1}" for j in active]])
    np.testing.assert_array_equal(guess.solution.x[:, len(active):],
                                  state[[f"p_{j + 1}" for j in active]])
    np.testing.assert_array_equal(guess.solution.Q, torque[[f"tau_{j + 1}" for j in active]])
    # the logged fine grid starts and ends on fake's first and last nodes: p_a = (M q')_a
    x_fake = paper_problem("table1").initial_guess(11)[0]
    np.testing.assert_allclose(guess.solution.x[[0, -1]], x_fake[[0, -1]], rtol=1e-9,
                               atol=1e-9)


def test_two_jobs_give_the_same_rows_as_one(fake, tmp_path):
    args = ["run", "table1", "table2", "--methods", "fake,fake-crash", "--quiet"]
    assert main([*args, "--out", str(tmp_path / "one")]) == EXIT_FAILED
    assert main([*args, "--out", str(tmp_path / "two"), "--jobs", "2"]) == EXIT_FAILED
    pd.testing.assert_frame_equal(_stable(read_results(tmp_path / "one")),
                                  _stable(read_results(tmp_path / "two")))


def test_dask_local_cluster_on_loopback_gives_the_same_rows(fake, tmp_path):
    distributed = pytest.importorskip("distributed")
    args = ["run", "table1", "--methods", "fake,fake-crash", "--quiet"]
    assert main([*args, "--out", str(tmp_path / "local")]) == EXIT_FAILED
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                                  host="127.0.0.1", protocol="tcp", dashboard_address=None) as c:
        assert c.scheduler_address.startswith("tcp://127.0.0.1")
        assert main([*args, "--out", str(tmp_path / "dask"), "--executor", "dask",
                     "--scheduler", c.scheduler_address]) == EXIT_FAILED
    pd.testing.assert_frame_equal(_stable(read_results(tmp_path / "local")),
                                  _stable(read_results(tmp_path / "dask")))


@pytest.mark.parametrize("argv, expected", [
    (["run", "nope"], "not a suite"),
    (["run", "table1", "--methods", "fancy"], "unknown method label 'fancy'"),
    (["run", "table1", "--methods", "fake:M=3"], "unknown option(s) ['M']"),
    (["report", "/nonexistent/dir"], "no such results directory"),
    (["run", "table1", "--methods", "fake:N=nan"], "option N = 'nan' is not a finite number"),
    (["run", "table1", "--methods", "collocation-hard-hs:ipopt=zzz"],
     "option ipopt takes a dict (CollocationOptions.ipopt), which a label override cannot"),
    (["sweep", "--lengths", "nan:0.5:2"], "--lengths: 'nan:0.5:2' has a value that is not"),
    (["sweep", "--obstacle", "inf"], "--obstacle inf: need a finite height >= 0"),
    # an option of the wrong type stops before any run, not inside the solver
    (["run", "table1", "--methods", "pmp-continuation:tol=abc"],
     "tol='abc'; PMPOptions.tol takes a number"),
    (["run", "table1", "--methods", "scp:N=5.5"], "N=5.5; SCPOptions.N takes an integer"),
    (["run", "table1", "--methods", "collocation-hard-hs:warm_start=no"],
     "CollocationOptions.warm_start takes true or false"),  # 'no' was kept, a true string
    (["run", "table1", "--methods", "pmp:jit=maybe"], "PMPOptions.jit takes true or false or"),
    (["run", "table1", "--methods", "pmp:max_iter=-1"], "'pmp:max_iter=-1': PMPOptions.max_iter"),
    (["run", "table1", "--methods", "pmp-continuation:continuation_ds=-1"],
     "PMPOptions.continuation_ds must be > 0"),  # once unchecked when nodes was None
    # two spellings of one override: one row and one log would hold the later run only
    (["run", "table1", "--methods", "fake:N=7,N=7 fake:N=7;N=7"], "are the same run"),
    (["run", "table1", "--methods", "fake:N=7,N=8 fake:N=8"], "are the same run"),
    (["bench", "--sizes", "10,10"], "--sizes: '10,10' names a value twice"),
    (["sweep", "--method", "pmp"], "'collocation-paper', which a sweep does not run"),
    (["run", "table1", "--methods", "fake", "--executor", "dask", "--scheduler", "noport",
      "--out", "{tmp}"],
     "--scheduler noport: cannot connect to a Dask scheduler"),
])
def test_bad_input_is_one_line_and_exit_2(fake, argv, expected, capsys, tmp_path):
    assert main([a.replace("{tmp}", str(tmp_path / "out")) for a in argv]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and expected in err


def test_an_output_path_that_is_a_file_is_refused_and_kept(fake, tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("mine")
    for argv in (["run", "table1", "--methods", "fake", "--out", str(afile)],
                 ["bench", "--sizes", "10", "--out", str(afile)],
                 ["inspect", "--export", "csv", str(afile), str(afile)]):
        assert main(argv) == EXIT_USAGE
        assert f"{afile}: exists and is not a directory" in capsys.readouterr().err
    assert afile.read_text() == "mine"


def test_the_progress_line_says_when_a_converged_run_is_infeasible():
    from gaitbench.comparisons.runner import status_line

    row = dict(scenario="table2", method="pmp", success=True, feasible=False,
               status="converged", energy_J=93.5, max_violation=111.2,
               worst_constraint="contact_B", failed_checks="contact_B 111 > 8.55",
               total_s=0.5)
    assert status_line(3, 36, row).endswith("(converged, infeasible: contact_B 111 > 8.55)")
    assert "infeasible" not in status_line(3, 36, {**row, "feasible": True})


def test_an_infeasible_row_names_the_checks_it_failed_not_its_largest_number():
    """SCP N = 20 on Table I: the largest violation by value is the end state's 1.5e-11
    (within its 1e-6), and the motion is infeasible because its re-simulated heel misses by
    3 mm (DYNAMICS_TOL 1 mm). The row and the progress line say the second."""
    from types import SimpleNamespace

    from gaitbench.comparisons.results import make_row
    from gaitbench.comparisons.runner import status_line
    from gaitbench.comparisons.specs import SPECS

    violations = {"end_state": 1.5e-11, "joint_bounds": 0.0, "clearance": 0.0,
                  "torque_box": 0.0, "contact_A": 0.0, "contact_B": 0.0}
    ev = SimpleNamespace(violations=violations, dyn_consistency=2.98e-3, energy_J=58.9,
                         max_violation=1.5e-11, peak_torque=(57.7,))
    res = SimpleNamespace(status="converged", success=True, message="", stats={},
                          options={}, evaluation=ev)
    row = make_row("table1", SPECS["scp"], res)
    assert row["feasible"] is False and row["worst_constraint"] == "end_state"
    assert row["failed_checks"] == "dyn_consistency 0.00298 > 0.001"
    assert status_line(1, 1, row).endswith("(converged, infeasible: dyn_consistency 0.00298 > "
                                           "0.001)")
    ok = make_row("table1", SPECS["scp"], SimpleNamespace(
        **{**vars(res), "evaluation": SimpleNamespace(**{**vars(ev), "dyn_consistency": 1e-4})}))
    assert ok["feasible"] is True and ok["failed_checks"] == ""


def test_the_row_and_its_log_name_the_same_commit(fake, tmp_path):
    """Both come from logs.provenance.checkout (the package's checkout, else the working
    directory's): a pip-installed copy once logged none while its row had one. And the
    log's stats carry the row's code digest."""
    out = tmp_path / "r"
    assert main(["run", "table1", "--methods", "fake", "--out", str(out)]) == 0
    row = read_results(out).iloc[0]
    log = read(out / row["log"])
    assert log.metadata["stats"]["code_digest"] == row["code_digest"]
    run = log.run
    full = run["git_commit"]
    if full is None:
        assert pd.isna(row["commit"])
    else:
        assert row["commit"] == full[:7] + ("+dirty" if full.endswith("+dirty") else "")
        assert run["git_commit_source"] in ("package", "working directory")



@pytest.mark.parametrize("name", sorted(SUITES))
def test_every_suite_names_scenarios_and_labels_that_build(name):
    """A typo in a suite's label or option fails here, not after a long run has started:
    every label parses and each override reaches the method's options."""
    sel = select([name])
    assert [ref for ref, _ in sel.scenarios] == list(SUITES[name].scenarios)
    for text in sel.methods:
        label = specs.parse_label(text)
        opts = specs.build_options(label)
        for key, value in label.options.items():
            got = getattr(opts, key)
            assert getattr(got, "value", got) == value, (text, key)


def test_a_suite_with_a_reference_says_how_to_report_against_it(fake, tmp_path, capsys,
                                                                 monkeypatch):
    from gaitbench.comparisons.suites import Suite

    monkeypatch.setitem(SUITES, "mini", Suite("mini", "", ("table1",), ("fake", "fake-chained"),
                                              reference="fake"))
    out = tmp_path / "r"
    assert main(["run", "mini", "--out", str(out)]) == 0
    assert f"tables: gaitbench report {out} --reference fake\n" in capsys.readouterr().out
    # the reference not run: no --reference to offer
    assert main(["run", "mini", "--methods", "fake:N=5", "--out", str(tmp_path / "s")]) == 0
    assert f"tables: gaitbench report {tmp_path / 's'}\n" in capsys.readouterr().out


def test_a_scenario_file_may_not_pass_itself_off_as_a_paper_scenario(tmp_path, capsys):
    """A copy of table1.toml with another step length but still named 'table1' would be
    captioned with the paper's Table I and replace the paper run's row: refused, exit 2,
    before anything runs. An unchanged copy is the paper scenario and is accepted."""
    text = Path(get_scenario("table1").source).read_text()
    same = tmp_path / "copy.toml"
    same.write_text(text)
    assert [sc.name for _, sc in select([str(same)]).scenarios] == ["table1"]
    changed = tmp_path / "mine.toml"
    changed.write_text(text.replace("length_m = 0.51", "length_m = 0.45"))
    out = tmp_path / "r"
    assert main(["run", str(changed), "--methods", "collocation-hard-hs:N=20",
                 "--out", str(out)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert str(changed) in err and "'table1' is a paper scenario's" in err
    assert not out.exists()
    for argv in (["scenarios", "show", str(changed)], ["sweep", "--scenario", str(changed)],
                 ["bench", "--scenario", str(changed)]):  # every command that reads a file
        assert main(argv) == EXIT_USAGE
        assert "'table1' is a paper scenario's" in capsys.readouterr().err


def test_a_ctrl_c_that_the_solver_swallows_still_stops_the_run(monkeypatch):
    """CasADi turns a KeyboardInterrupt raised inside IPOPT's callbacks into a failed
    function evaluation; IPOPT went on and the suite saved the cut-short result as a
    finished run. A method that swallows the interrupt and returns 'converged' stands for
    it: methods.solve raises KeyboardInterrupt instead of returning that result."""
    import os
    import signal

    def swallowing(problem, options, guess):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(10**6):  # the handler runs between bytecodes
                pass
        except KeyboardInterrupt:
            pass  # what CasADi does with it
        return SolveResult(problem.name, "swallow", True, "converged")

    monkeypatch.setitem(registry._REGISTRY, "swallow",
                        registry.MethodSpec("swallow", FakeOptions, swallowing))
    with pytest.raises(KeyboardInterrupt, match="interrupted during swallow on table1"):
        registry.solve(paper_problem("table1"), "swallow", FakeOptions())
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back

    def turned_into_an_error(problem, options, guess):  # the interrupt as an exception
        swallowing(problem, options, guess)
        raise RuntimeError("KeyboardInterruptException")

    monkeypatch.setitem(registry._REGISTRY, "swallow",
                        registry.MethodSpec("swallow", FakeOptions, turned_into_an_error))
    with pytest.raises(KeyboardInterrupt):  # not a failed result with status 'error'
        registry.solve(paper_problem("table1"), "swallow", FakeOptions())


def test_a_long_label_still_names_a_log_file_and_stays_apart():
    """A 94-character scenario name with a 300-character label gave a run without a log
    ('File name too long'); run ids are capped, a hash of the whole keeps them apart."""
    from gaitbench.comparisons.results import MAX_RUN_ID, run_id

    assert run_id("table1", "collocation-hard-hs:N=20") == "table1__collocation-hard-hs_N_20"
    long = "collocation-hard-hs:" + "max_iter=60," * 24
    a, b = run_id("s" * 94, long + "tol=1e-8"), run_id("s" * 94, long + "tol=1e-9")
    assert len(a) == len(b) == MAX_RUN_ID and a != b


def test_a_label_that_is_the_same_run_as_one_in_the_directory_is_refused(fake, tmp_path, capsys):
    """'fake:N=010' beside an earlier 'fake:N=10' in the same directory was solved again as
    a second, identical column."""
    out = tmp_path / "r"
    assert main(["run", "table1", "--methods", "fake:N=10", "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["run", "table1", "--methods", "fake:N=010", "--out", str(out)]) == EXIT_USAGE
    assert "is the same run as 'fake:N=10', already in" in capsys.readouterr().err
    assert main(["run", "table1", "--methods", "fake:N=10", "--out", str(out)]) == 0  # resumed
    assert len(read_results(out)) == 1


def _nap(x: int) -> int:
    """A work item: 0 returns at once, the others take a minute."""
    import time

    if x:
        time.sleep(60)
    return x


def _sigint_disposition(_: int) -> str:
    import signal

    return str(signal.getsignal(signal.SIGINT))


def test_a_stopped_parallel_run_ends_its_workers_at_once():
    """Ctrl-C (or an error) in the main process ends the local workers: before, the run
    waited for each running solve and every idle worker printed a KeyboardInterrupt
    traceback. The workers ignore SIGINT themselves; the main process ends them."""
    import multiprocessing
    import signal
    import time

    from gaitbench.comparisons.executors import stream

    assert list(stream(_sigint_disposition, [0, 1], workers=2)) == [str(signal.SIG_IGN)] * 2
    before = set(multiprocessing.active_children())  # that pool's may still be ending
    items = stream(_nap, [0, 1, 2], workers=2)
    assert next(items) == 0
    mine = [p for p in multiprocessing.active_children() if p not in before]
    assert len(mine) == 2
    start = time.monotonic()
    items.close()  # what a KeyboardInterrupt in the consuming loop does to the generator
    assert time.monotonic() - start < 10.0

    def running(pid: int) -> bool:  # by /proc: is_alive() can miss a reaping by the pool
        try:
            return "State:\tZ" not in Path(f"/proc/{pid}/status").read_text()
        except FileNotFoundError:
            return False

    while any(running(p.pid) for p in mine) and time.monotonic() - start < 10.0:
        time.sleep(0.05)
    assert not [p.pid for p in mine if running(p.pid)]


def test_a_second_command_on_a_directory_in_use_is_refused_and_writes_nothing(tmp_path,
                                                                              capsys):
    """Two runs on one directory each rewrote the whole table from their own copy, so the
    later one dropped the other's finished rows (crash audit, 2026-12-21)."""
    from gaitbench.comparisons.paths import directory_lock

    out = tmp_path / "busy"
    out.mkdir()
    with directory_lock(out):
        for argv in (["run", "smoke", "--out", str(out)],
                     ["sweep", "--lengths", "0.5:0.51:2", "--durations", "0.32:0.34:2",
                      "--out", str(out)],
                     ["bench", "--sizes", "10", "--out", str(out)]):
            assert main(argv) == EXIT_USAGE
            err = capsys.readouterr().err
            assert "another gaitbench command is writing here" in err
            assert f"(pid {os.getpid()})" in err
        assert sorted(p.name for p in out.iterdir()) == [".gaitbench.lock"]
        assert main(["run", "smoke", "--out", str(out), "--dry-run"]) == 0  # reading is fine
    with directory_lock(out):  # released: taken again at once
        pass


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_sigterm_ends_a_run_keeping_its_rows_and_no_worker_outlives_it(tmp_path, jobs):
    """SIGTERM (a batch scheduler's stop) killed the command at once: with --jobs 2 its
    workers went on solving the queued runs, writing logs no row names, and a log being
    written stayed as a fragment (crash audit, 2026-12-21). Now the finished row stays,
    the workers end with the command, and the next run removes any fragment."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "r"
    cmd = [sys.executable, "-m", "gaitbench.comparisons.cli", "run", "table1",
           "table4_swing_ankle", "--methods", "collocation-hard-hs", "--out", str(out),
           "--jobs", jobs]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    for line in proc.stdout:  # table1 takes a second, table4 minutes
        if line.startswith("[1/2]"):
            break
    workers = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                             text=True).stdout.split()
    assert len(workers) == (2 if jobs == "2" else 0)
    proc.send_signal(signal.SIGTERM)
    code = proc.wait(timeout=30)
    err = proc.stderr.read()
    assert "Traceback" not in err
    # between solves (the parent of --jobs 2): 143 and said; inside a solve of its own
    # (--jobs 1) at once, by SIGTERM's default action (-15), as the solver may not return
    assert code in ((143,) if jobs == "2" else (143, -signal.SIGTERM))
    assert ("terminated (SIGTERM)" in err) == (code == 143)
    deadline = time.monotonic() + 10
    while any(Path(f"/proc/{w}").exists() for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [w for w in workers if Path(f"/proc/{w}").exists()]
    assert list(read_results(out)["scenario"]) == ["table1"]
    fragment = out / "logs" / ".table4_swing_ankle__x.mcap.1.abc.part"
    fragment.write_bytes(b"half a log")
    table_tmp = out / ".results.csv.abc123.tmp"  # a kill while the table was written
    table_tmp.write_text("run_id,")
    done = subprocess.run([*cmd[:4], "table1", "--methods", "collocation-hard-hs", "--out",
                           str(out)], capture_output=True, text=True)
    assert done.returncode == 0 and "removed 2 unfinished file(s)" in done.stdout
    assert not fragment.exists() and not table_tmp.exists()


def test_a_log_copied_over_another_runs_is_not_taken_for_it(fake, tmp_path, capsys):
    """``cp logs/table2__fake.mcap logs/table1__fake.mcap`` passed the resume's check, and
    features drew table2's motion as table1's (crash audit, 2026-12-21)."""
    import shutil

    out = tmp_path / "r"
    args = ["run", "table1", "table2", "--methods", "fake,fake-chained", "--out", str(out)]
    assert main(args) == 0
    logs = out / "logs"
    shutil.copy(logs / "table2__fake.mcap", logs / "table1__fake.mcap")
    shutil.copy(logs / "table2__fake.mcap", logs / "table2__fake-chained.mcap")
    capsys.readouterr()
    CALLS.clear()
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "table1__fake: running again: its log holds a run of table2, not table1" in text
    assert ("table2__fake-chained: running again: its log holds another method's or other "
            "options' run") in text
    # only those two are solved again (table2's chained run from table2's fake, read back)
    assert sorted(CALLS) == [("table1", "fake-guess", None), ("table2", "fake-guess", "table2")]
    assert read(logs / "table1__fake.mcap").metadata["run"]["scenario"] == "table1"


def test_plot_with_a_damaged_log_leaves_every_earlier_figure_as_it_was(fake, tmp_path,
                                                                        capsys):
    """plot wrote scenario by scenario, so a damaged log of the second scenario stopped it
    with the first one's figures replaced and the rest old (crash audit, 2026-12-21)."""
    out = tmp_path / "r"
    assert main(["run", "table1", "table2", "--methods", "fake", "--out", str(out)]) == 0
    assert main(["plot", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in (out / "figures").iterdir()}
    assert any(name.startswith("table1_") for name in before)
    log = out / "logs" / "table2__fake.mcap"
    data = bytearray(log.read_bytes())
    data[len(data) // 3: len(data) // 3 + 16] = b"JUNKJUNKJUNKJUNK"
    log.write_bytes(bytes(data))
    capsys.readouterr()
    assert main(["plot", str(out)]) == EXIT_USAGE
    assert "table2__fake.mcap" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in (out / "figures").iterdir()} == before


def test_a_directory_that_cannot_be_written_is_a_clear_refusal(tmp_path, capsys):
    """The lock file could not be created: an OSError traceback, exit 1 (re-audit)."""
    from gaitbench.comparisons.paths import LOCK_NAME

    out = tmp_path / "r"
    out.mkdir()
    (out / LOCK_NAME).mkdir()  # as unwritable as a read-only mount, even for root
    assert main(["run", "smoke", "--out", str(out)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "cannot write here" in err and "Traceback" not in err


def test_a_directory_with_a_row_whose_problem_could_not_be_built_can_be_run_again(
        fake, tmp_path, capsys):
    """A row whose problem could not be built (an unreachable step) once had no
    scenario_hash; read back it is pandas' NA, and comparing it with the scenario's digest
    raised 'boolean value of NA is ambiguous': every later run in the directory ended with
    a traceback (fresh-eyes audit). The row now keeps the scenario's digest, so it is a
    finished failed run like any other: skipped until the scenario changes or
    --retry-failed asks for it."""
    out = tmp_path / "r"
    path = _unreachable(tmp_path)
    args = ["run", str(path), "table1", "--methods", "fake", "--out", str(out)]
    assert main(args) == EXIT_FAILED
    row = read_results(out).set_index("scenario").loc["too_long"]
    assert row["scenario_hash"] == load_scenario(path).digest()
    assert "BoundaryError" in row["message"]
    capsys.readouterr()
    CALLS.clear()
    assert main(args) == EXIT_FAILED  # the selection still holds a failed run
    assert "0 to run, 2 already finished" in capsys.readouterr().out
    assert main([*args, "--retry-failed"]) == EXIT_FAILED
    assert "1 to run, 1 already finished" in capsys.readouterr().out
    path.write_text(path.read_text().replace("length_m = 2.0", "length_m = 2.1"))
    assert main(args) == EXIT_FAILED
    assert "too_long__fake: running again: its scenario has changed since" in \
        capsys.readouterr().out
    assert CALLS == []  # table1's finished run is skipped; too_long's fails in its build


def test_a_run_whose_log_cannot_be_written_says_so_on_its_status_line(fake, tmp_path,
                                                                      capsys):
    """The row kept the reason ('log failed: ...') but the status line said only 'ok', so
    the missing log surfaced first at report --recheck (fresh-eyes audit)."""
    out = tmp_path / "r"
    out.mkdir()
    (out / "logs").write_text("a file where the logs directory goes")
    assert main(["run", "table1", "--methods", "fake", "--out", str(out)]) == 0
    line = [s for s in capsys.readouterr().out.splitlines() if "table1" in s][0]
    assert " ok " in line and "(log failed: FileExistsError" in line
    assert pd.isna(read_results(out)["log"].iloc[0])


def test_plot_of_runs_that_all_failed_before_solving_is_no_traceback(fake, tmp_path, capsys):
    """Rows with no runtime (the problem could not be built) left the cost-against-runtime
    figure's log axis empty: a matplotlib ValueError traceback, exit 1 (fresh-eyes audit)."""
    out = tmp_path / "r"
    assert main(["run", str(_unreachable(tmp_path)), "--methods", "fake", "--out",
                 str(out)]) == EXIT_FAILED
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0
    said = capsys.readouterr().out
    assert "cost_vs_runtime: no run has a runtime and a cost, skipped" in said


def test_plot_into_a_directory_it_cannot_write_names_the_file(fake, tmp_path, capsys):
    """A figure that could not be saved (read-only directory, full disk) was an OSError
    traceback, exit 1 (fresh-eyes audit)."""
    out = tmp_path / "r"
    assert main(["run", "table1", "--methods", "fake", "--out", str(out)]) == 0
    figures = tmp_path / "figs"
    (figures / "table1_stick.png").mkdir(parents=True)  # unwritable, even for root
    capsys.readouterr()
    assert main(["plot", str(out), "--out", str(figures)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert f"{figures / 'table1_stick.png'}: cannot write" in err and "Traceback" not in err


def test_plot_and_features_leave_out_a_log_copied_over_another_runs(fake, tmp_path, capsys):
    import shutil

    out = tmp_path / "r"
    assert main(["run", "table1", "table2", "--methods", "fake", "--out", str(out)]) == 0
    shutil.copy(out / "logs" / "table2__fake.mcap", out / "logs" / "table1__fake.mcap")
    capsys.readouterr()
    assert main(["plot", str(out)]) == 0
    said = "".join(capsys.readouterr())
    assert "table1: fake left out of the figures: its log holds a run of table2" in said
    assert not list((out / "figures").glob("table1_*"))
    from gaitbench.comparisons.features import feature_table

    stream = io.StringIO()
    table = feature_table(out, stream)
    assert "table1" not in set(table["scenario"])
    assert "its log holds a run of table2, not table1" in stream.getvalue()


def test_a_resume_checks_only_the_logs_of_the_runs_it_selects(fake, tmp_path, monkeypatch):
    """Every row's log was checked at each start, 15 ms apiece with the CRCs (re-audit:
    6.9 s for a dry run of 8 runs in a directory of 400)."""
    import gaitbench.logs as logs_pkg

    out = tmp_path / "r"
    assert main(["run", "table1", "table2", "--methods", "fake", "--out", str(out)]) == 0
    seen = []
    real = logs_pkg.check
    monkeypatch.setattr(logs_pkg, "check", lambda path: seen.append(Path(path).name)
                        or real(path))
    assert main(["run", "table1", "--methods", "fake", "--out", str(out), "--dry-run"]) == 0
    assert seen == ["table1__fake.mcap"]


def test_a_local_dask_clusters_workers_leave_ctrl_c_to_this_process():
    """Ctrl-C at the terminal reached the local cluster's worker processes too, and each
    printed a KeyboardInterrupt traceback; they now start with SIGINT ignored."""
    import signal

    pytest.importorskip("distributed")
    from gaitbench.comparisons.executors import stream

    assert list(stream(_sigint_disposition, [0], workers=1, executor="dask")) == [
        str(signal.SIG_IGN)]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # ours is back


def test_a_log_name_taken_by_a_directory_is_refused_before_anything_is_solved(fake, tmp_path,
                                                                              capsys):
    out = tmp_path / "r"
    taken = out / "logs" / "table1__fake.mcap"
    taken.mkdir(parents=True)
    (taken / "mine.txt").write_text("mine")
    CALLS.clear()
    assert main(["run", "table1", "--methods", "fake", "--out", str(out)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{taken}: is where the log of run table1__fake" in err
    assert CALLS == [] and not (out / "results.csv").exists()
    assert [p.name for p in taken.iterdir()] == ["mine.txt"]


@pytest.mark.parametrize("lost_as", [SystemError, None])
def test_an_interrupt_whose_exception_was_lost_still_stops_the_run(fake, tmp_path, monkeypatch,
                                                                   lost_as):
    """A signal handler's KeyboardInterrupt can be lost where it is raised: inside NumPy's
    conversion of a CasADi matrix it became a SystemError, and the suite wrote an error
    row and went on solving (SIGTERM test, 1 run in 4 with both cores busy). The handler
    also notes the stop, and the run ends at the next check instead: no row for the
    interrupted run, nothing after it solved."""
    from gaitbench.methods.interrupts import request_stop

    def lost(problem, options, guess):
        request_stop("SIGTERM")  # what the handler does before its exception is lost
        if lost_as is not None:
            raise lost_as("<function DM.__array__> returned a result with an exception set")
        return _guess(problem, options, guess)

    monkeypatch.setitem(registry._REGISTRY, "fake-lost",
                        registry.MethodSpec("fake-lost", FakeOptions, lost))
    monkeypatch.setitem(specs.SPECS, "fake-lost", specs.MethodLabel("fake-lost", "fake-lost"))
    out = tmp_path / "r"
    CALLS.clear()
    code = main(["run", "table1", "table2", "--methods", "fake,fake-lost", "--out", str(out)])
    assert code == EXIT_INTERRUPTED
    df = read_results(out)
    assert "table1__fake-lost" not in set(df["run_id"])
    assert not any(c[0] == "table2" for c in CALLS)  # nothing after the stop was solved
    from gaitbench.methods.interrupts import stop_requested
    assert stop_requested() is None  # the command forgot it on its way out
