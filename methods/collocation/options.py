"""Options of the direct collocation method (one frozen dataclass, checked on creation).

Figures in this module's docstrings are dated; those from before commit ``29322c4`` read
O of eqs. (16)-(17) under the stance ankle, and cold starts before ``8ed075b`` began from
the straight-interpolation guess (docs/results.md says what each change moved).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from itertools import pairwise
from typing import Any, Literal, get_args

Formulation = Literal["hard", "paper"]
Scheme = Literal["trapezoidal", "hermite-simpson", "lgr"]
Start = Literal["auto", "direct", "homotopy"]
Derivatives = Literal["blocks", "casadi"]
MuStrategy = Literal["auto", "adaptive", "monotone"]
LinearSolver = Literal["mumps", "spral"]
MumpsAnalysis = Literal["amd", "ipopt"]


class CollocationOptionsError(ValueError):
    """An option of ``CollocationOptions`` out of its allowed set."""


_IPOPT_ACCEPTED: set[str] = set()
"""Raw option sets IPOPT has accepted in this process (``dataclasses.replace`` re-runs
``__post_init__`` at every step of a homotopy or continuation)."""


def _check_ipopt(raw: dict) -> None:
    """Let IPOPT itself check the raw options on a one-variable NLP (about 1 ms; ~10 ms and
    its option help printed for a bad value), so that a bad name or value is refused here,
    naming the field, not inside a solve. Each accepted set is checked once."""
    key = repr(sorted(raw.items()))
    if not raw or key in _IPOPT_ACCEPTED:
        return
    import casadi as ca

    x = ca.SX.sym("x")
    try:
        ca.nlpsol("ipopt_option_check", "ipopt", {"x": x, "f": x * x},
                  {"ipopt": {**raw, "print_level": 0, "sb": "yes"}, "print_time": False})
    except RuntimeError as exc:
        lines = str(exc).strip().splitlines() or ["rejected"]
        reason = lines[-1].split(".cpp:", 1)[-1].split(": ", 1)[-1]
        raise CollocationOptionsError(
            f"CollocationOptions.ipopt = {raw!r}: IPOPT refuses it ({reason})") from None
    _IPOPT_ACCEPTED.add(key)


def _check_choice(name: str, value: Any, choices: Any) -> None:
    """Refuse ``value`` of field ``name`` unless it is one of the Literal ``choices``."""
    if value not in get_args(choices):
        raise CollocationOptionsError(
            f"CollocationOptions.{name} = {value!r}; allowed: {get_args(choices)}")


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
    start: Start = "auto"
    """How the 'hard' formulation is started ('paper' always solves directly).
    'direct': one IPOPT solve from ``guess`` (or the problem's neutral guess).
    'homotopy': the 'paper' formulation on the same mesh first (unless ``guess`` has a
    solution), then the hard problem from it (``homotopy_direct_first``); if that fails,
    the hard problem with the contact bounds relaxed to N_A, N_B >= -s W (W the weight)
    for s in ``homotopy_s`` and finally s = 0, each solve warm-starting the next from its
    primal and dual solution; a failed step is retried once at the geometric mean of the
    last solved s and the failed one. 'auto': 'direct' when ``guess`` was solved
    by collocation in the same formulation (on the same NLP: a warm re-solve; on another
    mesh, scheme or obstacle height: its multipliers carried over, ``mesh_transfer.py``),
    or otherwise when ``cold_direct_first``, else 'homotopy';
    if 'direct' fails, the homotopy is tried from the same guess (trajectory only). For
    'paper' (and 'direct'), a failed start from carried multipliers is retried from the
    trajectory only; the result counts both attempts (``stats['first_attempt']``)."""
    cold_direct_first: bool = True
    """'auto' start of 'hard' without a collocation guess: one hard solve straight from the
    neutral guess (or the guess's trajectory) first, the homotopy only if it fails (both
    counted). Measured 2026-12-15 with O at the stance toe (HS, N = 100, IPOPT iterations
    and J, direct-first against the homotopy): table1 31 / 0.0668 against 95 + 31 /
    0.0757; table2 23 / 0.0582 against 78 / 0.0624; obstacle 251 against 279, table3 30
    against 40 (the same optima); table5 60 / 0.2630 against 41 / 0.2672. On the old
    Table I the paper pre-solve took 20 iterations; on the new one 95, oscillating where
    the clearance penalty's second derivative jumps. Again from the clearing neutral guess
    (commit ``f54e0db``, same columns): table1 18 / 0.0528 against 59 / 0.0757; table2 76 /
    0.0491 against 75 / 0.0492; obstacle 44 against 108, table3 25 against 38, table5 19
    against 26 (the same optima). False: the homotopy first (the default before commit
    ``fcd927b``)."""
    homotopy_s: tuple[float, ...] = (1.0, 0.1, 0.01)
    """Contact relaxations s of the 'homotopy' start, decreasing, > 0 (0 is appended)."""
    homotopy_direct_first: bool = True
    """'homotopy' start: solve the hard problem (s = 0) straight from the 'paper' solution
    first and walk ``homotopy_s`` only if that fails. Measured (HS, N = 100, IPOPT
    iterations paper + hard, direct-first vs the walk 1, 0.1, 0.01, 0): table1 20 + 6 vs
    20 + 6; table2 34 + 23 vs 34 + 126; obstacle 59 + 23 vs 59 + 62; table5 17 + 98 vs
    17 + 197, and there a lower optimum (J 0.2772 vs 0.3034). On table3/table4 the direct
    attempt fails and the walk runs after it (it fails too, at s ~ 0.09)."""
    obstacle_walk_from: float = 0.1
    """'homotopy' start on a scenario with an obstacle lower than this height (m): when the
    homotopy fails, the hard problem is solved at this height first (its own homotopy) and
    walked down to the scenario's in steps of at most 2 cm, each solve from the last with
    its multipliers (``continuation.obstacle_height_walk``); 0 turns it off. A low bump
    defeats the homotopy: the 'paper' solution passes the foot under it, and from there
    the hard problem cannot lift the foot over (obstacle scenario, trapezoidal N = 50:
    the homotopy alone fails at 0.01 and 0.02 m; walked down from 0.1 m, 0.08 ... 0.01 m
    solve in 10-17 iterations each). It changes nothing where the homotopy succeeds."""
    warm_start: bool = True
    """Start from ``guess`` when one is given: its primal trajectory, and its IPOPT
    multipliers too when it was solved by collocation in the same formulation and model
    (as they are on the same NLP, carried over on another mesh or scheme)."""
    tol: float = 1e-8
    """IPOPT ``tol`` (also sets ``constr_viol_tol`` to tol / 10)."""
    max_iter: int = 1000
    """IPOPT ``max_iter``."""
    mu_strategy: MuStrategy = "auto"
    """IPOPT's barrier update. 'auto': 'monotone' for the 'paper' formulation, 'adaptive'
    for 'hard' (the better of the two on each, measured below); the others force one.
    A 'hard' homotopy's 'paper' pre-solve keeps the hard solve's strategy.
    Measured 2026-12-15 (HS, N = 100, cold from the neutral guess, max_iter 3000, IPOPT
    iterations adaptive / monotone and the cost reached). 'paper': table1 28 / 16 (J_r
    0.05837 / 0.05283, monotone reaching the hard problem's optimum, where adaptive stops
    at a higher local one), table2 51 / 52, obstacle 39 / 41, table3 24 / 36, table4
    1190 / 279 (the same J_r 0.35078; adaptive failed the 1000-iteration limit), table5
    10 / 39, the same optima elsewhere. 'hard': table1 18 / 28, table2 76 / 55, obstacle
    44 / 78 (and a higher J, 0.18058 against 0.18040), table3 25 / 28, table5 19 / 29 (the
    same optima), table4 infeasible with both. Before this option every solve was
    'adaptive'."""
    linear_solver: LinearSolver = "mumps"
    """IPOPT's sparse linear solver: the two that CasADi's IPOPT carries here. 'spral' gave
    the same Table I optimum, hard HS N = 100, in the same 18 iterations, 7x slower (1.8 s
    against 0.24 s, 2026-12-15). The HSL solvers need a library this build does not have:
    IPOPT stops with Invalid_Option, and asking for 'ma97' crashed the process, so
    ``ipopt`` may not name another one."""
    mumps_analysis: MumpsAnalysis = "amd"
    """How MUMPS orders the KKT matrix before factorising it ('mumps' only). 'amd': the
    approximate minimum degree ordering (``mumps_pivot_order`` 0) with no maximum-transversal
    permutation (``mumps_permuting_scaling`` 0); 'ipopt': IPOPT's defaults (automatic
    ordering, MC64 permutation and scaling, 7 and 7). MUMPS's scaling (``mumps_scaling``)
    stays IPOPT's automatic one in both. Why 'amd': the MC64 step of the analysis grows
    faster than the mesh and is paid once per IPOPT call. Table I hard HS, cold, IPOPT's
    ``print_timing_statistics``, 2026-12-15: the symbolic factorisation took 0.028 /
    0.415 / 1.76 s at N = 100 / 400 / 1000 with 'ipopt', 0.003 / 0.013 / 0.034 s with
    'amd', for the same 17-18 iterations and optimum; the solve 0.24 / 1.54 / 4.60 s
    against 0.20 / 0.98 / 2.66 s. The factor has 2.3 M entries at N = 1000 (0.23 M at
    100), fronts of at most 46. Over the paper scenarios (HS, cold, both formulations,
    hard Table IV left out above N = 100) the iteration counts change both ways, since
    the pivot sequence differs: at N = 100 the same optima in the same iterations except
    hard table2 (86 against 76 iterations, J 0.049155 against 0.049137), paper table4
    (333 / 279) and paper trapezoidal table2 (52 / 41), hard table4 infeasible with
    both; summed wall time over the
    scenarios at N = 400 hard 14.9 / 15.0 s, paper 11.9 / 23.7 s, at N = 1000 hard 66.8 /
    90.9 s, paper 59.9 / 44.4 s (paper table4 247 iterations against 75; paper table2
    reaches J 0.04893 against 0.05247). With MUMPS's scaling off as well
    (``mumps_scaling`` 0) paper HS table4 N = 100 did not converge in 1000 iterations,
    so that is not part of 'amd'."""
    derivatives: Derivatives = "blocks"
    """How IPOPT's derivatives are made. 'blocks': assembled from per-point Jacobians and
    per-point Lagrangian Hessians mapped over the mesh (``pointfuns.py``, ``assembly.py``;
    nothing is derived on the whole NLP, so building is ~10x faster and evaluation too).
    'casadi': nlpsol derives them from the mapped graph (the reference; same values)."""
    compile: bool = True
    """'blocks' only: compile the point functions to C with gcc, cached on disk
    (``pointfuns.py``); falls back to interpreted SX without a compiler."""
    expand: bool = True
    """'casadi' only: expand the mapped MX graph to SX before IPOPT."""
    disk_cache: bool = False
    """'casadi' only: keep built solvers on disk across processes (``diskcache.py``). Off
    by default: the serialised expanded-SX solver of table1 hard HS N = 100 is 322 MB and
    loads in 6 s (vs a 30 s build, loaded machine)."""
    ipopt: dict[str, Any] = field(default_factory=dict)
    """Raw IPOPT options, passed through last (they override the fields above)."""
    blas_threads: int | None = 1
    """Threads of the BLAS under MUMPS (casadi's bundled OpenBLAS, ``blas.py``), set for
    the whole process before each solve; None does not touch it (OpenBLAS's default is
    one per core; a count set by an earlier solve in the process stays). Table I HS, idle
    2-core machine, ``bench.py``: the same iterations, but the second thread, used from
    N = 400 on, costs wall time and doubles cpu time: hard N = 400 / 1000 cold 14.3 /
    19.6 s wall with 1 thread against 17.9 / 25.1 s wall (33.8 / 44.1 s cpu) with 2;
    paper N = 1000 7.7 s against 8.0 s (14.8 s cpu). Until 2026-12-21, in a process where
    IPOPT was loaded before the first collocation solve (another method's neutral guess,
    raw ``ipopt`` options), the setting reached an unused copy of the library and MUMPS ran
    on one thread per core (``blas.py``). Measured after the fix, Table I hard HS
    N = 1000 cold, 2-core AMD EPYC guest, 3 alternating pairs of 2 solves: 1 thread
    5.2-7.4 s wall (cpu the same), 2 threads 5.8-6.9 s wall and 8.6-9.7 s cpu, 2.5-2.8 s
    of it system time from the second thread's spinning."""

    def __post_init__(self):
        _check_choice("formulation", self.formulation, Formulation)
        _check_choice("scheme", self.scheme, Scheme)
        if not (math.isfinite(self.obstacle_walk_from) and self.obstacle_walk_from >= 0):
            raise CollocationOptionsError(
                f"CollocationOptions.obstacle_walk_from = {self.obstacle_walk_from!r}; need a "
                "finite height >= 0 (m)")
        if not isinstance(self.N, int) or self.N < 2:
            raise CollocationOptionsError(f"CollocationOptions.N = {self.N!r}; need an int >= 2")
        if not isinstance(self.degree, int) or not 1 <= self.degree <= 9:
            raise CollocationOptionsError(
                f"CollocationOptions.degree = {self.degree!r}; allowed: 1..9"
            )
        _check_choice("derivatives", self.derivatives, Derivatives)
        _check_choice("start", self.start, Start)
        hs = tuple(self.homotopy_s)
        if any(v <= 0 for v in hs) or any(a <= b for a, b in pairwise(hs)):
            raise CollocationOptionsError(
                f"CollocationOptions.homotopy_s = {self.homotopy_s!r}; need decreasing values > 0"
            )
        if self.blas_threads is not None and (
            not isinstance(self.blas_threads, int) or self.blas_threads < 1
        ):
            raise CollocationOptionsError(
                f"CollocationOptions.blas_threads = {self.blas_threads!r}; need None or an "
                "int >= 1"
            )
        if not (isinstance(self.tol, int | float) and math.isfinite(self.tol) and self.tol > 0):
            raise CollocationOptionsError(
                f"CollocationOptions.tol = {self.tol!r}; need a finite number > 0")
        _check_choice("linear_solver", self.linear_solver, LinearSolver)
        _check_choice("mumps_analysis", self.mumps_analysis, MumpsAnalysis)
        if not isinstance(self.ipopt, dict):
            raise CollocationOptionsError(
                f"CollocationOptions.ipopt = {self.ipopt!r}; need a dict of IPOPT options")
        raw = self.ipopt.get("linear_solver", self.linear_solver)
        if raw not in get_args(LinearSolver):
            raise CollocationOptionsError(
                f"CollocationOptions.ipopt['linear_solver'] = {raw!r}; allowed: "
                f"{get_args(LinearSolver)} (set CollocationOptions.linear_solver)"
            )
        _check_ipopt(self.ipopt)
        _check_choice("mu_strategy", self.mu_strategy, MuStrategy)
        if not isinstance(self.max_iter, int) or self.max_iter < 0:
            raise CollocationOptionsError(
                f"CollocationOptions.max_iter = {self.max_iter!r}; need an int >= 0")

    @property
    def structure_key(self) -> tuple:
        """What fixes the NLP's structure (the cache key part from the options)."""
        deg = self.degree if self.scheme == "lgr" else 0
        how = (self.derivatives, self.compile) if self.derivatives == "blocks" else (
            self.derivatives, self.expand)
        return (self.formulation, self.scheme, self.N, deg, *how)

    @property
    def resolved_mu_strategy(self) -> str:
        """The IPOPT ``mu_strategy`` that ``mu_strategy`` stands for in this formulation."""
        if self.mu_strategy != "auto":
            return self.mu_strategy
        return "monotone" if self.formulation == "paper" else "adaptive"

    def ipopt_options(self) -> dict[str, Any]:
        """The IPOPT option dict these fields stand for."""
        opts = {
            "tol": self.tol,
            "constr_viol_tol": self.tol / 10,
            "max_iter": self.max_iter,
            "print_level": 0,
            "sb": "yes",
            "linear_solver": self.linear_solver,
            "mu_strategy": self.resolved_mu_strategy,
        }
        if self.linear_solver == "mumps" and self.mumps_analysis == "amd":
            opts.update(mumps_pivot_order=0, mumps_permuting_scaling=0)
        opts.update(self.ipopt)
        return opts
