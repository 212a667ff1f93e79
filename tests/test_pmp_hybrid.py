"""PMP from the hybrid guess (collocation 'paper' formulation, Hermite-Simpson, N = 200).

The maximum principle and the direct method solve the same problem (eqs. 30-32 with the
exact penalty): at the shooting solution the boundary residual of (35) vanishes, the cost
and the joint trajectories agree with collocation, and the collocation multipliers
estimate the costate of eq. (37).
"""

import numpy as np
import pytest

from gaitbench.methods import solve
from gaitbench.methods.collocation import CollocationOptions
from gaitbench.methods.pmp import PMPOptions
from gaitbench.methods.pmp.shooting import levenberg_marquardt
from gaitbench.methods.pmp.solver import costate_unknowns, shooting_problem
from gaitbench.methods.pmp.system import parameters
from gaitbench.problems import paper_problem

OPTIONS = PMPOptions(guess="costate", nodes=10, steps=200)


@pytest.fixture(scope="module")
def table1():
    problem = paper_problem("table1")
    guess = solve(problem, "collocation",
                  CollocationOptions(formulation="paper", scheme="hermite-simpson", N=200),
                  evaluate=False)
    assert guess.success, guess.message
    result = solve(problem, "pmp", OPTIONS, guess, evaluate=False)
    return problem, guess, result


def _at(t, source_t, values):
    return np.stack([np.interp(t, source_t, v) for v in values.T], axis=1)


def test_boundary_residual_vanishes(table1):
    """Eq. (35): xs(tau_f) = xs_f and the node matching conditions, scaled, <= 1e-8."""
    _, _, result = table1
    assert result.success, result.message
    assert result.stats["boundary_residual"] <= 1e-8
    assert result.stats["newton_iterations"] <= 6


def test_cost_and_joint_trajectories_agree_with_collocation(table1):
    """J_r of eq. (32) within 0.1 %, the joint angles within 1e-3 rad."""
    problem, guess, result = table1
    assert result.stats["objective"] == pytest.approx(guess.stats["objective"], rel=1e-3)
    n = problem.n
    q_coll = _at(result.solution.t, guess.solution.t, guess.solution.x[:, :n])
    assert np.max(np.abs(result.solution.x[:, :n] - q_coll)) <= 1e-3


def test_multipliers_estimate_the_costate(table1):
    """Collocation multipliers ~ w of eq. (37): within 2 % of each component's largest
    magnitude (the estimate is first-order accurate in the mesh step and least accurate
    at the two ends, where it comes from the bound multipliers)."""
    _, guess, result = table1
    w = result.costate.w
    w_coll = _at(result.costate.t, guess.costate.t, guess.costate.w)
    scale = np.max(np.abs(w), axis=0)
    assert np.all(np.max(np.abs(w - w_coll), axis=0) <= 0.02 * scale)


def test_newton_converges_from_a_perturbed_costate(table1):
    """The transition-matrix Newton (Levenberg-Marquardt) recovers the solution from
    costates perturbed by 2 % of their size at every node (node states kept)."""
    problem, guess, result = table1
    sp = shooting_problem(problem, OPTIONS)
    par = parameters(0.0, problem.scenario.penalty.r)
    y_star = costate_unknowns(problem, sp, result)
    r, _ = sp.residual(y_star, par)
    assert np.max(np.abs(r)) <= 1e-6  # the logged trajectory reproduces the solution
    n2 = 2 * problem.n
    costate = np.zeros(y_star.size, dtype=bool)
    costate[:n2] = True  # y = (w_0, z_1, ..., z_{K-1}), z = (xs, w)
    for k in range(1, sp.K):
        costate[n2 + (k - 1) * 2 * n2 + n2 : n2 + k * 2 * n2] = True
    rng = np.random.default_rng(3)
    y = y_star.copy()
    y[costate] *= 1 + 0.02 * rng.standard_normal(costate.sum())
    history: list[dict] = []
    out = levenberg_marquardt(sp, y, par, 1e-9, 20, history)
    assert out.converged, out.reason
    assert history[0]["residual"] > 1e-4
    np.testing.assert_allclose(out.y, y_star, atol=1e-5 * np.max(np.abs(y_star)))


def test_table2_hybrid_converges_with_the_default_shooting_mesh():
    """table2 from collocation-paper's N = 100 optimum (the `paper` suite's hybrid route):
    with the default K (20 intervals for n = 4 and the 'costate' guess) Newton converges
    (measured 4 iterations); K = 10 stopped at max_iter from this optimum (residual 3.5e-3,
    PMPOptions.nodes)."""
    problem = paper_problem("table2")
    guess = solve(problem, "collocation", CollocationOptions(formulation="paper"),
                  evaluate=False)
    assert guess.success, guess.message
    assert PMPOptions(guess="costate").mesh(problem.n) == (20, 200)
    result = solve(problem, "pmp", PMPOptions(guess="costate"), guess, evaluate=False)
    assert result.success, result.message
    assert result.stats["boundary_residual"] <= 1e-8
    assert result.stats["objective"] == pytest.approx(guess.stats["objective"], rel=1e-3)


def test_table4_hybrid_converges_from_the_paper_formulation():
    """Table IV (5-dof, active swing ankle) by the paper's own method: from
    collocation-paper's N = 100 optimum (the `paper` suite's route), shooting meets the
    boundary conditions (35) and keeps the collocation cost. Before collocation-paper ran
    with mu_strategy 'monotone' its IPOPT solve stopped at max_iter and PMP failed from
    there (residual 0.0118 after max_iter). Like the paper's formulation on Tables V and
    the obstacle, the motion lets the stance foot pull on the ground (the contact is only
    weighted through xi_1, section 4): the result converges, it is not fine-grid feasible."""
    problem = paper_problem("table4_swing_ankle")
    guess = solve(problem, "collocation", CollocationOptions(formulation="paper"),
                  evaluate=False)
    assert guess.success, guess.message
    result = solve(problem, "pmp", PMPOptions(guess="costate"), guess, evaluate=False)
    assert result.success, result.message
    assert result.stats["boundary_residual"] <= 1e-8
    assert result.stats["objective"] == pytest.approx(guess.stats["objective"], rel=1e-3)
