"""The convex subproblem of one SCP iteration, a cvxpy problem built once per mesh.

With the reference (Xr, Ur) and its linearisation f ~ c_k + A_k x + B_k u,
g ~ e_k + G_k x + H_k u (the affine parts c, e absorb f(Xr,Ur) - A Xr - B Ur), solve

    min   sum_k w_k 1/2 u_k' R u_k + lambda (sum |V| + sum S) + mu/2 |(X, U) - (Xr, Ur)|^2
    s.t.  x_{k+1} - x_k - h/2 (flin_k + flin_{k+1}) = V_k     k = 0..N-1  (virtual control)
          glin_k <= S_k,  S_k >= 0                           k = 0..N    (virtual buffers)
          |u_k| <= u_max,  x_0 = x^i,  x_N = x^f
          |X - Xr| <= eta,  |U - Ur| <= eta                  (infinity-norm trust region)

Variables X (K, nx), U (K, nu), V (N, nx), S (K, ng). Parameters (cvxpy ``Parameter``,
so a re-solve only refreshes the OSQP data; the problem is DPP): c (K, nx), the structural
nonzeros of A (K, nnz_A) and B (K, nnz_B), e (K, ng), those of G and H, Xr, Ur, eta,
lambda and mu. Each linearised row is sum over nonzeros (i, j) of multiply(A[:, nz], X[:, j]).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from .ocp import Mesh


@dataclass(frozen=True)
class QPOutcome:
    """One subproblem solve."""

    status: str
    """cvxpy status ('optimal', 'optimal_inaccurate', 'infeasible', ...)."""
    X: np.ndarray | None
    """(K, nx) new state trajectory."""
    U: np.ndarray | None
    """(K, nu) new controls."""
    predicted: float
    """Penalised cost of the linearised problem at the solution, L(z*)."""
    iterations: int
    """QP solver iterations (ADMM for OSQP, interior-point for Clarabel)."""
    osqp_s: float
    """QP solver setup + solve time (s) (OSQP or Clarabel)."""
    compile_s: float
    """cvxpy canonicalisation (first solve) or parameter refresh (re-solves) time (s)."""
    wall_s: float
    """Wall time of the cvxpy call, parameter refresh included (s)."""


def _affine(c, coef, entries, Z_list, rows):
    """Columns of c + sum_nz coef[:, nz] * Z[entry col] as a list of (K,) expressions."""
    cols = [c[:, i] for i in range(rows)]
    for coef_p, ent, Z in zip(coef, entries, Z_list, strict=True):
        for nz, (i, j) in enumerate(ent):
            cols[i] = cols[i] + cp.multiply(coef_p[:, nz], Z[:, j])
    return cols


class Subproblem:
    """The parametrised convex subproblem on a ``Mesh`` (see module docstring)."""

    def __init__(self, mesh: Mesh):
        t0 = time.perf_counter()
        self.mesh = mesh
        ocp, K, N = mesh.ocp, mesh.K, mesh.N
        nx, nu, ng = ocp.nx, ocp.nu, ocp.ng
        ent = [mesh.entries(i) for i in range(len(mesh.sparsity))]
        self.X = cp.Variable((K, nx), name="X")
        self.U = cp.Variable((K, nu), name="U")
        self.V = cp.Variable((N, nx), name="V")
        self.dX = cp.Variable((K, nx), name="dX")  # the step, so that mu * |step|^2 is DPP
        self.dU = cp.Variable((K, nu), name="dU")
        self.c = cp.Parameter((K, nx), name="c")
        self.A = cp.Parameter((K, max(len(ent[0]), 1)), name="A")
        self.B = cp.Parameter((K, max(len(ent[1]), 1)), name="B")
        self.Xr = cp.Parameter((K, nx), name="Xr")
        self.Ur = cp.Parameter((K, nu), name="Ur")
        self.eta = cp.Parameter(nonneg=True, name="eta")
        self.lam = cp.Parameter(nonneg=True, name="lambda")
        self.mu = cp.Parameter(nonneg=True, name="mu")
        fcols = _affine(self.c, [self.A, self.B], ent[:2], [self.X, self.U], nx)
        F = cp.vstack(fcols).T
        self.defect = self.X[1:] - self.X[:-1] - 0.5 * mesh.h * (F[1:] + F[:-1])
        cons = [
            self.defect == self.V,
            self.X[0] == ocp.x_start,
            self.X[-1] == ocp.x_end,
            cp.abs(self.U) <= np.tile(ocp.u_max, (K, 1)),
            self.dX == self.X - self.Xr,
            self.dU == self.U - self.Ur,
            cp.abs(self.dX) <= self.eta,
            cp.abs(self.dU) <= self.eta,
        ]
        W = np.outer(mesh.weights, 0.5 * ocp.R)
        self.cost = cp.sum(cp.multiply(W, cp.square(self.U)))
        violation = cp.sum(cp.abs(self.V))
        self.glin = None
        if ng:
            self.S = cp.Variable((K, ng), nonneg=True, name="S")
            self.e = cp.Parameter((K, ng), name="e")
            self.G = cp.Parameter((K, max(len(ent[2]), 1)), name="G")
            self.H = cp.Parameter((K, max(len(ent[3]), 1)), name="H")
            gcols = _affine(self.e, [self.G, self.H], ent[2:], [self.X, self.U], ng)
            self.glin = cp.vstack(gcols).T
            cons.append(self.glin <= self.S)
            violation = violation + cp.sum(self.S)
        prox = cp.sum_squares(self.dX) + cp.sum_squares(self.dU)
        self.problem = cp.Problem(
            cp.Minimize(self.cost + self.lam * violation + 0.5 * self.mu * prox), cons
        )
        if not self.problem.is_dpp():
            raise TypeError(f"{ocp.name}: the SCP subproblem is not DPP")
        self.build_s = time.perf_counter() - t0

    def set_reference(
        self, X: np.ndarray, U: np.ndarray, eta: float, lam: float, mu: float = 0.0
    ) -> None:
        """Linearise about (X, U) and write every parameter."""
        lin = self.mesh.linearise(X, U)
        ent = [self.mesh.entries(i) for i in range(len(self.mesh.sparsity))]
        f, A, B = lin[:3]
        self.c.value = f - _apply(A, ent[0], X, f.shape[1]) - _apply(B, ent[1], U, f.shape[1])
        self.A.value = _pad(A)
        self.B.value = _pad(B)
        if self.glin is not None:
            g, G, H = lin[3:]
            self.e.value = g - _apply(G, ent[2], X, g.shape[1]) - _apply(H, ent[3], U, g.shape[1])
            self.G.value = _pad(G)
            self.H.value = _pad(H)
        self.Xr.value = X
        self.Ur.value = U
        self.eta.value = eta
        self.lam.value = lam
        self.mu.value = mu

    def linear_violation(self) -> float:
        """sum |V| + sum max(0, glin) at the current variable values."""
        total = float(np.abs(self.defect.value).sum())
        if self.glin is not None:
            total += float(np.maximum(self.glin.value, 0.0).sum())
        return total

    def solve(self, settings: dict, solver: str = "OSQP") -> QPOutcome:
        """Solve with ``solver`` ('OSQP' warm-started from the previous solution, or
        'CLARABEL') and its ``settings``."""
        t0 = time.perf_counter()
        _force_bounds_update(self.problem)
        try:
            self.problem.solve(solver=solver, warm_start=True, **settings)
        except cp.error.SolverError as exc:
            return QPOutcome(f"solver_error: {exc}", None, None, np.inf, 0, 0.0, 0.0,
                             time.perf_counter() - t0)
        wall = time.perf_counter() - t0
        compile_s = float(getattr(self.problem, "compilation_time", 0.0) or 0.0)
        st = self.problem.solver_stats
        osqp_s = (st.solve_time or 0.0) + (st.setup_time or 0.0)
        status = self.problem.status
        if self.X.value is None:
            return QPOutcome(status, None, None, np.inf, st.num_iters or 0, osqp_s, compile_s, wall)
        predicted = float(self.cost.value) + float(self.lam.value) * self.linear_violation()
        return QPOutcome(status, self.X.value.copy(), self.U.value.copy(), predicted,
                         int(st.num_iters or 0), osqp_s, compile_s, wall)


def _apply(coef: np.ndarray, entries, Z: np.ndarray, rows: int) -> np.ndarray:
    """sum_nz coef[:, nz] Z[:, j] into column i: the Jacobian times Z at every node."""
    out = np.zeros((Z.shape[0], rows))
    for nz, (i, j) in enumerate(entries):
        out[:, i] += coef[:, nz] * Z[:, j]
    return out


def _pad(a: np.ndarray) -> np.ndarray:
    return a if a.shape[1] else np.zeros((a.shape[0], 1))


def _force_bounds_update(problem: cp.Problem) -> None:
    """Make cvxpy's warm-started OSQP re-solve pass l together with u.

    cvxpy 1.9 calls ``OSQP.update(u=...)`` alone when only upper bounds changed (a trust
    radius change), and OSQP 1.1 rejects that call ('Problem data validation') and then
    silently re-solves the old problem. Updating l and u together is accepted, so the
    cached l is marked stale.
    """
    cache = getattr(problem, "_solver_cache", None) or {}
    if "OSQP" in cache:
        solver, data, results = cache["OSQP"]
        data = dict(data)
        data["l"] = np.full_like(data["l"], np.nan)
        cache["OSQP"] = (solver, data, results)
