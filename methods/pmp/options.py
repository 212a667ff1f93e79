"""Options of the indirect (PMP shooting) method."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

from gaitbench.methods.registry import MethodError

Guess = Literal["continuation", "costate"]
Globalization = Literal["levenberg-marquardt", "line-search"]
FirstProblem = Literal["embedding", "neutral"]
Walk = Literal["auto", "natural", "arclength"]
EmbeddingStart = Literal["passive", "neutral"]
WalkSchedule = Literal["auto", "joint", "staged"]
EndRates = Literal["kept", "scaled"]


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
    """K shooting intervals (None: for n = 4 active joints 20 with ``guess='costate'`` and
    10 with 'continuation', 40 for n = 5, see below;
    ``mesh(n)`` resolves it) (1 = single shooting; > 1 = multiple shooting with the
    state-costate z at K - 1 interior nodes as extra unknowns). With the hybrid guess every
    node starts from the collocation states and costates; the n = 5 scenarios (swing
    ankle, flexed knee) need K = 40 (shorter intervals keep the round-off of the transition
    matrices below the 1e-9 tolerance). For n = 4, K = 10 sufficed until the neutral guess
    changed (``problems/guess.py``, 2026-12-15): from the lower 'paper' optimum that
    collocation now finds on table2 (J 0.047376, E 53.8 J), K = 10 stops at max_iter
    (residual 3.5e-3 after 40 Newton iterations, 2e-4 after 200), K = 20 converges in 4.
    Measured with K = 20 against 10 (hybrid, 2-core machine): table1 3 / 4 Newton
    iterations, obstacle 3 / 4, table3_heel_up 3 / 3, the same extremals, 1.2-1.4 s against
    1.4-1.8 s; the continuation on table1 and table2 converges to the same extremals either
    way (177 / 186 and 233 / 251 Newton iterations, 20-31 s), but the embedding from the
    neutral guess on table3_heel_up at its full length stalls with K = 20 (s = -0.5) and
    converges with K = 10 (``tests/test_pmp_paper_path.py``), so the continuation keeps
    K = 10."""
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
    walk starts at the shortest step >= this whose end postures exist (see ``solver``;
    0.11 m on every paper scenario with O at the stance toe; 0.17 m, 0.18 m on
    table3_heel_up under the earlier stance-ankle reading, where the figures of this
    docstring were measured). Measured from there with the defaults
    (``walk_end_rates='scaled'``, ``walk_schedule='auto'``): converges on table1, table2,
    obstacle, table3_heel_up (15 embedding, 27 walk steps, 15.8 s jit, against 224, 46 and
    42 s from the target step) and table5_flexed_knee, fails in the embedding on
    table4_swing_ankle; with the target's end rates the joint walk fails from 0.17, 0.30
    and 0.35 m on table1 and converges from 0.40 m. A value >= the step length (first
    problem at the target step, the walk in c, r, eps, obstacle) converges on the same five
    and fails on table4_swing_ankle (see ``solver``)."""
    first_problem: FirstProblem = "embedding"
    """How the walk's first problem is solved without any outside guess: 'embedding' (the
    end-state embedding of the passive motion, ``embedding.end_state_embedding``: the
    motion from x0 with w = 0 is an exact extremal for its own end state, whose target is
    walked to x_f by pseudo-arclength continuation) or 'neutral' (Newton from
    ``Problem.initial_guess`` states with its holding torques as costates)."""
    embedding_start: EmbeddingStart = "passive"
    """Where the embedding starts (lambda = 0): 'passive' (the passive motion from x0,
    w = 0: zero node defects, only the end target is walked) or 'neutral' (the node states
    of ``Problem.initial_guess`` with holding-torque costates, ``neutral_unknowns``: a
    Newton homotopy that also walks the node defects to 0). Measured: 'neutral' takes 26
    embedding steps on table3_heel_up instead of 224 (the same extremal) but fails on
    table1 (lambda 0.18 in 400 steps), so 'passive' is the default."""
    embedding_eps: float = 0.05
    """Smoothing eps of the first problem with first_problem='embedding' (the walk then
    moves eps linearly in s to ``smoothing[0]``)."""
    embedding_torque_scale: float = 5.0
    """Torque-bound scale c of the first problem with first_problem='embedding': its
    controls are bounded by |Q_i| <= c Q_max,i (``system.parameters``), and the walk lowers
    c geometrically to 1 (the paper's bounds) by s = ``torque_walk_end``. With c = 1 the
    embedding path of table3_heel_up runs into the edge of the reachable set (every
    control saturated, the costates growing without bound as lambda -> 0.122); with
    c = 5 it reaches lambda = 1 (see ``solver``)."""
    torque_walk_end: float = 0.25
    """Walk parameter s at which the torque-bound scale reaches 1 (see
    ``embedding_torque_scale``; measured on table3_heel_up with the natural walk: 0.5
    stalls at s = 0.48, 0.25 gets to s = 0.6-0.83)."""
    eps_walk_end: float = 0.5
    """Walk parameter s at which eps reaches ``smoothing[0]`` (eps is walked down while r
    is still small: at r = 1e5 a change of eps moves the penalised costate too much)."""
    embedding_max_steps: int = 400
    """Pseudo-arclength steps (accepted and rejected) allowed to the embedding
    (table3_heel_up takes 224 at ``embedding_torque_scale`` = 5, table5 118; on the paper
    route from the short step, table5 took 185 in the paper suite at `c83566e`)."""
    continuation_r_start: float = 1.0
    """Penalty multiplier r of eq. (32) of the first problem; the walk raises it
    geometrically to the scenario's r together with the step length (and obstacle height,
    raised from 0)."""
    walk: Walk = "auto"
    """How the walk s: 0 -> 1 follows its solutions: 'natural' (Newton at s fixed, each
    solution seeding the next by a secant predictor; the increment halved on failure),
    'arclength' (pseudo-arclength continuation in (y, s), ``embedding.follow_path``, which
    passes turning points in s; at most ``max_continuation_steps`` arclength steps; dH/ds
    by a forward difference, so every corrector iteration builds the problems at s and
    s + 1e-6) or 'auto': 'natural' when an obstacle height is walked (its height is
    compiled into the system, a new system for each s), 'arclength' otherwise. Measured:
    the natural walk stalls on table3_heel_up (s = 0.83, Newton stagnating as near a
    turning point in s), the arclength walk gets through in 46 steps; table5 converges
    with both (table1, table2 converged with the natural walk at c = 1)."""
    walk_schedule: WalkSchedule = "auto"
    """How the walk from a short first step (``continuation_start_m`` < the step length)
    moves the data: 'joint' (one parameter s moves the step length, c, eps, r and obstacle
    together, see ``solver``), 'staged' (first the step length alone, L0 -> L, by
    pseudo-arclength continuation at the first problem's c, eps and r; then at the target
    step the walk of c, eps, r and obstacle as from a first problem at the target step) or
    'auto': 'staged' when the walk is natural (an obstacle height is walked, see
    ``walk``), 'joint' otherwise. Measured from 0.17 m: with ``walk_end_rates='kept'``
    on table1 'joint' stalls (s = 0.09 after 200 steps) and 'staged' converges (73
    length-walk steps, 536 Newton, 112 s); with 'scaled' both converge on table1, table2
    and table3_heel_up, 'joint' with less work (table1: 26 walk steps, 123 Newton, 37 s,
    against 26 + 7 steps, 140 Newton, 44 s), while on the obstacle 'joint' stalls at
    s = 0.97 and 'staged' converges (29 + 19 problems, 246 s; see ``solver``)."""
    walk_end_rates: EndRates = "scaled"
    """End joint rates of the walk's shorter steps: 'kept' (the scenario's dq1, dq2, dq6 at
    every step length) or 'scaled' (multiplied by L / L_target, like the hip travel, so
    that a short step starts and ends as slowly as it travels: on table1 at 0.17 m the
    hip's end speed is then 0.40 m/s for a mean 0.37 m/s, against 1.2 m/s with 'kept').
    'scaled' makes the joint walk from 0.17 m converge on table1, table2, table3_heel_up
    and table5 (see ``solver``); at the target step both are the same."""
    continuation_ds: float = 0.25
    """First increment of the walk parameter s in [0, 1]; halved on failure, grown by 1.5
    after an easy step."""
    continuation_min_ds: float = 1.0 / 128
    """Give up the walk when the increment falls below this."""
    max_continuation_steps: int = 200
    """Upper bound on continuation problems solved (successes and retries; arclength
    steps, accepted and rejected, with walk='arclength'; the length walk of
    ``walk_schedule='staged'`` has as many again). table3_heel_up takes 46."""
    jit: bool | Literal["auto"] = False
    """Compile the shooting functions with CasADi's JIT (gcc): slower setup, faster solve
    (measured before the RK4 variational step was written by the chain rule, which halved
    both the interpreted time and the code gcc compiles (``system``): one residual and
    Jacobian 0.21 -> 0.04 s on table3, 0.80 -> 0.25 s on table5;
    gcc takes ~80 s / ~100 s per scenario once, then ``compiled.cache_dir`` keeps it). In a
    walk only the systems equal to the target's are compiled. 'auto': only the systems with
    five or more active joints (K = 40, 400 RK4 steps by default), whose interpreted runs
    are long enough to repay gcc. Measured with the target-step route, an empty cache, load
    ~4 (two other engineers' jobs), jit=True against interpreted at load 1.8-2.9: table1
    299 s (gcc included) against 69 s, obstacle 688 against 290 s (the walked obstacle
    heights stay interpreted), table3 321 against 297 s, table4 432 against 1056 s (both
    fail the same way), table5 128 against 374 s."""
    extra: dict[str, Any] = field(default_factory=dict)
    """Pass-through options for the CasADi Functions (e.g. {'jit_options': {...}})."""

    def compiles(self, n: int) -> bool:
        """Whether the shooting functions of a problem with n active joints are compiled."""
        return self.jit is True or (self.jit == "auto" and n >= 5)

    def mesh(self, n: int) -> tuple[int, int]:
        """(K shooting intervals, RK4 steps) for a problem with n active joints."""
        four = 20 if self.guess == "costate" else 10
        nodes = self.nodes if self.nodes is not None else (four if n <= 4 else 40)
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
        if self.embedding_start not in ("passive", "neutral"):
            raise MethodError("PMPOptions.embedding_start must be 'passive' or 'neutral', "
                              f"got {self.embedding_start!r}")
        if self.walk not in ("auto", "natural", "arclength"):
            raise MethodError("PMPOptions.walk must be 'auto', 'natural' or 'arclength', "
                              f"got {self.walk!r}")
        if self.walk_schedule not in ("auto", "joint", "staged"):
            raise MethodError("PMPOptions.walk_schedule must be 'auto', 'joint' or 'staged', "
                              f"got {self.walk_schedule!r}")
        if self.jit not in (True, False, "auto"):
            raise MethodError(f"PMPOptions.jit must be True, False or 'auto', got {self.jit!r}")
        if self.walk_end_rates not in ("kept", "scaled"):
            raise MethodError("PMPOptions.walk_end_rates must be 'kept' or 'scaled', "
                              f"got {self.walk_end_rates!r}")
        if self.first_problem not in ("embedding", "neutral"):
            raise MethodError("PMPOptions.first_problem must be 'embedding' or 'neutral', "
                              f"got {self.first_problem!r}")
        for name in ("eps_walk_end", "torque_walk_end"):
            if not 0 < getattr(self, name) <= 1:
                raise MethodError(
                    f"PMPOptions.{name} must be in (0, 1], got {getattr(self, name)!r}")
        if not self.embedding_torque_scale >= 1.0:
            raise MethodError("PMPOptions.embedding_torque_scale must be >= 1, got "
                              f"{self.embedding_torque_scale!r}")
        if self.embedding_eps < 0 or self.embedding_max_steps < 1:
            raise MethodError("PMPOptions: need embedding_eps >= 0 and embedding_max_steps >= 1, "
                              f"got {self.embedding_eps!r}, {self.embedding_max_steps!r}")
        for name in ("nodes", "steps"):  # None: the scenario's default
            if getattr(self, name) is not None and getattr(self, name) < 1:
                raise MethodError(
                    f"PMPOptions.{name} must be None or >= 1, got {getattr(self, name)}")
        if self.nodes is not None and self.steps is not None:
            if self.steps < self.nodes:
                raise MethodError(f"PMPOptions: need nodes <= steps, got nodes={self.nodes}, "
                                  f"steps={self.steps}")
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
