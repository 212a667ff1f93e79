"""The neutral guess (problems/guess.py): the end postures of eqs. (16)-(21) joined by sine
modes on the swing leg that keep the foot above the ground, phi(x) - y <= -margin."""

import dataclasses
import math

import numpy as np
import pytest

from gaitbench.problems import PAPER_SCENARIOS, Problem, paper_problem
from gaitbench.problems import guess as guess_module
from gaitbench.problems.guess import MARGIN, NODES, neutral_motion


def _rows(problem, qa):
    return np.array(problem.state_constraints.map(qa.shape[0])(qa.T))


@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_guess_keeps_the_end_postures_and_clears_every_foot_point(name):
    """qa(0) = qa^i, qa(T) = qa^f; at the interior points the clearance rows of (25) are
    <= -MARGIN sin^2(pi s) and the joint bounds (23) hold."""
    p = paper_problem(name)
    assert p.guess_info.kind == "clearing", p.guess_info.status
    qa, _ = neutral_motion(p, p.guess_info, NODES)
    np.testing.assert_allclose(qa[0], p.x0[: p.n], atol=1e-12)
    np.testing.assert_allclose(qa[-1], p.xf[: p.n], atol=1e-12)
    H = _rows(p, qa[1:-1])
    s = np.linspace(0.0, 1.0, NODES)[1:-1]
    ncl = len(p.scenario.clearance_points)
    assert np.all(H[-ncl:] <= -MARGIN * np.sin(math.pi * s) ** 2 + 1e-7)
    assert np.all(H[:-ncl] <= 1e-7)
    x, Q = p.initial_guess(NODES)
    assert x.shape == (NODES, 2 * p.n) and np.all(np.abs(Q) <= p.torque_max)


def test_the_straight_interpolation_passes_the_foot_through_the_obstacle():
    """Why the modes: joint angles interpolated alone put the swing foot 11 cm inside the
    0.1 m bump (and 1-2 cm into flat ground); the swing that clears it flexes the knee."""
    sc = paper_problem("obstacle").scenario
    straight = Problem(sc, guess="straight")
    assert straight.guess_info.kind == "straight"
    assert straight.guess_info.worst_clearance_m > 0.1
    flat = Problem(paper_problem("table1").scenario, guess="straight")
    assert flat.guess_info.worst_clearance_m > 0.01
    clearing = paper_problem("obstacle").guess_info
    assert clearing.worst_clearance_m < 0
    knee = list(sc.active).index(4)
    qa, _ = neutral_motion(paper_problem("obstacle"), clearing, 21)
    assert qa[10, knee] < straight.x0[knee] - math.radians(30)  # flexed at mid-swing


def test_guess_rates_are_the_derivative_of_the_guess_angles():
    p = paper_problem("table4_swing_ankle")
    K = 2001
    qa, dqa = neutral_motion(p, p.guess_info, K)
    t = np.linspace(0.0, p.duration, K)
    np.testing.assert_allclose(np.gradient(qa, t, axis=0)[1:-1], dqa[1:-1], atol=1e-4)


def test_a_failed_guess_nlp_falls_back_to_the_straight_interpolation(monkeypatch):
    """A clearance of 5 m cannot be had (the hip is under 1 m high): the small NLP fails,
    and the guess says so."""
    monkeypatch.setattr(guess_module, "MARGIN", 5.0)
    p = Problem(paper_problem("table1").scenario)
    info = p.guess_info
    assert info.kind == "straight" and info.status != "Solve_Succeeded"
    assert not np.any(info.amplitudes)
    x, _ = p.initial_guess(11)
    straight, _ = Problem(p.scenario, guess="straight").initial_guess(11)
    np.testing.assert_allclose(x, straight)


def test_the_guess_is_made_only_when_a_start_asks_for_it():
    """A warm solve (here: none at all) does not pay for the small NLP."""
    p = Problem(paper_problem("table1").scenario)
    assert p.guess_summary() is None
    p.initial_guess(5)
    assert p.guess_summary().startswith("clearing")


def test_guess_kind_is_checked_and_inherited_by_variants():
    with pytest.raises(ValueError, match="guess='curved'"):
        Problem(paper_problem("table1").scenario, guess="curved")
    base = Problem(paper_problem("obstacle").scenario, guess="straight")
    low = base.with_scenario(dataclasses.replace(base.scenario, obstacle_height=0.05))
    assert low.guess_kind == "straight"


def test_a_low_obstacle_solves_directly_from_the_clearing_guess():
    """Obstacle scenario at 2 cm, hard, trapezoidal N = 50 (O at the stance toe): from the
    clearing guess the hard problem solves in one IPOPT call, feasible on the fine grid
    (measured 28 iterations, E = 69.4 J); from the straight interpolation it needed the
    walk down from 10 cm (``test_a_low_obstacle_is_reached_by_walking_down_from_a_higher_one``)."""
    from gaitbench.methods import solve
    from gaitbench.methods.collocation.options import CollocationOptions
    from gaitbench.problems.evaluator import infeasibilities

    base = paper_problem("obstacle")
    low = base.with_scenario(dataclasses.replace(base.scenario, obstacle_height=0.02))
    res = solve(low, "collocation", CollocationOptions(N=50, scheme="trapezoidal"))
    assert res.success, res.message
    assert "obstacle_walk" not in res.stats and "homotopy" not in res.stats
    assert res.stats["start"] == "neutral guess"
    assert res.stats["neutral_guess"].startswith("clearing (Solve_Succeeded")  # logged
    assert infeasibilities(res.evaluation.violations, res.evaluation.dyn_consistency) == []
