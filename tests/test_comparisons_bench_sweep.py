"""gaitbench bench and sweep on tiny grids, with a stand-in collocation method whose solve
time is known (c N^1.5), so the fitted exponent and the warm starts can be checked exactly."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from gaitbench.comparisons import specs
from gaitbench.comparisons.bench import fitted_exponent
from gaitbench.comparisons.cli import main
from gaitbench.comparisons.paths import LOCK_NAME
from gaitbench.methods import registry
from gaitbench.problems import Solution, SolveResult

GUESSES: list[str | None] = []


@dataclass(frozen=True)
class StandInOptions:
    """Options shaped like the collocation method's."""

    formulation: str = "hard"
    """Unused."""
    scheme: str = "trapezoidal"
    """Unused."""
    N: int = 10
    """Mesh size: sets the reported solve time 1e-3 N^1.5 s in N / 10 iterations."""


def _run(problem, options, guess):
    GUESSES.append(guess.scenario if guess else None)
    x, Q = problem.initial_guess(5)
    t = np.linspace(0.0, problem.duration, 5)
    sol = Solution(t, x, Q, lambda s: np.array([np.interp(s, t, q) for q in Q.T]))
    return SolveResult(problem.name, "collocation", True, "converged", solution=sol,
                       stats={"solve_s": 1e-3 * options.N**1.5, "total_s": 0.0,
                              "iterations": options.N // 10})


@pytest.fixture
def stand_in(monkeypatch):
    registry.available()  # import the real packages first so they do not re-register later
    GUESSES.clear()
    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, _run))
    monkeypatch.setitem(specs.SPECS, "stand-in",
                        specs.MethodLabel("stand-in", "collocation", {"N": 10}))


def test_fitted_exponent_of_a_power_law():
    N = np.array([25, 50, 100, 200])
    assert fitted_exponent(N, 0.01 * N**2.0) == pytest.approx(2.0)


def test_bench_table_and_exponent(stand_in, tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["bench", "--sizes", "10,20,40", "--schemes", "trapezoidal", "--out",
                 str(out)]) == 0
    df = pd.read_csv(out / "bench.csv")
    assert list(df["start"]) == ["cold", "cold", "warm", "cold", "warm"]
    assert GUESSES == [None, None, "table1", None, "table1"]  # warm: from the coarser mesh
    fits = pd.read_csv(out / "bench_fit.csv").set_index("start")
    assert fits.loc["cold", "exponent"] == pytest.approx(1.5)
    # 1e-3 N^1.5 s over N / 10 iterations: 10 N^0.5 ms per iteration
    assert fits.loc["cold", "exponent_per_iteration"] == pytest.approx(0.5)
    assert df["ms_per_iteration"].iloc[0] == pytest.approx(10 * 10**0.5)  # N = 10
    assert (out / "bench.png").exists() and (out / "bench.pdf").exists()
    # the tables name what produced them
    for table in (df, fits):
        assert set(table["scenario"]) == {"table1"} and set(table["formulation"]) == {"hard"}
        assert {"date", "cpu", "versions", "commit"} <= set(table.columns)
    assert fits.loc["cold", "points"] == 3 and fits.loc["warm", "points"] == 2


def test_sweep_warm_starts_from_neighbours_and_maps_failures(stand_in, tmp_path, capsys):
    out = tmp_path / "s"
    code = main(["sweep", "--lengths", "0.5:2.0:2", "--durations", "0.32:0.34:2",
                 "--method", "stand-in", "--out", str(out)])
    assert code == 1  # the 2 m steps are unreachable
    df = pd.read_csv(out / "sweep.csv", keep_default_na=False, na_values=[""])
    assert len(df) == 4
    short, long = df[df["step_length"] == 0.5], df[df["step_length"] == 2.0]
    assert short["success"].all() and not long["success"].any()
    assert long["message"].str.contains("BoundaryError").all()
    # the second short cell starts from the first one
    assert sorted(short["warm_from"].fillna("")) == ["", "L0.500_T0.320"]
    for name in ("sweep_energy", "sweep_success"):
        assert (out / f"{name}.png").exists() and (out / f"{name}.pdf").exists()
    # the evaluator's verdict beside the solver's, and what produced the table
    assert {"feasible", "worst_constraint", "date", "cpu", "versions", "commit"} <= set(
        df.columns)
    assert set(df["scenario"]) == {"table1"} and set(df["method"]) == {"stand-in"}
    assert long["feasible"].isna().all()  # no motion, no verdict
    # an infeasible cell says which checks its motion failed (the stand-in's guess motion)
    checks = short["failed_checks"].fillna("")
    assert ((checks == "") == short["feasible"].astype(bool)).all()
    assert (checks[~short["feasible"].astype(bool)].str.contains(" > ")).all()


def test_a_failed_solve_keeps_its_reason_and_iterations_in_the_sweep_table(
        stand_in, monkeypatch, tmp_path, capsys):
    def fail(problem, options, guess):
        return SolveResult(problem.name, "collocation", False, "Infeasible_Problem_Detected",
                           message="IPOPT: Infeasible_Problem_Detected; homotopy solved down "
                           "to s = 0.01", stats={"solve_s": 2.5, "iterations": 1234})
    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, fail))
    out = tmp_path / "f"
    assert main(["sweep", "--lengths", "0.5:0.51:2", "--durations", "0.32:0.34:2",
                 "--method", "stand-in", "--out", str(out)]) == 1
    df = pd.read_csv(out / "sweep.csv", keep_default_na=False, na_values=[""])
    assert list(df["status"]) == ["Infeasible_Problem_Detected"] * 4
    assert df["message"].str.contains("homotopy solved down to s = 0.01").all()
    assert list(df["iterations"]) == [1234] * 4
    assert df["feasible"].isna().all()


def test_bad_grid_is_a_usage_error(capsys):
    assert main(["sweep", "--lengths", "0.5:0.6"]) == 2
    assert "START:STOP:COUNT" in capsys.readouterr().err


def _sweep(out, *extra):
    return main(["sweep", "--lengths", "0.45:0.47:2", "--durations", "0.32:0.34:2",
                 "--method", "stand-in", "--out", str(out), *extra])


def _cells(out) -> pd.DataFrame:
    df = pd.read_csv(out / "sweep.csv", keep_default_na=False, na_values=[""])
    return df[["step_length", "duration", "success", "status", "energy_J"]]


def test_sweep_in_two_bands_solves_the_same_cells_warm_starting_inside_each_band(
        stand_in, tmp_path, capsys):
    assert _sweep(tmp_path / "one") == 0
    assert _sweep(tmp_path / "two", "--jobs", "2") == 0
    pd.testing.assert_frame_equal(_cells(tmp_path / "one"), _cells(tmp_path / "two"))
    two = pd.read_csv(tmp_path / "two" / "sweep.csv", keep_default_na=False)
    # one band per step length: each band's first cell is cold, its second starts from it
    for L, band in two.groupby("step_length"):
        assert band["band"].nunique() == 1
        assert sorted(band["warm_from"]) == ["", f"L{L:.3f}_T0.320"]
    one = pd.read_csv(tmp_path / "one" / "sweep.csv", keep_default_na=False)
    assert (one["band"] == 0).all() and (one["warm_from"] == "").sum() == 1


def test_sweep_on_a_dask_cluster_on_loopback(stand_in, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    assert _sweep(tmp_path / "one") == 0
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=1,
                                  host="127.0.0.1", protocol="tcp", dashboard_address=None) as c:
        assert _sweep(tmp_path / "dask", "--jobs", "2", "--executor", "dask", "--scheduler",
                      c.scheduler_address) == 0
    pd.testing.assert_frame_equal(_cells(tmp_path / "one"), _cells(tmp_path / "dask"))


def test_bench_defaults_to_the_issues_mesh_sizes():
    from gaitbench.comparisons.cli import build_parser

    args = build_parser().parse_args(["bench"])
    assert [int(v) for v in args.sizes.split(",")] == [25, 50, 100, 200, 400, 1000]


def test_a_column_of_failed_cells_stays_on_the_energy_map():
    from gaitbench.comparisons.sweep_command import _map

    df = pd.DataFrame({"step_length": [0.4, 0.4, 0.5, 0.5], "duration": [0.3, 0.35, 0.3, 0.35],
                       "energy_J": [1.0, 2.0, np.nan, np.nan]})
    ax = _map(df, "energy_J", "E", "viridis").axes[0]
    assert ax.images[0].get_array().shape == (2, 2)  # rows: durations, columns: lengths
    assert [t.get_text() for t in ax.texts] == ["1", "failed", "2", "failed"]


def test_sweep_verdict_keeps_converged_and_feasible_apart():
    from gaitbench.comparisons.sweep import verdict

    assert verdict(True, True) == "ok"
    assert verdict(True, False) == "infeasible"
    assert verdict(False, True) == verdict(False, None) == "failed"


def test_bench_and_sweep_tables_name_the_commit_they_started_at(stand_in, monkeypatch,
                                                                 tmp_path, capsys):
    """A commit made while a sweep or benchmark runs is not the code it ran: the stamp in
    the table is the one taken before the first solve."""
    from gaitbench.comparisons import environment, sweep_command

    solves = []
    stamps = iter(["started", "later", "later", "later"])

    def fake_stamp():
        return {"date": "d", "cpu": "c", "versions": "v",
                "commit": f"{next(stamps)} after {len(solves)} solves"}

    monkeypatch.setattr(environment, "stamp", fake_stamp)
    monkeypatch.setattr(sweep_command, "stamp", fake_stamp)

    def counting(problem, options, guess):
        solves.append(problem.name)
        return _run(problem, options, guess)

    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, counting))
    main(["sweep", "--lengths", "0.5:0.52:2", "--durations", "0.32:0.34:2",
          "--method", "stand-in", "--out", str(tmp_path / "s")])
    assert len(solves) >= 3
    assert set(pd.read_csv(tmp_path / "s" / "sweep.csv")["commit"]) == {"started after 0 solves"}
    solves.clear()
    stamps = iter(["started", "later"])
    assert main(["bench", "--sizes", "10,20", "--schemes", "trapezoidal", "--out",
                 str(tmp_path / "b")]) == 0
    for name in ("bench.csv", "bench_fit.csv"):
        assert set(pd.read_csv(tmp_path / "b" / name)["commit"]) == {"started after 0 solves"}


def test_an_earlier_sweep_or_benchmark_is_not_replaced_unasked(stand_in, tmp_path, capsys,
                                                                monkeypatch):
    """A second sweep into the same directory used to replace the first's sweep.csv
    without a word, and could leave the first's figures beside the new table."""
    out = tmp_path / "s"
    assert _sweep(out) == 0
    first = (out / "sweep.csv").read_bytes()
    capsys.readouterr()
    assert _sweep(out) == 2
    err = capsys.readouterr().err
    assert "sweep.csv exists" in err and "--overwrite" in err
    assert (out / "sweep.csv").read_bytes() == first
    (out / "sweep_success.pdf").write_bytes(b"an earlier figure")
    assert _sweep(out, "--overwrite") == 0
    assert (out / "sweep_success.pdf").read_bytes() != b"an earlier figure"
    bench = ["bench", "--sizes", "10,20", "--schemes", "trapezoidal", "--out", str(tmp_path / "b")]
    assert main(bench) == 0
    assert main(bench) == 2
    assert main([*bench, "--overwrite"]) == 0
    # --overwrite with a bad argument: refused before anything earlier is deleted
    assert _sweep(out, "--overwrite", "--jobs", "0") == 2
    assert (out / "sweep.csv").exists() and (out / "sweep_success.pdf").exists()
    earlier = (tmp_path / "b" / "bench.csv").read_bytes()
    monkeypatch.undo()  # the real collocation options, which refuse a bogus scheme
    assert main([*bench[:4], "bogus", *bench[5:], "--overwrite"]) == 2
    assert (tmp_path / "b" / "bench.csv").read_bytes() == earlier


def test_an_interrupted_sweep_keeps_its_finished_cells(stand_in, tmp_path, monkeypatch, capsys):
    """Ctrl-C during the third cell: the two finished cells are in sweep.partial.csv, with
    the columns that say what produced them; no sweep.csv claims to be the whole grid."""
    calls = []

    def interrupting(problem, options, guess):
        calls.append(problem.name)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return _run(problem, options, guess)

    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, interrupting))
    out = tmp_path / "s"
    assert _sweep(out) == 130
    assert "the 2 finished cell(s) are in" in capsys.readouterr().out
    kept = pd.read_csv(out / "sweep.partial.csv", keep_default_na=False)
    assert len(kept) == 2 and kept["success"].all()
    assert {"scenario", "method", "date", "commit"} <= set(kept.columns)
    assert not (out / "sweep.csv").exists()


def test_a_sweep_axis_has_at_most_max_count_values(capsys):
    """--lengths 0.45:0.45:1e9 once allocated until the machine ran out of memory."""
    from gaitbench.comparisons.sweep import MAX_COUNT

    assert main(["sweep", "--lengths", "0.45:0.45:1e9"]) == 2
    assert f"more than {MAX_COUNT}" in capsys.readouterr().err


# --- resuming an interrupted sweep ------------------------------------------------------

RESUME_GRID = ["--lengths", "0.45:0.47:3", "--durations", "0.32:0.34:2"]
"""Six cells, three step lengths x two swing times (all reachable)."""


def _resume_sweep(out, *extra):
    return main(["sweep", *RESUME_GRID, "--method", "stand-in", "--out", str(out), *extra])


def _interrupted(monkeypatch, out, after: int, *extra) -> bytes:
    """Run the six-cell sweep into ``out`` (with ``extra`` arguments) and press Ctrl-C
    during cell ``after + 1``; the bytes of the sweep.partial.csv it leaves (``after``
    cells)."""
    calls = []

    def interrupting(problem, options, guess):
        calls.append(problem.name)
        if len(calls) > after:
            raise KeyboardInterrupt
        return _run(problem, options, guess)

    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, interrupting))
    assert _resume_sweep(out, *extra) == 130
    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, _run))
    data = (out / "sweep.partial.csv").read_bytes()
    assert data.count(b"\n") == 1 + after  # the header and one line per finished cell
    GUESSES.clear()
    return data


def _cell_lines(out_text: str) -> list[str]:
    return [line for line in out_text.splitlines() if line.startswith("L=")]


@pytest.mark.parametrize(("jobs", "kept", "cold"), [("1", 3, 0), ("2", 3, 1), ("2", 4, 1)])
def test_a_resumed_sweep_solves_only_the_missing_cells_and_keeps_the_others_as_they_were(
        stand_in, monkeypatch, tmp_path, capsys, jobs, kept, cold):
    """A sweep interrupted after ``kept`` of its six cells, resumed (with --jobs 2 too:
    bands of lengths (0.45, 0.46) and (0.47,)): only the missing cells are solved, each
    kept line is in sweep.csv byte for byte, every cell once in grid order, the numbers
    those of an uninterrupted sweep. With 4 kept the first band is finished and not run.
    The kept cells' warm data are stored: a band with a kept cell starts from it, only a
    band with none (0.47 with --jobs 2) starts cold; with one job every cell starts from
    the cell the uninterrupted sweep started it from."""
    out = tmp_path / "s"
    partial = _interrupted(monkeypatch, out, kept)
    assert len(list((out / "sweep.warm").glob("*.npz"))) == kept
    capsys.readouterr()
    assert _resume_sweep(out, "--resume", "--jobs", jobs) == 0
    text = capsys.readouterr().out
    assert f"resuming {out / 'sweep.partial.csv'}: {kept} of 6 cell(s) kept, {6 - kept} to " \
           "solve" in text
    assert len(_cell_lines(text)) == 6 - kept
    table = (out / "sweep.csv").read_bytes()
    header, *old = partial.splitlines(keepends=True)
    assert table.startswith(header)
    assert all(table.count(line) == 1 for line in old)
    assert not (out / "sweep.partial.csv").exists() and not (out / "sweep.warm").exists()
    df = pd.read_csv(out / "sweep.csv", keep_default_na=False)
    cells = list(zip(df["step_length"], df["duration"], strict=True))
    assert len(cells) == 6 and cells == sorted(set(cells))
    if jobs == "1":  # the solves happen in this process: their guesses are the same
        resumed = list(GUESSES)
        assert len(resumed) == 6 - kept and None not in resumed
        GUESSES.clear()
        assert _resume_sweep(tmp_path / "whole") == 0
        assert GUESSES[kept:] == resumed
        pd.testing.assert_frame_equal(_cells(tmp_path / "whole"), _cells(out))
        whole = pd.read_csv(tmp_path / "whole" / "sweep.csv", keep_default_na=False)
        assert list(whole["warm_from"]) == list(df["warm_from"])
    before = pd.read_csv(io.BytesIO(partial))
    was_kept = pd.Series(cells).isin(set(zip(before["step_length"], before["duration"],
                                             strict=True)))
    new = df[~was_kept.to_numpy()]
    assert len(new) == 6 - kept
    assert (new["warm_from"] == "").sum() == cold
    # every warm start is from a cell of the same band, kept or solved now
    for r in new[new["warm_from"] != ""].itertuples():
        band = df[df["band"] == r.band]
        assert r.warm_from in {f"L{a:.3f}_T{b:.3f}" for a, b in zip(
            band["step_length"], band["duration"], strict=True)}
    for name in ("sweep_energy", "sweep_success"):
        assert (out / f"{name}.png").exists() and (out / f"{name}.pdf").exists()


def test_resume_refuses_another_sweeps_cells_naming_the_file_and_the_field(
        stand_in, monkeypatch, tmp_path, capsys):
    """A partial file of another scenario, method, obstacle, grid, edited scenario file or
    other code: exit 2, the file and the differing column named, nothing changed."""
    toml = (Path(__file__).parents[1] / "problems" / "scenarios" / "table1.toml").read_text()
    mine = tmp_path / "mine.toml"
    mine.write_text(toml.replace('name = "table1"', 'name = "mine"'))
    out = tmp_path / "s"
    _interrupted(monkeypatch, out, 2)
    partial = out / "sweep.partial.csv"
    base = ["sweep", *RESUME_GRID, "--method", "stand-in", "--out", str(out), "--resume"]
    capsys.readouterr()
    cases = [
        (["--method", "stand-in:N=20"], "method is stand-in, this sweep asks for stand-in:N=20"),
        (["--lengths", "0.45:0.47:4"], "lengths is 0.45:0.47:3, this sweep asks for "
                                       "0.45:0.47:4"),
        (["--durations", "0.32"], "durations is 0.32:0.34:2, this sweep asks for 0.32"),
        (["--obstacle", "0.05"], "obstacle_height_m is 0.0, this sweep asks for 0.05"),
        (["--scenario", str(mine)], "scenario is table1, this sweep asks for mine"),
    ]
    for extra, why in cases:
        before = partial.read_bytes()
        assert main([*base, *extra]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"gaitbench: error: {partial}: {why} (line 2)"), err
        assert partial.read_bytes() == before and not (out / "sweep.csv").exists()
    # rows of other code: another code digest in every row (as another checkout writes)
    from gaitbench.comparisons.sweep_table import COLUMNS

    rows = pd.read_csv(partial, dtype=str, keep_default_na=False)
    digest = rows["code_digest"].iloc[0]
    assert len(digest) == 12 and rows.columns.tolist() == list(COLUMNS)
    partial.write_bytes(partial.read_bytes().replace(digest.encode(), b"0" * 12))
    before = partial.read_bytes()
    assert main(base) == 2
    err = capsys.readouterr().err
    assert f"{partial}: code_digest is 000000000000, this code's is {digest}" in err
    assert partial.read_bytes() == before
    # the scenario file edited since its cells were solved
    other = tmp_path / "m"
    _interrupted(monkeypatch, other, 1, "--scenario", str(mine))
    mine.write_text(mine.read_text().replace("dq1_initial = -1.5", "dq1_initial = -1.4"))
    before = (other / "sweep.partial.csv").read_bytes()
    assert _resume_sweep(other, "--scenario", str(mine), "--resume") == 2
    assert "sweep.partial.csv: scenario mine has changed since its cells were solved" in \
        capsys.readouterr().err
    assert (other / "sweep.partial.csv").read_bytes() == before


def test_the_sweep_key_names_the_grid_exactly_and_the_code_with_its_options(stand_in):
    from gaitbench.comparisons import sweep
    from gaitbench.problems import get_scenario

    base = get_scenario("table1")
    key = sweep.sweep_key(base, "stand-in", None, [0.45, 0.5], [0.3])
    # the scenario's own obstacle given explicitly is the same sweep
    assert key == sweep.sweep_key(base, "stand-in", 0.0, np.array([0.45, 0.5]), [0.3])
    assert key.lengths == "0.45:0.5:2" and key.durations == "0.3"
    assert sweep.sweep_key(base, "stand-in", None, [0.45, 0.5000001], [0.3]).lengths \
        == "0.45:0.5000001:2"
    assert sweep.sweep_key(base, "stand-in:N=20", None, [0.45, 0.5], [0.3]).code_digest \
        != key.code_digest


def test_a_last_line_without_its_end_is_dropped_with_a_note_and_solved_again(
        stand_in, monkeypatch, tmp_path, capsys):
    """A crash can leave the last line cut short (no line end): that one cell is dropped,
    said so, and solved again; every complete line is kept byte for byte. A last line
    whose only loss is its line end is not trusted either (a cut can end at a comma)."""
    for cut in (40, 1):  # half the line, then only its line end
        out = tmp_path / f"cut{cut}"
        data = _interrupted(monkeypatch, out, 3)
        *complete, last = data.splitlines(keepends=True)
        partial = out / "sweep.partial.csv"
        partial.write_bytes(data[:-cut])
        capsys.readouterr()
        assert _resume_sweep(out, "--resume") == 0
        text = capsys.readouterr().out
        assert f"note: {partial}: its last line (line 4, cell L=" in text
        assert "has no line end, so it may be cut short: dropped, and its cell solved " \
               "again" in text
        assert "2 of 6 cell(s) kept, 4 to solve" in text and len(_cell_lines(text)) == 4
        assert len(GUESSES) == 4
        table = (out / "sweep.csv").read_bytes()
        assert table.count(b"\n") == 7
        if cut > 1:  # with only its line end lost, the cell solved again may give that line
            assert last[:-cut] + b"\n" not in table
        assert all(table.count(line) == 1 for line in complete)
        df = pd.read_csv(out / "sweep.csv")
        assert len(set(zip(df["step_length"], df["duration"], strict=True))) == 6


def _damaged(data: bytes, how: str) -> bytes:
    header, first, second = data.splitlines(keepends=True)
    return {"columns": b"step_length,duration\n0.45,0.32\n",
            "bytes": b"\xff\xfe not text\n",
            "fields": header + first + second.replace(b",", b"", 1),
            "value": header + first.replace(b",True,", b",yes,", 1) + second,
            "twice": header + first + first,
            "quote": header + first + b'0.45,"0.34\n'}[how]


@pytest.mark.parametrize(("how", "why"), [
    ("columns", "not a sweep table of this gaitbench (no band, success, feasible and 20 more "
                "column)"),
    ("bytes", "not a text (UTF-8) CSV file (byte 0)"),
    ("fields", "line 3 has 24 fields, a sweep row 25"),
    ("value", "line 2: success 'yes' is not one of 'True', 'False'"),
    ("twice", "line 3: L=0.45 T=0.32 is on line 2 too"),
    ("quote", "line 3 is not a CSV row"),
])
def test_a_damaged_partial_file_is_refused_naming_it(stand_in, monkeypatch, tmp_path, capsys,
                                                     how, why):
    out = tmp_path / "s"
    content = _damaged(_interrupted(monkeypatch, out, 2), how)
    partial = out / "sweep.partial.csv"
    partial.write_bytes(content)
    capsys.readouterr()
    assert _resume_sweep(out, "--resume") == 2
    err = capsys.readouterr().err
    assert err.startswith(f"gaitbench: error: {partial}: {why}"), err
    assert "cannot be resumed" in err and partial.read_bytes() == content


def test_resume_and_overwrite_together_are_refused_and_resume_says_what_it_found(
        stand_in, monkeypatch, tmp_path, capsys):
    out = tmp_path / "s"
    data = _interrupted(monkeypatch, out, 2)
    capsys.readouterr()
    assert _resume_sweep(out, "--resume", "--overwrite") == 2
    assert "--resume keeps the finished cells of an interrupted sweep, --overwrite discards " \
           "them" in capsys.readouterr().err
    assert _resume_sweep(out) == 2  # neither: the message points at --resume
    assert "sweep.partial.csv exists (an interrupted sweep's finished cells): pass --resume" \
        in capsys.readouterr().err
    assert (out / "sweep.partial.csv").read_bytes() == data
    # finished: nothing to resume, nothing touched, the exit code the sweep's
    assert _resume_sweep(out, "--resume") == 0
    table = (out / "sweep.csv").read_bytes()
    solves = len(GUESSES)
    stamps = {p.name: p.stat().st_mtime_ns for p in out.iterdir() if p.name != LOCK_NAME}
    capsys.readouterr()
    assert _resume_sweep(out, "--resume") == 0
    assert "nothing to resume: " + str(out / "sweep.csv") + " holds every cell of this sweep" \
        in capsys.readouterr().out
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir() if p.name != LOCK_NAME} \
        == stamps
    assert (out / "sweep.csv").read_bytes() == table and len(GUESSES) == solves
    assert _resume_sweep(out, "--resume", "--lengths", "0.45:0.47:2") == 2  # another sweep
    assert f"{out / 'sweep.csv'}: lengths is 0.45:0.47:3" in capsys.readouterr().err
    # nothing at all: said, and the sweep starts
    fresh = tmp_path / "fresh"
    assert _resume_sweep(fresh, "--resume") == 0
    assert f"nothing to resume in {fresh} (no sweep.partial.csv): starting the sweep" in \
        capsys.readouterr().out
    assert len(pd.read_csv(fresh / "sweep.csv")) == 6


def test_a_kept_failure_whose_message_spans_lines_is_kept_whole(stand_in, monkeypatch,
                                                                 tmp_path, capsys):
    """A solver's message may hold a line end: the CSV quotes it, and the row, two lines of
    the file, is one kept cell."""
    def fail(problem, options, guess):
        return SolveResult(problem.name, "collocation", False, "Maximum_Iterations_Exceeded",
                           message="IPOPT stopped\nat max_iter", stats={"iterations": 7})

    out = tmp_path / "s"
    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, fail))
    calls = []

    def interrupting(problem, options, guess):
        calls.append(problem.name)
        if len(calls) > 2:
            raise KeyboardInterrupt
        return fail(problem, options, guess)

    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, interrupting))
    assert _resume_sweep(out) == 130
    partial = (out / "sweep.partial.csv").read_bytes()
    assert partial.count(b"\n") == 1 + 2 * 2
    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, fail))
    capsys.readouterr()
    assert _resume_sweep(out, "--resume") == 1  # every cell failed
    assert "2 of 6 cell(s) kept, 4 to solve" in capsys.readouterr().out
    table = (out / "sweep.csv").read_bytes()
    lines = partial.splitlines(keepends=True)[1:]
    kept = [lines[0] + lines[1], lines[2] + lines[3]]  # two cells, two lines each
    assert all(row.count(b'"IPOPT stopped\n') == 1 and table.count(row) == 1 for row in kept)
    df = pd.read_csv(out / "sweep.csv")
    assert len(df) == 6 and (df["message"] == "IPOPT stopped\nat max_iter").all()


# --- the kept cells' warm data ----------------------------------------------------------

L2 = float(np.linspace(0.45, 0.47, 3)[1])
"""The second step length of RESUME_GRID, as the grid has it (0.45999999999999996)."""


def _entry(out, L, T) -> Path:
    """A cell's warm data: its file is named by the grid's values, exactly."""
    return out / "sweep.warm" / f"L{L!r}_T{T!r}.npz"


def _rewrite_checksummed(path: Path) -> None:
    """The entry with one number of its motion changed and its checksum left as it was."""
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    arrays["x"] = arrays["x"].copy()
    arrays["x"][1, 0] += 1e-9
    np.savez_compressed(path, **arrays)


@pytest.mark.parametrize(("how", "why"), [
    ("missing", "is missing"),
    ("cut", "is damaged (BadZipFile"),
    ("bytes", "is damaged ("),
    ("checksum", "is damaged (its arrays do not match their checksum)"),
    ("other cell", "holds another cell ([0.45, 0.32])"),
    ("other sweep", "is another sweep's (its method is 'stand-in:N=20', this sweep's "
                    "'stand-in')"),
])
def test_a_kept_cell_whose_warm_data_cannot_be_used_keeps_its_row_and_starts_no_cell(
        stand_in, monkeypatch, tmp_path, capsys, how, why):
    """Interrupted after four cells; the warm data of the fourth, L=0.46 T=0.32, removed,
    damaged, or replaced by another cell's or another sweep's entry. The resume names the
    cell and why, keeps its row byte for byte, and starts L=0.47 T=0.32 from the nearest
    cell that can start it (L=0.45 T=0.32, two cells away), not from that one; L=0.47
    T=0.34 starts, as uninterrupted, from the kept L=0.46 T=0.34 (as near as L=0.47
    T=0.32, and solved before it)."""
    out = tmp_path / "s"
    partial = _interrupted(monkeypatch, out, 4)
    entry = _entry(out, L2, 0.32)
    if how == "missing":
        entry.unlink()
    elif how == "cut":
        entry.write_bytes(entry.read_bytes()[: entry.stat().st_size // 2])
    elif how == "bytes":
        entry.write_bytes(b"not an archive")
    elif how == "checksum":
        _rewrite_checksummed(entry)
    elif how == "other cell":
        entry.write_bytes(_entry(out, 0.45, 0.32).read_bytes())
    else:  # another sweep's entry of the same cell
        _interrupted(monkeypatch, tmp_path / "other", 4, "--method", "stand-in:N=20")
        entry.write_bytes(_entry(tmp_path / "other", L2, 0.32).read_bytes())
    capsys.readouterr()
    assert _resume_sweep(out, "--resume") == 0
    text = capsys.readouterr().out
    assert "warm starts from 3 of the 4 kept converged cell(s)" in text
    assert f"note: kept cell L0.460_T0.320 cannot be a warm start (its row is kept): " \
           f"{_entry(out, L2, 0.32)} {why}" in text
    assert GUESSES == ["table1_L0.450_T0.320", "table1_L0.460_T0.340"]
    table = (out / "sweep.csv").read_bytes()
    assert all(table.count(line) == 1 for line in partial.splitlines(keepends=True)[1:])
    df = pd.read_csv(out / "sweep.csv", keep_default_na=False)
    assert len(df) == 6 and df["success"].all()
    new = df[df["step_length"] == 0.47].set_index("duration")["warm_from"]
    assert dict(new) == {0.32: "L0.450_T0.320", 0.34: "L0.460_T0.340"}
    assert not (out / "sweep.warm").exists()


def test_warm_data_that_cannot_be_stored_leave_the_sweep_going_and_its_rows_kept(
        stand_in, monkeypatch, tmp_path, capsys):
    """A file where the warm data's directory should be (or a full disk): the resume says
    once that it cannot store them, solves every cell, and writes the whole table; the kept
    cells cannot be warm starts, and say why."""
    out = tmp_path / "s"
    _interrupted(monkeypatch, out, 2)
    warm = out / "sweep.warm"
    for entry in warm.iterdir():
        entry.unlink()
    warm.rmdir()
    warm.write_text("not a directory")
    capsys.readouterr()
    assert _resume_sweep(out, "--resume") == 0
    text = capsys.readouterr().out
    assert text.count("note: cannot store the warm data of ") == 1
    assert f"in {warm} (File exists); the sweep goes on" in text
    assert f"note: kept cell L0.450_T0.320 cannot be a warm start (its row is kept): {warm} " \
           "is not a directory" in text
    df = pd.read_csv(out / "sweep.csv", keep_default_na=False)
    assert len(df) == 6 and df["success"].all()
    assert not warm.exists() and not (out / "sweep.partial.csv").exists()


def test_another_sweeps_warm_data_go_with_its_files(stand_in, monkeypatch, tmp_path, capsys):
    """A sweep.warm/ beside no partial file is an earlier sweep's output: a new sweep is
    refused without --overwrite, and with it the earlier entries are gone once the first
    cell is written, so a later --resume can only find this sweep's."""
    out = tmp_path / "s"
    _interrupted(monkeypatch, out, 2, "--method", "stand-in:N=20")
    (out / "sweep.partial.csv").unlink()
    stale = _entry(out, 0.45, 0.32).read_bytes()
    (out / "sweep.warm" / "unrelated.npz").write_bytes(b"x")
    capsys.readouterr()
    assert _resume_sweep(out) == 2
    assert f"{out / 'sweep.warm'} exists (an earlier run's output)" in capsys.readouterr().err
    _interrupted(monkeypatch, out, 1, "--overwrite")
    assert sorted(p.name for p in (out / "sweep.warm").iterdir()) == ["L0.45_T0.32.npz"]
    assert _entry(out, 0.45, 0.32).read_bytes() != stale
    assert _resume_sweep(out, "--resume") == 0
    assert "warm starts from 1 of the 1 kept converged cell(s)" in capsys.readouterr().out
    assert None not in GUESSES


def test_a_kept_band_is_not_read_and_a_failed_cell_leaves_no_warm_data(
        stand_in, monkeypatch, tmp_path, capsys):
    """Only the kept cells of bands still to run are loaded: with --jobs 2 after four cells
    the first band (0.45, 0.46) is finished, so its damaged entry is not even read. A cell
    that does not converge stores nothing."""
    out = tmp_path / "s"
    _interrupted(monkeypatch, out, 4)
    _entry(out, 0.45, 0.32).write_bytes(b"damaged")
    capsys.readouterr()
    assert _resume_sweep(out, "--resume", "--jobs", "2") == 0
    text = capsys.readouterr().out
    assert "warm starts from" not in text and "cannot be a warm start" not in text

    def fail(problem, options, guess):
        return SolveResult(problem.name, "collocation", False, "Maximum_Iterations_Exceeded",
                           message="IPOPT: Maximum_Iterations_Exceeded", stats={"iterations": 7})

    calls = []

    def fail_then_stop(problem, options, guess):
        calls.append(problem.name)
        if len(calls) > 2:
            raise KeyboardInterrupt
        return fail(problem, options, guess) if len(calls) == 2 else _run(problem, options,
                                                                           guess)

    monkeypatch.setitem(registry._REGISTRY, "collocation",
                        registry.MethodSpec("collocation", StandInOptions, fail_then_stop))
    assert _resume_sweep(tmp_path / "f") == 130
    assert [p.name for p in (tmp_path / "f" / "sweep.warm").iterdir()] == ["L0.45_T0.32.npz"]
