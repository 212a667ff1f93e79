"""IPOPT on exactly the NLP that SCP convexifies: the reference for cost and timing.

Decision vector z = (vec X, vec U) with X (K, nx) and U (K, nu) stored node-major
(z[k*nx + i] = X[k, i]); constraints, in this order: the N*nx trapezoidal defects = 0,
the K*ng path constraints g <= 0, the end states = 0.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .ocp import Mesh

WARM_START = {"mu_init": 1e-6, "bound_push": 1e-8, "bound_frac": 1e-8}
"""IPOPT options for a primal start at a (near-)optimal point: a small initial barrier
parameter and bound push, so that IPOPT does not first move the point into the interior.
With the defaults (mu_init 0.1) IPOPT from SCP's converged table2 N=50 point went back to
its own other optimum (0.122035, 49 iterations) instead of staying (see ``bench``)."""


@dataclass(frozen=True)
class ReferenceOutcome:
    """An IPOPT solve of the mesh NLP."""

    X: np.ndarray
    """(K, nx) states."""
    U: np.ndarray
    """(K, nu) controls."""
    success: bool
    """IPOPT reported success."""
    status: str
    """IPOPT return status."""
    cost: float
    """``Mesh.cost(U)``."""
    infeasibility: float
    """max |defect|, |end-state error| and g+ at the returned point."""
    stats: dict = field(default_factory=dict)
    """iterations, build_s, solve_s, t_wall_* of IPOPT."""
    lam_x: np.ndarray | None = None
    """IPOPT's bound multipliers (the layout of z)."""
    lam_g: np.ndarray | None = None
    """IPOPT's constraint multipliers (defects, path constraints, end states; module
    docstring order)."""


def ipopt_reference(
    mesh: Mesh, X0: np.ndarray, U0: np.ndarray, ipopt: dict | None = None
) -> ReferenceOutcome:
    """Solve the mesh NLP with IPOPT (exact Hessian, MUMPS) from (X0, U0).

    Args:
        mesh: the SCP mesh (same defects, constraints and cost as the subproblem's).
        X0, U0: starting trajectory (K, nx), (K, nu).
        ipopt: IPOPT options overriding the defaults (tol 1e-8); ``WARM_START`` for a
            start at a (near-)optimal point.

    Returns:
        The ``ReferenceOutcome``.
    """
    t0 = time.perf_counter()
    ocp, K, N = mesh.ocp, mesh.K, mesh.N
    nx, nu = ocp.nx, ocp.nu
    z = ca.MX.sym("z", K * (nx + nu))
    X = ca.reshape(z[: K * nx], nx, K)  # column k = node k
    U = ca.reshape(z[K * nx:], nu, K)
    F = ocp.f.map(K)(X, U)
    d = X[:, 1:] - X[:, :-1] - 0.5 * mesh.h * (F[:, 1:] + F[:, :-1])
    cons = [ca.vec(d)]
    if ocp.g is not None:
        cons.append(ca.vec(ocp.g.map(K)(X, U)))
    cons += [X[:, 0] - ocp.x_start, X[:, -1] - ocp.x_end]
    w = ca.DM(mesh.weights).T
    cost = ca.sum2(w * ca.sum1(0.5 * ca.DM(ocp.R) * U**2))
    g = ca.vertcat(*cons)
    n_eq = N * nx
    n_g = K * ocp.ng
    lbg = np.r_[np.zeros(n_eq), -np.inf * np.ones(n_g), np.zeros(2 * nx)]
    ubg = np.zeros(g.size1())
    ubx = np.r_[np.full(K * nx, np.inf), np.tile(ocp.u_max, K)]
    opts = {"ipopt.tol": 1e-8, "ipopt.print_level": 0, "print_time": False,
            "ipopt.sb": "yes", "ipopt.linear_solver": "mumps"}
    opts.update({f"ipopt.{k}": v for k, v in (ipopt or {}).items()})
    solver = ca.nlpsol("scp_reference", "ipopt", {"x": z, "f": cost, "g": g},
                       {**opts, "expand": True})
    build_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    sol = solver(x0=np.r_[X0.ravel(), U0.ravel()], lbx=-ubx, ubx=ubx, lbg=lbg, ubg=ubg)
    solve_s = time.perf_counter() - t1
    st = solver.stats()
    zopt = np.array(sol["x"]).ravel()
    Xo = zopt[: K * nx].reshape(K, nx)
    Uo = zopt[K * nx:].reshape(K, nu)
    worst = float(max(np.abs(mesh.defects(Xo, Uo)).max(), np.abs(Xo[0] - ocp.x_start).max(),
                      np.abs(Xo[-1] - ocp.x_end).max()))
    if ocp.g is not None:
        worst = max(worst, float(np.maximum(mesh.constraints(Xo, Uo), 0.0).max()))
    stats = {"iterations": int(st["iter_count"]), "build_s": build_s, "solve_s": solve_s}
    stats.update({k: v for k, v in st.items() if k.startswith("t_wall")})
    return ReferenceOutcome(Xo, Uo, bool(st["success"]), str(st["return_status"]),
                            mesh.cost(Uo), worst, stats, np.array(sol["lam_x"]).ravel(),
                            np.array(sol["lam_g"]).ravel())


def largest_penalised_multiplier(mesh: Mesh, out: ReferenceOutcome) -> float:
    """The largest |multiplier| of a defect or path constraint at IPOPT's answer: SCP's L1
    penalty (``SCPOptions.penalty_weight``) is exact at that point only if it is larger."""
    n = mesh.N * mesh.ocp.nx + mesh.K * mesh.ocp.ng
    if out.lam_g is None:
        return float("nan")
    return float(np.abs(out.lam_g[:n]).max())
