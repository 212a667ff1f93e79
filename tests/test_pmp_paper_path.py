"""PMP by the paper's way, with no collocation input: the end-state embedding of the
passive motion for the first problem, then the walk of the data (r, eps) to the target.

The passive motion (w = 0, hence u = 0 by eq. 39) is an exact extremal for its own end
state; walking that end state to x_f must end on an extremal of the scenario (boundary
residual of eq. 35 ~ 0), and the direct method seeded with it must find the same optimum.
"""

import numpy as np
import pytest

from gaitbench.methods import solve
from gaitbench.methods.collocation import CollocationOptions
from gaitbench.methods.pmp import PMPOptions
from gaitbench.methods.pmp.embedding import passive_unknowns
from gaitbench.methods.pmp.solver import shooting_problem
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
    par = np.array([0.05, 1.0])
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
