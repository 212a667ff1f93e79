"""The convex subproblem of one SCP iteration, a cvxpy problem built once per mesh.

With the reference (Xr, Ur) and its linearisation f ~ c_k + A_k x + B_k u,
g ~ e_k + G_k x + H_k u (the affine parts c, e absorb f(Xr,Ur) - A Xr - B Ur), solve

    min   sum_k w_k 1/2 u_k' R u_k + lambda sum(Vp + Vn + S) + mu_v/2 |(Vp, Vn, S)|^2
          + mu/2 |(X, U) - (Xr, Ur)|^2
    s.t.  x_{k+1} - x_k - h/2 (flin_k + flin_{k+1}) = Vp_k - Vn_k   k = 0..N-1
          glin_k <= S_k                                          k = 0..N
          Vp, Vn, S >= 0,  x_0 = x^i,  x_N = x^f
          Xr - eta <= X <= Xr + eta
          max(Ur - eta, -u_max) <= U <= min(Ur + eta, u_max)     (trust region and torque box)

Variables X (K, nx), U (K, nu), the virtual control split in its positive and negative
parts Vp, Vn (N, nx) and the buffers S (K, ng). At the optimum Vp Vn = 0, so the penalty
is lambda |V| + mu_v/2 V^2 per entry (and lambda s + mu_v/2 s^2 on the buffers): an
exact penalty still (its slope at 0 is lambda), with curvature mu_v in every virtual
variable. That curvature is for OSQP: with the pure L1 penalty and the abs() epigraph
variables cvxpy adds for it, the subproblem is LP-like in the virtual variables and ADMM
needed ~50,000 iterations per QP on table1, N=20 (see ``SCPOptions.virtual_quadratic``).
The bounds are written as bounds (no abs()), so cvxpy adds no epigraph variable at all.

Parameters (cvxpy ``Parameter``, so a re-solve only refreshes the QP data; the problem
is DPP): c (K, nx), the structural nonzeros of A (K, nnz_A) and B (K, nnz_B), e (K, ng),
those of G and H, the bounds on X and U, mu Xr and mu Ur (the proximal term is expanded
as mu/2 |X|^2 - (mu Xr) . X + const, which is DPP), lambda, mu and mu_v. Each linearised
row is sum over nonzeros (i, j) of multiply(A[:, nz], X[:, j]).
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
    qp_solver_s: float
    """QP solver setup + solve time (s) (OSQP or Clarabel)."""
    compile_s: float
    """cvxpy canonicalisation (first solve) or parameter refresh (re-solves) time (s)."""
    wall_s: float
    """Wall time of the cvxpy call, parameter refresh included (s)."""
    accurate: bool = True
    """Clarabel (interior point to its tolerances) or an OSQP answer whose polishing
    succeeded (exact for the guessed active set); False for a plain ADMM answer, accurate
    only to OSQP's eps."""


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
        ent = self._entries = [mesh.entries(i) for i in range(len(mesh.sparsity))]
        self.X = cp.Variable((K, nx), name="X")
        self.U = cp.Variable((K, nu), name="U")
        self.Vp = cp.Variable((N, nx), nonneg=True, name="Vp")
        self.Vn = cp.Variable((N, nx), nonneg=True, name="Vn")
        self.c = cp.Parameter((K, nx), name="c")
        self.A = cp.Parameter((K, max(len(ent[0]), 1)), name="A")
        self.B = cp.Parameter((K, max(len(ent[1]), 1)), name="B")
        self.X_lo = cp.Parameter((K, nx), name="X_lo")
        self.X_hi = cp.Parameter((K, nx), name="X_hi")
        self.U_lo = cp.Parameter((K, nu), name="U_lo")
        self.U_hi = cp.Parameter((K, nu), name="U_hi")
        self.mu_Xr = cp.Parameter((K, nx), name="mu_Xr")
        self.mu_Ur = cp.Parameter((K, nu), name="mu_Ur")
        self.lam = cp.Parameter(nonneg=True, name="lambda")
        self.mu = cp.Parameter(nonneg=True, name="mu")
        self.mu_v = cp.Parameter(nonneg=True, name="mu_v")
        fcols = _affine(self.c, [self.A, self.B], ent[:2], [self.X, self.U], nx)
        F = cp.vstack(fcols).T
        self.defect = self.X[1:] - self.X[:-1] - 0.5 * mesh.h * (F[1:] + F[:-1])
        cons = [
            self.defect == self.Vp - self.Vn,
            self.X[0] == ocp.x_start,
            self.X[-1] == ocp.x_end,
            self.X >= self.X_lo,
            self.X <= self.X_hi,
            self.U >= self.U_lo,
            self.U <= self.U_hi,
        ]
        W = np.outer(mesh.weights, 0.5 * ocp.R)
        self.cost = cp.sum(cp.multiply(W, cp.square(self.U)))
        l1 = cp.sum(self.Vp) + cp.sum(self.Vn)
        l2 = cp.sum_squares(self.Vp) + cp.sum_squares(self.Vn)
        self.glin = None
        if ng:
            self.S = cp.Variable((K, ng), nonneg=True, name="S")
            self.e = cp.Parameter((K, ng), name="e")
            self.G = cp.Parameter((K, max(len(ent[2]), 1)), name="G")
            self.H = cp.Parameter((K, max(len(ent[3]), 1)), name="H")
            gcols = _affine(self.e, [self.G, self.H], ent[2:], [self.X, self.U], ng)
            self.glin = cp.vstack(gcols).T
            cons.append(self.glin <= self.S)
            l1 = l1 + cp.sum(self.S)
            l2 = l2 + cp.sum_squares(self.S)
        # mu/2 |X - Xr|^2 without its constant mu/2 |Xr|^2 (mu * sum_squares(X - Xr) is
        # a product of parameter expressions, not DPP).
        prox = (0.5 * self.mu * (cp.sum_squares(self.X) + cp.sum_squares(self.U))
                - cp.sum(cp.multiply(self.mu_Xr, self.X))
                - cp.sum(cp.multiply(self.mu_Ur, self.U)))
        self.problem = cp.Problem(
            cp.Minimize(self.cost + self.lam * l1 + 0.5 * self.mu_v * l2 + prox), cons
        )
        if not self.problem.is_dpp():
            raise TypeError(f"{ocp.name}: the SCP subproblem is not DPP")
        self.build_s = time.perf_counter() - t0

    def set_reference(
        self, X: np.ndarray, U: np.ndarray, eta: float, lam: float, mu: float = 0.0,
        mu_v: float = 0.0,
    ) -> None:
        """Linearise about (X, U) and write every parameter (trust radius eta, penalty
        weights lam and mu_v, proximal weight mu)."""
        lin = self.mesh.linearise(X, U)
        f, A, B = lin[:3]
        self.A.value = _pad(A)
        self.B.value = _pad(B)
        g = None
        if self.glin is not None:
            g, G, H = lin[3:]
            self.G.value = _pad(G)
            self.H.value = _pad(H)
        self._expand_about(X, U, f, g)
        u_max = self.mesh.ocp.u_max
        self.X_lo.value = X - eta
        self.X_hi.value = X + eta
        self.U_lo.value = np.maximum(U - eta, -u_max)
        self.U_hi.value = np.minimum(U + eta, u_max)
        self.mu_Xr.value = mu * X
        self.mu_Ur.value = mu * U
        self.lam.value = lam
        self.mu.value = mu
        self.mu_v.value = mu_v

    def set_correction(self, Xp: np.ndarray, Up: np.ndarray) -> None:
        """Second-order correction of a trial point (Xp, Up) (Fletcher's SOC): keep the
        Jacobians, trust box and weights of the last ``set_reference`` and move the affine
        parts so that the linearised f and g equal the nonlinear ones at the trial point:
        f ~ f(Xp, Up) + A (x - xp) + B (u - up), g likewise. A solve then returns the
        trial step corrected for the defects and constraint violations that the
        linearisation's curvature left at the trial point."""
        g = self.mesh.constraints(Xp, Up) if self.glin is not None else None
        self._expand_about(Xp, Up, self.mesh.dynamics(Xp, Up), g)

    def _expand_about(self, X: np.ndarray, U: np.ndarray, f: np.ndarray,
                      g: np.ndarray | None) -> None:
        """The affine parts c = f - A X - B U and e = g - G X - H U, with the Jacobian
        parameters as set: the linearisation takes the values f, g at (X, U)."""
        ent = self._entries
        self.c.value = (f - _apply(self.A.value, ent[0], X, f.shape[1])
                        - _apply(self.B.value, ent[1], U, f.shape[1]))
        if g is not None:
            self.e.value = (g - _apply(self.G.value, ent[2], X, g.shape[1])
                            - _apply(self.H.value, ent[3], U, g.shape[1]))

    def violations(self) -> tuple[float, float]:
        """(sum, sum of squares) of |V| and max(0, glin) at the current variable values,
        V the linearised defect."""
        d = self.defect.value
        gp = np.maximum(self.glin.value, 0.0) if self.glin is not None else np.zeros(0)
        return float(np.abs(d).sum() + gp.sum()), float((d**2).sum() + (gp**2).sum())

    def linear_violation(self) -> float:
        """sum |V| + sum max(0, glin) at the current variable values."""
        return self.violations()[0]

    def solve(self, settings: dict, solver: str = "OSQP") -> QPOutcome:
        """Solve with ``solver`` ('OSQP' warm-started from the previous solution and
        reusing its set-up, or 'CLARABEL') and its ``settings``."""
        t0 = time.perf_counter()
        _force_bounds_update(self.problem)
        try:
            self.problem.solve(solver=solver, warm_start=True, **settings)
        except cp.error.SolverError as exc:
            return QPOutcome(f"solver_error: {exc}", None, None, np.inf, 0, 0.0, 0.0,
                             time.perf_counter() - t0, False)
        wall = time.perf_counter() - t0
        compile_s = float(getattr(self.problem, "compilation_time", 0.0) or 0.0)
        st = self.problem.solver_stats
        qp_solver_s = (st.solve_time or 0.0) + (st.setup_time or 0.0)
        status = self.problem.status
        accurate = True
        if solver == "OSQP":
            info = getattr(st.extra_stats, "info", None)
            accurate = getattr(info, "status_polish", 0) == 1
        if self.X.value is None:
            return QPOutcome(status, None, None, np.inf, st.num_iters or 0, qp_solver_s, compile_s,
                             wall, False)
        l1, l2 = self.violations()
        predicted = (float(self.cost.value) + float(self.lam.value) * l1
                     + 0.5 * float(self.mu_v.value) * l2)
        return QPOutcome(status, self.X.value.copy(), self.U.value.copy(), predicted,
                         int(st.num_iters or 0), qp_solver_s, compile_s, wall, accurate)


def _apply(coef: np.ndarray, entries, Z: np.ndarray, rows: int) -> np.ndarray:
    """sum_nz coef[:, nz] Z[:, j] into column i: the Jacobian times Z at every node."""
    out = np.zeros((Z.shape[0], rows))
    for nz, (i, j) in enumerate(entries):
        out[:, i] += coef[:, nz] * Z[:, j]
    return out


def _pad(a: np.ndarray) -> np.ndarray:
    return a if a.shape[1] else np.zeros((a.shape[0], 1))


def _force_bounds_update(problem: cp.Problem) -> None:
    """Make cvxpy's warm-started OSQP re-solve pass l and u together.

    cvxpy 1.9 re-uses the cached OSQP object (no new set-up: only ``OSQP.update`` of the
    changed q, l, u, Ax; a new Ax is a numeric refactorisation) and calls ``update`` with
    only the bound vectors that changed. OSQP 1.1 rejects an update of u alone ('Problem
    data validation' on stderr) and then silently re-solves the old problem: that is a
    trust-radius change. It rejects l alone too (a re-solve of the same data at another
    eps: harmless, the old problem is the same, but the error is printed). Both cached
    vectors are therefore marked stale, so both are always passed.
    """
    cache = getattr(problem, "_solver_cache", None) or {}
    if "OSQP" in cache:
        solver, data, results = cache["OSQP"]
        data = dict(data)
        data["l"] = np.full_like(data["l"], np.nan)
        data["u"] = np.full_like(data["u"], np.nan)
        cache["OSQP"] = (solver, data, results)
