"""The paper's statements about its motions, as measures on ours (comparisons/features.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from gaitbench.comparisons import features as ft


def motion(tau1=None, N_A=None, N_B=None, K=101, T=0.34):
    t = np.linspace(0.0, T, K)
    tau = np.zeros((K, 6))
    if tau1 is not None:
        tau[:, 0] = tau1
    return ft.Motion(t, np.zeros((K, 6)), np.zeros((K, 6)), tau,
                     np.full(K, 400.0) if N_A is None else N_A,
                     np.full(K, 400.0) if N_B is None else N_B)


@pytest.mark.parametrize(("negative", "holds"), [(4, True), (6, False)])
def test_a_torque_is_positive_when_it_is_so_on_95_percent_of_the_swing(negative, holds):
    tau1 = np.ones(100)
    tau1[:negative] = -1.0
    text, ok = ft._positive(tau1)
    assert ok is holds
    assert text.startswith(f"{100 - negative} % > 0")


def test_weight_goes_from_heel_to_toe_when_the_toe_share_crosses_one_half():
    s = np.linspace(0.2, 0.8, 101)  # toe share N_B / (N_A + N_B)
    m = motion(N_A=(1 - s) * 800.0, N_B=s * 800.0)
    assert ft._transfer(m)[1] and not ft._no_transfer(m)[1]
    still = motion(N_A=np.full(101, 600.0), N_B=np.full(101, 200.0))
    assert ft._no_transfer(still)[1] and not ft._transfer(still)[1]


def test_forces_remain_positive_within_the_evaluators_contact_tolerance():
    tol = ft.FEASIBILITY_TOL["contact_A"]
    assert ft._contact(motion(N_B=np.full(101, -0.5 * tol)))[1]
    assert not ft._contact(motion(N_B=np.full(101, -2.0 * tol)))[1]


def test_a_peak_in_the_last_quarter_is_just_before_the_final_time():
    m = motion()
    m.tau[80, 3] = m.tau[90, 4] = 50.0
    assert ft._late_peak(m, (3, 4)) == ("peak at t/T 0.80, 0.90", True)
    m.tau[10, 4] = 60.0
    assert not ft._late_peak(m, (3, 4))[1]


def test_every_statement_names_a_paper_scenario():
    from gaitbench.problems import PAPER_SCENARIOS

    assert {f.scenario for f in ft.FEATURES} == set(PAPER_SCENARIOS)


def test_features_of_a_run_are_measured_on_its_log(tmp_path, capsys):
    """The smoke suite's Table I run: the stance-ankle statement's share is the log's."""
    from gaitbench.comparisons.cli import main
    from gaitbench.comparisons.results import read_results
    from gaitbench.logs.reader import read

    out = tmp_path / "smoke"
    assert main(["run", "smoke", "--out", str(out)]) == 0
    table = ft.feature_table(out)
    assert set(table["scenario"]) == {"table1"}
    row = table[table["says"].str.startswith("the stance-ankle torque")].iloc[0]
    tau1 = read(next((out / "logs").glob("*.mcap"))).topics["/biped/torque"]["tau_1"]
    assert row["measured"].startswith(f"{100 * np.mean(tau1.to_numpy() > 0):.0f} % > 0")
    assert row["holds"] == (np.mean(tau1.to_numpy() > 0) >= ft.POSITIVE_SHARE)
    capsys.readouterr()
    assert main(["features", str(out)]) == 0
    assert "**table1**, 5.1.1, Fig. 7" in capsys.readouterr().out
    csv = out / "results.csv"  # a table from before the verdict columns: read from the log
    kept = csv.read_text()
    verdict = read_results(out)["feasible"].tolist()
    assert all(isinstance(v, bool) for v in verdict)
    pd.read_csv(csv, dtype=str, keep_default_na=False).drop(
        columns=["feasible", "failed_checks"]).to_csv(csv, index=False)
    assert read_results(out)["feasible"].isna().all()
    assert set(ft.feature_table(out)["feasible"]) == set(verdict)
    csv.write_text(kept)

    log = next((out / "logs").glob("*.mcap"))
    log.write_bytes(log.read_bytes()[:2000])  # a truncated log: named, exit 2, no traceback
    assert main(["features", str(out)]) == 2
    assert str(log.name) in capsys.readouterr().err
    log.unlink()  # a missing log: the run is left out and said so
    assert main(["features", str(out)]) == 1
    err = capsys.readouterr().err
    assert "left out" in err and "no run of a scenario" in err
    empty = tmp_path / "empty"
    empty.mkdir()  # no results at all: bad input, as for report and plot
    for cmd in ("features", "report", "plot"):
        assert main([cmd, str(empty)]) == 2
        assert "no results.csv with results" in capsys.readouterr().err


def test_stance_ankle_impulse_is_the_angular_momentum_balance_about_the_ankle():
    """The reason the reading of O decides the sign of Table I's stance-ankle torque
    (docs/choices.md): about the still stance ankle O1, dH/dt = Q1 - M g x_G for the six
    links above the stance foot, so the torque's impulse is Delta H + M g int x_G dt. Checked
    on the evaluator's fine grid of a hard Table I solve; with O at the stance toe the
    centre of mass is ahead of the ankle on average and the impulse is positive (the
    paper's 'positive, i.e. it tends to slow down the motion', section 5.1.1). Measured on
    the suite's run: impulse 7.74 N m s, Delta H -0.20, M g int x_G 7.94, mean x_G +2.8 cm,
    the balance closing to under 1e-3 N m s."""
    from gaitbench.methods import solve
    from gaitbench.methods.collocation import CollocationOptions
    from gaitbench.problems import paper_problem
    from gaitbench.problems.model import full_model

    f = full_model()
    P = f.params
    m = np.array(P.m)
    I_c = np.array([P.inertia_about_com(i) for i in range(6)])
    res = solve(paper_problem("table1"), "collocation", CollocationOptions(N=100))
    assert res.success
    fine = res.evaluation.fine
    t, q, dq, tau = (np.asarray(fine[k], float) for k in ("t", "q", "dq", "tau"))
    xG, H = [], []
    for qk, vk in zip(q, dq, strict=True):
        G = np.array(f.points(qk)[1]) - np.array([[0.0], [P.foot.ankle_height]])
        vG = np.array(f.velocities(qk, vk)[1])
        xG.append(float(m @ G[0]) / m.sum())
        H.append(float(m @ (G[0] * vG[1] - G[1] * vG[0]) + I_c @ np.cumsum(vk)))
    impulse = np.trapezoid(tau[:, 0], t)
    gravity = m.sum() * P.gravity * np.trapezoid(xG, t)
    assert impulse == pytest.approx(H[-1] - H[0] + gravity, abs=1e-2)  # N m s
    assert np.mean(xG) > 0.0 and impulse > 0.0


def test_the_obstacle_statement_needs_the_clearance_and_the_contact():
    """'The collision zone is avoided (contact too)' was measured on the contact alone."""
    K = 5
    base = dict(t=np.linspace(0, 0.3, K), q=np.zeros((K, 6)), dq=np.zeros((K, 6)),
                tau=np.zeros((K, 6)), N_A=np.full(K, 100.0), N_B=np.full(K, 100.0))
    avoided = next(f.measure for f in ft.FEATURES if f.scenario == "obstacle")
    assert avoided(ft.Motion(**base, clearance=0.0))[1]
    assert not avoided(ft.Motion(**base, clearance=0.002))[1]  # 2 mm inside: over 1 mm
    assert not avoided(ft.Motion(**base))[1]  # no verdict in the log: not shown to hold
    base["N_A"] = np.full(K, -50.0)
    assert not avoided(ft.Motion(**base, clearance=0.0))[1]


def test_a_statement_on_an_infeasible_motion_is_marked():
    table = pd.DataFrame([
        {"scenario": "table4_swing_ankle", "where": "5.2.1", "says": "a transfer",
         "method": m, "success": s, "feasible": f, "measured": "x", "holds": True}
        for m, s, f in (("a", True, True), ("b", True, False), ("c", False, None))])
    text = ft.markdown(table)
    assert "| a | yes |" in text and "| b (infeasible) | yes |" in text
    assert "| c (failed) | yes |" in text
