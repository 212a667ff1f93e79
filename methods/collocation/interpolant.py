"""The scheme's own torque interpolant, which also carries the NLP vectors for warm starts."""

from __future__ import annotations

import numpy as np

from .schemes import SchemeTable, lagrange_coefficients


class SchemeInterpolant:
    """t -> Q(t) (N m): per mesh interval, the Lagrange polynomial of the scheme through the
    controls at ``table.control_points`` (linear for trapezoidal, quadratic for
    Hermite-Simpson, degree-1 through the Radau points for LGR).

    Attributes besides the call: ``key`` (the transcription it came from) and ``w``,
    ``lam_x``, ``lam_g`` (IPOPT's primal and dual solution) used to warm-start a re-solve on
    the same transcription.
    """

    def __init__(self, t, Q, table: SchemeTable, N: int, key, w, lam_x, lam_g):
        self.t = np.asarray(t, dtype=float)
        self.Q = np.asarray(Q, dtype=float)
        self.table, self.N, self.key = table, N, key
        self.w, self.lam_x, self.lam_g = w, lam_x, lam_g
        self._nodes = table.c[list(table.control_points)]
        self._coef = lagrange_coefficients(self._nodes).T  # one row per power, highest first
        self._cp = np.array(table.control_points)
        self._h = self.t[-1] / N

    def __call__(self, t: float) -> np.ndarray:
        k = int(np.clip(np.floor(t / self._h), 0, self.N - 1))
        s = t / self._h - k
        # the basis at s by Horner's rule, as numpy's polyval evaluates each polynomial
        # (the evaluator calls this ~5000 times a run; lagrange_matrix took 30 us a call)
        ell = np.zeros(len(self._nodes))
        for row in self._coef:
            ell = ell * s + row
        return ell @ self.Q[k * self.table.m + self._cp]
