"""Options of the indirect (PMP shooting) method."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from gaitbench.methods.registry import MethodError

Guess = Literal["continuation", "costate"]
Globalization = Literal["levenberg-marquardt", "line-search"]
FirstProblem = Literal["embedding", "neutral"]


@dataclass(frozen=True)
class PMPOptions:
    """How the two-point boundary value problem (40, 35) is solved.

    The right-hand side of (40) is only piecewise smooth (Sat of eq. 39 and max of eq. 32).
    It is handled by smoothing: Sat and max are replaced by the eps-smooth versions of
    ``system.smooth_sat``/``system.smooth_max`` and eps is driven along ``smoothing`` to its
    last value (0 = the exact, non-smooth problem, solved by Newton with the AD
    generalised Jacobian, each stage seeded by the previous one).
    """

    guess: Guess = "continuation"
    """'continuation': the paper's way, from a short step walked to the target data;
    'costate': the hybrid way, from ``guess.costate`` (and ``guess.solution``) of an earlier
    result, e.g. the collocation multipliers."""
    nodes: int | None = None
    """K shooting intervals (None: 10 for n = 4 active joints, 40 for n = 5, see below;
    ``mesh(n)`` resolves it) (1 = single shooting; > 1 = multiple shooting with the
    state-costate z at K - 1 interior nodes as extra unknowns). With the hybrid guess every
    node starts from the collocation states and costates; K = 10 suffices for the n = 4
    scenarios, the n = 5 ones (swing ankle, flexed knee) need K = 40 (shorter intervals
    keep the round-off of the transition matrices below the 1e-9 tolerance)."""
    steps: int | None = None
    """Total fixed RK4 steps over [0, T / T-bar] (None: 200 for n = 4, 400 for n = 5), split
    evenly over the K intervals; the variational equations are the exact derivatives of
    these steps (AD). 400 for n = 5, where 200 steps do not resolve the entry and exit of
    the stiff penalty (r = 1e5) well enough for Newton to converge."""
    tol: float = 1.0e-9
    """Newton stops when the max-norm of the scaled shooting residual is below this (last
    smoothing stage)."""
    stage_tol: float = 1.0e-6
    """The same for the intermediate stages (eps > 0, and continuation steps)."""
    max_iter: int = 40
    """Newton iterations per stage."""
    globalization: Globalization = "levenberg-marquardt"
    """How Newton's method is kept from diverging: 'levenberg-marquardt' (trust-region
    damping, ``shooting.levenberg_marquardt``) or 'line-search' (Armijo backtracking,
    ``shooting.newton``)."""
    min_alpha: float = 1.0 / 256
    """Smallest line-search step before a stage is declared failed ('line-search')."""
    smoothing: tuple[float, ...] = (0.0,)
    """eps schedule of the smooth Sat / smooth max; the last entry is the problem solved.
    Default: no smoothing, Newton on the exact piecewise-smooth system with the AD
    (generalised) Jacobian. Smoothing is harmful here: the constraint violations that the
    penalty of r = 1e5 leaves are ~1e-4 m, so an eps of 1e-3 changes the problem, and the
    eps = 0 problem converges in 2-4 iterations from the hybrid guess."""
    continuation_start_m: float = 0.10
    """Shortest step length tried for the first problem (paper: about ten centimeters); the
    walk starts at the shortest step >= this whose end postures exist (see ``solver``).
    Measured: no first problem converges at 0.17 or 0.30 m on table1; a value >= the step
    length (first problem at the target step, the walk in r, eps, obstacle) converges on
    table1, table2 and obstacle."""
    first_problem: FirstProblem = "embedding"
    """How the walk's first problem is solved without any outside guess: 'embedding' (the
    end-state embedding of the passive motion, ``embedding.end_state_embedding``: the
    motion from x0 with w = 0 is an exact extremal for its own end state, whose target is
    walked to x_f by pseudo-arclength continuation) or 'neutral' (Newton from
    ``Problem.initial_guess`` states with its holding torques as costates)."""
    embedding_eps: float = 0.05
    """Smoothing eps of the first problem with first_problem='embedding' (the walk then
    moves eps linearly in s to ``smoothing[0]``)."""
    eps_walk_end: float = 0.5
    """Walk parameter s at which eps reaches ``smoothing[0]`` (eps is walked down while r
    is still small: at r = 1e5 a change of eps moves the penalised costate too much)."""
    embedding_max_steps: int = 120
    """Pseudo-arclength steps (accepted and rejected) allowed to the embedding."""
    continuation_r_start: float = 1.0
    """Penalty multiplier r of eq. (32) of the first problem; the walk raises it
    geometrically to the scenario's r together with the step length (and obstacle height,
    raised from 0)."""
    continuation_ds: float = 0.25
    """First increment of the walk parameter s in [0, 1]; halved on failure, grown by 1.5
    after an easy step."""
    continuation_min_ds: float = 1.0 / 128
    """Give up the walk when the increment falls below this."""
    max_continuation_steps: int = 60
    """Upper bound on continuation problems solved (successes and retries)."""
    jit: bool = False
    """Compile the shooting functions with CasADi's JIT (gcc): slower setup, faster solve."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Pass-through options for the CasADi Functions (e.g. {'jit_options': {...}})."""

    def mesh(self, n: int) -> tuple[int, int]:
        """(K shooting intervals, RK4 steps) for a problem with n active joints."""
        nodes = self.nodes if self.nodes is not None else (10 if n <= 4 else 40)
        steps = self.steps if self.steps is not None else (200 if n <= 4 else 400)
        if nodes < 1 or steps < nodes or steps % nodes:
            raise MethodError(
                f"PMPOptions: need 1 <= nodes <= steps with steps a multiple of nodes, got "
                f"nodes={nodes}, steps={steps}"
            )
        return nodes, steps

    def __post_init__(self):
        if self.guess not in ("continuation", "costate"):
            raise MethodError(
                f"PMPOptions.guess must be 'continuation' or 'costate', got {self.guess!r}"
            )
        if self.globalization not in ("levenberg-marquardt", "line-search"):
            raise MethodError(
                "PMPOptions.globalization must be 'levenberg-marquardt' or 'line-search', "
                f"got {self.globalization!r}"
            )
        if self.first_problem not in ("embedding", "neutral"):
            raise MethodError("PMPOptions.first_problem must be 'embedding' or 'neutral', "
                              f"got {self.first_problem!r}")
        if not 0 < self.eps_walk_end <= 1:
            raise MethodError(
                f"PMPOptions.eps_walk_end must be in (0, 1], got {self.eps_walk_end!r}")
        if self.embedding_eps < 0 or self.embedding_max_steps < 1:
            raise MethodError("PMPOptions: need embedding_eps >= 0 and embedding_max_steps >= 1, "
                              f"got {self.embedding_eps!r}, {self.embedding_max_steps!r}")
        if self.nodes is None or self.steps is None:
            return
        if self.nodes < 1 or self.steps < self.nodes:
            raise MethodError(
                f"PMPOptions: need 1 <= nodes <= steps, got nodes={self.nodes}, steps={self.steps}"
            )
        if self.steps % self.nodes:
            raise MethodError(
                f"PMPOptions.steps ({self.steps}) must be a multiple of nodes ({self.nodes})"
            )
        if not self.smoothing or any(e < 0 for e in self.smoothing):
            raise MethodError(
                f"PMPOptions.smoothing must be a non-empty schedule of eps >= 0, "
                f"got {self.smoothing!r}"
            )
        for name in ("tol", "stage_tol", "min_alpha", "continuation_start_m",
                     "continuation_r_start", "continuation_ds", "continuation_min_ds"):
            if getattr(self, name) <= 0:
                raise MethodError(f"PMPOptions.{name} must be > 0, got {getattr(self, name)}")
        if self.max_iter < 1 or self.max_continuation_steps < 1:
            raise MethodError("PMPOptions.max_iter and max_continuation_steps must be >= 1")
