"""Options of the sequential convex programming method."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, get_args

QPSolver = Literal["OSQP", "CLARABEL"]


def _default_osqp() -> dict[str, Any]:
    return {"eps_abs": 1e-7, "eps_rel": 1e-7, "max_iter": 200000, "polishing": True}


@dataclass(frozen=True)
class SCPOptions:
    """SCvx successive convexification on a trapezoidal mesh; convex subproblems solved
    through cvxpy by Clarabel (default) or OSQP (see ``solver``).

    Variables are in the paper's scaled units (eq. 14-15): the trust region is an
    infinity-norm box on the scaled state and normalised torque.
    """

    N: int = 50
    """Mesh intervals (N + 1 uniform nodes, trapezoidal defects)."""
    max_iter: int = 500
    """Largest number of SCP iterations (convex subproblems solved). The obstacle scenario
    needs ~290 at N=20 and ~360 at N=50 with the defaults (Clarabel, 2-core machine)."""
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
    rho1: float = 0.1
    """Accepted steps with rho < rho1 shrink the trust region (0.25 shrank it on too many
    useful steps: obstacle stopped at 200 iterations)."""
    rho2: float = 0.5
    """Accepted steps with rho >= rho2 grow it."""
    penalty_weight: float = 10.0
    """lambda of the exact L1 penalty on virtual control and constraint buffers. It must
    exceed the multipliers (O(0.1-1) here: the cost is O(0.1)); larger values make the
    penalised cost so curved that accepted steps stay tiny (1e3: eta ~ 6e-5 on table1)."""
    penalty_growth: float = 10.0
    """lambda <- lambda * penalty_growth at a stationary point that is not feasible."""
    penalty_max: float = 1.0e4
    """Largest lambda; stationary and infeasible there is reported as 'infeasible'."""
    prox_weight: float = 0.1
    """mu of the proximal term mu/2 |z - z_r|^2 in the subproblem, a crude second-order
    model (the linearisation has none in the states); it vanishes at a stationary point.
    0.1 saves 10-30 % of the iterations; 1.0 is too strong (table1 N=20: 390 iterations,
    and to another, lower local optimum 0.0761 instead of 0.0820)."""
    step_tol: float = 1e-6
    """Converged when an accepted step's infinity norm is below this ..."""
    feas_tol: float = 1e-7
    """... and the nonlinear defects and constraint violations are below this."""
    decrease_tol: float = 1e-6
    """... or when the predicted decrease is below decrease_tol (1 + |J|) at a feasible point.
    1e-7 costs a first-order tail of 40+ iterations with eta ~ 1e-4 for a cost change of
    2e-4 relative (table1 N=20; obstacle N=50 then needs more than 400 iterations)."""
    solver: QPSolver = "CLARABEL"
    """The QP solver behind cvxpy. Measured on hard table1, N=20, 2-core machine:
    'CLARABEL' (interior point): 80 SCP iterations, 1037 IP iterations (~13 per QP),
    2.9 s, cost 0.0819658; 'OSQP' (ADMM, warm-started, eps 1e-7, polishing): 81 SCP
    iterations, 3.7e6 ADMM iterations (~45,000 per QP, still ~1e-5 off in the QP
    objective), 245 s, cost 0.0819659 and lambda raised to 1e3 on the way. The L1 exact
    penalty makes the subproblem LP-like, which ADMM solves slowly; Clarabel is the default."""
    osqp: dict[str, Any] = field(default_factory=_default_osqp)
    """Settings passed to OSQP through cvxpy (eps_abs, eps_rel, max_iter, polishing, ...)."""
    clarabel: dict[str, Any] = field(default_factory=dict)
    """Settings passed to Clarabel through cvxpy (tol_gap_abs, tol_feas, max_iter, ...)."""

    def __post_init__(self):
        if self.solver not in get_args(QPSolver):
            raise ValueError(
                f"SCPOptions.solver = {self.solver!r}; allowed: {get_args(QPSolver)}"
            )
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
        if self.penalty_growth <= 1 or self.penalty_max < self.penalty_weight:
            raise ValueError("SCPOptions needs penalty_growth > 1 and "
                             "penalty_max >= penalty_weight")
        if self.prox_weight < 0:
            raise ValueError("SCPOptions.prox_weight must be >= 0")
        for name in ("penalty_weight", "step_tol", "feas_tol", "decrease_tol"):
            if getattr(self, name) <= 0:
                raise ValueError(f"SCPOptions.{name} must be > 0")
