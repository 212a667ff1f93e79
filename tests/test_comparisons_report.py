"""gaitbench report on a fixed hand-made results table; expected values worked out by hand.

Two methods A and B on table1 (paper E = 70.6 J) and table2 (121.5 J); B fails table2.
"""

from __future__ import annotations

import importlib.util
import math

import pandas as pd
import pytest

from gaitbench.comparisons.cli import main
from gaitbench.comparisons.report import build_tables
from gaitbench.comparisons.results import frame, read_results, write_results
from gaitbench.comparisons.tables import energy_overview, method_comparison, reproduction_table
from gaitbench.problems import get_scenario


def _row(scenario, method, success, E, setup, solve, it, viol, dyn, paper_E):
    return dict(run_id=f"{scenario}__{method}", scenario=scenario, method=method,
                solver="fake", status="converged" if success else "failed", success=success,
                energy_J=E, paper_energy_J=paper_E, paper_mean_speed_kmh=4.0,
                paper_single_support_pct=75.0, mean_speed_kmh=4.1, single_support_pct=70.0,
                setup_s=setup, solve_s=solve, total_s=setup + solve, iterations=it,
                max_violation=viol, dyn_consistency=dyn, cpu="TestCPU x2",
                versions="python=3.11", commit="abc1234")


@pytest.fixture
def results():
    return frame([
        _row("table1", "A", True, 72.0, 1.0, 1.0, 10, 1e-7, 1e-4, 70.6),
        _row("table1", "B", True, 71.0, 0.5, 2.0, 20, 5e-6, 3e-4, 70.6),
        _row("table2", "A", True, 120.0, 1.0, 3.0, 30, 2e-7, 2e-4, 121.5),
        _row("table2", "B", False, 150.0, 0.5, 2.5, 100, 1.0, 0.5, 121.5),
    ])


def test_reproduction_table_puts_the_paper_beside_each_method(results):
    t = reproduction_table(results, "table1")
    assert list(t.index) == ["paper", "A", "B"]
    assert t.loc["paper", "energy_J"] == 70.6
    assert t.loc["A", "dE_pct"] == pytest.approx(100 * (72.0 - 70.6) / 70.6)
    assert t.loc["B", "dE_pct"] == pytest.approx(100 * (71.0 - 70.6) / 70.6)


def test_method_comparison_is_shifted_geometric_means_normalised_to_the_best(results):
    t = method_comparison(results)
    assert t.loc["A", "success_pct"] == 100.0 and t.loc["B", "success_pct"] == 50.0
    # energy over the scenarios both solved (table1 only): 72 vs 71
    assert t.loc["B", "energy"] == 1.0 and t.loc["A", "energy"] == pytest.approx(72 / 71)
    # failures count as the suite's largest value: solve 3.0 s, setup 1.0 s, 100 iterations
    sgm_a = math.sqrt((1.0 + 0.1) * (3.0 + 0.1)) - 0.1
    sgm_b = math.sqrt((2.0 + 0.1) * (3.0 + 0.1)) - 0.1
    assert t.loc["A", "solve_s"] == 1.0 and t.loc["B", "solve_s"] == pytest.approx(sgm_b / sgm_a)
    setup_b = math.sqrt((0.5 + 0.1) * (1.0 + 0.1)) - 0.1
    assert t.loc["A", "setup_s"] == pytest.approx(1.0 / setup_b)
    it_a = math.sqrt((10 + 10) * (30 + 10)) - 10
    it_b = math.sqrt((20 + 10) * (100 + 10)) - 10
    assert t.loc["B", "iterations"] == pytest.approx(it_b / it_a)
    # violations and consistency only over successful runs
    assert t.loc["B", "max_violation"] == 5e-6 and t.loc["A", "dyn_consistency"] == 2e-4


def test_markdown_report_rows(results, tmp_path, capsys):
    write_results(tmp_path, results)
    assert main(["report", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "| A | 2 | 100 | 1.014 | 2.0e-07 | 2.0e-04 | 1.404 | 1.000 | 1.000 |" in text
    assert "| B | 2 | 50 | 1.000 | 5.0e-06 | 3.0e-04 | 1.000 | 1.404 | 2.595 |" in text
    assert "| A | yes | 72.0 | +2.0 | 4.10 | 70 | 1.0e-07 |" in text
    assert "| paper |  | 70.6 |  | 4.00 | 75 |  |" in text
    assert "| cpu | TestCPU x2 |" in text and "| commit | abc1234 |" in text


def test_latex_is_booktabs_with_the_best_value_bold(results, tmp_path, capsys):
    write_results(tmp_path, results)
    assert main(["report", str(tmp_path), "--format", "latex"]) == 0
    text = capsys.readouterr().out
    # environment, energies, 2 scenarios, methods
    assert text.count(r"\toprule") == text.count(r"\bottomrule") == 5
    assert (r"A & 2 & \textbf{100} & 1.014 & \textbf{2.0e-07} & \textbf{2.0e-04} & 1.404 & "
            r"\textbf{1.000} & \textbf{1.000} \\") in text
    assert r"B & yes & 71.0 & \textbf{+0.6}" in text


def test_csv_tables_are_the_same_dataframes(results, tmp_path):
    write_results(tmp_path, results)
    assert main(["report", str(tmp_path), "--format", "csv", "--output",
                 str(tmp_path / "t")]) == 0
    tables = {k: t for k, _, t in build_tables(read_results(tmp_path), "today")}
    back = pd.read_csv(tmp_path / "t" / "methods.csv", index_col="method")
    pd.testing.assert_frame_equal(back, tables["methods"], check_dtype=False)


def test_results_roundtrip_keeps_the_fixed_types(results, tmp_path):
    write_results(tmp_path, results)
    back = read_results(tmp_path)
    pd.testing.assert_frame_equal(back, results)
    has_pyarrow = importlib.util.find_spec("pyarrow") is not None  # the 'parquet' extra
    assert (tmp_path / "results.parquet").exists() == has_pyarrow
    assert not list(tmp_path.glob(".results*"))  # no temporary file left behind


def test_a_method_that_fails_everywhere_does_not_empty_the_energy_comparison(results):
    crash = _row("table1", "C", False, float("nan"), 0.1, 0.1, 1, float("nan"),
                 float("nan"), 70.6)
    t = method_comparison(frame([*results.to_dict("records"), crash]))
    assert math.isnan(t.loc["C", "energy"]) and t.loc["C", "success_pct"] == 0.0
    assert t.loc["B", "energy"] == 1.0 and t.loc["A", "energy"] == pytest.approx(72 / 71)


def test_energy_overview_is_the_paper_beside_each_successful_run(results):
    t = energy_overview(results)
    assert list(t.columns) == ["paper", "A", "B"]
    assert t.loc["table1"].tolist() == [70.6, 72.0, 71.0]
    assert t.loc["table2", "A"] == 120.0 and math.isnan(t.loc["table2", "B"])  # B failed


def test_reproduction_titles_carry_the_papers_table_and_data(results):
    titles = {k: title for k, title, _ in build_tables(results, "today")}
    sc = get_scenario("table2")
    assert titles["reproduction_table2"].startswith("Reproduction: table2: paper Table II")
    assert f"L = {sc.step_length:g} m, T = {sc.duration:g} s" in titles["reproduction_table2"]
