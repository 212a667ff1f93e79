"""Options of the direct collocation method (one frozen dataclass, checked on creation)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, get_args

Formulation = Literal["hard", "paper"]
Scheme = Literal["trapezoidal", "hermite-simpson", "lgr"]


class CollocationOptionsError(ValueError):
    """An option of ``CollocationOptions`` out of its allowed set."""


@dataclass(frozen=True)
class CollocationOptions:
    """How the swing problem is transcribed and how IPOPT solves it."""

    formulation: Formulation = "hard"
    """'hard': torque box, contact N_A, N_B >= 0, joint bounds and clearance as hard path
    constraints, cost (30-31). 'paper': the PMP method's problem, cost (31) + penalty (32),
    only the torque box constrained (as bounds)."""
    scheme: Scheme = "hermite-simpson"
    """Collocation scheme: 'trapezoidal', 'hermite-simpson' (separated form) or 'lgr'
    (Legendre-Gauss-Radau, differential form, ``degree`` points per interval)."""
    N: int = 100
    """Number of mesh intervals (uniform in time)."""
    degree: int = 3
    """Collocation points per interval of the 'lgr' scheme (ignored by the others)."""
    warm_start: bool = True
    """Start from ``guess`` when one is given: its primal trajectory, and its IPOPT
    multipliers too when it was solved on the same NLP (same structure and mesh)."""
    tol: float = 1e-8
    """IPOPT ``tol`` (also sets ``constr_viol_tol`` to tol / 10)."""
    max_iter: int = 1000
    """IPOPT ``max_iter``."""
    expand: bool = True
    """Expand the mapped MX graph to SX before IPOPT (faster evaluations)."""
    ipopt: dict[str, Any] = field(default_factory=dict)
    """Raw IPOPT options, passed through last (they override the fields above)."""

    def __post_init__(self):
        if self.formulation not in get_args(Formulation):
            raise CollocationOptionsError(
                f"CollocationOptions.formulation = {self.formulation!r}; "
                f"allowed: {get_args(Formulation)}"
            )
        if self.scheme not in get_args(Scheme):
            raise CollocationOptionsError(
                f"CollocationOptions.scheme = {self.scheme!r}; allowed: {get_args(Scheme)}"
            )
        if not isinstance(self.N, int) or self.N < 2:
            raise CollocationOptionsError(f"CollocationOptions.N = {self.N!r}; need an int >= 2")
        if not isinstance(self.degree, int) or not 1 <= self.degree <= 9:
            raise CollocationOptionsError(
                f"CollocationOptions.degree = {self.degree!r}; allowed: 1..9"
            )
        if self.tol <= 0 or self.max_iter < 0:
            raise CollocationOptionsError("CollocationOptions.tol must be > 0, max_iter >= 0")

    @property
    def structure_key(self) -> tuple:
        """What fixes the NLP's structure (the cache key part from the options)."""
        deg = self.degree if self.scheme == "lgr" else 0
        return (self.formulation, self.scheme, self.N, deg, self.expand)

    def ipopt_options(self) -> dict[str, Any]:
        """The IPOPT option dict these fields stand for."""
        opts = {
            "tol": self.tol,
            "constr_viol_tol": self.tol / 10,
            "max_iter": self.max_iter,
            "print_level": 0,
            "sb": "yes",
            "linear_solver": "mumps",
            "mu_strategy": "adaptive",
        }
        opts.update(self.ipopt)
        return opts
