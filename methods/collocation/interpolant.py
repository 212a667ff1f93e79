"""The scheme's own torque interpolant, which also carries the NLP vectors for warm starts."""

from __future__ import annotations

import numpy as np

from .schemes import SchemeTable


class SchemeInterpolant:
    """t -> Q(t) (N m): per mesh interval, the Lagrange polynomial of the scheme through the
    controls at ``table.control_points`` (linear for trapezoidal, quadratic for
    Hermite-Simpson, degree-1 through the Radau points for LGR).

    The call is ``rule``'s (``SchemeTable.torque_rule``, a
    ``problems.interpolant.PiecewiseLagrange``), which is what the solution gives as its
    ``torque_rule`` and a log records: the nodes and that rule rebuild every torque value
    this call returns, bit for bit.

    Attributes besides the call: ``rule``; ``key`` (the transcription it came from) and
    ``w``, ``lam_x``, ``lam_g`` (IPOPT's primal and dual solution) used to warm-start a
    re-solve on the same transcription.
    """

    def __init__(self, t, Q, table: SchemeTable, N: int, key, w, lam_x, lam_g):
        self.t = np.asarray(t, dtype=float)
        self.Q = np.asarray(Q, dtype=float)
        self.table, self.N, self.key = table, N, key
        self.w, self.lam_x, self.lam_g = w, lam_x, lam_g
        self.rule = table.torque_rule(N, float(self.t[-1]))
        self._torque = self.rule.bind(self.t, self.Q)

    def __call__(self, t: float) -> np.ndarray:
        return self._torque(t)
