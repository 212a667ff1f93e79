"""SCP (SCvx) method: the subproblem is the linearisation, the trust region works, and the
iteration reaches a known optimum."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from gaitbench.methods.scp.method import starting_point, subproblem
from gaitbench.methods.scp.ocp import ConvexifiableOCP, Mesh
from gaitbench.methods.scp.options import SCPOptions
from gaitbench.methods.scp.scvx import BINDING, merit, scvx, trust_update
from gaitbench.methods.scp.subproblem import Subproblem
from gaitbench.problems import paper_problem


def _double_integrator() -> ConvexifiableOCP:
    """x'' = u on [0, 1], (0, 0) -> (1, 0), min int u^2: u* = 6 - 12 t, J* = 12."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    f = ca.Function("f", [x, u], [ca.vertcat(x[1], u)])
    return ConvexifiableOCP("double_integrator", f, None, np.array([2.0]), np.array([100.0]),
                            np.zeros(2), np.array([1.0, 0.0]), 1.0)


def _pendulum() -> ConvexifiableOCP:
    """theta'' = u - sin(theta), swing-up (0, 0) -> (pi, 0) in tau = 3."""
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    f = ca.Function("f", [x, u], [ca.vertcat(x[1], u - ca.sin(x[0]))])
    return ConvexifiableOCP("pendulum", f, None, np.array([1.0]), np.array([3.0]),
                            np.zeros(2), np.array([np.pi, 0.0]), 3.0)


def _discrete_optimum(mesh: Mesh) -> tuple[np.ndarray, float]:
    """The exact optimum of the transcribed (linear-quadratic) double integrator by its KKT
    system, independent of cvxpy: z = (x_0..x_N, u_0..u_N)."""
    K, h, N = mesh.K, mesh.h, mesh.N
    nz = 3 * K
    P = np.zeros((nz, nz))
    P[2 * K:, 2 * K:] = np.diag(mesh.weights * mesh.ocp.R[0])
    rows, rhs = [], []
    for k in range(N):  # trapezoidal defects of x1' = x2, x2' = u
        r = np.zeros(nz)
        r[2 * (k + 1)], r[2 * k], r[2 * k + 1], r[2 * k + 3] = 1, -1, -h / 2, -h / 2
        rows.append(r)
        rhs.append(0.0)
        r = np.zeros(nz)
        r[2 * (k + 1) + 1], r[2 * k + 1], r[2 * K + k], r[2 * K + k + 1] = 1, -1, -h / 2, -h / 2
        rows.append(r)
        rhs.append(0.0)
    for i, (node, val) in enumerate([(0, 0.0), (0, 0.0), (N, 1.0), (N, 0.0)]):
        r = np.zeros(nz)
        r[2 * node + i % 2] = 1.0
        rows.append(r)
        rhs.append(val)
    A, b = np.array(rows), np.array(rhs)
    kkt = np.block([[P, A.T], [A, np.zeros((len(b), len(b)))]])
    z = np.linalg.solve(kkt, np.concatenate([np.zeros(nz), b]))[:nz]
    U = z[2 * K:]
    return U, mesh.cost(U[:, None])


def _linear(sub, X, U):
    """The subproblem's linearised defects and constraints at the trajectory (X, U)."""
    sub.X.value, sub.U.value = X, U
    return sub.defect.value.copy(), sub.glin.value.copy()


def test_subproblem_is_the_linearisation_of_defects_and_constraints():
    """c + A x + B u fed to the subproblem equals the defects and g at the reference and
    their central finite-difference derivative along a random direction (table1)."""
    problem = paper_problem("table1")
    N = 4
    sub = subproblem(problem, N)
    assert sub.problem.is_dpp()
    mesh = sub.mesh
    X, U, _ = starting_point(problem, N, None)
    rng = np.random.default_rng(0)
    X = X + 0.05 * rng.standard_normal(X.shape)
    U = U + 0.05 * rng.standard_normal(U.shape)
    dX, dU = rng.standard_normal(X.shape), rng.standard_normal(U.shape)
    sub.set_reference(X, U, eta=1.0, lam=1.0)

    d0, g0 = _linear(sub, X, U)
    np.testing.assert_allclose(d0, mesh.defects(X, U), atol=1e-12)
    np.testing.assert_allclose(g0, mesh.constraints(X, U), atol=1e-12)
    d1, g1 = _linear(sub, X + dX, U + dU)
    eps = 1e-6
    fd_d = (mesh.defects(X + eps * dX, U + eps * dU)
            - mesh.defects(X - eps * dX, U - eps * dU)) / (2 * eps)
    fd_g = (mesh.constraints(X + eps * dX, U + eps * dU)
            - mesh.constraints(X - eps * dX, U - eps * dU)) / (2 * eps)
    np.testing.assert_allclose(d1 - d0, fd_d, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(g1 - g0, fd_g, rtol=1e-6, atol=1e-6)


def test_second_order_correction_reexpands_about_the_trial_point():
    """Subproblem.set_correction: the linearised defects and constraints equal the
    nonlinear ones at the trial point (Xp, Up), and their derivative is still the
    reference's Jacobian (table1, N = 4)."""
    problem = paper_problem("table1")
    sub = subproblem(problem, 4)
    mesh = sub.mesh
    X, U, _ = starting_point(problem, 4, None)
    rng = np.random.default_rng(2)
    Xp = X + 0.05 * rng.standard_normal(X.shape)
    Up = U + 0.05 * rng.standard_normal(U.shape)
    dX, dU = rng.standard_normal(X.shape), rng.standard_normal(U.shape)
    sub.set_reference(X, U, eta=1.0, lam=1.0)

    def slope():
        (d0, g0), (d1, g1) = _linear(sub, X, U), _linear(sub, X + dX, U + dU)
        return d1 - d0, g1 - g0

    before = slope()
    # what the correction is for: the reference's linearisation misses the defects at
    # the trial point by its curvature
    assert np.abs(_linear(sub, Xp, Up)[0] - mesh.defects(Xp, Up)).max() > 1e-5
    sub.set_correction(Xp, Up)
    d, g = _linear(sub, Xp, Up)
    np.testing.assert_allclose(d, mesh.defects(Xp, Up), atol=1e-12)
    np.testing.assert_allclose(g, mesh.constraints(Xp, Up), atol=1e-12)
    for old, new in zip(before, slope(), strict=True):
        np.testing.assert_allclose(new, old, atol=1e-12)


def test_second_order_correction_reaches_the_same_optimum_in_fewer_iterations():
    """SCPOptions.second_order_correction on table1, N = 20 (Clarabel), from the straight
    interpolation of the end postures: the run converges to the optimum the plain
    iteration reaches, a corrected step is judged by its trial's predicted decrease, and
    fewer SCP iterations are needed (measured 42 against 60; 55 against 80 under the
    earlier stance-ankle reading of O). From the default clearing guess
    (``problems/guess.py``) no correction is taken on this problem: 88 iterations both."""
    from gaitbench.methods import solve
    from gaitbench.problems import Problem

    problem = Problem(paper_problem("table1").scenario, guess="straight")
    plain = solve(problem, "scp", SCPOptions(N=20))
    soc = solve(problem, "scp", SCPOptions(N=20, second_order_correction=True))
    assert plain.success and soc.success, (plain.message, soc.message)
    assert soc.stats["objective"] == pytest.approx(plain.stats["objective"], rel=1e-4)
    assert plain.stats["corrections"] == 0 < soc.stats["corrections_used"]
    corrected = [h for h in soc.history if h["correction"]]
    assert len(corrected) == soc.stats["corrections_used"]
    for h in corrected:
        predicted = h["J_ref"] - h["predicted"]
        assert h["ratio"] == pytest.approx((h["J_ref"] - h["J_new"]) / predicted)
    assert soc.stats["iterations"] < plain.stats["iterations"]


def test_model_is_exact_at_the_reference_and_an_exact_answer_never_predicts_a_rise():
    """scvx docstring: L(z_r) = J(z_r), so z_r with V = d(z_r), S = g+(z_r) is feasible for
    the subproblem and an exact (Clarabel) answer has dL = J(z_r) - L(z*) >= 0 at every
    radius (an OSQP answer can break this, docs/scp_osqp.md). table1, N = 4, a reference
    off the dynamics and the constraints."""
    problem = paper_problem("table1")
    sub = subproblem(problem, 4)
    mesh, opt = sub.mesh, SCPOptions()
    X, U, _ = starting_point(problem, 4, None)
    rng = np.random.default_rng(1)
    X = X + 0.05 * rng.standard_normal(X.shape)
    U = np.clip(U + 0.05 * rng.standard_normal(U.shape), -1.0, 1.0)
    X[0], X[-1] = mesh.ocp.x_start, mesh.ocp.x_end
    lam, mu_v = 10.0, opt.virtual_quadratic
    J, worst = merit(mesh, X, U, lam, mu_v)
    assert worst > 1e-3  # the reference is infeasible: the penalty terms count
    sub.set_reference(X, U, eta=0.1, lam=lam, mu=opt.prox_weight, mu_v=mu_v)
    sub.X.value, sub.U.value = X, U
    l1, l2 = sub.violations()
    assert mesh.cost(U) + lam * l1 + 0.5 * mu_v * l2 == pytest.approx(J, rel=1e-12)
    for eta in (1e-3, 1e-2, 0.1, 0.5):
        sub.set_reference(X, U, eta=eta, lam=lam, mu=opt.prox_weight, mu_v=mu_v)
        qp = sub.solve(dict(opt.clarabel), "CLARABEL")
        assert qp.status == "optimal"
        assert J - qp.predicted >= -1e-9 * (1.0 + abs(J))
        assert J - qp.predicted > 1e-6  # and it does predict a fall here


@pytest.mark.parametrize(("rho", "accept", "factor"),
                         [(-1.0, False, 0.5), (0.05, True, 0.5), (0.3, True, 1.0),
                          (0.9, True, 2.0)])
def test_trust_region_rule(rho, accept, factor):
    """The SCvx update of the scvx docstring with rho0 = 0, rho1 = 0.1, rho2 = 0.5."""
    opt = SCPOptions()
    assert trust_update(rho, 0.5, opt) == (accept, 0.5 * factor)


@pytest.mark.parametrize("solver", ["CLARABEL", "OSQP"])
def test_rejected_step_is_not_taken(solver):
    """On the pendulum swing-up from rest with a large trust region, the first linearisation
    (sin theta ~ theta) is poor: its full step earns well under half the predicted decrease,
    so with rho0 = 0.2 it is rejected; rejected steps leave the reference and shrink the
    radius. Plain L1 penalty (virtual_quadratic 0): with the default 10 the quadratic part
    of the merit is modelled exactly and the first ratio is 0.62 instead of 0.11."""
    mesh = Mesh(_pendulum(), 20)
    opt = SCPOptions(N=20, trust_radius=4.0, trust_max=8.0, max_iter=40, rho0=0.2, rho1=0.25,
                     rho2=0.7, solver=solver, virtual_quadratic=0.0)
    out = scvx(Subproblem(mesh), np.zeros((21, 2)), np.zeros((21, 1)), opt)
    hist = out.history
    rejected = [i for i, h in enumerate(hist[:-1]) if not h["accepted"]]
    assert rejected, "this start is expected to produce at least one rejected step"
    for i in rejected:
        assert hist[i + 1]["J_ref"] == hist[i]["J_ref"]
        assert hist[i + 1]["trust_radius"] == pytest.approx(hist[i]["trust_radius"] / 2)
        assert hist[i]["ratio"] < opt.rho0
    assert out.converged, out.message
    # The returned trajectory is the last accepted one and satisfies the dynamics.
    assert np.abs(mesh.defects(out.X, out.U)).max() <= opt.feas_tol


def test_a_stop_at_a_small_binding_trust_radius_is_confirmed_at_the_initial_radius():
    """A small trust radius makes every predicted decrease small, so a stopping test met
    with the step at the box is re-checked from the same reference at ``trust_radius``
    (scvx docstring), and only once per decrease of J at one lambda. The pendulum from rest with
    settings that force it: the first full step earns 0.62 of its prediction and rho0 =
    0.65 rejects it, trust_shrink = 1e4 takes the radius to 4e-4, and at decrease_tol 1e-3
    the step there (at the box, predicted 0.017 of J = 81) meets the decrease test."""
    mesh = Mesh(_pendulum(), 20)
    opt = SCPOptions(N=20, trust_radius=4.0, trust_max=8.0, max_iter=40, rho0=0.65,
                     rho1=0.7, rho2=0.97, trust_shrink=1e4, trust_min=1e-12,
                     decrease_tol=1e-3)
    hist = scvx(Subproblem(mesh), np.zeros((21, 2)), np.zeros((21, 1)), opt).history
    small = [h["J_ref"] - h["predicted"] <= opt.decrease_tol * (1 + abs(h["J_ref"]))
             for h in hist]
    binding = [h["step"] >= BINDING * h["trust_radius"] for h in hist]
    first = next(i for i, h in enumerate(hist)
                 if small[i] and binding[i] and h["trust_radius"] < opt.trust_radius)
    confirm = hist[first + 1]
    assert confirm["confirmation"] and confirm["trust_radius"] == opt.trust_radius
    assert confirm["J_ref"] == hist[first]["J_new"]  # the same (accepted) reference
    tol = opt.decrease_tol * (1 + abs(confirm["J_ref"]))
    assert confirm["J_ref"] - confirm["predicted"] > 10 * tol  # much more than at 4e-4
    # met again at lambda = 10 with J not fallen by tol since: not re-checked
    lam10 = [i for i, h in enumerate(hist) if h["penalty_weight"] == opt.penalty_weight]
    met = [i for i in lam10 if small[i] and binding[i] and i != first]
    assert met and all(hist[i]["J_ref"] > confirm["J_ref"] - tol for i in met)
    assert [i for i in lam10 if hist[i]["confirmation"]] == [first + 1]


@pytest.mark.parametrize("solver", ["CLARABEL", "OSQP"])
def test_double_integrator_reaches_the_known_optimum(solver):
    """SCP returns the exact optimum of the transcribed problem (KKT solve), and that
    optimum tends to the analytic J* = 12, u* = 6 - 12 t as the mesh is refined. The
    stopping test is tightened to 1e-10 (default 1e-6 stops within ~1e-5 of J) and the
    proximal term is off (it damps steps, so the step test stops ~1e-4 short in u): the
    comparison is of plain SCvx with the exact optimum."""
    ocp = _double_integrator()
    errors = []
    for N in (10, 20):
        mesh = Mesh(ocp, N)
        opt = SCPOptions(N=N, trust_radius=4.0, trust_max=64.0, solver=solver,
                         osqp={"max_iter": 200000}, osqp_eps_max=1e-7,
                         feas_tol=1e-6, decrease_tol=1e-10, prox_weight=0.0)
        out = scvx(Subproblem(mesh), np.zeros((N + 1, 2)), np.zeros((N + 1, 1)), opt)
        assert out.converged, out.message
        U_kkt, J_kkt = _discrete_optimum(mesh)
        np.testing.assert_allclose(out.U[:, 0], U_kkt, atol=1e-4)
        assert mesh.cost(out.U) == pytest.approx(J_kkt, rel=1e-6)
        errors.append(abs(J_kkt - 12.0))
        t = np.linspace(0.0, 1.0, N + 1)
        assert np.abs(U_kkt - (6 - 12 * t)).max() < 6 * mesh.h
    assert errors[1] < 0.6 * errors[0]


@pytest.mark.parametrize("solver", ["CLARABEL", "OSQP"])
def test_table1_converges_to_the_ipopt_optimum_of_the_same_mesh(solver):
    """Hard Table I on 20 intervals: SCP converges with every constraint imposed at every
    node, the evaluator finds no mesh violation, and the cost is IPOPT's on the same NLP
    from the same start: the issue asks for 1 %; the test holds it to 1e-4, since SCP stops
    once its predicted decrease is below decrease_tol (1 + |J|), about 2e-5 of this J.
    Measured from the default clearing guess (``problems/guess.py``), 2026-12-21: 0.0531396
    against IPOPT's 0.0531391, 9.2e-6 above it with either QP solver (SCP 88 iterations,
    IPOPT 18). From the straight
    interpolation SCP stopped at another local optimum, 2.4 % above IPOPT's (0.06287
    against 0.06137); under the earlier stance-ankle reading of O the straight start gave
    0.08197 both, and the clearing one sends IPOPT to 0.835 (365 iterations) while SCP
    reaches 0.0348."""
    from gaitbench.methods import solve
    from gaitbench.methods.scp.reference import ipopt_reference

    problem = paper_problem("table1")
    N = 20
    res = solve(problem, "scp", SCPOptions(N=N, solver=solver))
    assert res.success, res.message
    assert res.evaluation.max_violation_mesh < 1e-6
    X0, U0, _ = starting_point(problem, N, None)
    ref = ipopt_reference(subproblem(problem, N).mesh, X0, U0)
    assert ref.success, ref.status
    assert res.stats["objective"] == pytest.approx(ref.cost, rel=1e-4)


def test_osqp_is_set_up_once_and_sees_every_bound_change():
    """Re-solves reuse cvxpy's cached OSQP object (no second set-up), a change of the
    trust radius alone (only the bounds u change) reaches OSQP, and a re-solve of
    unchanged data returns the same answer."""
    mesh = Mesh(_double_integrator(), 10)
    sub = Subproblem(mesh)
    X, U = np.zeros((11, 2)), np.zeros((11, 1))
    X[:, 0] = np.linspace(0.0, 1.0, 11)  # meets both end states
    settings = {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iter": 200000, "polishing": True}
    sub.set_reference(X, U, eta=0.2, lam=1e3)
    first = sub.solve(settings, "OSQP")
    osqp_object = sub.problem._solver_cache["OSQP"][0]
    sub.set_reference(X, U, eta=8.0, lam=1e3)
    wide = sub.solve(settings, "OSQP")
    assert sub.problem._solver_cache["OSQP"][0] is osqp_object
    assert not sub.problem.solver_stats.setup_time
    # eta = 0.2 binds (the optimum has u = 6 - 12 t), eta = 8 does not: the dynamics
    # (linear here) are then met without virtual control (lambda above the multipliers).
    assert np.abs(first.U - U).max() == pytest.approx(0.2, abs=1e-6)
    assert np.abs(mesh.defects(first.X, first.U)).max() > 1e-2
    assert 1.0 < np.abs(wide.U - U).max() < 8.0 - 1e-3
    assert np.abs(mesh.defects(wide.X, wide.U)).max() < 1e-6
    again = sub.solve(settings, "OSQP")
    np.testing.assert_allclose(again.X, wide.X, atol=1e-6)


def test_table1_scp_and_ipopt_answers_are_optima_of_each_others_problem():
    """Hard Table I on 20 intervals: IPOPT on the same mesh NLP started at SCP's converged
    trajectory (primal only, ``WARM_START``) reports it first-order optimal in a few
    iterations without moving the cost, and SCP started at IPOPT's answer stays there.
    Measured: IPOPT 5 iterations, cost change -4.1e-6 (44 iterations from the neutral
    guess); SCP 3 iterations, +2.8e-6 (``bench``: -2e-6 .. -2e-5 and 5-8 IPOPT iterations
    on the five benchmarked cases). SCP stops on a predicted decrease of 1e-6 (1 + |J|),
    so its cost is a few 1e-6 above the KKT point's; 1e-5 is 2.4x the measured change
    and 1000x below the 1 % of the issue and the 6-36 % between the other local optima."""
    from gaitbench.methods import solve
    from gaitbench.methods.scp.reference import WARM_START, ipopt_reference

    problem = paper_problem("table1")
    N = 20
    opt = SCPOptions(N=N)
    res = solve(problem, "scp", opt)
    assert res.success, res.message
    mesh = subproblem(problem, N).mesh
    J_scp = res.stats["objective"]
    Xs, Us, source = starting_point(problem, N, res)
    assert source == "guess:scp"
    # the resampled start is SCP's own trajectory (the same nodes: equal up to rounding)
    assert abs(mesh.cost(Us) - J_scp) <= 8 * np.finfo(float).eps * J_scp
    at_scp = ipopt_reference(mesh, Xs, Us, WARM_START)
    assert at_scp.success, at_scp.status
    assert at_scp.infeasibility < 1e-7
    assert at_scp.stats["iterations"] <= 10
    assert abs(at_scp.cost - J_scp) < 1e-5 * J_scp
    X0, U0, _ = starting_point(problem, N, None)
    ref = ipopt_reference(mesh, X0, U0)
    assert ref.success, ref.status
    assert ref.stats["iterations"] > 3 * at_scp.stats["iterations"]
    back = scvx(subproblem(problem, N), ref.X, ref.U, opt)
    assert back.converged, back.message
    assert back.stats["iterations"] <= 10
    assert abs(back.stats["objective"] - ref.cost) < 1e-5 * ref.cost
