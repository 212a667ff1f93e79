"""The SCvx iteration (Mao, Szmuk & Acikmese 2016) on a ``Mesh``.

Penalised nonlinear cost of a trajectory z = (X, U):
    J(z) = cost(U) + lambda (sum |d(z)| + sum max(0, g(z)))
with d the trapezoidal defects and g the path constraints at the nodes; its convex model
about the reference z_r is the subproblem's objective L(z) (exact at z_r: L(z_r) = J(z_r);
the optional proximal term is not part of L).

Each iteration solves the subproblem with trust radius eta and forms
    predicted decrease  dL = J(z_r) - L(z*)   (>= 0: z_r is feasible for the subproblem)
    actual decrease     dJ = J(z_r) - J(z*)
    ratio               rho = dJ / dL.
Trust-region update: rho < rho0: reject (z_r kept), eta /= shrink; rho0 <= rho < rho1:
accept, eta /= shrink; rho1 <= rho < rho2: accept, eta kept; rho >= rho2: accept,
eta *= grow (clipped to trust_max).
Convergence: z_r feasible (max |d| and max g+ <= feas_tol) and either the predicted
decrease dL <= decrease_tol (1 + |J|) or an accepted step with |z* - z_r|_inf <= step_tol.
Penalty update: when that stationarity test is met at an infeasible z_r, lambda may be
below the multipliers (the penalty is not yet exact): lambda *= penalty_growth, up to
penalty_max, and the iteration goes on from z_r.
Local infeasibility (success False, status 'infeasible'): the stationarity test is met at
lambda = penalty_max but z_r is not feasible: the virtual control cannot be driven to zero
(for lambda above the multipliers this is a stationary point of the constraint violation,
what IPOPT reports as Infeasible_Problem_Detected).
Other failures (success False): max_iter, eta < trust_min, or a subproblem the QP solver
cannot solve.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .ocp import Mesh
from .options import SCPOptions
from .subproblem import Subproblem


@dataclass(frozen=True)
class SCvxOutcome:
    """Result of ``scvx``: the last accepted trajectory and how the iteration went."""

    X: np.ndarray
    """(K, nx) last accepted states."""
    U: np.ndarray
    """(K, nu) last accepted controls."""
    converged: bool
    """The convergence test of the module docstring was met."""
    status: str
    """'converged', 'infeasible', 'max_iter', 'trust_region_collapsed' or 'qp_failed'."""
    message: str
    """Detail on a failure."""
    stats: dict = field(default_factory=dict)
    """iterations, qp_iterations, canonicalisation_s, osqp_s, qp_wall_s, linearise_s,
    objective, infeasibility."""
    history: list = field(default_factory=list)
    """One dict per iteration: iter, cost, J_ref, J_new, predicted, virtual_control,
    trust_radius, penalty_weight, ratio, accepted, step, qp_iterations, qp_status."""


def trust_update(rho: float, eta: float, opt: SCPOptions) -> tuple[bool, float]:
    """SCvx rule of the module docstring: (accept, new radius)."""
    if rho < opt.rho0:
        return False, eta / opt.trust_shrink
    if rho < opt.rho1:
        return True, eta / opt.trust_shrink
    if rho < opt.rho2:
        return True, eta
    return True, min(eta * opt.trust_grow, opt.trust_max)


def infeasibility(mesh: Mesh, X: np.ndarray, U: np.ndarray) -> tuple[float, float]:
    """(sum, max) of |defects| and constraint violations g+ of a trajectory."""
    d = np.abs(mesh.defects(X, U))
    g = np.maximum(mesh.constraints(X, U), 0.0)
    total = float(d.sum() + g.sum())
    worst = float(max(d.max(initial=0.0), g.max(initial=0.0)))
    return total, worst


def _stationary(worst: float, opt: SCPOptions, why: str) -> tuple[str, str]:
    """Status and message at a stationary point with max violation ``worst``."""
    if worst <= opt.feas_tol:
        return "converged", why
    return "infeasible", (
        f"{why} with max defect/constraint violation {worst:.3g} > feas_tol "
        f"{opt.feas_tol:g}: the constraints appear locally infeasible"
    )


def scvx(
    sub: Subproblem, X: np.ndarray, U: np.ndarray, opt: SCPOptions
) -> SCvxOutcome:
    """Run SCvx from (X, U) (the end nodes are set to the end states first)."""
    mesh, lam = sub.mesh, opt.penalty_weight
    X = np.array(X, dtype=float)
    U = np.clip(np.array(U, dtype=float), -mesh.ocp.u_max, mesh.ocp.u_max)
    X[0], X[-1] = mesh.ocp.x_start, mesh.ocp.x_end
    eta = opt.trust_radius
    history: list[dict] = []
    qp_iters, osqp_s, qp_wall, lin_s, compile_s = 0, 0.0, 0.0, 0.0, 0.0
    viol, worst = infeasibility(mesh, X, U)
    J = mesh.cost(U) + lam * viol
    status, message = "max_iter", f"no convergence in {opt.max_iter} SCP iterations"
    for it in range(opt.max_iter):
        t0 = time.perf_counter()
        sub.set_reference(X, U, eta, lam, opt.prox_weight)
        lin_s += time.perf_counter() - t0
        settings = opt.osqp if opt.solver == "OSQP" else opt.clarabel
        qp = sub.solve(settings, opt.solver)
        qp_iters += qp.iterations
        osqp_s += qp.osqp_s
        qp_wall += qp.wall_s
        compile_s += qp.compile_s
        # An inexact QP answer is still a candidate step: the ratio test judges it.
        if qp.X is None or qp.status not in ("optimal", "optimal_inaccurate", "user_limit"):
            status, message = "qp_failed", f"iteration {it}: OSQP status {qp.status}"
            break
        dL = J - qp.predicted
        viol_new, worst_new = infeasibility(mesh, qp.X, qp.U)
        J_new = mesh.cost(qp.U) + lam * viol_new
        step = float(max(np.abs(qp.X - X).max(), np.abs(qp.U - U).max()))
        rho = (J - J_new) / dL if dL > 0 else 1.0
        small = dL <= opt.decrease_tol * (1.0 + abs(J))
        accept, eta_new = (True, eta) if small else trust_update(rho, eta, opt)
        history.append({
            "iter": it, "cost": mesh.cost(qp.U if accept else U), "J_ref": J, "J_new": J_new,
            "predicted": qp.predicted, "virtual_control": float(sub.linear_violation()),
            "trust_radius": eta, "penalty_weight": lam, "ratio": rho,
            "accepted": accept, "step": step,
            "qp_iterations": qp.iterations, "qp_status": qp.status,
        })
        why = ""
        if small:
            why = "predicted decrease below tolerance"
        if accept:
            X, U, J, worst = qp.X, qp.U, J_new, worst_new
            if step <= opt.step_tol:
                why = "step below tolerance"
        if why:
            status, message = _stationary(worst, opt, why)
            if status == "converged" or lam >= opt.penalty_max:
                break
            # Stationary but infeasible: lambda may be below the multipliers, so the
            # penalty is not yet exact. Raise it and carry on from the same reference.
            lam = min(lam * opt.penalty_growth, opt.penalty_max)
            J = mesh.cost(U) + lam * infeasibility(mesh, X, U)[0]
            status, message = "max_iter", f"no convergence in {opt.max_iter} SCP iterations"
        eta = eta_new
        if eta < opt.trust_min:
            status, message = "trust_region_collapsed", f"trust radius {eta:.3g} < trust_min"
            break
    stats = {
        "iterations": len(history),
        "qp_iterations": qp_iters,
        "canonicalisation_s": compile_s,
        "build_s": sub.build_s,
        "osqp_s": osqp_s,
        "qp_wall_s": qp_wall,
        "linearise_s": lin_s,
        "objective": mesh.cost(U),
        "penalised_objective": J,
        "penalty_weight": lam,
        "infeasibility": worst,
    }
    return SCvxOutcome(X, U, status == "converged", status, message, stats, history)
