"""The common evaluator: one judge, the same rules for every method.

Given a ``Solution`` (nodes, states, torques and the method's own torque interpolant):

1. Re-simulation: the Hamiltonian dynamics (eq. 10) integrated from the scenario's initial
   state under the method's torque interpolant, interval by interval between the method's
   nodes (DOP853, rtol = atol = 1e-10). Dynamic consistency is the distance between the
   re-simulated final heel and its target (eq. 17).
2. Sampling: a uniform fine grid of ``FINE_POINTS`` points. States between nodes are the
   cubic Hermite interpolant of the node states and their time derivatives f(x, Q) (the
   same for every method); torques come from the method's interpolant.
3. Violations of every constraint, on the method's nodes ("mesh") and on the fine grid:
   end conditions (eqs. 35: rad and rad/s), joint bounds (22, rad), clearance/obstacle (25,
   m), torque box (26, as a fraction of Q_max), contact N_A, N_B >= 0 (29, N).
4. Figures of merit: J (30-31), J_r (32), energy E (section 5.1), peak torques, minimum
   normal forces, mean speed and single-support percentage.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from .biped import BIP, GRAVITY
from .problem import Problem
from .result import Evaluation, Solution

FINE_POINTS = 2001
"""Uniform samples over [0, T] (the issue asks for at least 1000)."""
RESIM_TOL = 1e-10
"""Relative and absolute tolerance of the re-simulation."""

VIOLATION_FAMILIES = ("end_state", "joint_bounds", "clearance", "torque_box", "contact_A",
                      "contact_B")

_WEIGHT_N = BIP.total_mass * GRAVITY

FEASIBILITY_TOL: dict[str, float] = {
    "end_state": 1e-6,
    "joint_bounds": 1e-3,
    "clearance": 1e-3,
    "torque_box": 1e-3,
    "contact_A": 0.01 * _WEIGHT_N,
    "contact_B": 0.01 * _WEIGHT_N,
}
"""Largest fine-grid violation per family with which a motion still counts as feasible
(``feasible``), in each family's unit: end conditions 1e-6 rad and rad/s (every method
imposes them exactly); joint bounds 1e-3 rad (0.06 deg); clearance and obstacle 1 mm;
torque box 0.1 % of Q_max; contact 1 % of BIP's weight (87.2 kg x 9.81 = 855 N, so
8.6 N), the size of normal-force error that the rigid-contact, no-friction-limit model of
eq. (27) cannot claim to resolve. Fixed once for every scenario and method, not chosen per
result; a solver's own convergence test (``SolveResult.success``) is a separate verdict."""


DYNAMICS_TOL = 1e-3
"""Largest dynamic-consistency error (``Evaluation.dyn_consistency``: the re-simulated final
heel position's distance from its target, m) of a feasible motion: issue 3's bound for
the collocation method (1e-3 m), applied to every method. It is what catches a motion whose
own dynamics defects are not met (SCP stopped with its linearised constraints unmet on
Table III: 4.7 mm), and a coarse or low-order torque interpolant that does not reproduce
the motion (trapezoidal N = 100 on Table V: 3.6 mm)."""


def _float(v) -> float:
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def infeasibilities(violations: dict[str, float], dyn_consistency: float
                    ) -> list[tuple[str, float, float]]:
    """(name, value, tolerance) of every check a motion fails: the constraint families of
    ``violations`` (``Evaluation.violations``) against ``FEASIBILITY_TOL`` and the dynamic
    consistency against ``DYNAMICS_TOL``; a missing or non-finite value fails."""
    out = []
    for family, tol in FEASIBILITY_TOL.items():
        v = _float(violations.get(family))
        if not v <= tol:
            out.append((family, v, tol))
    d = _float(dyn_consistency)
    if not d <= DYNAMICS_TOL:
        out.append(("dyn_consistency", d, DYNAMICS_TOL))
    return out


def worst_family(violations: dict[str, float]) -> str:
    """The constraint family of the largest violation ('' when every one is met or the
    values are missing)."""
    values = {k: _float(v) for k, v in (violations or {}).items()}
    values = {k: v for k, v in values.items() if v > 0}  # NaN compares False: dropped
    return max(values, key=values.get) if values else ""


def feasible(violations: dict[str, float], dyn_consistency: float) -> bool:
    """Whether the motion passes every check of ``infeasibilities``."""
    return not infeasibilities(violations, dyn_consistency)


class _Batch:
    """Mapped (vectorised) model functions of one problem, built once.

    ``rates`` gives every sampled quantity from the angles, their rates and the torques;
    ``sample`` is the same along the Hamiltonian state, the rates being M_r^-1 p.
    """

    def __init__(self, problem: Problem):
        m = problem.model
        n = m.n
        qa = ca.SX.sym("qa", n)
        dq = ca.SX.sym("dqa", n)
        Q = ca.SX.sym("Q", n)
        ddq = m.forward_dynamics(qa, dq, Q)
        NA, NB, FX = m.contact(qa, dq, ddq, Q)
        q6 = m.q_full(qa)
        S = m.selection
        dq6 = ca.mtimes(S, dq)
        ddq6 = ca.mtimes(S, ddq)
        full = m.full
        p6 = ca.mtimes(full.mass_matrix(q6), dq6)
        tau6 = ca.mtimes(full.mass_matrix(q6), ddq6) + full.bias(q6, dq6)  # holding torques
        tau6 = ca.vertcat(*[Q[m.active.index(j)] if j in m.active else tau6[j] for j in range(6)])
        _, _, C, _, _ = m.points(qa)
        O = m.points(qa)[0]
        rows = [
            problem.state_constraints(qa),
            problem.stage_cost(Q),
            problem.penalty(qa) / m.scaling.time,
            ca.sum1(ca.fabs(dq * Q)),
            NA, NB, FX, C, O[0, 2],
        ]
        out = ca.vertcat(*rows)
        self.n_h = problem.state_constraints.size1_out(0)
        self.rates = ca.Function("rates", [qa, dq, Q], [out, q6, dq6, p6, tau6, dq])
        x = ca.SX.sym("x", 2 * n)
        self.sample = ca.Function("sample", [x, Q], self.rates(x[:n], m.velocity(x), Q))
        self.rhs = m.rhs
        self.problem = problem

    def evaluate(self, X: np.ndarray, Qs: np.ndarray) -> dict[str, np.ndarray]:
        K = X.shape[0]
        return self._named(self.sample.map(K)(X.T, Qs.T))

    def evaluate_rates(self, qa: np.ndarray, dqa: np.ndarray, Qs: np.ndarray
                       ) -> dict[str, np.ndarray]:
        return self._named(self.rates.map(qa.shape[0])(qa.T, dqa.T, Qs.T))

    def _named(self, values) -> dict[str, np.ndarray]:
        out, q6, dq6, p6, tau6, dq = (np.array(v) for v in values)
        h = self.n_h
        return {
            "h": out[:h].T,
            "stage": out[h],
            "penalty": out[h + 1],
            "power": out[h + 2],
            "N_A": out[h + 3],
            "N_B": out[h + 4],
            "F_X": out[h + 5],
            "C": out[h + 6 : h + 8].T,
            "hip_x": out[h + 8],
            "q": q6.T,
            "dq": dq6.T,
            "p": p6.T,
            "tau": tau6.T,
            "dqa": dq.T,
        }


def _batch(problem: Problem) -> _Batch:
    cache = problem.__dict__.setdefault("_evaluator_batch", None)
    if cache is None:
        cache = _Batch(problem)
        problem.__dict__["_evaluator_batch"] = cache
    return cache


def sample(problem: Problem, X: np.ndarray, Q: np.ndarray) -> dict[str, np.ndarray]:
    """The model's quantities at K samples of a motion, by one mapped call.

    Args:
        problem: the problem whose functions are used.
        X: (K, 2n) SI states (qa, p); the rates are M_r(qa)^-1 p.
        Q: (K, n) torques of the active joints (N m).

    Returns:
        h (K, N_h) state constraints, stage (K,) cost integrand of eq. (31) per unit t,
        penalty (K,) that of eq. (32), power (K,) sum |dqa Q|, N_A, N_B, F_X (K,), C (K, 2)
        swing heel, hip_x (K,), q, dq, p, tau (K, 6) as a log records them, dqa (K, n).
    """
    return _batch(problem).evaluate(X, Q)


def sample_rates(problem: Problem, qa: np.ndarray, dqa: np.ndarray, Q: np.ndarray
                 ) -> dict[str, np.ndarray]:
    """``sample`` from the angles ``qa`` (K, n) and their rates ``dqa`` (K, n) instead of
    the state: the same expressions, so a log's q, dq and tau (the evaluator's fine grid)
    give back its numbers bit for bit."""
    return _batch(problem).evaluate_rates(qa, dqa, Q)


def end_state_error(problem: Problem, qa: np.ndarray, dqa: np.ndarray) -> float:
    """Largest error of eqs. (35) at the first and last of the angles ``qa`` (K, n) and
    their rates ``dqa`` (K, n): angles (rad) and rates (rad/s) against the scenario's end
    states."""
    n = problem.n
    idx = list(problem.scenario.active)
    return float(max(
        np.max(np.abs(qa[0] - problem.x0[:n])),
        np.max(np.abs(qa[-1] - problem.xf[:n])),
        np.max(np.abs(dqa[0] - problem.start.dq[idx])),
        np.max(np.abs(dqa[-1] - problem.end.dq[idx])),
    ))


def violation_families(problem: Problem, s: dict[str, np.ndarray], Q: np.ndarray,
                       end_err: float) -> dict[str, float]:
    """Largest violation per family (``VIOLATION_FAMILIES``) over samples ``s`` (as
    ``sample`` gives them) with torques ``Q`` (K, n); ``end_err`` is the end_state one
    (``end_state_error``). 0 for a family that is met."""
    h = s["h"]
    names = problem.h_names
    jb = [i for i, nm in enumerate(names) if nm.startswith("q")]
    cl = [i for i, nm in enumerate(names) if nm.startswith("clearance")]
    pos = lambda a: float(max(0.0, np.max(a))) if np.size(a) else 0.0  # noqa: E731
    return {
        "end_state": float(end_err),
        "joint_bounds": pos(h[:, jb]) if jb else 0.0,
        "clearance": pos(h[:, cl]) if cl else 0.0,
        "torque_box": pos(np.abs(Q) / problem.torque_max - 1.0),
        "contact_A": pos(-s["N_A"]),
        "contact_B": pos(-s["N_B"]),
    }


def merits(problem: Problem, s: dict[str, np.ndarray], Q: np.ndarray, t: np.ndarray
           ) -> dict[str, float | tuple[float, ...]]:
    """The figures of merit of samples ``s`` (as ``sample`` gives them) with torques ``Q``
    (K, n) at times ``t`` (K,) spanning the swing, by the trapezoidal rule: energy_J,
    cost, cost_penalized (``Evaluation`` fields of the same names), peak_torque,
    min_N_A, min_N_B, mean_speed_kmh and single_support_pct."""
    cost = _trapz(s["stage"], t)
    hip = s["hip_x"]
    travel = float(hip[-1] - hip[0])
    return {
        "energy_J": _trapz(s["power"], t),
        "cost": cost,
        "cost_penalized": cost + _trapz(s["penalty"], t),
        "peak_torque": tuple(float(v) for v in np.max(np.abs(Q), axis=0)),
        "min_N_A": float(np.min(s["N_A"])),
        "min_N_B": float(np.min(s["N_B"])),
        "mean_speed_kmh": 3.6 * travel / problem.duration,
        "single_support_pct": 100.0 * travel / problem.scenario.step_length,
    }


def final_errors(problem: Problem, x_end: np.ndarray, ok: bool = True
                 ) -> tuple[float, float, float]:
    """(dyn_consistency, resim_heel_velocity, resim_final_state_error) of a re-simulation
    that ended in state ``x_end`` (2n,): the final heel's distance from its target (m,
    eq. 17), its speed (m/s) and the max-norm of (qa, dqa) minus the target end state;
    inf each when the re-simulation failed (``ok`` False)."""
    n = problem.n
    idx = list(problem.scenario.active)
    qa_end = x_end[:n]
    heel = np.array(problem.model.points(qa_end)[2]).ravel()
    target = np.array([problem.end_data.x, 0.0])
    dyn = float(np.hypot(*(heel - target))) if ok else math.inf
    dq_resim_end = np.array(problem.model.velocity(x_end)).ravel()
    J_C = np.array(problem.model.full.foot_jacobian(problem.model.expand(qa_end))[0])
    S = problem.model.selection
    heel_vel = float(np.hypot(*(J_C @ S @ dq_resim_end))) if ok else math.inf
    final_err = (
        float(max(np.max(np.abs(qa_end - problem.xf[:n])),
                  np.max(np.abs(dq_resim_end - problem.end.dq[idx]))))
        if ok else math.inf
    )
    return dyn, heel_vel, final_err


def hermite_states(t_nodes, x_nodes, dx_nodes, t):
    """Cubic Hermite interpolation of node states with their derivatives at times t."""
    k = np.clip(np.searchsorted(t_nodes, t, side="right") - 1, 0, len(t_nodes) - 2)
    h = t_nodes[k + 1] - t_nodes[k]
    s = ((t - t_nodes[k]) / h)[:, None]
    h = h[:, None]
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return (h00 * x_nodes[k] + h10 * h * dx_nodes[k]
            + h01 * x_nodes[k + 1] + h11 * h * dx_nodes[k + 1])


def fine_states(problem: Problem, t_nodes: np.ndarray, X: np.ndarray, Q: np.ndarray,
                t: np.ndarray) -> np.ndarray:
    """The states between a method's nodes at times ``t`` (spanning the nodes' first to
    last), by the rule of step 2 of the module docstring: the cubic Hermite interpolant of
    the node states ``X`` (K, 2n) and their derivatives f(x, Q) under the node torques
    ``Q`` (K, n); the first and last sample are the end nodes' states exactly."""
    dX = np.array(_batch(problem).rhs.map(len(t_nodes))(X.T, Q.T)).T
    out = hermite_states(t_nodes, X, dX, t)
    out[0], out[-1] = X[0], X[-1]
    return out


def resimulate(problem: Problem, solution: Solution, t_eval: np.ndarray):
    """Integrate the dynamics from x0 under the solution's torque interpolant.

    Returns:
        (states at t_eval (len, 2n), final state (2n,), success flag, message).
    """
    n = problem.n
    # the rhs through a CasADi call buffer of this call's own (re-entrant): the same
    # evaluation, bit for bit, at ~2.5 us a call instead of ~30 us through numpy and DM
    buffer, trigger = _batch(problem).rhs.buffer()
    x_in, q_in, dx = np.zeros(2 * n), np.zeros(n), np.zeros(2 * n)
    for i, a in enumerate((x_in, q_in)):
        buffer.set_arg(i, memoryview(a))
    buffer.set_res(0, memoryview(dx))

    def f(t, x):
        x_in[:] = x
        q_in[:] = np.ravel(solution.torque(t))
        trigger()
        return dx.copy()

    t_nodes = np.asarray(solution.t, dtype=float)
    x = np.array(problem.x0, dtype=float)
    states = np.full((len(t_eval), 2 * n), np.nan)
    last = len(t_nodes) - 2
    for k in range(last + 1):
        a, b = t_nodes[k], t_nodes[k + 1]
        sel = (t_eval >= a) & ((t_eval < b) | ((k == last) & (t_eval <= b)))
        sol = solve_ivp(f, (a, b), x, method="DOP853", rtol=RESIM_TOL, atol=RESIM_TOL,
                        dense_output=bool(sel.any()))  # the steps are the same either way
        if not sol.success or not np.all(np.isfinite(sol.y)):
            return states, x, False, f"re-simulation failed at t = {a:.4f} s: {sol.message}"
        if sel.any():
            states[sel] = sol.sol(t_eval[sel]).T
        x = sol.y[:, -1]
    return states, x, True, ""


def _trapz(y, t):
    return float(np.trapezoid(y, t))


def evaluate(problem: Problem, solution: Solution) -> Evaluation:
    """Judge a solution by the common rules (module docstring).

    Args:
        problem: the problem the solution claims to solve.
        solution: the method's motion.

    Returns:
        The ``Evaluation``.
    """
    batch = _batch(problem)
    n = problem.n
    T = problem.duration
    t_nodes = np.asarray(solution.t, dtype=float)
    X = np.asarray(solution.x, dtype=float)
    Qn = np.asarray(solution.Q, dtype=float)
    if not np.isclose(t_nodes[-1], T, rtol=1e-9, atol=1e-12) or t_nodes[0] != 0.0:
        raise ValueError(f"solution grid spans [{t_nodes[0]}, {t_nodes[-1]}], expected [0, {T}]")

    t_fine = np.linspace(0.0, T, FINE_POINTS)
    X_fine = fine_states(problem, t_nodes, X, Qn, t_fine)
    Q_fine = np.array([np.asarray(solution.torque(t), dtype=float).ravel() for t in t_fine])

    mesh = batch.evaluate(X, Qn)
    fine = batch.evaluate(X_fine, Q_fine)

    end_err = end_state_error(problem, X[:, :n], mesh["dqa"])
    v_mesh = violation_families(problem, mesh, Qn, end_err)
    v_fine = violation_families(problem, fine, Q_fine, end_err)
    v_fine = {k: max(v, v_mesh[k]) for k, v in v_fine.items()}

    resim_states, x_end, ok, msg = resimulate(problem, solution, t_fine)
    dyn, heel_vel, final_err = final_errors(problem, x_end, ok)
    resim_dq = np.array(problem.model.velocity.map(len(t_fine))(resim_states.T)).T \
        if ok else np.full((len(t_fine), n), np.nan)
    S = problem.model.selection
    fom = merits(problem, fine, Q_fine, t_fine)

    return Evaluation(
        energy_J=fom["energy_J"],
        cost=fom["cost"],
        cost_penalized=fom["cost_penalized"],
        max_violation=max(v_fine.values()),
        violations=v_fine,
        max_violation_mesh=max(v_mesh.values()),
        violations_mesh=v_mesh,
        dyn_consistency=dyn,
        resim_final_state_error=final_err,
        resim_heel_velocity=heel_vel,
        peak_torque=fom["peak_torque"],
        min_N_A=fom["min_N_A"],
        min_N_B=fom["min_N_B"],
        mean_speed_kmh=fom["mean_speed_kmh"],
        single_support_pct=fom["single_support_pct"],
        resim_ok=ok,
        resim_message=msg,
        fine={
            "t": t_fine,
            "q": fine["q"],
            "dq": fine["dq"],
            "p": fine["p"],
            "tau": fine["tau"],
            "N_A": fine["N_A"],
            "N_B": fine["N_B"],
            "F_X": fine["F_X"],
        },
        resim={
            "t": t_fine,
            "q": np.array([problem.model.expand(x[:n]) for x in resim_states]),
            "dq": (S @ resim_dq.T).T,
        },
    )
