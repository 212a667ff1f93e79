"""The common evaluator judges a motion whose truth is known independently."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gaitbench.problems import Solution
from gaitbench.problems.evaluator import FINE_POINTS, evaluate


@pytest.fixture(scope="module")
def simulated(table1):
    """A motion of Table I's model from its toe-off state under smooth known torques."""
    p = table1
    T = p.duration

    def Q(t):
        return np.array([40 * np.cos(6 * t), -20.0 + 50 * t, 30 * np.sin(8 * t), -10.0])

    f = lambda t, x: np.array(p.model.rhs(x, Q(t))).ravel()  # noqa: E731
    sol = solve_ivp(f, (0, T), p.x0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    t = np.linspace(0, T, 201)
    X = sol.sol(t).T
    Qn = np.array([Q(s) for s in t])
    return p, Solution(t=t, x=X, Q=Qn, torque=Q, interpolation="exact"), sol, Q


def test_resimulation_reproduces_the_true_motion(simulated):
    p, solution, sol, _ = simulated
    ev = evaluate(p, solution)
    assert ev.resim_ok
    q_true = p.model.expand(sol.y[: p.n, -1])
    np.testing.assert_allclose(ev.resim["q"][-1], q_true, atol=1e-8)
    heel = np.array(p.model.points(sol.y[: p.n, -1])[2]).ravel()
    expected = np.hypot(heel[0] - p.end_data.x, heel[1])
    assert ev.dyn_consistency == pytest.approx(expected, abs=1e-8)
    assert ev.violations["end_state"] > 0.01  # this motion does not end at heel-touch


def test_energy_is_the_integral_of_absolute_joint_power(simulated):
    p, solution, sol, Q = simulated
    ev = evaluate(p, solution)
    t = np.linspace(0, p.duration, 20001)
    power = [np.sum(np.abs(np.array(p.model.velocity(sol.sol(s))).ravel() * Q(s))) for s in t]
    assert ev.energy_J == pytest.approx(np.trapezoid(power, t), rel=1e-5)
    assert len(ev.fine["t"]) == FINE_POINTS >= 1000
    T_bar = p.model.scaling.time
    u2 = [0.5 * np.sum(p.xi * (Q(s) / p.torque_max) ** 2) for s in t]
    assert ev.cost == pytest.approx(np.trapezoid(u2, t) / T_bar, rel=1e-6)


def test_torque_box_violation_is_reported_as_a_fraction_of_the_limit(table1):
    p = table1
    t = np.linspace(0, p.duration, 11)
    x, _ = p.initial_guess(11)
    Q = np.tile(1.1 * p.torque_max, (11, 1))
    ev = evaluate(p, Solution(t=t, x=x, Q=Q, torque=lambda s: 1.1 * p.torque_max))
    assert ev.violations["torque_box"] == pytest.approx(0.1, rel=1e-9)
    assert ev.max_violation >= ev.violations["torque_box"]


def test_locked_joint_torques_are_the_holding_torques(simulated):
    """tau of a locked joint is what holds it: the full inverse dynamics with q'' = 0 there."""
    p, solution, _, _ = simulated
    ev = evaluate(p, solution)
    k = 500
    q, dq = ev.fine["q"][k], ev.fine["dq"][k]
    full = p.model.full
    x = np.concatenate([q[list(p.scenario.active)], ev.fine["p"][k][list(p.scenario.active)]])
    ddqa = np.array(p.model.forward_dynamics(x[: p.n], dq[list(p.scenario.active)],
                                             ev.fine["tau"][k][list(p.scenario.active)])).ravel()
    ddq = np.zeros(6)
    ddq[list(p.scenario.active)] = ddqa
    tau_full = np.array(full.mass_matrix(q)) @ ddq + np.array(full.bias(q, dq)).ravel()
    np.testing.assert_allclose(ev.fine["tau"][k], tau_full, atol=1e-8)
