"""Options of the sequential convex programming method.

Figures in this module's docstrings are dated; those from before commit ``29322c4`` read
O of eqs. (16)-(17) under the stance ankle, and cold starts before ``8ed075b`` began from
the straight-interpolation guess (docs/results.md says what each change moved).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, get_args

QPSolver = Literal["OSQP", "CLARABEL"]


def _default_osqp() -> dict[str, Any]:
    return {"max_iter": 200000, "polishing": True}


@dataclass(frozen=True)
class SCPOptions:
    """SCvx successive convexification on a trapezoidal mesh; convex subproblems solved
    through cvxpy by Clarabel (default) or OSQP (see ``solver``; OSQP measured 6-12x
    slower at N=20, 20-25x at N=50).

    Variables are in the paper's scaled units (eq. 14-15): the trust region is an
    infinity-norm box on the scaled state and normalised torque.
    """

    N: int = 50
    """Mesh intervals (N + 1 uniform nodes, trapezoidal defects)."""
    max_iter: int = 1000
    """Largest number of SCP iterations (convex subproblems solved). With the defaults
    (Clarabel) the obstacle scenario needs 292 at N=20 and 637 at N=50, where it reaches
    IPOPT's optimum 0.121115 (at 500 it was still descending, 0.121695; the earlier
    abs() formulation stopped on the decrease test at 359 iterations, 0.121778)."""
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
    """lambda of the exact L1 penalty on virtual control and constraint buffers. It is exact
    at a KKT point only above its multipliers: IPOPT's largest |multiplier| of a defect or
    path constraint measured 3.6-11.6 at SCP's converged answers and 6-12 at IPOPT's own,
    but 115 at IPOPT's table1 N=50 answer, from which SCP at 10 walks away to its own
    cheaper optimum (at 200 or 1000 it stays; ``bench``). Larger values from the neutral
    guess make the penalised cost so curved that accepted steps stay tiny (1e3: eta ~
    6e-5 on table1)."""
    virtual_quadratic: float = 10.0
    """mu_v: the virtual control and buffers are also penalised by mu_v/2 |v|^2 (and the
    nonlinear merit by mu_v/2 (|d|^2 + |g+|^2)): still an exact penalty (slope lambda at
    0), and it gives every virtual variable curvature, which ADMM needs. Hard table1,
    N=20, OSQP eps 1e-6 replaying the 80 subproblems of Clarabel's run (loaded 2-core
    machine): ADMM iterations per QP ~50,000 with the former pure-L1 form and its abs()
    epigraph variables; with the split form 0 / 10 / 100 / 1000 give ~2100 / ~970 /
    ~350 / ~400 (at 10 the first four QPs take 6,000-21,000, the others ~300). Clarabel
    follows the same path to the same optimum 0.0819659 with 0, 10, 100, 1000 (80-83
    SCP iterations). OSQP's polishing succeeds on 85 % of the QPs at 10 but on 1 % at
    100, whose answers are then only eps-accurate: a full OSQP run with 100 ended at the
    other local optimum 0.0761 (144 iterations)."""
    penalty_growth: float = 10.0
    """lambda <- lambda * penalty_growth at a stationary point that is not feasible."""
    penalty_max: float = 1.0e4
    """Largest lambda; stationary and infeasible there is reported as 'infeasible'."""
    prox_weight: float = 0.1
    """mu of the proximal term mu/2 |z - z_r|^2 in the subproblem, a crude second-order
    model (the linearisation has none in the states); it vanishes at a stationary point.
    0.1 saves 10-30 % of the iterations; 1.0 is too strong (table1 N=20: 390 iterations,
    and to another, lower local optimum 0.0761 instead of 0.0820)."""
    second_order_correction: bool = False
    """When a step earns less than rho1 of its predicted decrease, correct it once before
    the ratio test (Fletcher's second-order correction, ``Subproblem.set_correction``):
    the subproblem is solved again with the reference's Jacobians and trust box but with
    f and g re-expanded about the trial point, so the defects and violations that the
    linearisation's curvature left there are removed; the corrected point replaces the
    trial when its merit is lower, and the ratio uses the trial's predicted decrease.
    Off by default: the documented runs and the suites use the plain iteration. Measured
    2026-12-15, Clarabel, from ``problem.initial_guess``, one run each on the 2-core
    machine (SCP iterations, of them corrected; plain iterations; costs; corrections are
    extra QPs, counted in qp_iterations):

        case          SOC it (corr.)   plain it   J SOC        J plain
        table1 20      55 (31)           80      0.0819654    0.0819659
        table2 20      35 (5)            64      0.1237210    0.1237210
        obstacle 20    83 (52)          292      0.1316736    0.1316737
        table5 20      68 (40)          428      0.2747850    0.2748787
        table1 50      61 (33)           99      0.0724664    0.0724661
        table2 50      58 (3)            67      0.1212233    0.1212235
        obstacle 50   165 (141)         637      0.1217872    0.1211150
        table5 50     103 (64)          813      0.2726313    0.2726320

    Table V at N=50 takes 7.0 s instead of 69-81 s. Every case but one ends at the optimum
    the plain iteration reaches (table5 N=20 a little lower, IPOPT 0.27478). The
    exception is the obstacle at N=50: SCP stops on the decrease test at 0.1217872, 0.55 %
    above, on the flat stretch where OSQP's plain run stopped (docs/scp_osqp.md). There
    the exact predicted decrease is 1.0e-6 at radius 0.5, so the stop is a genuine
    first-order one, but IPOPT from that point (exact Hessian) descends to 0.1211138 in 11
    iterations: a nearly stationary point that a convex model cannot leave. From
    collocation's start (``bench --second-order-correction``) the gaps to collocation are
    those of the plain iteration (table1 N=20 -0.86 %, table2 N=20 +6.8 %, obstacle N=20
    +5e-7, table1 N=50 -4.1 %, table2 N=50 -0.03 %, obstacle N=50 +7.7e-6) in as many or
    fewer iterations (14, 8, 10, 49, 17, 17 against 14, 8, 10, 97, 43, 17). Tables III
    and IV (N=50) end 'infeasible' (689 and 643 iterations; plain: 'infeasible' after
    798, max_iter). Tried before it, the same day, and not adopted: curvature in the
    model instead, the Lagrangian Hessian of the defects and constraints (multipliers
    from the last QP's duals) per node with its negative eigenvalues dropped: table1 N=20
    86 iterations (plain 80), obstacle N=20 330 (292), the same optima; accepted ratios
    stayed at 0.25-0.5 down to steps of 2e-4, the merit's charge for the trial's
    second-order defects, which only a correction removes. With OSQP the correction makes
    runs 1.7-5x faster, and the obstacle at N=50 then reaches the optimum (0.1211153,
    361 s; docs/scp_osqp.md)."""
    step_tol: float = 1e-6
    """Converged when an accepted step's infinity norm is below this ..."""
    feas_tol: float = 1e-7
    """... and the nonlinear defects and constraint violations are below this."""
    decrease_tol: float = 1e-6
    """... or when the predicted decrease is below decrease_tol (1 + |J|) at a feasible point.
    1e-7 costs a first-order tail of 40+ iterations with eta ~ 1e-4 for a cost change of
    2e-4 relative (table1 N=20; obstacle N=50 then needs more than 400 iterations).
    Tried 2026-12-15 and not adopted: counting the test only with the step inside half the
    trust radius (a binding region makes any predicted decrease small). Table V N=50, which
    stops with the region binding (step 0.000976, eta 0.000977; 803 iterations,
    0.2726339), then stops at 0.2726272 (824 iterations; collocation hard N=50:
    0.272627); table1, table2, obstacle N=50 stop where they do now. But OSQP on table1
    N=20 then goes on from IPOPT's optimum 0.081966 to another local optimum, 0.072669.
    Adopted instead (later the same day): a test met with the step at a small trust box is
    confirmed by one subproblem at ``trust_radius`` (scvx docstring). With Clarabel from
    the neutral guess table1, table2, obstacle at N=20 and N=50 are unchanged (none stops
    at a binding box); Table V N=50 confirms at iteration 803 and goes on to 0.2726320
    (813 iterations); Table III N=50 no longer ends 'infeasible' after a stop at a binding
    box at lambda = 1000 but descends from there until max_iter. It does not cure OSQP's
    false stop on the obstacle at N=50 (docs/scp_osqp.md): the confirmation at 737 finds
    the step inside the box, and OSQP's inexact answer predicts no decrease; the run stops
    at 738, at 0.1217798."""
    solver: QPSolver = "CLARABEL"
    """The QP solver behind cvxpy, 'CLARABEL' (interior point, default) or 'OSQP' (ADMM,
    warm-started, polished, eps from ``osqp_eps_*``). Hard scenarios, N=20, from
    ``problem.initial_guess``, defaults, ``bench`` on a loaded 2-core machine (2-3
    engineers running; times vary ~2x with the load):

        scenario  solver    SCP it  QP it    QP it/SCP it  QP s  total s  J         J_ipopt
        table1    CLARABEL    80      1071      13          0.7    1.9   0.0819659 0.0819656
        table1    OSQP        84    520600    6198         11.8   12.9   0.0819667
        table2    CLARABEL    64       848      13          0.6    1.5   0.1237210 0.1237209
        table2    OSQP        60    274925    4582          7.9    8.9   0.1237205
        obstacle  CLARABEL   292      3696      13          2.6    5.7   0.131674  0.124479
        obstacle  OSQP       419   2238575    5343         62.4   68.3   0.131675

    Both converge to the same optimum (obstacle: both to a local optimum 5.8 % above
    IPOPT's); OSQP is 6-12x slower here at N=20 (table1 N=50, 20x: 129 iterations, 1,182,950
    ADMM iterations, 67.8 s against Clarabel's 99 and 3.4 s, same cost 0.072466).
    N=50, ``bench --solver OSQP --no-collocation``, 2026-12-14, load average ~3.5 (two
    other engineers' jobs): table2 converges in 66 iterations (1,193,950 ADMM
    iterations, 39 re-solves at osqp_eps_min, 102.7 s of which QP 100.3 s) to 0.121222
    (Clarabel 67 it, 3.3 s, 0.121223); IPOPT from its answer stays (6 it, -2.0e-6).
    obstacle reports 'converged' after 737 iterations (21,577,950 ADMM iterations, 503
    re-solves, 2083 s, QP 2062 s) at 0.12178, 0.55 % above the optimum 0.121114 that
    Clarabel (637 it, 31 s) and IPOPT reach: IPOPT from that answer goes down to 0.121114
    in 11 iterations (-0.55 %), so with OSQP the stopping test accepted a point that is not
    first-order optimal (Clarabel's answers stay within 2.1e-5 under IPOPT, ``bench``).
    The evaluator's mesh violation of the OSQP answers is 8.6e-6 / 6.0e-6 (Clarabel's
    8e-12 / 7e-12).
    Before the split virtual control with curvature (``virtual_quadratic``) and bounds
    without abs() epigraphs, OSQP needed ~45,000 ADMM iterations per QP (245 s on
    table1). With osqp_eps_min 1e-7 instead of 1e-8 table1 takes 248,325 ADMM iterations
    (8.3 s) but obstacle ends 'infeasible' (defect 1.5e-7 > feas_tol, lambda raised to
    1e4). Tried on OSQP and not better: fixed rho 1/3/10/30 with or without adaptation,
    alpha 1.0/1.8, sigma 1e-3, scaling 0/3/25/50 (3 helps polishing at
    virtual_quadratic 100 only), no duality-gap check, step variables (X - Xr) instead
    of X (10-40x more ADMM iterations: the relative tolerance is then relative to the
    step), osqp_eps_max 1e-5 (table1 goes to another local optimum, 0.0761), a fixed eps
    1e-6 with the re-solve (537,025 ADMM iterations on table1). ADMM converges slowly on
    these trajectory QPs even cold-started with no inequality active (21,000 iterations
    to eps 1e-6 for the third table1 QP), and polishing fails on 20-80 % of them, so
    Clarabel stays the default. Why ADMM is slow here (the subproblems' multipliers sit at
    the L1 penalty's weight, a degenerate kink) and the variants tried on 2026-12-15 (a
    hard-form subproblem, larger lambda, an augmented-Lagrangian merit): docs/scp_osqp.md."""
    osqp: dict[str, Any] = field(default_factory=_default_osqp)
    """Settings passed to OSQP through cvxpy (max_iter, polishing, rho, scaling, ...);
    eps_abs and eps_rel are set per solve from ``osqp_eps_*``."""
    osqp_eps_max: float = 1e-6
    """OSQP eps_abs = eps_rel far from convergence (1e-5 sends table1 N=20 to another
    local optimum, 0.0761; 1e-4 makes its first steps poor: 6 rejections in a row)."""
    osqp_eps_min: float = 1e-8
    """OSQP eps near convergence, and of the re-solve that confirms a stopping test on an
    answer whose polishing failed (feas_tol 1e-7 needs defects below it)."""
    osqp_eps_decrease: float = 1e-2
    """eps = clip(osqp_eps_decrease * dL / (1 + |J|), osqp_eps_min, osqp_eps_max), dL the
    predicted decrease of the last accepted step: the QP error stays a small fraction of
    the decrease the ratio test measures."""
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
        if self.prox_weight < 0 or self.virtual_quadratic < 0:
            raise ValueError("SCPOptions.prox_weight and virtual_quadratic must be >= 0")
        if not 0 < self.osqp_eps_min <= self.osqp_eps_max or self.osqp_eps_decrease <= 0:
            raise ValueError("SCPOptions needs 0 < osqp_eps_min <= osqp_eps_max and "
                             "osqp_eps_decrease > 0")
        if {"eps_abs", "eps_rel"} & set(self.osqp):
            raise ValueError("SCPOptions.osqp: eps_abs/eps_rel are set from osqp_eps_max, "
                             "osqp_eps_min and osqp_eps_decrease")
        for name in ("penalty_weight", "step_tol", "feas_tol", "decrease_tol"):
            if getattr(self, name) <= 0:
                raise ValueError(f"SCPOptions.{name} must be > 0")
