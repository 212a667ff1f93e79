"""gaitbench bench and sweep on tiny grids, with a stand-in collocation method whose solve
time is known (c N^1.5), so the fitted exponent and the warm starts can be checked exactly."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pytest

from gaitbench.comparisons import specs
from gaitbench.comparisons.bench import fitted_exponent
from gaitbench.comparisons.cli import main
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
    from gaitbench.comparisons.sweep import _map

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
    from gaitbench.comparisons import environment, sweep

    solves = []
    stamps = iter(["started", "later", "later", "later"])

    def fake_stamp():
        return {"date": "d", "cpu": "c", "versions": "v",
                "commit": f"{next(stamps)} after {len(solves)} solves"}

    monkeypatch.setattr(environment, "stamp", fake_stamp)
    monkeypatch.setattr(sweep, "stamp", fake_stamp)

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
