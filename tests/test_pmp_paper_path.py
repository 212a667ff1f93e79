"""PMP by the paper's way, with no collocation input: the end-state embedding of the
passive motion (or of the neutral guess) for the first problem, with widened torque bounds,
then the walk of the data (torque-bound scale, eps, r) to the target.

The passive motion (w = 0, hence u = 0 by eq. 39) is an exact extremal for its own end
state; walking that end state to x_f must end on an extremal of the scenario (boundary
residual of eq. 35 ~ 0), and the direct method seeded with it must find the same optimum.
"""

import dataclasses

import numpy as np
import pytest

from gaitbench.methods import solve
from gaitbench.methods.collocation import CollocationOptions
from gaitbench.methods.pmp import PMPOptions
from gaitbench.methods.pmp.embedding import passive_unknowns
from gaitbench.methods.pmp.solver import shooting_problem
from gaitbench.methods.pmp.system import parameters
from gaitbench.problems import paper_problem

STEPS = 200


@pytest.fixture(scope="module")
def table1_paper_path():
    problem = paper_problem("table1")
    options = PMPOptions(guess="continuation", nodes=10, steps=STEPS,
                         continuation_start_m=problem.scenario.step_length)
    return problem, options, solve(problem, "pmp", options, evaluate=False)


def test_passive_motion_is_an_exact_extremal_of_its_own_end_state():
    """w(0) = 0 gives u = 0 and zero node defects: only the end condition (35) is off."""
    problem = paper_problem("table1")
    sp = shooting_problem(problem, PMPOptions(nodes=10, steps=STEPS))
    par = parameters(0.05, 1.0)
    y = passive_unknowns(sp, par)
    r, _ = sp.residual(y, par)
    n2 = 2 * problem.n
    assert np.max(np.abs(r[:-n2])) <= 1e-12
    assert np.max(np.abs(r[-n2:])) > 0.1  # far from x_f: the embedding has work to do
    w_nodes = [z[n2:] for z in sp.nodes(y)]
    np.testing.assert_array_equal(np.array(sp.system.control(w_nodes[0], par)).ravel(), 0.0)


def test_paper_path_converges_without_any_guess(table1_paper_path):
    """The embedding reaches lambda = 1 and the walk ends on eq. (35) to <= 1e-8."""
    _, _, result = table1_paper_path
    assert result.success, result.message
    assert result.stats["embedding_lambda"] >= 1.0
    assert result.stats["boundary_residual"] <= 1e-8


def test_collocation_seeded_by_the_paper_path_keeps_its_optimum(table1_paper_path):
    """The extremal is a local optimum of the direct method too: J_r within 0.1 %."""
    problem, _, result = table1_paper_path
    coll = solve(problem, "collocation",
                 CollocationOptions(formulation="paper", scheme="hermite-simpson", N=100),
                 result, evaluate=False)
    assert coll.success, coll.message
    assert coll.stats["objective"] == pytest.approx(result.stats["objective"], rel=1e-3)


def test_walk_from_the_short_step_reaches_the_target_steps_extremal(table1_paper_path):
    """The paper's own start: the shortest step with end postures (0.11 m with O at the stance
    toe; at 10 cm eqs. (16)-(17) put the heel-touch heel on the toe-off toe),
    its end rates scaled with the step length (``walk_end_rates='scaled'``), then the walk
    of L, c, eps and r to the target. It ends on eq. (35) at the extremal that the walk
    from the target step reaches (J_r equal to 1e-6)."""
    problem, options, at_target = table1_paper_path
    short = dataclasses.replace(options, continuation_start_m=0.10, walk_end_rates="scaled")
    result = solve(problem, "pmp", short, evaluate=False)
    assert result.success, result.message
    assert result.stats["continuation_start_m"] == pytest.approx(0.11)
    assert result.stats["boundary_residual"] <= 1e-9
    assert result.stats["objective"] == pytest.approx(at_target.stats["objective"], rel=1e-6)


@pytest.mark.slow
def test_heel_up_converges_without_any_guess_to_the_hybrid_extremal():
    """table3_heel_up, which the paper calls tricky, with no outside guess: the embedding
    with widened torque bounds (c = 5) from the neutral guess, then the arclength walk in
    (c, eps, r); it ends on the collocation-paper optimum (J_r within 0.1 %, joints within
    1e-3 rad), i.e. on the hybrid route's extremal."""
    problem = paper_problem("table3_heel_up")
    options = PMPOptions(guess="continuation", embedding_start="neutral",
                         continuation_start_m=problem.scenario.step_length)
    result = solve(problem, "pmp", options, evaluate=False)
    assert result.success, result.message
    assert result.stats["boundary_residual"] <= 1e-8
    assert result.stats["walk"] == "arclength"
    coll = solve(problem, "collocation",
                 CollocationOptions(formulation="paper", scheme="hermite-simpson", N=200),
                 evaluate=False)
    assert coll.success, coll.message
    assert result.stats["objective"] == pytest.approx(coll.stats["objective"], rel=1e-3)
    n = problem.n
    q_coll = np.stack([np.interp(result.solution.t, coll.solution.t, coll.solution.x[:, j])
                       for j in range(n)], axis=1)
    assert np.max(np.abs(result.solution.x[:, :n] - q_coll)) <= 1e-3
