"""The one result type every method returns and every report reads.

A method produces a ``Solution`` (its trajectory on its own time grid plus how it
interpolates torques between nodes); ``SolveResult`` wraps it with the status, statistics
and the common evaluator's verdict (``Evaluation``, see ``evaluator.py``). A failed solve is
a ``SolveResult`` with ``success=False`` and the reason in ``status``/``message``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import InterpolantError
from .interpolant import CostateLaw, PiecewiseLagrange, PiecewiseLinear, TorqueRule


@dataclass(frozen=True)
class Solution:
    """A swing motion as a method computed it.

    Layout: K time nodes; n active joints (``BipedModel.active`` order).
    """

    t: np.ndarray
    """(K,) motion time from the start of the swing (s), increasing, t[0] = 0."""
    x: np.ndarray
    """(K, 2n) SI Hamiltonian state (qa, p) at the nodes."""
    Q: np.ndarray
    """(K, n) actuating torques at the nodes (N m)."""
    torque: Callable[[float], np.ndarray]
    """The method's own torque interpolant t -> (n,) (N m): what the evaluator re-simulates."""
    interpolation: str = "linear"
    """Name of that interpolant, for logs ('linear', 'hermite-simpson', 'lgr', 'pmp', ...)."""
    torque_rule: TorqueRule | None = None
    """``torque`` described without its method (``interpolant``): ``torque`` is
    ``torque_rule.bind(t, Q)``, so the nodes and the rule rebuild it (a log records the
    rule); None when ``torque`` is a method's own closure with no rule."""

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("Solution.t must be a strictly increasing 1-D grid of >= 2 points")
        if self.x.shape[0] != t.size or self.Q.shape[0] != t.size:
            raise ValueError("Solution.x and Solution.Q need one row per time node")
        rule = self.torque_rule
        if not (rule is None
                or isinstance(rule, PiecewiseLagrange | PiecewiseLinear | CostateLaw)):
            raise InterpolantError(f"Solution.torque_rule = {type(rule).__name__}: a "
                                   "PiecewiseLagrange, a PiecewiseLinear, a CostateLaw or None")
        if isinstance(rule, PiecewiseLagrange) and max(max(r) for r in rule.index) >= t.size:
            raise InterpolantError(f"Solution.torque_rule reads node "
                                   f"{max(max(r) for r in rule.index)}; the solution has "
                                   f"{t.size}")


def linear_solution(t, x, Q) -> Solution:
    """A ``Solution`` of node values alone, its torques joined by straight lines between the
    nodes (held beyond them): for a motion read back without its method's interpolant."""
    t, x, Q = (np.asarray(a, dtype=float) for a in (t, x, Q))
    rule = PiecewiseLinear()
    return Solution(t, x, Q, rule.bind(t, Q), "linear", rule)


@dataclass(frozen=True)
class Costate:
    """Costates of the maximum principle (paper eq. 37) or their estimates."""

    t: np.ndarray
    """(K,) times (s)."""
    w: np.ndarray
    """(K, 2n) costate in the PMP method's coordinates: scaled state of eq. (14),
    Pontryagin function H = w'(F + B u) - L of eq. (36), reduced time tau."""
    source: str = "pmp"
    """'pmp' (shooting) or 'multipliers' (collocation estimates)."""


@dataclass(frozen=True)
class Evaluation:
    """The common evaluator's verdict on a ``Solution`` (same rules for every method)."""

    energy_J: float
    """E = integral of sum |q_i' Q_i| dt over the active joints (paper section 5.1), J."""
    cost: float
    """J of eqs. (30-31): integral of 1/2 sum xi_i nu_i^2 u_i^2 d(tau), adimensional."""
    cost_penalized: float
    """J_r of eq. (32): cost plus the exact penalty of the state constraints."""
    max_violation: float
    """Largest violation over every constraint on the fine grid (units of each: m, rad, N,
    or torque as a fraction of its limit)."""
    violations: dict[str, float]
    """Largest violation per constraint family: end_state, joint_bounds, clearance,
    torque_box, contact_A, contact_B (0 when met)."""
    max_violation_mesh: float
    """Largest violation at the method's own nodes (same units)."""
    violations_mesh: dict[str, float]
    """Per family, at the method's nodes."""
    dyn_consistency: float
    """|final heel position of the re-simulation - target| (m)."""
    resim_final_state_error: float
    """max-norm of (q, dq) at t_f of the re-simulation minus the target end state."""
    resim_heel_velocity: float
    """|final heel velocity of the re-simulation| (m/s); the target is 0 (eq. 17)."""
    peak_torque: tuple[float, ...]
    """max |Q_i| over the fine grid per active joint (N m)."""
    min_N_A: float
    """Smallest heel normal force on the stance foot (N), eq. (27)."""
    min_N_B: float
    """Smallest toe normal force (N)."""
    resim_ok: bool
    """False when the re-simulation itself failed (then the resim numbers are inf)."""
    resim_message: str
    """Why the re-simulation failed, or empty."""
    mean_speed_kmh: float
    """Mean horizontal hip speed over the swing (km/h), the paper's v-bar."""
    single_support_pct: float
    """Hip travel during the swing over the step length, in %: the paper's P if the hip
    moves at its mean speed over the whole step."""
    fine: dict[str, np.ndarray] = field(repr=False, default_factory=dict)
    """Samples on the fine grid: t, q (6), dq (6), p (6), tau (6), N_A, N_B, F_X."""
    resim: dict[str, np.ndarray] = field(repr=False, default_factory=dict)
    """Re-simulated trajectory: t, q (6), dq (6)."""


@dataclass(frozen=True)
class SolveResult:
    """What every method returns. Never raised: failures have success=False."""

    scenario: str
    """Scenario name."""
    method: str
    """Registry name of the method ('pmp', 'collocation', 'scp')."""
    success: bool
    """True when the solver met its own convergence test."""
    status: str
    """Solver status text (e.g. IPOPT's return status, 'converged', 'max_iter', 'error')."""
    message: str = ""
    """Reason of a failure or extra detail; the exception text when one was caught."""
    options: dict[str, Any] = field(default_factory=dict)
    """The method's options as plain values (formulation, scheme, N, ...)."""
    solution: Solution | None = None
    """The motion, when the method produced one (also for some failures)."""
    costate: Costate | None = None
    """Costates or multiplier estimates, where the method has them."""
    stats: dict[str, Any] = field(default_factory=dict)
    """Numbers: iterations, objective, setup_s, solve_s, total_s (the method's wall time),
    inf_pr, inf_du, ...; evaluate_s (the evaluator's, added by ``methods.solve``)."""
    history: list[dict[str, float]] = field(default_factory=list)
    """One dict per solver iteration (IPOPT: iter, objective, inf_pr, inf_du; shooting and
    SCP: residual, step, ...)."""
    evaluation: Evaluation | None = None
    """The common evaluator's verdict (None if there is no solution to judge)."""
