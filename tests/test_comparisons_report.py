"""gaitbench report on a fixed hand-made results table; expected values worked out by hand.

Two methods A and B on table1 (paper E = 70.6 J) and table2 (121.5 J); B fails table2.
"""

from __future__ import annotations

import importlib.util
import math
import shutil
import subprocess

import pandas as pd
import pytest

from gaitbench.comparisons.cli import main
from gaitbench.comparisons.render import best_rows, cell
from gaitbench.comparisons.report import build_tables
from gaitbench.comparisons.results import frame, read_results, write_results
from gaitbench.comparisons.tables import energy_overview, method_comparison, reproduction_table
from gaitbench.problems import get_scenario


def _row(scenario, method, success, E, setup, solve, it, viol, dyn, paper_E, feasible=None):
    return dict(run_id=f"{scenario}__{method}", scenario=scenario, method=method,
                solver="fake", status="converged" if success else "failed", success=success,
                feasible=success if feasible is None else feasible,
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


def test_a_converged_infeasible_run_shows_the_checks_it_failed_in_the_status_cell():
    rows = [_row("table1", "A", True, 72.0, 1.0, 1.0, 10, 1.5e-11, 3e-3, 70.6, feasible=False),
            _row("table1", "B", False, 150.0, 0.5, 2.5, 100, 1.0, 0.5, 70.6),
            _row("table1", "C", True, 71.0, 1.0, 1.0, 10, 1e-9, 1e-4, 70.6)]
    rows[0]["failed_checks"] = "dyn_consistency 0.003 > 0.001"
    t = reproduction_table(frame(rows), "table1")
    assert t.loc["A", "status"] == "dyn_consistency 0.003 > 0.001"
    assert t.loc["B", "status"] == "failed"  # the solver's status where it failed
    assert t.loc["C", "status"] == ""  # converged and feasible
    # a table written before failed_checks existed: a blank cell, as before
    old = frame(rows).assign(failed_checks=pd.NA)
    assert reproduction_table(old, "table1").loc["A", "status"] == ""


def test_method_comparison_is_shifted_geometric_means_normalised_to_the_best(results):
    t = method_comparison(results)
    assert t.loc["A", "success_pct"] == 100.0 and t.loc["B", "success_pct"] == 50.0
    # energy over the scenarios both solved (table1 only): 72 vs 71
    assert t.loc["A", "feasible_pct"] == 100.0 and t.loc["B", "feasible_pct"] == 50.0
    assert t.loc["B", "energy_ratio"] == 1.0
    assert t.loc["A", "energy_ratio"] == pytest.approx(72 / 71)
    # failures count as the suite's largest value: solve 3.0 s, setup 1.0 s, 100 iterations
    sgm_a = math.sqrt((1.0 + 0.1) * (3.0 + 0.1)) - 0.1
    sgm_b = math.sqrt((2.0 + 0.1) * (3.0 + 0.1)) - 0.1
    assert t.loc["A", "solve_ratio"] == 1.0
    assert t.loc["B", "solve_ratio"] == pytest.approx(sgm_b / sgm_a)
    setup_b = math.sqrt((0.5 + 0.1) * (1.0 + 0.1)) - 0.1
    assert t.loc["A", "setup_ratio"] == pytest.approx(1.0 / setup_b)
    it_a = math.sqrt((10 + 10) * (30 + 10)) - 10
    it_b = math.sqrt((20 + 10) * (100 + 10)) - 10
    assert t.loc["B", "iterations_ratio"] == pytest.approx(it_b / it_a)
    # violations and consistency only over successful runs
    assert t.loc["B", "max_violation"] == 5e-6 and t.loc["A", "dyn_consistency"] == 2e-4


def test_markdown_report_rows(results, tmp_path, capsys):
    write_results(tmp_path, results)
    assert main(["report", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "| A | 2 | 100 | 100 | 1.014 | 2.0e-07 | 2.0e-04 | 1.404 | 1.000 | 1.000 |" in text
    assert "| B | 2 | 50 | 50 | 1.000 | 5.0e-06 | 3.0e-04 | 1.000 | 1.404 | 2.595 |" in text
    assert "| A | yes | yes | 72.0 | +2.0 | 4.10 | 70.0 | 1.0e-07 |" in text
    assert "| paper |  |  | 70.6 |  | 4.00 | 75.0 |  |" in text
    # a failed run: no dE against the paper, its status shown
    assert "| B | no | no | 150.0 |  | 4.10 | 70.0 | 1.0e+00 |  | 3.0 | failed |" in text
    assert "| table2 | yes |  |" in text  # the feasibility table: B failed there
    assert "| cpu | TestCPU x2 |" in text and "| commit | abc1234 |" in text


def test_latex_is_booktabs_with_the_best_value_bold(results, tmp_path, capsys):
    write_results(tmp_path, results)
    assert main(["report", str(tmp_path), "--format", "latex"]) == 0
    text = capsys.readouterr().out
    # environment, energies, feasibility, 2 scenarios, methods, columns
    assert text.count(r"\toprule") == text.count(r"\bottomrule") == 7
    assert (r"A & 2 & \textbf{100} & \textbf{100} & 1.014 & 2.0e-07 & "
            r"\textbf{2.0e-04} & 1.404 & \textbf{1.000} & \textbf{1.000} \\") in text
    assert r"B & yes & yes & 71.0 & \textbf{+0.6}" in text


def test_bold_goes_to_feasible_motions_and_ties_as_printed():
    """An infeasible motion's energy is not the best one (it may be low because a
    constraint is broken); values that print the same are all best; max_violation, whose
    unit is each row's own worst family, is not ranked."""
    t = reproduction_table(frame([
        _row("table1", "A", True, 70.0, 1, 1, 10, 1e-7, 1e-4, 70.6, feasible=False),
        _row("table1", "B", True, 65.0, 1, 1, 10, 2e-7, 1e-4, 70.6),  # dE -7.93 %
        _row("table1", "C", True, 64.99, 1, 1, 10, 3e-7, 1e-4, 70.6),  # -7.95 %
        _row("table1", "D", True, 50.0, 1, 1, 10, 4e-7, 1e-4, 70.6)]), "table1")
    best = best_rows(t)
    assert cell(t.loc["B", "dE_pct"], "dE_pct") == cell(t.loc["C", "dE_pct"], "dE_pct")
    assert best["dE_pct"] == {"B", "C"}  # A is closer to 70.6 J but infeasible
    assert "max_violation" not in best
    m = method_comparison(frame([
        _row("table1", "A", True, 50.0, 1, 1, 10, 1e-7, 1e-4, 70.6, feasible=False),
        _row("table2", "A", True, 100.0, 1, 1, 10, 1e-7, 1e-4, 121.5),
        _row("table1", "B", True, 60.0, 1, 1, 10, 1e-7, 1e-4, 70.6),
        _row("table2", "B", True, 110.0, 1, 1, 10, 1e-7, 1e-4, 121.5)]))
    # energies compared on table2 only, where both motions are feasible
    assert m.loc["A", "energy_ratio"] == 1.0 and m.loc["B", "energy_ratio"] == pytest.approx(1.1)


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
    assert math.isnan(t.loc["C", "energy_ratio"]) and t.loc["C", "success_pct"] == 0.0
    assert t.loc["B", "energy_ratio"] == 1.0
    assert t.loc["A", "energy_ratio"] == pytest.approx(72 / 71)
    # C's fast failures (0.1 s) would count as the suite's largest value and could tie
    # with the best; a method with no successful run gets no ratio
    assert all(math.isnan(t.loc["C", c])
               for c in ("setup_ratio", "solve_ratio", "iterations_ratio"))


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


def test_a_failed_run_is_never_bold_as_best(results, tmp_path, capsys):
    """C fails table1 with the energy closest to the paper's (dE 0) and the smallest
    violation: in LaTeX the best values are picked among the runs that converged."""
    close = _row("table1", "C", False, 70.6, 0.1, 0.1, 1, 1e-12, 1e-9, 70.6)
    write_results(tmp_path, frame([*results.to_dict("records"), close]))
    assert main(["report", str(tmp_path), "--format", "latex"]) == 0
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if line.startswith("C & no"))
    assert r"\textbf" not in row
    assert r"B & yes & yes & 71.0 & \textbf{+0.6}" in text


def test_the_feasible_column_is_filled_from_the_log_of_an_older_table(tmp_path, monkeypatch):
    """A results.csv written before the column existed gets feasible from the run's
    logged evaluation (the same rule as a new row: FEASIBILITY_TOL)."""
    from gaitbench.comparisons.results import fill_from_logs
    from gaitbench.problems.evaluator import DYNAMICS_TOL, FEASIBILITY_TOL, feasible

    ok = {k: 0.5 * v for k, v in FEASIBILITY_TOL.items()}
    dyn = 0.5 * DYNAMICS_TOL
    assert feasible(ok, dyn)
    assert not feasible({**ok, "contact_B": 2 * FEASIBILITY_TOL["contact_B"]}, dyn)
    assert not feasible(ok, 2 * DYNAMICS_TOL)  # the re-simulated heel misses its target
    assert not feasible({k: v for k, v in ok.items() if k != "clearance"}, dyn)  # missing
    assert not feasible({**ok, "torque_box": float("nan")}, dyn)
    assert not feasible(ok, None)

    class FakeLog:
        metadata = {"evaluation": {"violations": {**ok, "contact_A": 20.0},
                                   "dyn_consistency": dyn}}

    monkeypatch.setattr("gaitbench.logs.read", lambda path: FakeLog())
    df = frame([dict(_row("table1", "A", True, 72.0, 1, 1, 1, 20.0, 0, 70.6),
                     feasible=None, worst_constraint=None, log="a.mcap")])
    assert pd.isna(df.loc[0, "feasible"])
    filled = fill_from_logs(df, tmp_path)
    assert pd.notna(filled.loc[0, "feasible"]) and not filled.loc[0, "feasible"]
    assert filled.loc[0, "worst_constraint"] == "contact_A"
    tol = FEASIBILITY_TOL["contact_A"]
    assert filled.loc[0, "failed_checks"] == f"contact_A 20 > {tol:.3g}"
    # a feasible row's empty failed_checks reads back as NA: it is filled without its log
    reads = []
    monkeypatch.setattr("gaitbench.logs.read", lambda path: reads.append(path) or FakeLog())
    fine = frame([dict(_row("table1", "B", True, 72.0, 1, 1, 1, 0.0, 0, 70.6),
                       worst_constraint="", log="b.mcap")])
    assert fine.loc[0, "feasible"] and pd.isna(fine.loc[0, "failed_checks"])
    assert fill_from_logs(fine, tmp_path).loc[0, "failed_checks"] == "" and reads == []


def test_results_file_mode_follows_the_umask_and_long_messages_are_marked_cut(tmp_path):
    import os

    from gaitbench.comparisons.results import MESSAGE_CHARS, _first

    old = os.umask(0o022)
    try:
        path = write_results(tmp_path, frame([]))
    finally:
        os.umask(old)
    assert path.stat().st_mode & 0o777 == 0o644  # mkstemp alone gives 0600
    text = "x" * 400 + "\nsecond line"
    assert _first(text) == "x" * (MESSAGE_CHARS - 3) + "..."
    assert _first("short\nsecond") == "short"


def test_csv_tables_into_a_used_directory_name_the_files_they_did_not_write(results,
                                                                          tmp_path, capsys):
    write_results(tmp_path / "r", results)
    target = tmp_path / "t"
    target.mkdir()
    (target / "reproduction_far.csv").write_text("left from another report\n")
    assert main(["report", str(tmp_path / "r"), "--format", "csv", "--output",
                 str(target)]) == 0
    out = capsys.readouterr().out
    assert "1 file(s) this command did not write (kept): reproduction_far.csv" in out
    assert (target / "reproduction_far.csv").read_text() == "left from another report\n"


def test_cost_gap_is_each_methods_cost_relative_to_the_reference(results, tmp_path, capsys):
    """(J - J_ref) / J_ref in %, per scenario; blank where either run failed."""
    from gaitbench.comparisons.tables import cost_gap

    costs = {("table1", "A"): 0.08, ("table1", "B"): 0.09, ("table2", "A"): 0.12,
             ("table2", "B"): 0.10}
    df = results.copy()
    df["cost"] = [costs[s, m] for s, m in zip(df["scenario"], df["method"], strict=True)]
    t = cost_gap(df, "A")
    assert list(t.columns) == ["J A", "B (%)", "infeasible"]
    assert t.loc["table1", "J A"] == 0.08
    assert t.loc["table1", "B (%)"] == pytest.approx(100 * (0.09 - 0.08) / 0.08)  # +12.5 %
    assert math.isnan(t.loc["table2", "B (%)"])  # B failed table2: no gap, though cheaper
    assert list(t["infeasible"]) == ["", ""]
    df.loc[(df["scenario"] == "table1") & (df["method"] == "A"), "feasible"] = False
    assert list(cost_gap(df, "A")["infeasible"]) == ["A", ""]  # the reference's own too
    write_results(tmp_path, df)
    assert main(["report", str(tmp_path), "--reference", "A"]) == 0
    assert "| table1 | 0.08 | 12.5 | A |" in capsys.readouterr().out
    assert main(["report", str(tmp_path), "--reference", "Z"]) == 2
    assert "--reference: no run of method 'Z'" in capsys.readouterr().err


def test_tables_do_not_depend_on_the_order_the_runs_finished_in(results):
    """Workers finish in any order: the report lists paper scenarios in the paper's order
    and methods in the label table's (overrides after their plain label, unknown last)."""
    from gaitbench.comparisons.tables import canonical_order

    shuffled = frame(results.to_dict("records")[::-1])
    for (k1, _, t1), (k2, _, t2) in zip(build_tables(results, "d"),
                                        build_tables(shuffled, "d"), strict=True):
        assert k1 == k2
        pd.testing.assert_frame_equal(t1, t2)
    rows = [_row(s, m, True, 1.0, 1, 1, 1, 0, 0, 70.6)
            for s, m in [("table2", "scp"), ("table1", "zz"), ("table1", "pmp:N=5"),
                         ("table1", "scp"), ("table1", "pmp"), ("table1", "collocation-paper")]]
    order = canonical_order(frame(rows))
    assert list(order["scenario"]) == ["table1"] * 5 + ["table2"]
    assert list(order["method"])[:5] == ["collocation-paper", "pmp", "pmp:N=5", "scp", "zz"]


def test_the_report_dates_the_runs_not_the_file(results, tmp_path, capsys):
    """The date was the results.csv modification time, which a copy of the directory
    changes: it is now when the runs finished (UTC), from their rows."""
    write_results(tmp_path, results.assign(finished_utc=["2026-12-21 18:03", "2026-12-21 18:05",
                                                         "2026-12-21 18:04", "2026-12-21 18:03"]))
    assert main(["report", str(tmp_path)]) == 0
    assert "| date | 2026-12-21 18:03 to 2026-12-21 18:05 UTC (runs finished) |" in (
        capsys.readouterr().out)
    write_results(tmp_path, results)  # a table from before the column: says what it shows
    assert main(["report", str(tmp_path)]) == 0
    assert "UTC (results.csv last written; no run times in it) |" in capsys.readouterr().out


def test_report_output_that_is_a_directory_is_refused(results, tmp_path, capsys):
    write_results(tmp_path, results)
    (tmp_path / "adir").mkdir()
    assert main(["report", str(tmp_path), "--output", str(tmp_path / "adir")]) == 2
    assert "is a directory" in capsys.readouterr().err
    (tmp_path / "figures").write_text("not a directory")
    assert main(["plot", str(tmp_path)]) == 2
    assert "exists and is not a directory" in capsys.readouterr().err


def test_runs_without_a_commit_are_counted_and_pointed_to_their_logs():
    from gaitbench.comparisons.tables import environment_table

    df = pd.DataFrame({"cpu": ["x", "x"], "versions": ["v", "v"],
                       "commit": pd.array(["abc1234", None], dtype="string")})
    row = environment_table(df, "today").loc["commit", "value"]
    assert row == "abc1234; 1 run(s) without one (the log's git_commit_source says why)"
    none = environment_table(df.assign(commit=pd.NA), "today").loc["commit", "value"]
    assert none.startswith("2 run(s) without one")


def test_report_output_never_replaces_the_table_or_a_log_it_reads(results, tmp_path, capsys):
    """``report DIR --output DIR/results.csv`` replaced the table with Markdown (crash
    audit, 2026-12-21)."""
    d = tmp_path / "r"
    write_results(d, results)
    table = (d / "results.csv").read_bytes()
    log = d / "logs" / "x.mcap"
    log.parent.mkdir()
    log.write_bytes(b"\x89MCAP0\r\n" + b"\0" * 32)
    for target in (d / "results.csv", log):
        assert main(["report", str(d), "--output", str(target)]) == 2
        assert "is a results table or a run's log" in capsys.readouterr().err
    copy = tmp_path / "old_table.csv"  # a copy is a results table too
    copy.write_bytes(table)
    assert main(["report", str(d), "--format", "latex", "--output", str(copy)]) == 2
    assert (d / "results.csv").read_bytes() == table and copy.read_bytes() == table
    assert main(["report", str(d), "--output", str(tmp_path / "report.md")]) == 0


def _long_status_results(results):
    rows = results.to_dict("records")
    rows[1]["feasible"] = False
    rows[1]["failed_checks"] = "clearance 0.00124 > 0.001; contact_A 363 > 8.55 | 1 of 2"
    return frame(rows)


def test_latex_escapes_what_ot1_misprints_and_wraps_long_text(results, tmp_path, capsys):
    """'>' and '|' come out as an inverted question mark and a dash in LaTeX's default font
    encoding; a long status or legend is a wrapped column, not a line wider than a page."""
    write_results(tmp_path, _long_status_results(results))
    assert main(["report", str(tmp_path), "--format", "latex"]) == 0
    text = capsys.readouterr().out
    assert text.startswith(r"% gaitbench report: LaTeX tables; the preamble needs "
                           r"\usepackage{booktabs,array,graphicx}")
    assert (r"clearance 0.00124 \textgreater{} 0.001; contact\_\allowbreak{}A 363 "
            r"\textgreater{} 8.55 \textbar{} 1 of 2") in text
    assert r"sum \textbar{}dq\_\allowbreak{}i Q\_\allowbreak{}i\textbar{} dt" in text
    assert "|" not in text.replace(r"\textbar{}", "").replace("{lr", "")
    legend = text[text.index(r"\label{tab:columns}"):]
    assert r"\sbox0{\begin{tabular}{l>{\raggedright\arraybackslash}p{0.6\linewidth}}" in legend
    assert r"{}*\_ratio & " in legend  # a row may not begin with \\* (no page break)
    assert text.count(r"\ifdim\wd0>\linewidth\resizebox{\linewidth}{!}{\usebox0}") == 7


@pytest.mark.skipif(shutil.which("pdflatex") is None, reason="no pdflatex on this machine")
def test_the_latex_report_compiles_with_every_table_inside_the_page(results, tmp_path,
                                                                     capsys):
    write_results(tmp_path, _long_status_results(results))
    assert main(["report", str(tmp_path), "--format", "latex"]) == 0
    body = capsys.readouterr().out
    packages = body.splitlines()[0].split("needs ")[1]
    (tmp_path / "doc.tex").write_text("\\documentclass{article}\n" + packages + "\n"
                                      "\\begin{document}\n" + body + "\\end{document}\n")
    done = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", "doc.tex"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    log = (tmp_path / "doc.log").read_text(errors="replace")
    assert done.returncode == 0, log[-2000:]
    assert "Overfull \\hbox" not in log and "Missing character" not in log
    assert (tmp_path / "doc.pdf").stat().st_size > 0
