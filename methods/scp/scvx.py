"""The SCvx iteration (Mao, Szmuk & Acikmese 2016) on a ``Mesh``.

Penalised nonlinear cost of a trajectory z = (X, U):
    J(z) = cost(U) + lambda (sum |d(z)| + sum max(0, g(z)))
                   + mu_v/2 (sum d(z)^2 + sum max(0, g(z))^2)
with d the trapezoidal defects and g the path constraints at the nodes (mu_v =
``virtual_quadratic``; the quadratic part has zero slope at a feasible point, so J is an
exact penalty for lambda above the multipliers, as with mu_v = 0); its convex model
about the reference z_r is the subproblem's objective L(z) (exact at z_r: L(z_r) = J(z_r);
the optional proximal term is not part of L).

Each iteration solves the subproblem with trust radius eta and forms
    predicted decrease  dL = J(z_r) - L(z*)   (>= 0: z_r is feasible for the subproblem)
    actual decrease     dJ = J(z_r) - J(z*)
    ratio               rho = dJ / dL.
Trust-region update: rho < rho0: reject (z_r kept), eta /= shrink; rho0 <= rho < rho1:
accept, eta /= shrink; rho1 <= rho < rho2: accept, eta kept; rho >= rho2: accept,
eta *= grow (clipped to trust_max). A step that meets the decrease test below keeps eta and
is accepted unless J rises (J(z*) > J(z_r), possible only with an inexact QP answer).
Second-order correction (``SCPOptions.second_order_correction``): a step with
rho < rho1 that does not meet the decrease test is corrected once before the update: the
subproblem is solved again with f and g re-expanded about the trial point z* (the
reference's Jacobians and trust box kept, ``Subproblem.set_correction``), and its answer
replaces z* when J is lower there; rho is then recomputed with z*'s predicted decrease.
The linearisation's curvature leaves second-order defects at z* that the L1 merit
charges at lambda, and this removes them.
Convergence: z_r feasible (max |d| and max g+ <= feas_tol) and either the predicted
decrease dL <= decrease_tol (1 + |J|) or an accepted step with |z* - z_r|_inf <= step_tol.
Confirmation: a small trust radius makes any predicted decrease and any step small, so
when either test is met with the trust region binding (step >= BINDING eta; a step inside
the box is the subproblem's answer at any larger radius too, the subproblem being convex)
and eta below the initial radius ``trust_radius``, the next subproblem is solved from the
same reference at ``trust_radius``, and the run stops only if a test is met there too (for
lambda above the multipliers a KKT point of the mesh NLP is the convex subproblem's
minimiser at any radius, so a genuine stop costs one more subproblem; otherwise the ratio
test goes on from the larger radius). A confirmation is asked again only after J has
fallen by more than decrease_tol (1 + |J|) since the last (or lambda has changed), so the
run cannot cycle. The penalty update below is applied to confirmed stops.
Penalty update: when that stationarity test is met at an infeasible z_r, lambda may be
below the multipliers (the penalty is not yet exact): lambda *= penalty_growth, up to
penalty_max, and the iteration goes on from z_r.
Local infeasibility (success False, status 'infeasible'): the stationarity test is met at
lambda = penalty_max but z_r is not feasible: the virtual control cannot be driven to zero
(for lambda above the multipliers this is a stationary point of the constraint violation,
what IPOPT reports as Infeasible_Problem_Detected).
Other failures (success False): max_iter, eta < trust_min, or a subproblem the QP solver
cannot solve.

Accuracy of the OSQP answers: iteration k solves with eps_abs = eps_rel =
clip(osqp_eps_decrease * dL_{k-1} / (1 + |J|), osqp_eps_min, osqp_eps_max), dL_{k-1} the
predicted decrease of the last accepted step (osqp_eps_max first). An answer whose
polishing failed is only eps-accurate, which can fake stationarity (a dL <= 0) or leave
a defect of ~eps: before either stopping test is applied to it, the same subproblem is
solved again at osqp_eps_min (warm-started), and the tests use that answer.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .ocp import Mesh
from .options import SCPOptions
from .subproblem import Subproblem

BINDING = 0.99
"""A step of at least BINDING times the trust radius counts as limited by it."""

_SOLVED = ("optimal", "optimal_inaccurate", "user_limit")
"""cvxpy statuses whose answer is a candidate step (an inexact one too: the ratio test
judges it)."""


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
    """iterations, qp_iterations (all solves, re-solves and corrections included),
    qp_resolves (OSQP re-solves at osqp_eps_min), corrections (second-order correction
    subproblems solved), corrections_used (taken), canonicalisation_s, qp_solver_s,
    qp_wall_s, linearise_s, objective, infeasibility."""
    history: list = field(default_factory=list)
    """One dict per iteration: iter, cost, J_ref, J_new, predicted, virtual_control,
    trust_radius, penalty_weight, ratio, accepted, step, qp_iterations (re-solve
    included), qp_status, qp_eps (OSQP eps of the answer used, None for Clarabel),
    qp_accurate, confirmation (this subproblem re-checked a stopping test at the initial
    radius), correction (the step is the second-order-corrected trial; qp_iterations
    include the correction's)."""


def trust_update(rho: float, eta: float, opt: SCPOptions) -> tuple[bool, float]:
    """SCvx rule of the module docstring: (accept, new radius)."""
    if rho < opt.rho0:
        return False, eta / opt.trust_shrink
    if rho < opt.rho1:
        return True, eta / opt.trust_shrink
    if rho < opt.rho2:
        return True, eta
    return True, min(eta * opt.trust_grow, opt.trust_max)


def infeasibility(mesh: Mesh, X: np.ndarray, U: np.ndarray) -> tuple[float, float, float]:
    """(sum, max, sum of squares) of |defects| and constraint violations g+ of a
    trajectory."""
    d = np.abs(mesh.defects(X, U))
    g = np.maximum(mesh.constraints(X, U), 0.0)
    total = float(d.sum() + g.sum())
    worst = float(max(d.max(initial=0.0), g.max(initial=0.0)))
    return total, worst, float((d**2).sum() + (g**2).sum())


def merit(mesh: Mesh, X: np.ndarray, U: np.ndarray, lam: float, mu_v: float
          ) -> tuple[float, float]:
    """(J, max violation) of the module docstring."""
    total, worst, squares = infeasibility(mesh, X, U)
    return mesh.cost(U) + lam * total + 0.5 * mu_v * squares, worst


def qp_settings(opt: SCPOptions, dl_rel: float | None) -> dict:
    """Solver settings of one subproblem solve: Clarabel's as given; OSQP's with eps from
    the relative predicted decrease ``dl_rel`` of the last accepted step (None: eps_min)."""
    if opt.solver != "OSQP":
        return dict(opt.clarabel)
    if dl_rel is None:
        eps = opt.osqp_eps_min
    else:
        eps = min(opt.osqp_eps_max, max(opt.osqp_eps_min, opt.osqp_eps_decrease * dl_rel))
    return {**opt.osqp, "eps_abs": eps, "eps_rel": eps}


def _step(Xa: np.ndarray, Ua: np.ndarray, X: np.ndarray, U: np.ndarray) -> float:
    """Infinity norm of the step from (X, U) to (Xa, Ua)."""
    return float(max(np.abs(Xa - X).max(), np.abs(Ua - U).max()))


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
    mesh, lam, mu_v = sub.mesh, opt.penalty_weight, opt.virtual_quadratic
    X = np.array(X, dtype=float)
    U = np.clip(np.array(U, dtype=float), -mesh.ocp.u_max, mesh.ocp.u_max)
    X[0], X[-1] = mesh.ocp.x_start, mesh.ocp.x_end
    eta = opt.trust_radius
    history: list[dict] = []
    spent = {"qp_iterations": 0, "canonicalisation_s": 0.0, "qp_solver_s": 0.0,
             "qp_wall_s": 0.0}
    lin_s, resolves = 0.0, 0

    def solve(settings: dict):
        """One subproblem solve, its QP iterations and times added to ``spent``."""
        qp = sub.solve(settings, opt.solver)
        spent["qp_iterations"] += qp.iterations
        spent["canonicalisation_s"] += qp.compile_s
        spent["qp_solver_s"] += qp.qp_solver_s
        spent["qp_wall_s"] += qp.wall_s
        return qp

    n_soc, n_soc_used = 0, 0  # second-order corrections solved, and taken
    J, worst = merit(mesh, X, U, lam, mu_v)
    dl_rel = np.inf
    status, message = "max_iter", f"no convergence in {opt.max_iter} SCP iterations"
    confirming, J_confirmed = False, np.inf
    for it in range(opt.max_iter):
        t0 = time.perf_counter()
        sub.set_reference(X, U, eta, lam, opt.prox_weight, mu_v)
        lin_s += time.perf_counter() - t0
        settings = qp_settings(opt, dl_rel)
        qp_before = spent["qp_iterations"]
        for _ in range(2):  # the second pass only re-solves an inexact OSQP answer
            qp = solve(settings)
            # An inexact QP answer is still a candidate step: the ratio test judges it.
            if qp.X is None or qp.status not in _SOLVED:
                break
            dL = J - qp.predicted
            J_new, worst_new = merit(mesh, qp.X, qp.U, lam, mu_v)
            step = _step(qp.X, qp.U, X, U)
            small = dL <= opt.decrease_tol * (1.0 + abs(J))
            tight = qp_settings(opt, None)
            if (qp.accurate or not (small or step <= opt.step_tol)
                    or settings.get("eps_abs") == tight.get("eps_abs")):
                break
            settings = tight
            resolves += 1
        if qp.X is None or qp.status not in _SOLVED:
            status, message = "qp_failed", f"iteration {it}: {opt.solver} status {qp.status}"
            break
        virtual = float(sub.linear_violation())
        X_new, U_new = qp.X, qp.U
        rho = (J - J_new) / dL if dL > 0 else 1.0
        corrected = False
        if opt.second_order_correction and not small and dL > 0 and rho < opt.rho1:
            # the defects and violations the linearisation's curvature left at the trial
            # point, removed by one more subproblem; judged by the same predicted decrease
            t0 = time.perf_counter()
            sub.set_correction(qp.X, qp.U)
            lin_s += time.perf_counter() - t0
            soc = solve(settings)
            n_soc += 1
            if soc.X is not None and soc.status in _SOLVED:
                J_soc, worst_soc = merit(mesh, soc.X, soc.U, lam, mu_v)
                if J_soc < J_new:
                    corrected, n_soc_used = True, n_soc_used + 1
                    X_new, U_new, J_new, worst_new = soc.X, soc.U, J_soc, worst_soc
                    rho = (J - J_new) / dL
                    step = _step(X_new, U_new, X, U)
        # a step meeting the decrease test is taken unless it raises J (an inexact QP answer
        # can predict a rise), and the radius is kept
        accept, eta_new = (J_new <= J, eta) if small else trust_update(rho, eta, opt)
        history.append({
            "iter": it, "cost": mesh.cost(U_new if accept else U), "J_ref": J, "J_new": J_new,
            "predicted": qp.predicted, "virtual_control": virtual,
            "trust_radius": eta, "penalty_weight": lam, "ratio": rho,
            "accepted": accept, "step": step,
            "qp_iterations": spent["qp_iterations"] - qp_before, "qp_status": qp.status,
            "qp_eps": settings.get("eps_abs"), "qp_accurate": qp.accurate,
            "confirmation": confirming, "correction": corrected,
        })
        confirming = False
        why = ""
        if small:
            why = "predicted decrease below tolerance"
        if accept:
            X, U, J, worst = X_new, U_new, J_new, worst_new
            dl_rel = max(dL, 0.0) / (1.0 + abs(J))
            if step <= opt.step_tol:
                why = "step below tolerance"
        if why and step >= BINDING * eta and eta < opt.trust_radius \
                and J < J_confirmed - opt.decrease_tol * (1.0 + abs(J)):
            # met at a small radius: confirm at the initial one before stopping
            confirming, J_confirmed, eta = True, J, opt.trust_radius
            continue
        if why:
            status, message = _stationary(worst, opt, why)
            if status == "converged" or lam >= opt.penalty_max:
                break
            # Stationary but infeasible: lambda may be below the multipliers, so the
            # penalty is not yet exact. Raise it and carry on from the same reference.
            lam = min(lam * opt.penalty_growth, opt.penalty_max)
            J, J_confirmed = merit(mesh, X, U, lam, mu_v)[0], np.inf  # a new merit
            status, message = "max_iter", f"no convergence in {opt.max_iter} SCP iterations"
        eta = eta_new
        if eta < opt.trust_min:
            status, message = "trust_region_collapsed", f"trust radius {eta:.3g} < trust_min"
            break
    stats = {
        "iterations": len(history),
        "qp_iterations": spent["qp_iterations"],
        "canonicalisation_s": spent["canonicalisation_s"],
        "build_s": sub.build_s,
        "qp_solver_s": spent["qp_solver_s"],
        "qp_wall_s": spent["qp_wall_s"],
        "linearise_s": lin_s,
        "objective": mesh.cost(U),
        "penalised_objective": J,
        "penalty_weight": lam,
        "infeasibility": worst,
        "qp_resolves": resolves,
        "corrections": n_soc,
        "corrections_used": n_soc_used,
    }
    return SCvxOutcome(X, U, status == "converged", status, message, stats, history)
