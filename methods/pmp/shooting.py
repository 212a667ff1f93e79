"""Damped Newton on the shooting equations (transition-matrix method, Bryson & Ho).

Unknowns y (layout written here, unpacked by ``ShootingProblem.nodes``):

    y = (w(tau_0) (2n), z(tau_1) (4n), ..., z(tau_{K-1}) (4n))

with z = (xs, w), tau_k = k tau_f / K; K = 1 is single shooting. Residuals, in the same
scaled units:

    r = (z_end(0) - z_1, ..., z_end(K-2) - z_{K-1}, xs_end(K-1) - xs_f)

where z_end(k) is z integrated over interval k; the Jacobian blocks are the transition
matrices of the variational equations (``PMPSystem.interval``), never finite differences.
Two globalisations of Newton's method: Armijo backtracking (``newton``) and
Levenberg-Marquardt (``levenberg_marquardt``), which copes better with the very
ill-conditioned Jacobian of a long interval.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .system import PMPSystem


@dataclass(frozen=True)
class NewtonOutcome:
    """Result of one Newton solve."""

    y: np.ndarray
    """Last iterate of the unknowns."""
    residual: float
    """max-norm of the scaled residual at y."""
    iterations: int
    """Newton iterations taken."""
    converged: bool
    """residual <= tol."""
    reason: str
    """'converged', 'max_iter', 'line_search', 'not_finite'."""


class ShootingProblem:
    """The shooting equations of one problem for a given system, K and eps."""

    def __init__(self, system: PMPSystem, xs0: np.ndarray, xsf: np.ndarray, tau_f: float,
                 nodes: int):
        self.system = system
        self.xs0 = np.asarray(xs0, dtype=float)
        self.xsf = np.asarray(xsf, dtype=float)
        self.K = nodes
        self.tau = np.linspace(0.0, tau_f, nodes + 1)
        self.h = tau_f / (nodes * system.steps_per_interval)
        self.n = system.n
        self.size = 2 * self.n + (nodes - 1) * 4 * self.n

    def nodes(self, y: np.ndarray) -> list[np.ndarray]:
        """The K starting points z(tau_k) (4n each) from the unknowns y."""
        n2 = 2 * self.n
        out = [np.concatenate([self.xs0, y[:n2]])]
        for k in range(1, self.K):
            a = n2 + (k - 1) * 2 * n2
            out.append(y[a : a + 2 * n2])
        return out

    def residual_only(self, y: np.ndarray, par) -> np.ndarray:
        """Residual r(y) without the Jacobian (the RK4 steps only)."""
        n2, K = 2 * self.n, self.K
        z = self.nodes(y)
        t0 = time.perf_counter()
        ends = [np.array(self.system.flow(z[k], par, self.h)).ravel() for k in range(K)]
        self.system.integration_s += time.perf_counter() - t0
        return np.concatenate([*(ends[k] - z[k + 1] for k in range(K - 1)),
                               ends[-1][:n2] - self.xsf])

    def residual(self, y: np.ndarray, par) -> tuple[np.ndarray, np.ndarray]:
        """Residual r(y) and its Jacobian dr/dy."""
        n2, nz, K = 2 * self.n, 4 * self.n, self.K
        z = self.nodes(y)
        r = np.zeros(self.size)
        J = np.zeros((self.size, self.size))
        for k in range(K):
            fun = self.system.interval_w if k == 0 else self.system.interval
            t0 = time.perf_counter()
            zend, Phi = fun(z[k], par, self.h)
            self.system.integration_s += time.perf_counter() - t0
            zend, Phi = np.array(zend).ravel(), np.array(Phi)
            rows = slice(k * nz, (k + 1) * nz) if k < K - 1 else slice(k * nz, k * nz + n2)
            cols = slice(0, n2) if k == 0 else slice(n2 + (k - 1) * nz, n2 + k * nz)
            if k < K - 1:
                r[rows] = zend - z[k + 1]
                J[rows, cols] = Phi
                J[rows, n2 + k * nz : n2 + (k + 1) * nz] = -np.eye(nz)
            else:
                r[rows] = zend[:n2] - self.xsf
                J[rows, cols] = Phi[:n2]
        return r, J


def _start(sp: ShootingProblem, y0: np.ndarray, par):
    """(y, r, J, None) at the first iterate, or a 'not_finite' outcome in place of None."""
    y = np.array(y0, dtype=float)
    r, J = sp.residual(y, par)
    if not np.all(np.isfinite(r)):
        return y, r, J, NewtonOutcome(y, float("inf"), 0, False, "not_finite")
    return y, r, J, None


def levenberg_marquardt(sp: ShootingProblem, y0: np.ndarray, par, tol: float, max_iter: int,
                        history: list[dict], label: str = "",
                        max_rejections: int = 16) -> NewtonOutcome:
    """Levenberg-Marquardt on the square shooting system (a trust-region Newton).

    Each iteration first tries the Newton step J dy = -r whenever the damping mu has fallen
    to 0; otherwise, and after a rejection, it solves (J'J + mu D) dy = -J'r with
    Marquardt's scaling D = diag(J'J). A trial is accepted when it decreases ||r||_2; then
    mu is divided by 10 (and set to 0 below 1e-10, i.e. Newton again), on a rejection it
    is multiplied by 10 (from 1e-8 at least). The shooting Jacobian of this system is very
    ill-conditioned, so the usual gentle update (mu / 3) leaves the iteration crawling
    along the well-determined directions; dropping back to Newton as soon as it is accepted
    keeps its quadratic rate. ``max_rejections`` rejections in a row end the solve
    ('line_search').

    History rows as in ``newton``, with 'alpha' the damping mu of the accepted step.
    """
    y, r, J, bad = _start(sp, y0, par)
    if bad is not None:
        return bad
    mu = 0.0
    for it in range(max_iter + 1):
        res = float(np.max(np.abs(r)))
        if res <= tol:
            return NewtonOutcome(y, res, it, True, "converged")
        if it == max_iter:
            break
        A, g = J.T @ J, J.T @ r
        D = np.diag(np.maximum(np.diag(A), 1e-300))
        cost = float(r @ r)
        for _ in range(max_rejections):
            try:
                dy = np.linalg.solve(J, -r) if mu == 0.0 else np.linalg.solve(A + mu * D, -g)
            except np.linalg.LinAlgError:
                mu = max(10 * mu, 1e-8)
                continue
            y_try = y + dy
            r_try, J_try = sp.residual(y_try, par)
            if np.all(np.isfinite(r_try)) and float(r_try @ r_try) < cost:
                break
            mu = max(10 * mu, 1e-8)
        else:
            history.append({"stage": label, "eps": float(par[0]), "iter": it, "residual": res,
                            "step": 0.0, "alpha": 0.0})
            return NewtonOutcome(y, res, it, False, "line_search")
        history.append({"stage": label, "eps": float(par[0]), "iter": it, "residual": res,
                        "step": float(np.max(np.abs(dy))), "alpha": mu})
        mu = mu / 10 if mu > 1e-10 else 0.0
        y, r, J = y_try, r_try, J_try
    return NewtonOutcome(y, float(np.max(np.abs(r))), max_iter, False, "max_iter")


def newton(sp: ShootingProblem, y0: np.ndarray, par, tol: float, max_iter: int,
           min_alpha: float, history: list[dict], label: str = "") -> NewtonOutcome:
    """Newton with backtracking on ||r||_2 (Armijo), so that a poor guess cannot diverge.

    Appends one dict per iteration to ``history`` (par = ``system.parameters``): stage, eps, iter,
    residual (max-norm before the step), step (max-norm of the accepted step), alpha.
    """
    y, r, J, bad = _start(sp, y0, par)
    if bad is not None:
        return bad
    for it in range(max_iter + 1):
        res = float(np.max(np.abs(r)))
        if res <= tol:
            return NewtonOutcome(y, res, it, True, "converged")
        if it == max_iter:
            break
        try:
            dy = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            dy = np.linalg.lstsq(J, -r, rcond=None)[0]
        norm0 = np.linalg.norm(r)
        alpha = 1.0
        while True:
            y_try = y + alpha * dy
            r_try, J_try = sp.residual(y_try, par)
            if np.all(np.isfinite(r_try)) and np.linalg.norm(r_try) <= (1 - 1e-4 * alpha) * norm0:
                break
            alpha *= 0.5
            if alpha < min_alpha:
                history.append({"stage": label, "eps": float(par[0]), "iter": it, "residual": res,
                                "step": 0.0, "alpha": 0.0})
                return NewtonOutcome(y, res, it, False, "line_search")
        history.append({"stage": label, "eps": float(par[0]), "iter": it, "residual": res,
                        "step": float(np.max(np.abs(alpha * dy))), "alpha": alpha})
        y, r, J = y_try, r_try, J_try
    return NewtonOutcome(y, float(np.max(np.abs(r))), max_iter, False, "max_iter")
