"""Direct collocation on the paper scenarios."""

import numpy as np
import pytest

from gaitbench.methods.collocation import CollocationOptions, CollocationOptionsError, run
from gaitbench.problems import PAPER_SCENARIOS, paper_problem


def test_options_name_the_allowed_values():
    with pytest.raises(CollocationOptionsError, match="hermite-simpson"):
        CollocationOptions(scheme="simpson")


@pytest.mark.parametrize(("kw", "pattern"), [
    ({"tol": float("nan")}, r"tol = nan; need a finite number > 0"),
    ({"tol": -1.0}, r"tol = -1.0; need a finite number > 0"),
    ({"max_iter": -3}, r"max_iter = -3; need an int >= 0"),
])
def test_tolerance_and_iteration_limit_are_checked_one_by_one(kw, pattern):
    with pytest.raises(CollocationOptionsError, match=pattern):
        CollocationOptions(**kw)


def test_blas_threads_option_reaches_openblas_and_leaves_the_solution_alone():
    """One BLAS thread (the default) against two at N = 400, where OpenBLAS uses the
    second: the same IPOPT iterations and optimum; the count is set in the process."""
    from gaitbench.methods.collocation.blas import blas_threads

    problem = paper_problem("table1")
    with pytest.raises(CollocationOptionsError, match="blas_threads"):
        CollocationOptions(blas_threads=0)
    res = {}
    for n in (2, 1):
        res[n] = run(problem, CollocationOptions(formulation="paper", N=400, blas_threads=n))
        assert res[n].success, res[n].status
        if blas_threads() is not None:  # casadi builds without a bundled OpenBLAS
            assert blas_threads() == n
    assert res[1].stats["iterations"] == res[2].stats["iterations"]
    assert res[1].stats["objective"] == pytest.approx(res[2].stats["objective"], rel=1e-10)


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
    "table3_heel_up": "measured: with Q_max = 150 N m the contact homotopy N >= -s W stops "
    "at s = 0.09 (IPOPT Infeasible_Problem_Detected below), the stance hip at 150 N m over "
    "94 % of the swing; with every Q_max = 400 N m it solves (hips and swing knee at 400 N m, "
    "E = 1513 J), at 300 N m it stops at s = 0.006 (bench.py --torque-limits); the heel-up "
    "knee under q5 <= 0 is what fails (contact_diagnosis.py)",
    "table4_swing_ankle": "measured: with Q_max = 150 N m the homotopy stops at s = 0.075; "
    "with every Q_max = 300 N m the problem solves (stance ankle and both hips at 300 N m, "
    "E = 1031 J), at 250 N m it stops at s = 0.003 (bench.py --torque-limits); at 150 N m "
    "it solves with both q1 ends 1 deg earlier (contact_diagnosis.py, test below)",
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


def test_hard_table4_is_feasible_once_the_torque_box_is_wider():
    """The reason given for table4's xfail above: its end conditions admit a motion with
    N_A, N_B >= 0 when every |Q_i| may reach 300 N m, so the failure at 150 N m is not the
    transcription's: a wider box, or other end data (the next test), admits one."""
    import dataclasses

    from gaitbench.methods import solve
    from gaitbench.problems import Problem

    base = paper_problem("table4_swing_ankle")
    wide = Problem(dataclasses.replace(base.scenario, torque_max=(300.0,) * 6))
    res = solve(wide, "collocation", CollocationOptions(N=100))
    assert res.success, res.message
    assert res.evaluation.max_violation_mesh <= 1e-6
    assert res.evaluation.dyn_consistency <= 1e-3
    assert np.abs(res.solution.Q).max() > 150.0  # the wider box is used, not idle


def test_hard_table4_is_feasible_at_150_Nm_with_q1_one_degree_earlier():
    """The other half of table4's xfail reason (contact_diagnosis.py): at our 150 N m the
    hard problem fails with q1 at both ends placed by the equal-reach rule, but solves
    with both q1 ends shifted by -1 deg (a diagnosis; the scenario is not changed). The
    swing leg is 5 / 18 mm short of straight at the ends there, 13 / 13 mm under the rule."""
    from gaitbench.methods import solve
    from gaitbench.methods.collocation.contact_diagnosis import shifted
    from gaitbench.problems import Problem

    moved = Problem(shifted(paper_problem("table4_swing_ankle").scenario, -1.0))
    res = solve(moved, "collocation", CollocationOptions(N=100))
    assert res.success, res.message
    assert res.evaluation.max_violation_mesh <= 1e-6
    assert res.evaluation.dyn_consistency <= 1e-3
    assert np.abs(res.solution.Q).max() <= 150.0 + 1e-6
