"""The optimal control problem SCP works on, in scaled units, and its trapezoidal mesh.

``ConvexifiableOCP`` is method-internal and generic (the tests use a double integrator and
a pendulum); ``biped_ocp`` builds it from a ``Problem`` with the collocation ``hard``
constraints:

    minimise  J = int_0^tau_f 1/2 sum_i R_i u_i^2 dtau        (eq. 31, R_i = xi_i nu_i^2)
    s.t.      dx/dtau = f(x, u)                                (rhs_scaled, eqs. 13-15)
              g(x, u) <= 0 at every node: -N_A/W, -N_B/W (eqs. 27-28, W the biped's
              weight), joint bounds (23) and clearance/obstacle (25)
              |u_i| <= 1 (torque box), x(0) = x^i, x(tau_f) = x^f (eq. 12)

Trapezoidal transcription on K = N + 1 uniform nodes, step h = tau_f / N:
    defect d_k = x_{k+1} - x_k - h/2 (f_k + f_{k+1}),  k = 0..N-1
    cost       sum_k w_k 1/2 sum_i R_i u_{k,i}^2,  w = h (1/2, 1, ..., 1, 1/2).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from gaitbench.problems.problem import Problem


@dataclass(frozen=True)
class ConvexifiableOCP:
    """A fixed-horizon OCP with quadratic control cost, box controls and smooth f, g."""

    name: str
    """Label for messages."""
    f: ca.Function
    """f(x, u) -> dx/dtau (nx)."""
    g: ca.Function | None
    """g(x, u) -> (ng) path constraints g <= 0 at the nodes, or None."""
    R: np.ndarray
    """(nu,) cost weights: L = 1/2 sum R_i u_i^2."""
    u_max: np.ndarray
    """(nu,) box |u_i| <= u_max_i."""
    x_start: np.ndarray
    """(nx,) initial state."""
    x_end: np.ndarray
    """(nx,) final state."""
    horizon: float
    """tau_f, length of the time interval."""

    @property
    def nx(self) -> int:
        """State dimension."""
        return self.f.size1_in(0)

    @property
    def nu(self) -> int:
        """Control dimension."""
        return self.f.size1_in(1)

    @property
    def ng(self) -> int:
        """Number of path constraints per node."""
        return 0 if self.g is None else self.g.size1_out(0)


class Mesh:
    """Trapezoidal mesh of an OCP with K = N + 1 nodes; nonlinear evaluations over it.

    Arrays are node-major: X (K, nx), U (K, nu). ``linearise`` maps one CasADi function
    (values and Jacobians by AD) over all nodes with ``Function.map``.
    """

    def __init__(self, ocp: ConvexifiableOCP, N: int):
        self.ocp, self.N, self.K = ocp, N, N + 1
        self.h = ocp.horizon / N
        w = np.full(self.K, self.h)
        w[0] = w[-1] = 0.5 * self.h
        self.weights = w
        x = ca.SX.sym("x", ocp.nx)
        u = ca.SX.sym("u", ocp.nu)
        fx = ocp.f(x, u)
        outs = [fx, ca.jacobian(fx, x), ca.jacobian(fx, u)]
        if ocp.g is not None:
            gx = ocp.g(x, u)
            outs += [gx, ca.jacobian(gx, x), ca.jacobian(gx, u)]
        # Only the structural nonzeros become subproblem parameters.
        self.sparsity = [o.sparsity() for o in outs[1:3] + outs[4:6]]
        flat = [outs[0], outs[1].nz[:], outs[2].nz[:]]
        if ocp.g is not None:
            flat += [outs[3], outs[4].nz[:], outs[5].nz[:]]
        lin = ca.Function("scp_linearisation", [x, u], flat)
        self._lin = lin.map(self.K)
        self._f = ocp.f.map(self.K)
        self._g = ocp.g.map(self.K) if ocp.g is not None else None

    def entries(self, which: int) -> list[tuple[int, int]]:
        """(row, col) of the nonzeros of Jacobian ``which``: 0 df/dx, 1 df/du, 2 dg/dx,
        3 dg/du, in the order of the flattened parameter columns."""
        sp = self.sparsity[which]
        return list(zip(*sp.get_triplet(), strict=True))

    def linearise(self, X: np.ndarray, U: np.ndarray) -> list[np.ndarray]:
        """Values and Jacobian nonzeros at every node, each (K, .):
        f, df/dx, df/du[, g, dg/dx, dg/du]."""
        outs = self._lin(X.T, U.T)
        return [np.array(o).T for o in outs]

    def dynamics(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """f at the nodes (K, nx)."""
        return np.array(self._f(X.T, U.T)).T

    def defects(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """Trapezoidal defects (N, nx)."""
        F = self.dynamics(X, U)
        return X[1:] - X[:-1] - 0.5 * self.h * (F[1:] + F[:-1])

    def constraints(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        """g at the nodes (K, ng), imposed at every node, the two end nodes included."""
        if self._g is None:
            return np.zeros((self.K, 0))
        return np.array(self._g(X.T, U.T)).T

    def cost(self, U: np.ndarray) -> float:
        """Quadrature of 1/2 sum R u^2."""
        return float(self.weights @ (0.5 * (U**2) @ self.ocp.R))


def biped_ocp(problem: Problem, contact: bool = True) -> ConvexifiableOCP:
    """The ``hard`` formulation of a scenario in scaled units (see module docstring).

    Args:
        problem: the scenario.
        contact: impose N_A, N_B >= 0; False drops those two rows (a diagnostic relaxation,
            no longer the collocation ``hard`` problem).
    """
    m = problem.model
    n = problem.n
    sc = m.scaling
    xs = ca.SX.sym("xs", 2 * n)
    u = ca.SX.sym("u", n)
    x_si = ca.vertcat(xs[:n], xs[n:] * sc.momentum)
    Q = u * ca.DM(problem.torque_max)
    NA, NB, _ = m.contact_state(x_si, Q)
    weight = m.params.total_mass * m.params.gravity
    contact_rows = [-NA / weight, -NB / weight] if contact else []
    g = ca.vertcat(*contact_rows, problem.state_constraints(xs[:n]))
    nu = np.array(sc.nu)
    return ConvexifiableOCP(
        name=problem.name if contact else f"{problem.name} (no contact rows)",
        f=m.rhs_scaled,
        g=ca.Function("hard_constraints", [xs, u], [g], ["xs", "u"], ["g"]),
        R=problem.xi * nu**2,
        u_max=np.ones(n),
        x_start=m.scale_state(problem.x0),
        x_end=m.scale_state(problem.xf),
        horizon=problem.duration / sc.time,
    )
