"""Options of the sequential convex programming method."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


def _default_osqp() -> dict[str, Any]:
    return {"eps_abs": 1e-5, "eps_rel": 1e-5, "max_iter": 100000, "polishing": True}


@dataclass(frozen=True)
class SCPOptions:
    """SCvx successive convexification on a trapezoidal mesh, subproblems solved by OSQP.

    Variables are in the paper's scaled units (eq. 14-15): the trust region is an
    infinity-norm box on the scaled state and normalised torque.
    """

    N: int = 50
    """Mesh intervals (N + 1 uniform nodes, trapezoidal defects)."""
    max_iter: int = 60
    """Largest number of SCP iterations (convex subproblems solved)."""
    trust_radius: float = 0.5
    """Initial trust radius eta_0 (infinity norm of the step in scaled units)."""
    trust_min: float = 1e-7
    """The run fails ('trust_region_collapsed') when eta falls below this."""
    trust_max: float = 4.0
    """Largest trust radius."""
    trust_shrink: float = 2.0
    """eta <- eta / trust_shrink when rho < rho1 (and on a rejection)."""
    trust_grow: float = 2.0
    """eta <- eta * trust_grow when rho >= rho2."""
    rho0: float = 0.0
    """A step with ratio rho < rho0 is rejected."""
    rho1: float = 0.25
    """Accepted steps with rho < rho1 shrink the trust region."""
    rho2: float = 0.7
    """Accepted steps with rho >= rho2 grow it."""
    penalty_weight: float = 1.0e3
    """lambda of the exact L1 penalty on virtual control and constraint buffers."""
    prox_weight: float = 0.0
    """mu of an optional proximal term mu/2 |z - z_r|^2 in the subproblem (helps OSQP;
    it vanishes at a stationary point, so the converged trajectory is unchanged)."""
    step_tol: float = 1e-4
    """Converged when an accepted step's infinity norm is below this ..."""
    feas_tol: float = 1e-4
    """... and the nonlinear defects and constraint violations are below this."""
    decrease_tol: float = 1e-7
    """... or when the predicted decrease is below decrease_tol (1 + |J|) at a feasible point."""
    osqp: dict[str, Any] = field(default_factory=_default_osqp)
    """Settings passed to OSQP through cvxpy (eps_abs, eps_rel, max_iter, polishing, ...)."""

    def __post_init__(self):
        if self.N < 2:
            raise ValueError(f"SCPOptions.N must be >= 2, got {self.N}")
        if self.max_iter < 1:
            raise ValueError(f"SCPOptions.max_iter must be >= 1, got {self.max_iter}")
        if not 0 < self.trust_min <= self.trust_radius <= self.trust_max:
            raise ValueError(
                "SCPOptions needs 0 < trust_min <= trust_radius <= trust_max, got "
                f"{self.trust_min}, {self.trust_radius}, {self.trust_max}"
            )
        if self.trust_shrink <= 1 or self.trust_grow < 1:
            raise ValueError("SCPOptions needs trust_shrink > 1 and trust_grow >= 1")
        if not 0 <= self.rho0 < self.rho1 <= self.rho2 < 1:
            raise ValueError(
                f"SCPOptions needs 0 <= rho0 < rho1 <= rho2 < 1, got "
                f"{self.rho0}, {self.rho1}, {self.rho2}"
            )
        if self.prox_weight < 0:
            raise ValueError("SCPOptions.prox_weight must be >= 0")
        for name in ("penalty_weight", "step_tol", "feas_tol", "decrease_tol"):
            if getattr(self, name) <= 0:
                raise ValueError(f"SCPOptions.{name} must be > 0")
