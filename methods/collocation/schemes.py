"""Collocation schemes as tables of coefficients on one mesh interval.

Every scheme places m + 1 points on an interval at local times c (c[0] = 0, c[m] = 1; the
end point is the next interval's start) and writes its defects linearly in the point states
X_j and their time derivatives F_j = f(X_j, U_j):

    defect_r = sum_j A[r, j] X_j - h sum_j B[r, j] F_j = 0,   r = 0..rows-1,

with h the interval length. The running cost is h sum_j weights[j] L_j. Controls live at
every point; within an interval the control interpolant is the Lagrange polynomial through
the points listed in ``control_points``.

Costate estimates (see ``costate_rows``): for defects written as above and CasADi's
Lagrangian f + lam_g' g, the multiplier of row r divided by ``scale`` approximates the
maximum-principle costate w (H = w'f - L) at local time ``at``.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from gaitbench.problems.interpolant import PiecewiseLagrange, lagrange_basis


@dataclass(frozen=True)
class SchemeTable:
    """Coefficients of one scheme on the unit interval."""

    name: str
    """Scheme name (the option value)."""
    c: np.ndarray
    """(m+1,) local times of the points, c[0] = 0, c[-1] = 1."""
    A: np.ndarray
    """(rows, m+1) state coefficients of the defects."""
    B: np.ndarray
    """(rows, m+1) derivative coefficients of the defects (times h)."""
    weights: np.ndarray
    """(m+1,) quadrature weights of the running cost (sum 1)."""
    control_points: tuple[int, ...]
    """Local points whose controls define the control polynomial of an interval."""
    costate_rows: tuple[tuple[int, float, np.ndarray], ...]
    """(defect row, local time, scale): multiplier / scale ~ w at that time."""

    @property
    def m(self) -> int:
        """Points per interval not shared with the next interval."""
        return len(self.c) - 1

    def point_weights(self, N: int) -> np.ndarray:
        """(N m + 1,) quadrature weight of each point of an N-interval mesh, in units of h
        (a point shared by two intervals gets both weights)."""
        m = self.m
        qw = np.zeros(N * m + 1)
        for k in range(N):
            qw[k * m : k * m + m + 1] += self.weights
        return qw

    def torque_rule(self, N: int, span: float) -> PiecewiseLagrange:
        """The control interpolant of an N-interval mesh of [0, span] as a method-neutral
        rule: per interval k, the Lagrange polynomial through the controls of its points
        ``control_points`` (point k m + j of the mesh)."""
        cp = self.control_points
        return PiecewiseLagrange(
            span=float(span), intervals=int(N),
            local_nodes=tuple(float(c) for c in self.c[list(cp)]),
            index=tuple(tuple(k * self.m + j for j in cp) for k in range(N)),
        )

    def point_times(self, N: int) -> np.ndarray:
        """(N m + 1,) times of the points of an N-interval mesh, in units of h (0 .. N)."""
        local = np.asarray(self.c[:-1], dtype=float)
        return np.append((np.arange(N)[:, None] + local[None, :]).ravel(), float(N))


def lagrange_matrix(nodes, at) -> np.ndarray:
    """(len(at), len(nodes)) values of the Lagrange basis on ``nodes`` at times ``at``."""
    basis = lagrange_basis(nodes)
    return np.array([[b(t) for b in basis] for t in np.atleast_1d(at)])


def trapezoidal() -> SchemeTable:
    """x_{k+1} - x_k - h/2 (f_k + f_{k+1}) = 0; linear controls."""
    return SchemeTable(
        "trapezoidal",
        c=np.array([0.0, 1.0]),
        A=np.array([[-1.0, 1.0]]),
        B=np.array([[0.5, 0.5]]),
        weights=np.array([0.5, 0.5]),
        control_points=(0, 1),
        costate_rows=((0, 0.5, np.ones(1)),),
    )


def hermite_simpson() -> SchemeTable:
    """Separated Hermite-Simpson: the Simpson defect and the Hermite midpoint defect,
    midpoint state and control as variables; quadratic controls through k, k+1/2, k+1."""
    return SchemeTable(
        "hermite-simpson",
        c=np.array([0.0, 0.5, 1.0]),
        A=np.array([[-1.0, 0.0, 1.0], [-0.5, 1.0, -0.5]]),
        B=np.array([[1 / 6, 4 / 6, 1 / 6], [1 / 8, 0.0, -1 / 8]]),
        weights=np.array([1 / 6, 4 / 6, 1 / 6]),
        control_points=(0, 1, 2),
        costate_rows=((0, 0.5, np.ones(1)),),
    )


def lgr(degree: int) -> SchemeTable:
    """Legendre-Gauss-Radau collocation, differential form, ``degree`` points in (0, 1]
    (the last at 1). States are interpolated through 0 and the Radau points; controls
    through the Radau points only; the multiplier of point i over its quadrature weight
    estimates w there (Garg et al. 2010)."""
    r = np.array(ca.collocation_points(degree, "radau"))
    c = np.concatenate([[0.0], r])
    basis = lagrange_basis(c)
    D = np.array([[b.deriv()(ci) for b in basis] for ci in r])
    w = np.array([np.polyint(b)(1.0) - np.polyint(b)(0.0) for b in lagrange_basis(r)])
    B = np.hstack([np.zeros((degree, 1)), np.eye(degree)])
    return SchemeTable(
        "lgr",
        c=c,
        A=D,
        B=B,
        weights=np.concatenate([[0.0], w]),
        control_points=tuple(range(1, degree + 1)),
        costate_rows=tuple((i, float(r[i]), np.array([w[i]])) for i in range(degree)),
    )


def scheme_table(name: str, degree: int = 3) -> SchemeTable:
    """The table of a scheme option value."""
    if name == "trapezoidal":
        return trapezoidal()
    if name == "hermite-simpson":
        return hermite_simpson()
    if name == "lgr":
        return lgr(degree)
    raise ValueError(f"unknown collocation scheme {name!r}")
