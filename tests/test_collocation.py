"""Direct collocation on the paper scenarios."""

import numpy as np
import pytest

from gaitbench.methods.collocation import CollocationOptions, CollocationOptionsError, run
from gaitbench.problems import PAPER_SCENARIOS, paper_problem


def test_options_name_the_allowed_values():
    with pytest.raises(CollocationOptionsError, match="hermite-simpson"):
        CollocationOptions(scheme="simpson")


def test_failure_is_a_result_with_ipopt_status():
    res = run(paper_problem("table1"), CollocationOptions(formulation="paper", N=20, max_iter=2))
    assert not res.success
    assert res.status == "Maximum_Iterations_Exceeded"
    assert len(res.history) == 3


def test_paper_formulation_converges_under_mesh_refinement():
    """N = 50, 100, 200, each mesh started from the coarser one's solution: the problem has
    several local minima (cold solves at N = 50 and N = 100 land on different ones), so the
    refinement must follow one of them for the successive changes to mean anything."""
    problem = paper_problem("table1")
    J, previous = [], None
    for N in (50, 100, 200):
        previous = run(problem, CollocationOptions(formulation="paper", N=N), previous)
        assert previous.success, previous.status
        J.append(previous.stats["objective"])
    assert abs(J[2] - J[1]) < abs(J[1] - J[0])
    assert abs(J[2] - J[1]) < 1e-4 * J[2]


def test_warm_restart_from_own_solution_is_immediate():
    problem = paper_problem("table1")
    opts = CollocationOptions(formulation="paper", N=50)
    cold = run(problem, opts)
    warm = run(problem, opts, cold)
    assert warm.success and warm.stats["start"] == "warm (primal + dual)"
    assert warm.stats["iterations"] <= 3
    assert warm.stats["objective"] == pytest.approx(cold.stats["objective"], rel=1e-8)
    assert np.allclose(warm.solution.x, cold.solution.x, atol=1e-6)


_HARD_FAILS = {
    "table3_heel_up": "measured: from the paper solution (min N_B = -263 N) the contact "
    "homotopy solves N >= -0.1 W, then IPOPT reports Infeasible_Problem_Detected at "
    "s = 0.03, 0.01 and 0 (400-800 iterations, 30-55 s each)",
    "table4_swing_ankle": "measured: the homotopy solves s = 1, 0.3, 0.1 (J 0.33 -> 0.82) and "
    "stalls below; a walk from table1's step data to table4's in this structure solves 0, "
    "25, 50, 75 % with J 0.034, 0.084, 0.24, 0.80; at 100 % no convergence in 3 min (stopped)",
}
"""Paper scenarios 'hard' does not solve yet (run=False: each failure costs minutes)."""


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(run=False, reason=_HARD_FAILS[n]))
    if n in _HARD_FAILS else n
    for n in PAPER_SCENARIOS
])
def test_hard_hermite_simpson_meets_every_constraint(name):
    """Issue 3: hard, Hermite-Simpson, N = 100, default start (paper formulation, then the
    contact homotopy N >= -s W, s -> 0)."""
    from gaitbench.methods import solve

    res = solve(paper_problem(name), "collocation", CollocationOptions(N=100))
    assert res.success, res.message
    assert res.evaluation.max_violation_mesh <= 1e-6
    assert res.evaluation.dyn_consistency <= 1e-3
