"""The swing problem of a ``Problem`` as per-point functions for the transcription.

Coordinates (both formulations): reduced time tau = t / T-bar; state xs = (qa, p / momentum
unit) of eq. (14); control u = Q / Q_max of eq. (15). The velocity is not computed by
solving M(q) v = p inside the NLP (its second derivatives dominate IPOPT's time); it is an
algebraic variable v = dqa/dtau with the residual M(q) v / I-bar - p_s = 0. Then eq. (9)
reads dp_s/dtau = (dT/dq(q, v / T-bar) - dV/dq(q) + Q) T-bar^2 / I-bar, with the model's
own gradient functions.

Point variables (``PointModel``): x = xs (2n), u (n), z = (v (n) [, a (n) for 'hard']),
a = d2qa/dtau2 defined by the inverse-dynamics residual (M a / T-bar^2 + bias - Q) / Q-bar,
needed by the contact forces of eqs. (27-28).

Path constraints of 'hard' (per point): h(qa) <= 0 (joint bounds, clearance), then
-N_A / W <= 0 and -N_B / W <= 0 with W the biped's weight (so rows are O(1)).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from gaitbench.problems.problem import Problem

from .transcription import PointModel


def point_model(problem: Problem, formulation: str) -> PointModel:
    """The per-point functions of ``problem`` in the given formulation ('hard' | 'paper')."""
    m, n = problem.model, problem.n
    sc = m.scaling
    Tb, Ib, Qb = sc.time, sc.inertia, sc.torque
    Qmax = ca.DM(problem.torque_max)
    xs = ca.SX.sym("xs", 2 * n)
    u = ca.SX.sym("u", n)
    v = ca.SX.sym("v", n)
    q, ps = xs[:n], xs[n:]
    Q = Qmax * u
    dq = v / Tb
    dps = (m.kinetic_gradient(q, dq) - m.potential_gradient(q) + Q) * (Tb**2 / Ib)
    f = ca.vertcat(v, dps)
    alg = [ca.mtimes(m.mass_matrix(q), v) / Ib - ps]
    L = problem.lagrangian_scaled(u)
    if formulation == "hard":
        a = ca.SX.sym("a", n)
        z = ca.vertcat(v, a)
        ddq = a / Tb**2
        alg.append((m.inverse_dynamics(q, dq, ddq) - Q) / Qb)
        weight = m.params.total_mass * m.params.gravity
        NA, NB, _ = m.contact(q, dq, ddq, Q)
        h = problem.state_constraints(q)
        g = ca.vertcat(h, -NA / weight, -NB / weight)
        ng = g.shape[0]
        g_lb, g_ub = np.full(ng, -np.inf), np.zeros(ng)
    elif formulation == "paper":
        z = v
        L = L + problem.penalty(q)
        g = ca.SX(0, 1)
        g_lb = g_ub = np.zeros(0)
    else:
        raise ValueError(f"unknown formulation {formulation!r}")
    fun = ca.Function(
        f"point_{formulation}", [xs, u, z], [f, ca.vertcat(*alg), L, g],
        ["x", "u", "z"], ["f", "alg", "L", "g"],
    )
    return PointModel(fun, -np.ones(n), np.ones(n), g_lb, g_ub)


CONTACT_ROWS = 2
"""The last path rows of 'hard' are -N_A / W <= 0 and -N_B / W <= 0."""


def contact_relaxed_ub(g_ub: np.ndarray, s: float) -> np.ndarray:
    """Upper bounds of the 'hard' path rows with the contact relaxed to N_A, N_B >= -s W."""
    ub = np.array(g_ub, dtype=float)
    ub[-CONTACT_ROWS:] = s
    return ub


def structure_key(problem: Problem) -> tuple:
    """What of a problem fixes the point functions (not the end states nor T): two problems
    with equal keys share one NLP, e.g. the steps of a step-length continuation."""
    sc = problem.scenario
    obstacle = (
        (sc.obstacle_height, sc.obstacle_peak, problem.obstacle_start, problem.obstacle_span)
        if sc.obstacle_height != 0.0
        else None
    )
    return (
        problem.model.active,
        tuple(sorted(problem.model.locked.items())),
        problem.model.torque_max,
        problem.model.scaling,
        problem.model.params,
        tuple(problem.xi),
        tuple(sorted(sc.bounds.items())),
        sc.clearance_points,
        obstacle,
        sc.penalty,
    )


def algebraic_guess(problem: Problem, formulation: str, Xs: np.ndarray, U: np.ndarray):
    """Algebraic variables consistent with scaled states Xs (K, 2n) and controls U (K, n)."""
    m, n = problem.model, problem.n
    sc = m.scaling
    K = Xs.shape[0]
    X_si = m.unscale_state(Xs.T)
    V = np.array(m.velocity.map(K)(X_si)) * sc.time
    if formulation == "paper":
        return V.T
    Q = U.T * problem.torque_max[:, None]
    A = np.array(m.forward_dynamics.map(K)(Xs.T[:n], V / sc.time, Q)) * sc.time**2
    return np.vstack([V, A]).T
