"""The BIP model against the paper's section 2 and elementary mechanics."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gaitbench.problems.biped import BIP
from gaitbench.problems.model import BipedModel


def random_q(rng, k):
    base = np.array([math.pi / 2, 0.2, 0.0, -math.pi, -0.5, 0.0])
    return base + rng.uniform(-0.6, 0.6, size=(k, 6))


def test_foot_triangle_gives_ankle_height_and_offsets():
    foot = BIP.foot
    assert math.hypot(foot.heel_x, foot.ankle_height) == pytest.approx(0.12, abs=1e-12)
    assert math.hypot(foot.toe_x, foot.ankle_height) == pytest.approx(0.165, abs=1e-12)
    assert foot.toe_x - foot.heel_x == pytest.approx(0.2, abs=1e-12)
    assert foot.heel_x < 0 < foot.toe_x


def test_mass_matrix_is_symmetric_positive_definite(full, rng):
    for q in random_q(rng, 50):
        M = np.array(full.mass_matrix(q))
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0


def test_closed_form_mass_matrix_equals_sum_over_links_of_jacobians(full, rng):
    """T = 1/2 sum m_i |v(G_i)|^2 + 1/2 I_Gi omega_i^2, built independently from points()."""
    qs = ca.SX.sym("q", 6)
    G = full.points(qs)[1]
    A = np.tril(np.ones((6, 6)))
    M_ref = ca.SX.zeros(6, 6)
    for i in range(6):
        J = ca.jacobian(G[:, i], qs)
        M_ref += BIP.m[i] * ca.mtimes(J.T, J)
        w = A[i : i + 1, :]
        M_ref += BIP.inertia_about_com(i) * (w.T @ w)
    ref = ca.Function("ref", [qs], [M_ref])
    for q in random_q(rng, 10):
        np.testing.assert_allclose(np.array(full.mass_matrix(q)), np.array(ref(q)), atol=1e-12)


def test_named_points_in_the_upright_posture(full):
    """Standing straight (q = pi/2, 0, 0, -pi, 0, 0) the swing foot lies on the stance foot."""
    h = BIP.foot.ankle_height
    O, G, C, D, M = (np.array(v) for v in full.points([math.pi / 2, 0, 0, -math.pi, 0, 0]))
    np.testing.assert_allclose(O[:, 0], [0, h], atol=1e-12)
    np.testing.assert_allclose(O[:, 2], [0, h + 0.81], atol=1e-12)  # hip O3 = O4
    np.testing.assert_allclose(O[:, 5], [0, h], atol=1e-12)  # swing ankle
    np.testing.assert_allclose(C.ravel(), [BIP.foot.heel_x, 0], atol=1e-12)
    np.testing.assert_allclose(D.ravel(), [BIP.foot.toe_x, 0], atol=1e-12)
    np.testing.assert_allclose(M.ravel(), [(BIP.foot.heel_x + BIP.foot.toe_x) / 2, 0], atol=1e-12)
    np.testing.assert_allclose(G[:, 5], [0.08, h - 0.004], atol=1e-12)  # O6G6 = a6 X6 + b6 Y6
    np.testing.assert_allclose(G[:, 2], [0, h + 0.81 + 0.33], atol=1e-12)  # trunk


def test_named_points_with_the_stance_shin_horizontal(full):
    """q1 = 0 lays the shin along X0: the knee O2 is r1 ahead of the ankle."""
    h = BIP.foot.ankle_height
    O = np.array(full.points([0.0, math.pi / 2, 0, 0, 0, 0])[0])
    np.testing.assert_allclose(O[:, 1], [0.4, h], atol=1e-12)
    np.testing.assert_allclose(O[:, 2], [0.4, h + 0.41], atol=1e-12)


def test_normal_forces_carry_the_whole_weight_when_standing_still(full, rng):
    """Static posture held by its gravity torques: N_A + N_B = total weight, and the centre
    of pressure is under the centre of mass of the whole biped (eqs. 27-28)."""
    g = BIP.gravity
    for q in random_q(rng, 20):
        Q1 = float(full.dV_dq(q)[0])
        NA, NB, FX = (float(v) for v in full.contact(q, np.zeros(6), np.zeros(6), Q1))
        assert pytest.approx(BIP.total_mass * g, rel=1e-12) == NA + NB
        assert pytest.approx(0.0, abs=1e-9) == FX
        G = np.array(full.points(q)[1])
        com_moment = g * (sum(BIP.m[i] * G[0, i] for i in range(6)) + BIP.m[5] * BIP.b[5])
        cop_moment = BIP.foot.heel_x * NA + BIP.foot.toe_x * NB
        assert cop_moment == pytest.approx(com_moment, rel=1e-9, abs=1e-9)


@pytest.fixture(scope="module")
def model4():
    return BipedModel((0, 2, 3, 4), {1: 0.0, 5: -0.2}, (150.0,) * 4)


def test_hamiltonian_of_a_passive_motion_is_conserved(model4):
    """Zero torque, no dissipation: H(q, p) of eq. (6) is a first integral of eq. (9)."""
    x0 = np.concatenate([[1.9, -0.3, -3.5, 0.2], [0.5, -1.0, 2.0, 0.3]])
    f = lambda t, x: np.array(model4.rhs(x, np.zeros(4))).ravel()  # noqa: E731
    sol = solve_ivp(f, (0, 0.4), x0, method="DOP853", rtol=1e-11, atol=1e-11)
    H = [float(model4.hamiltonian(x)) for x in sol.y.T]
    assert max(H) - min(H) < 1e-8 * max(1.0, abs(H[0]))


def test_inverse_dynamics_of_a_forward_simulation_returns_the_torques(model4):
    """Simulate the Hamiltonian form (eq. 10) under known torques, then the Lagrangian inverse
    dynamics (eq. 4) of the simulated motion must give those torques back."""
    def Q(t):
        return np.array([20 * np.sin(9 * t), -15 + 30 * t, 10 * np.cos(5 * t), 5.0])

    x0 = np.concatenate([[1.8, -0.2, -3.6, 0.1], [0.3, -0.5, 1.0, 0.2]])
    f = lambda t, x: np.array(model4.rhs(x, Q(t))).ravel()  # noqa: E731
    sol = solve_ivp(f, (0, 0.3), x0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    for t in (0.05, 0.13, 0.27):
        x = sol.sol(t)
        dq = np.array(model4.velocity(x)).ravel()
        eps = 1e-5
        ddq = (np.array(model4.velocity(sol.sol(t + eps))).ravel()
               - np.array(model4.velocity(sol.sol(t - eps))).ravel()) / (2 * eps)
        Q_id = np.array(model4.inverse_dynamics(x[:4], dq, ddq)).ravel()
        np.testing.assert_allclose(Q_id, Q(t), atol=1e-4)


def test_scaled_dynamics_is_the_si_dynamics_in_the_papers_units(model4):
    """Eqs. (13)-(15): dxs/dtau = T-bar * scale(dx/dt) with u = Q / Q_max, B2 = diag(nu)."""
    x = np.concatenate([[1.8, -0.2, -3.6, 0.1], [0.3, -0.5, 1.0, 0.2]])
    Q = np.array([30.0, -20.0, 10.0, 5.0])
    xs = model4.scale_state(x)
    dxs = np.array(model4.rhs_scaled(xs, Q / np.array(model4.torque_max))).ravel()
    dx = np.array(model4.rhs(x, Q)).ravel()
    np.testing.assert_allclose(dxs, model4.scale_state(dx) * model4.scaling.time, rtol=1e-12)
    du = np.array(model4.rhs_scaled(xs, np.eye(4)[0])).ravel() - np.array(
        model4.rhs_scaled(xs, np.zeros(4))).ravel()
    np.testing.assert_allclose(du[4:], [model4.scaling.nu[0], 0, 0, 0], atol=1e-12)


def test_reduced_model_is_the_full_model_restricted_to_the_active_joints(full, model4):
    qa = np.array([1.8, -0.2, -3.6, 0.1])
    q = model4.expand(qa)
    assert q[1] == 0.0 and q[5] == -0.2
    M = np.array(full.mass_matrix(q))
    sub = M[np.ix_([0, 2, 3, 4], [0, 2, 3, 4])]
    np.testing.assert_allclose(np.array(model4.mass_matrix(qa)), sub)


def test_momenta_are_the_lagrangian_gradient_and_H_is_T_plus_V(full, model4):
    """Eq. (5): p = dL/dq' = M q'; eq. (6): H = p'q' - L = T + V."""
    q = np.array([1.8, 0.0, -0.2, -3.6, 0.1, -0.2])
    dq = np.array([0.3, 0.0, -0.5, 1.0, 0.2, 0.0])
    qs, dqs = ca.SX.sym("q", 6), ca.SX.sym("dq", 6)
    grad = ca.Function("g", [qs, dqs], [ca.gradient(full.lagrangian(qs, dqs), dqs)])
    p = np.array(grad(q, dq)).ravel()
    np.testing.assert_allclose(p, np.array(full.mass_matrix(q)) @ dq, atol=1e-12)
    idx = [0, 2, 3, 4]
    x = np.concatenate([q[idx], p[idx]])
    H = float(model4.hamiltonian(x))
    T, V = float(full.kinetic(q, dq)), float(full.potential(q))
    assert H == pytest.approx(T + V, rel=1e-12)


def test_point_velocities_are_time_derivatives_of_the_positions(full):
    q = np.array([1.8, 0.1, -0.2, -3.6, 0.1, -0.2])
    dq = np.array([0.3, -0.1, -0.5, 1.0, 0.2, 0.4])
    eps = 1e-6
    plus, minus = full.points(q + eps * dq), full.points(q - eps * dq)
    for v, a, b in zip(full.velocities(q, dq), plus, minus, strict=True):
        np.testing.assert_allclose(np.array(v), (np.array(a) - np.array(b)) / (2 * eps), atol=1e-8)
