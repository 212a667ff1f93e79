"""Direct collocation on the paper scenarios."""

import numpy as np
import pytest

from gaitbench.methods.collocation import CollocationOptions, CollocationOptionsError, run
from gaitbench.problems import PAPER_SCENARIOS, Problem, paper_problem
from gaitbench.problems.evaluator import evaluate


def earlier_reading(name: str) -> Problem:
    """A paper scenario with O of eqs. (16)-(17) under the stance ankle (the reading before
    commit 29322c4) and the straight-interpolation neutral guess (the only one before
    ``problems/guess.py``): the instance and start on which the tests that use it were
    measured. They test a property of the method (refinement follows one optimum, carried
    multipliers are the costate, the obstacle walk), and what they assert was measured
    on this instance with the homotopy start (``cold_direct_first=False``, the default
    then); on the stance-toe Table I the landscape differs (each docstring)."""
    from dataclasses import replace

    return Problem(replace(paper_problem(name).scenario, origin="stance_ankle"),
                   guess="straight")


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


def test_barrier_update_is_monotone_for_paper_adaptive_for_hard_and_recorded():
    assert CollocationOptions(formulation="paper").ipopt_options()["mu_strategy"] == "monotone"
    assert CollocationOptions(formulation="hard").ipopt_options()["mu_strategy"] == "adaptive"
    forced = CollocationOptions(formulation="paper", mu_strategy="adaptive")
    assert forced.ipopt_options()["mu_strategy"] == "adaptive"
    with pytest.raises(CollocationOptionsError, match="mu_strategy = 'fast'"):
        CollocationOptions(mu_strategy="fast")
    res = run(paper_problem("table1"), CollocationOptions(formulation="paper", N=20))
    assert res.stats["mu_strategy"] == "monotone"
    raw = CollocationOptions(formulation="paper", N=20, ipopt={"mu_strategy": "adaptive"})
    assert run(paper_problem("table1"), raw).stats["mu_strategy"] == "adaptive"


def test_mumps_analysis_amd_reaches_the_same_table1_optimum_as_ipopts_default():
    """'amd' (AMD ordering, no MC64 permutation) only changes how MUMPS orders the KKT
    matrix, so Table I hard HS N = 100 ends at the same optimum as under IPOPT's default
    analysis; the stats say which analysis ran, and SPRAL gets no MUMPS options."""
    with pytest.raises(CollocationOptionsError, match="mumps_analysis = 'metis'"):
        CollocationOptions(mumps_analysis="metis")
    assert "mumps_pivot_order" not in CollocationOptions(linear_solver="spral").ipopt_options()
    p = paper_problem("table1")
    amd = run(p, CollocationOptions(N=100))
    default = run(p, CollocationOptions(N=100, mumps_analysis="ipopt"))
    assert amd.success and default.success
    assert (amd.stats["mumps_pivot_order"], amd.stats["mumps_permuting_scaling"]) == (0, 0)
    assert (default.stats["mumps_pivot_order"], default.stats["mumps_permuting_scaling"]) == (7, 7)
    assert amd.stats["objective"] == pytest.approx(default.stats["objective"], rel=1e-6)
    assert np.max(np.abs(amd.solution.Q - default.solution.Q)) < 1e-3 * np.max(
        np.abs(default.solution.Q))


@pytest.mark.parametrize(("kw", "pattern"), [
    ({"linear_solver": "ma27"}, r"linear_solver = 'ma27'; allowed: \('mumps', 'spral'\)"),
    ({"ipopt": {"linear_solver": "ma97"}}, r"ipopt\['linear_solver'\] = 'ma97'"),
    ({"ipopt": 3}, r"ipopt = 3; need a dict"),
])
def test_only_the_linear_solvers_this_ipopt_carries_are_accepted(kw, pattern):
    """The HSL solvers need a library CasADi's IPOPT does not have here: 'ma27' and
    'ma57' stop with Invalid_Option, and 'ma97' crashed the process (measured
    2026-12-15), so they are refused before any solve."""
    with pytest.raises(CollocationOptionsError, match=pattern):
        CollocationOptions(**kw)


@pytest.mark.parametrize(("raw", "reason"), [
    ({"bogus_option": 1}, "No such IPOPT option: bogus_option"),
    ({"tol": "abc"}, "type mismatch"),
    ({"nlp_scaling_method": "no-such-method"}, "Invalid options were detected by Ipopt"),
])
def test_raw_ipopt_options_are_checked_by_ipopt_when_the_options_are_made(raw, reason):
    with pytest.raises(CollocationOptionsError, match=r"CollocationOptions\.ipopt = .*" + reason):
        CollocationOptions(ipopt=raw)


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
            assert res[n].stats["blas_threads"] == n  # recorded with the result
    assert res[1].stats["iterations"] == res[2].stats["iterations"]
    assert res[1].stats["objective"] == pytest.approx(res[2].stats["objective"], rel=1e-10)


def test_blas_threads_reach_the_openblas_copy_that_mumps_calls():
    """casadi's wheel ships its OpenBLAS as separate files (``.so``, ``.so.0``, ``.so.0.3``)
    and MUMPS calls the copy of its soname. With IPOPT loaded before the option is first
    applied (here by the neutral guess's small IPOPT solve), the option must
    set that copy's thread count and must not map a second, unused copy. In a fresh
    process, because a process that applied the option earlier has settled which copy
    MUMPS uses."""
    import json
    import subprocess
    import sys

    script = """
import ctypes, json
from gaitbench.methods.collocation import CollocationOptions, run
from gaitbench.methods.collocation.blas import mapped_copies
from gaitbench.problems import Problem, paper_problem
problem = Problem(paper_problem("table1").scenario)
problem.initial_guess(3)  # the guess's small NLP loads IPOPT, and MUMPS's OpenBLAS
before, seen = mapped_copies(), []
for n in (2, 1):
    ok = run(problem, CollocationOptions(formulation="paper", N=20, blas_threads=n)).success
    seen.append([n, ok, mapped_copies(),
                 [ctypes.CDLL(p).openblas_get_num_threads() for p in mapped_copies()]])
print(json.dumps([before, seen]))
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    before, seen = json.loads(out.stdout.strip().splitlines()[-1])
    if not before:
        pytest.skip("no casadi OpenBLAS mapped here (another BLAS, or no /proc/self/maps)")
    for n, ok, copies, threads in seen:
        assert ok
        assert copies == before  # no second copy mapped
        assert threads == [n] * len(before)


def test_failure_is_a_result_with_ipopt_status():
    res = run(paper_problem("table1"), CollocationOptions(formulation="paper", N=20, max_iter=2))
    assert not res.success
    assert res.status == "Maximum_Iterations_Exceeded"
    assert len(res.history) == 3


def test_paper_formulation_converges_under_mesh_refinement():
    """N = 50, 100, 200 of 'paper' Hermite-Simpson, each mesh started from the coarser one's
    solution. On Table I the cold solve lands on an optimum where no penalised constraint
    is active (the hard problem's), so J_r is smooth there and its successive changes
    shrink at the scheme's order 4: measured 2026-12-15 (mu_strategy 'monotone', the
    'paper' default) 0.05282497, 0.05282503, 0.05282503 (changes 5.8e-8, 3.6e-9: ratio 16).
    Where the penalty is active the changes need not shrink from N = 50: with 'adaptive'
    the cold solve stopped at a higher optimum with a 0.4 mm clearance violation
    (J_r 0.0583710, 0.0583708, 0.0583713: changes 2.3e-7 then 4.8e-7)."""
    problem = paper_problem("table1")
    J, previous = [], None
    for N in (50, 100, 200):
        previous = run(problem, CollocationOptions(formulation="paper", N=N), previous)
        assert previous.success, previous.status
        J.append(previous.stats["objective"])
    verdict = evaluate(problem, previous.solution)
    assert verdict.cost_penalized - verdict.cost < 1e-9 * verdict.cost   # no penalty active
    ratio = abs(J[1] - J[0]) / abs(J[2] - J[1])
    assert 2 ** 3 < ratio < 2 ** 5


@pytest.mark.parametrize("scheme, order", [("trapezoidal", 2), ("hermite-simpson", 4)])
def test_hard_formulation_converges_under_mesh_refinement(scheme, order):
    """The issue's N = 50, 100, 200 for 'hard', each mesh started from the coarser one's
    solution (its multipliers carried over, so the walk stays on one local optimum), the
    first from the default start. The successive changes of J shrink, by about 2^order
    per halving of h for a scheme of that order: measured (O at the stance toe, clearing
    guess) trapezoidal 0.0528782, 0.0528387, 0.0528285 (changes 3.95e-5, 1.02e-5: ratio
    3.9), Hermite-Simpson 0.05282503, 0.05282509, 0.05282509 (5.8e-8, 3.6e-9: ratio 16).
    From the straight guess the default chain lay on another optimum whose changes did
    not shrink (Hermite-Simpson 1.5e-6 then 1.6e-5)."""
    problem = paper_problem("table1")
    J, previous = [], None
    for N in (50, 100, 200):
        previous = run(problem, CollocationOptions(formulation="hard", scheme=scheme, N=N),
                       previous)
        assert previous.success, previous.status
        J.append(previous.stats["objective"])
    ratio = abs(J[1] - J[0]) / abs(J[2] - J[1])
    assert 2 ** (order - 1) < ratio < 2 ** (order + 1)


def test_multipliers_carried_to_a_finer_mesh_are_the_costate():
    """mesh_transfer: the defect multipliers of Hermite-Simpson's Simpson row estimate the
    costate w, which does not depend on h, so those carried from N = 100 to N = 200 match
    the N = 200 solution's own (same local optimum) to 1 % of their largest value (measured
    0.5 %); the Hermite row scales with h (0.8 %). Earlier reading of O: on the stance-toe
    Table I the N = 200 solve from N = 100 moves to another optimum (J 0.0757 -> 0.0774)."""
    from gaitbench.methods.collocation import mesh_transfer, transcription

    problem = earlier_reading("table1")
    fine = CollocationOptions(formulation="hard", N=200, cold_direct_first=False)
    coarse = run(problem, CollocationOptions(formulation="hard", N=100,
                                             cold_direct_first=False))
    refined = run(problem, fine, coarse)
    assert refined.success and refined.stats["start"] == "mesh transfer (primal + dual)"
    assert refined.stats["objective"] == pytest.approx(coarse.stats["objective"], rel=1e-6)
    tr, _ = transcription(problem, fine)
    lam_x, lam_g = mesh_transfer.transfer(coarse.solution.torque, tr)
    carried = tr.layout.defect_multipliers(lam_g)
    own = tr.layout.defect_multipliers(refined.solution.torque.lam_g)
    for row, tol in ((0, 1e-2), (1, 2e-2)):
        scale = np.abs(own[row]).max()
        assert np.abs(carried[row] - own[row]).max() < tol * scale


def test_refining_the_mesh_with_multipliers_stays_on_the_optimum_and_is_cheaper():
    """Hard Hermite-Simpson table1 from N = 50 to N = 100: started with the carried
    multipliers IPOPT needs 12 iterations and stays near the N = 50 solution (joint angles
    within 0.009 rad; J 0.07307 -> 0.07421); from the re-sampled trajectory alone (the
    homotopy route) it needs 82 and moves further (0.021 rad, J = 0.07300). Earlier
    reading of O (on the stance-toe Table I: 14 against 23 iterations)."""
    from gaitbench.methods.collocation.method import homotopy

    problem = earlier_reading("table1")
    coarse = run(problem, CollocationOptions(formulation="hard", N=50,
                                             cold_direct_first=False))
    fine = CollocationOptions(formulation="hard", N=100, cold_direct_first=False)
    carried = run(problem, fine, coarse)
    primal = homotopy(problem, fine, coarse)
    assert carried.success and primal.success
    assert carried.stats["start"] == "mesh transfer (primal + dual)"
    assert 2 * carried.stats["iterations"] < primal.stats["iterations"]

    def joint_distance(res):
        """Largest |q - q_coarse| (rad) on the fine points."""
        sol, ref = res.solution, coarse.solution
        return max(np.abs(np.interp(sol.t, ref.t, ref.x[:, i]) - sol.x[:, i]).max()
                   for i in range(problem.n))

    assert joint_distance(carried) < joint_distance(primal)  # measured 0.009 vs 0.021


def test_a_failed_carried_start_is_retried_without_and_both_attempts_are_counted():
    problem = paper_problem("table1")
    coarse = run(problem, CollocationOptions(formulation="paper", N=50))
    res = run(problem, CollocationOptions(formulation="paper", N=100, max_iter=1), coarse)
    assert not res.success
    assert res.stats["first_attempt"] == (
        "mesh transfer (primal + dual) Maximum_Iterations_Exceeded 1 it")
    assert res.stats["start"] == "primal from guess"
    assert res.stats["iterations"] == 2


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
    "table4_swing_ankle": "measured (O at the stance toe, 2026-12-15): with Q_max = 150 N m "
    "the contact homotopy N >= -s W stops at s = 0.032 (IPOPT Infeasible_Problem_Detected; "
    "3478 iterations with the direct attempt from the straight guess, 3712 from the "
    "clearing one, commit 3e040c7); with every Q_max = 300 N m it converges "
    "on its mesh (E = 1428 J, not fine-grid feasible), at 200 N m it stops at s = 0.009, "
    "and with both q1 ends shifted by -1 ... +1 deg it fails too (docs/results.md); under "
    "the earlier reading of "
    "O it stopped at s = 0.075 and solved only with a wider box or q1 shifted by -1 deg "
    "(tests below, contact_diagnosis.py); with the unstated toe-off swing-ankle angle "
    "q6^i = +10 deg instead of 0 it solves (E = 49.7 J), and walked from there towards 0 "
    "the cost rises 25-fold by 1.75 deg and the walk stops (contact_diagnosis groups q6, "
    "q6walk); with the ankle locked at 0 (4-dof, the same end states) it fails too; the "
    "paper formulation, without the contact constraints, converges (122.4 J, the heel "
    "pulled with 430 N)",
}
"""Paper scenarios 'hard' does not solve yet (run=False: each failure costs minutes)."""


@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.xfail(run=False, reason=_HARD_FAILS[n]))
    if n in _HARD_FAILS else n
    for n in PAPER_SCENARIOS
])
def test_hard_hermite_simpson_meets_every_constraint(name):
    """Issue 3: hard, Hermite-Simpson, N = 100, default start (the hard problem from the
    neutral guess, then on failure the paper formulation and the contact homotopy
    N >= -s W, s -> 0)."""
    from gaitbench.methods import solve

    res = solve(paper_problem(name), "collocation", CollocationOptions(N=100))
    assert res.success, res.message
    assert res.evaluation.max_violation_mesh <= 1e-6
    assert res.evaluation.dyn_consistency <= 1e-3


@pytest.mark.parametrize("name", PAPER_SCENARIOS)
def test_paper_formulation_converges_on_every_scenario(name):
    """The 'paper' formulation (eqs. 31-32, the PMP method's problem), Hermite-Simpson,
    N = 100, default options: IPOPT converges and its motion meets the end conditions
    and the torque box (the only hard constraints of that problem). Table IV converged
    only once 'paper' ran with mu_strategy 'monotone' (279 iterations; 'adaptive' stopped
    at the 1000-iteration limit, 1190 needed); its stance foot then pulls on the ground,
    as Table V's and the obstacle's do in this formulation (docs/results.md)."""
    from gaitbench.methods import solve

    res = solve(paper_problem(name), "collocation", CollocationOptions(formulation="paper"))
    assert res.success, res.message
    mesh = res.evaluation.violations_mesh
    assert mesh["end_state"] <= 1e-6
    assert mesh["torque_box"] <= 1e-6


def test_hard_table4_converges_on_its_mesh_once_the_torque_box_is_wider():
    """Under the earlier reading of O (the ground point under the stance ankle; the
    figures of docs/results_stance_ankle.md): with every |Q_i| allowed 300 N m the
    hard problem converges and meets N_A, N_B >= 0 and every other constraint at its
    nodes (the issue's mesh test), so the failure at 150 N m is the box's, not the
    transcription's. This solution is not a feasible motion on the evaluator's fine grid
    (N_A -12.7 N between nodes: its torques switch at the box and the quadratic torque
    interpolant overshoots; docs/results_stance_ankle.md); the q1 variant of the next
    test is."""
    import dataclasses

    from gaitbench.methods import solve
    from gaitbench.methods.collocation.contact_diagnosis import scenario
    from gaitbench.problems import Problem

    base = scenario("table4_swing_ankle")
    wide = Problem(dataclasses.replace(base, torque_max=(300.0,) * 6))
    res = solve(wide, "collocation", CollocationOptions(N=100))
    assert res.success, res.message
    assert res.evaluation.max_violation_mesh <= 1e-6
    assert res.evaluation.dyn_consistency <= 1e-3
    assert np.abs(res.solution.Q).max() > 150.0  # the wider box is used, not idle


def test_hard_table4_is_feasible_at_150_Nm_with_q1_one_degree_earlier():
    """Under the earlier reading of O, as the test above (contact_diagnosis.py): at 150 N m the
    hard problem fails with q1 at both ends placed by the equal-reach rule, but solves
    with both q1 ends shifted by -1 deg (a diagnosis; the scenario is not changed). The
    swing leg is 5 / 18 mm short of straight at the ends there, 13 / 13 mm under the rule."""
    from gaitbench.methods import solve
    from gaitbench.methods.collocation.contact_diagnosis import scenario, shifted
    from gaitbench.problems import Problem
    from gaitbench.problems.evaluator import infeasibilities

    moved = Problem(shifted(scenario("table4_swing_ankle"), -1.0))
    res = solve(moved, "collocation", CollocationOptions(N=100))
    assert res.success, res.message
    assert res.evaluation.max_violation_mesh <= 1e-6
    # and a feasible motion on the fine grid too (E = 143.9 J measured)
    assert infeasibilities(res.evaluation.violations, res.evaluation.dyn_consistency) == []
    assert res.evaluation.dyn_consistency <= 1e-3
    assert np.abs(res.solution.Q).max() <= 150.0 + 1e-6


def test_history_holds_every_ipopt_solve_of_the_homotopy():
    """The 'paper' solve and the hard solve(s) after it are all in the history, numbered by
    'solve', each with IPOPT's iteration 0: rows = iterations + solves (no restoration
    phase here; IPOPT records its restoration iterations too)."""
    res = run(paper_problem("table1"), CollocationOptions(formulation="hard", N=20,
                                                          cold_direct_first=False))
    assert res.success
    solves = res.stats["homotopy"].split("; ")
    assert solves[0].startswith("paper ")
    numbers = [int(h["solve"]) for h in res.history]
    assert sorted(set(numbers)) == list(range(len(solves)))
    assert numbers == sorted(numbers)
    assert len(res.history) == res.stats["iterations"] + len(solves)
    assert [h["iter"] for h in res.history] == list(range(len(res.history)))


def test_a_failed_warm_attempt_is_not_solved_again_as_the_homotopys_direct_step():
    """From a solution on the same NLP the first attempt is the warm direct solve; when it
    fails, the homotopy's direct step would be the same IPOPT call from the same point, so
    it is logged as not repeated, and every iteration counted is one of a logged solve."""
    from dataclasses import replace

    p = paper_problem("table1")
    opts = CollocationOptions(N=20, max_iter=2)  # the options are part of the NLP's key
    unfinished = run(p, opts)  # stopped at max_iter, but on this NLP
    near = Problem(replace(p.scenario, step_length=p.scenario.step_length + 0.02))
    res = run(near, opts, unfinished)
    assert not res.success
    log = res.stats["homotopy"].split("; ")
    assert log[0] == "warm (primal + dual) Maximum_Iterations_Exceeded 2 it"
    assert log[1] == "direct = the first attempt, not repeated"
    logged = [int(entry.split()[-2]) for entry in log if entry.endswith(" it")]
    assert res.stats["iterations"] == sum(logged)
    assert len(res.history) == res.stats["iterations"] + len(logged)
    assert res.stats["homotopy_s_reached"] == float("inf")  # no step of the walk solved,
    assert "the homotopy solved no step" in res.message  # said in words, not 's = inf'
    assert "s = inf" not in res.message


def test_walks_in_step_length_and_obstacle_height_reuse_each_solution():
    """Each step of a walk starts from the last solution: on the same NLP (step length) a
    warm re-solve, on the NLP of another obstacle height with the multipliers carried
    over. Measured (hard, N = 50): step 0.49, 0.50, 0.51 m in 40, 20, 9 iterations;
    obstacle 0.1 down to 0.02 m in 77, 16, 14, 14, 17."""
    from gaitbench.methods.collocation import obstacle_height_walk, step_length_walk

    opts = CollocationOptions(formulation="hard", N=50)
    steps = step_length_walk(paper_problem("table1"), [0.49, 0.50, 0.51], opts)
    assert all(r.success for r in steps)
    assert [r.stats["start"] for r in steps[1:]] == ["warm (primal + dual)"] * 2
    heights = obstacle_height_walk(paper_problem("obstacle"), [0.1, 0.08, 0.06, 0.04, 0.02],
                                   opts)
    assert all(r.success for r in heights), [r.status for r in heights]
    assert [r.stats["start"] for r in heights[1:]] == ["mesh transfer (primal + dual)"] * 4
    assert max(r.stats["iterations"] for r in heights[1:]) < heights[0].stats["iterations"]
    J = [r.stats["objective"] for r in heights]
    assert J == sorted(J, reverse=True)  # a lower bump costs less on this branch


@pytest.mark.parametrize(("source", "target"), [("hermite-simpson", "lgr"),
                                                ("trapezoidal", "hermite-simpson")])
def test_multipliers_are_carried_across_schemes(source, target):
    """Another scheme on the same N: the costate rows of one scheme seed those of the other
    (LGR's Radau rows, Hermite-Simpson's Simpson row). Measured (table1 hard, N = 100):
    HS -> LGR 4 IPOPT iterations against 111 cold, trapezoidal -> HS 16 against 26."""
    problem = paper_problem("table1")
    first = run(problem, CollocationOptions(formulation="hard", scheme=source))
    carried = run(problem, CollocationOptions(formulation="hard", scheme=target), first)
    cold = run(problem, CollocationOptions(formulation="hard", scheme=target,
                                           warm_start=False))
    assert first.success and carried.success and cold.success
    assert carried.stats["start"] == "mesh transfer (primal + dual)"
    assert carried.stats["iterations"] < cold.stats["iterations"]


def test_a_low_obstacle_is_reached_by_walking_down_from_a_higher_one():
    """Obstacle scenario at 2 cm, hard, trapezoidal N = 50: the homotopy fails (the paper
    solution passes the foot under the bump), so the method solves at 10 cm and walks
    down (``CollocationOptions.obstacle_walk_from``). Measured: 129, 11, 17, 13, 12
    iterations over 0.1 ... 0.02 m after 879 in the failed homotopy; E = 79.4 J. Every
    constraint holds on the fine grid (clearance 1.5e-4 m); the re-simulated heel lands
    1.06 mm off, just over DYNAMICS_TOL, which is the coarse trapezoidal mesh's accuracy,
    not the walk's. Earlier reading of O: on the stance-toe obstacle at 2 cm the walk
    fails at its first height, 0.1 m, on this coarse trapezoidal mesh."""
    import dataclasses

    from gaitbench.methods import solve
    from gaitbench.problems.evaluator import infeasibilities

    base = earlier_reading("obstacle")
    low = base.with_scenario(dataclasses.replace(base.scenario, obstacle_height=0.02))
    opts = CollocationOptions(N=50, scheme="trapezoidal", cold_direct_first=False)
    res = solve(low, "collocation", opts)
    assert res.success, res.message
    steps = res.stats["obstacle_walk"].split("; ")
    assert [s.split()[0] for s in steps] == ["h=0.1", "h=0.08", "h=0.06", "h=0.04", "h=0.02"]
    assert all("Solve_Succeeded" in s for s in steps)
    failed = infeasibilities(res.evaluation.violations, res.evaluation.dyn_consistency)
    assert [name for name, _, _ in failed] in ([], ["dyn_consistency"])
    solves = [int(h["solve"]) for h in res.history]  # every solve of the run, in order
    assert solves == sorted(solves) and set(solves) == set(range(solves[-1] + 1))
    assert len(res.history) >= res.stats["iterations"] + len(set(solves))
    off = solve(low, "collocation", dataclasses.replace(opts, obstacle_walk_from=0.0))
    assert not off.success and "obstacle_walk" not in off.stats
