"""The PMP method: guesses, continuation, and the result (paper sections 4.2 and 5).

Continuation (guess='continuation'), the paper's way, with no outside guess. The paper
starts from a ~10 cm step. Intermediate steps keep the scenario's ratio P = hip travel /
step length (hip speed scaled with L), so that the end-posture rule of ``Problem`` applies
along the way. Even so a step shorter than about 0.2 m has no end posture (no q1 gives
equal reach at 0.10 m; the toe-off posture leaves the joint bounds at 0.15 m: ``Problem``
raises), so the walk starts at the shortest step length >= ``continuation_start_m``,
scanned down from the target in 1 cm steps, for which the end postures exist. The first
problem has the penalty multiplier r = ``continuation_r_start``, no obstacle and the
smoothing ``embedding_eps``; it is solved (``first_problem``) either by the end-state
embedding of the passive motion (``embedding.end_state_embedding``, default: the motion
from x0 with w = 0, hence u = 0, is an exact extremal for its own end state; its end target
is walked to x_f by pseudo-arclength continuation, which passes the fold where a plain walk
in the target stops) or by Newton from the neutral guess (``Problem.initial_guess`` states,
costates w_p = xi nu u of its holding torques, w_q = 0). Then one parameter s in [0, 1]
walks the data to the target: step length linearly, log r linearly, obstacle height
linearly from 0, eps linearly to ``smoothing[0]`` at s = ``eps_walk_end``; each solution
seeds the next through a secant predictor in s. At the target the smoothing schedule is
walked to its end.

Status (measured, see ``bench.py --continuation``): the neutral first problem does not
converge (L = 0.17-0.20 m: Levenberg-Marquardt stagnates at 4e-3..2e-2 with the stance
ankle saturated over 40-90 % of the swing; at the target length a plain walk in the end
target from the neutral guess folds back at lambda = 0.22). The embedding converges at
the target length (``continuation_start_m`` >= the step length: the walk then moves r,
eps and the obstacle only). Measured (K = 10, 200 RK4 steps, interpreted, 2 loaded
cores): table1 4 problems / 156 Newton iterations / 26 s, residual 8e-14; table2 4 / 185 /
67 s, 1e-12; obstacle 20 / 486 / 160 s, 2e-11 (embedding: 38-39 arclength steps each).
The obstacle step reaches the hybrid path's optimum (J_r 0.119114, equal to 6 digits);
table1 and table2 reach *different* extremals: J_r = 0.0346 against 0.0696 and 0.0631
against 0.1189, table1 with the swing knee flexed (q5 = -57 deg at mid-swing instead of
+4 deg); collocation seeded with the table1 one stays there (the same J_r to six digits),
so it is a second, cheaper local optimum of the same problem, not a shooting artefact.
Not converging: the embedding on a short first step (table1 at L0 = 0.17 m and 0.30 m:
lambda reaches 0.42 / 0.56 in 120 arclength steps), so the paper's walk in the step
length has no working first problem with our end-posture rule; table3_heel_up at its
target length (lambda 0.12 in 120 steps); table4/table5 (n = 5, K = 40) not tried.
With eps walked to 0 only at s = 1 (``eps_walk_end`` = 1) table2 and obstacle stall at
s = 0.99; lowering eps at r = 1e5 diverges.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from gaitbench.problems.errors import GaitbenchError
from gaitbench.problems.problem import Problem
from gaitbench.problems.result import Costate, Solution, SolveResult

from .blas import single_threaded_blas
from .embedding import end_state_embedding
from .options import PMPOptions
from .shooting import ShootingProblem, levenberg_marquardt, newton
from .system import PMPSystem, system_key

_SYSTEMS: dict[tuple, PMPSystem] = {}


def get_system(problem: Problem, steps_per_interval: int, jit: bool, extra: dict) -> PMPSystem:
    """The (cached) system of a problem; problems that differ only in end data share it."""
    key = (system_key(problem), steps_per_interval, jit)
    if key not in _SYSTEMS:
        if len(_SYSTEMS) > 16:
            _SYSTEMS.clear()
        _SYSTEMS[key] = PMPSystem(problem, steps_per_interval, jit, extra)
    return _SYSTEMS[key]


def shooting_problem(problem: Problem, options: PMPOptions) -> ShootingProblem:
    """The shooting equations of ``problem`` with the options' K and RK4 steps."""
    nodes, steps = options.mesh(problem.n)
    sysm = get_system(problem, steps // nodes, options.jit, options.extra)
    m = problem.model
    return ShootingProblem(sysm, m.scale_state(problem.x0), m.scale_state(problem.xf),
                           problem.duration / m.scaling.time, nodes)


def neutral_unknowns(problem: Problem, sp: ShootingProblem) -> np.ndarray:
    """Unknowns from ``Problem.initial_guess``: node states, w_p = xi nu u, w_q = 0."""
    n, K = problem.n, sp.K
    x, Q = problem.initial_guess(K + 1)
    wp = sp.system.xi_nu * Q / problem.torque_max
    z = [np.concatenate([problem.model.scale_state(x[k]), np.zeros(n), wp[k]])
         for k in range(K)]
    return pack(z, n)


def pack(z: list[np.ndarray], n: int) -> np.ndarray:
    """Unknowns y from the K node points z_k (inverse of ``ShootingProblem.nodes``)."""
    return np.concatenate([z[0][2 * n :], *z[1:]])


def costate_unknowns(problem: Problem, sp: ShootingProblem, guess: SolveResult) -> np.ndarray:
    """Unknowns from an earlier result's costate (and solution for the node states)."""
    if guess is None or guess.costate is None:
        raise GaitbenchError("PMPOptions.guess='costate' needs a guess result with a costate")
    c = guess.costate
    T_bar = problem.model.scaling.time
    t_nodes = sp.tau[:-1] * T_bar
    w = np.stack([np.interp(t_nodes, c.t, c.w[:, j]) for j in range(c.w.shape[1])], axis=1)
    if guess.solution is not None:
        s = guess.solution
        x = np.stack([np.interp(t_nodes, s.t, s.x[:, j]) for j in range(s.x.shape[1])], axis=1)
    else:
        x = problem.initial_guess(sp.K + 1)[0][: sp.K]
    z = [np.concatenate([problem.model.scale_state(x[k]), w[k]]) for k in range(sp.K)]
    return pack(z, problem.n)


def _stages(sp, y, r, options, history, label, schedule):
    """Newton through an eps schedule; returns (outcome, iterations)."""
    its = 0
    out = None
    for i, eps in enumerate(schedule):
        last = i == len(schedule) - 1 and label == "target"
        tol = options.tol if last else options.stage_tol
        par, tag = np.array([eps, r]), f"{label} eps={eps:g}"
        if options.globalization == "line-search":
            out = newton(sp, y, par, tol, options.max_iter, options.min_alpha, history, tag)
        else:
            out = levenberg_marquardt(sp, y, par, tol, options.max_iter, history, tag)
        its += out.iterations
        if not out.converged:
            return out, its
        y = out.y
    return out, its


def _short_step(target, L: float, **changes):
    """The target scenario with step length L and the hip travel scaled with it (the ratio
    P = hip travel / L kept, so that the end postures exist on the way)."""
    return dataclasses.replace(target, step_length=L,
                               hip_speed=target.hip_speed * L / target.step_length, **changes)


def _eps_at(options: PMPOptions, s: float) -> float:
    """Smoothing of the walk at s: from the first problem's eps to ``smoothing[0]``."""
    e0 = options.embedding_eps if options.first_problem == "embedding" else options.smoothing[0]
    a = min(1.0, s / options.eps_walk_end)
    return e0 + a * (options.smoothing[0] - e0)


def _scenario_at(target, L0, r0, s):
    pen = target.penalty
    r = math.exp(math.log(r0) + s * (math.log(pen.r) - math.log(r0)))
    return _short_step(
        target, L0 + s * (target.step_length - L0),
        obstacle_height=s * target.obstacle_height,
        penalty=dataclasses.replace(pen, r=r),
    )


def _start_length(target, start_m: float) -> float:
    L = target.step_length
    best = L
    k = 1
    while L - 0.01 * k >= start_m - 1e-12:
        try:
            Problem(_short_step(target, L - 0.01 * k, obstacle_height=0.0))
        except GaitbenchError:
            break
        best = L - 0.01 * k
        k += 1
    return best


def continuation(problem: Problem, options: PMPOptions, history: list[dict], stats: dict):
    """The paper's walk from a short step; returns (sp, outcome) at the target data."""
    target = problem.scenario
    L0 = _start_length(target, options.continuation_start_m)
    r0 = min(options.continuation_r_start, target.penalty.r)
    stats["continuation_start_m"] = L0
    s, ds = 0.0, options.continuation_ds
    prob = problem if L0 == target.step_length and r0 == target.penalty.r and \
        not target.obstacle_height else Problem(_scenario_at(target, L0, r0, 0.0))
    sp = shooting_problem(prob, options)
    stats["continuation_steps"] = 1
    if options.first_problem == "embedding":
        emb = end_state_embedding(sp, [_eps_at(options, 0.0), r0], options.stage_tol,
                                  options.max_iter, history,
                                  max_steps=options.embedding_max_steps)
        out = emb.outcome
        stats["embedding_steps"] = emb.steps
        stats["embedding_lambda"] = emb.lam
        stats["newton_iterations"] += emb.corrector_iterations
    else:
        out, its = _stages(sp, neutral_unknowns(prob, sp), r0, options, history, "s=0",
                           [_eps_at(options, 0.0)])
        stats["newton_iterations"] += its
    if not out.converged:
        return sp, out
    pts = [(0.0, out.y)]
    while s < 1.0:
        if stats["continuation_steps"] >= options.max_continuation_steps:
            return sp, dataclasses.replace(out, converged=False, reason="continuation_steps")
        s_new = min(1.0, s + ds)
        y_pred = pts[-1][1]
        if len(pts) > 1:
            (s_a, y_a), (s_b, y_b) = pts[-2], pts[-1]
            y_pred = y_b + (y_b - y_a) * (s_new - s_b) / (s_b - s_a)
        sc = _scenario_at(target, L0, r0, s_new)
        stats["continuation_steps"] += 1
        try:
            prob_new = problem if s_new == 1.0 else Problem(sc)
            sp_new = shooting_problem(prob_new, options)
            r_new = sc.penalty.r
            out_new, its = _stages(sp_new, y_pred, r_new, options, history, f"s={s_new:.4g}",
                                   [_eps_at(options, s_new)])
            stats["newton_iterations"] += its
        except GaitbenchError:
            out_new = None
        if out_new is None or not out_new.converged:
            ds *= 0.5
            if ds < options.continuation_min_ds:
                reason = out_new.reason if out_new else "no end posture"
                reason = f"continuation stalled at s={s:.4g}: {reason}"
                return sp, dataclasses.replace(out, converged=False, reason=reason)
            continue
        s, sp, out = s_new, sp_new, out_new
        pts.append((s, out.y))
        if its <= 4:
            ds *= 1.5
    return sp, out


def run(problem: Problem, options: PMPOptions, guess: SolveResult | None = None) -> SolveResult:
    """Solve the TPBVP (40, 35) by shooting; see the module docstring for the guesses.

    BLAS runs single-threaded meanwhile (``blas.single_threaded_blas``: the Newton systems
    are small and the threads' busy-waiting slows the integration on a loaded machine).
    """
    with single_threaded_blas():
        return _run(problem, options, guess)


def _run(problem: Problem, options: PMPOptions, guess: SolveResult | None) -> SolveResult:
    t0 = time.perf_counter()
    history: list[dict] = []
    stats: dict = {"newton_iterations": 0, "continuation_steps": 0}
    opts = dataclasses.asdict(options)
    r = problem.scenario.penalty.r
    for sysm in _SYSTEMS.values():
        sysm.integration_s = 0.0
    setup_t = time.perf_counter()
    sp = shooting_problem(problem, options)
    setup_s = time.perf_counter() - setup_t
    t_solve = time.perf_counter()
    try:
        if options.guess == "continuation":
            sp_c, out = continuation(problem, options, history, stats)
            schedule = options.smoothing[1:]
            y = out.y
            if out.converged and not schedule:  # the walk ended at stage tolerance only
                schedule = options.smoothing[-1:]
        else:
            y = costate_unknowns(problem, sp, guess)
            out, schedule = None, options.smoothing
        if out is None or out.converged:
            out, its = _stages(sp, y, r, options, history, "target", schedule)
            stats["newton_iterations"] += its
    except GaitbenchError as exc:
        return SolveResult(problem.name, "pmp", False, "error", str(exc), opts, stats=stats,
                           history=history)
    solve_s = time.perf_counter() - t_solve
    eps = options.smoothing[-1]
    solution, costate, quad = _trajectory(problem, sp, out.y, np.array([eps, r]))
    stats.update(
        iterations=stats["newton_iterations"], objective=quad[1], cost=quad[0],
        boundary_residual=out.residual, setup_s=setup_s, solve_s=solve_s,
        integration_s=sum(sysm.integration_s for sysm in _SYSTEMS.values()),
        jit_error=sp.system.jit_error,
        total_s=time.perf_counter() - t0,
    )
    return SolveResult(
        scenario=problem.name, method="pmp", success=out.converged,
        status="converged" if out.converged else out.reason,
        message="" if out.converged else f"shooting stopped: {out.reason}, "
        f"residual {out.residual:.3g}",
        options=opts, solution=solution, costate=costate, stats=stats, history=history,
    )


def _trajectory(problem: Problem, sp: ShootingProblem, y: np.ndarray, par: np.ndarray):
    """Dense state, costate and torques on the RK4 grid; quadratures (J, J_r)."""
    sysm, n = sp.system, problem.n
    T_bar = problem.model.scaling.time
    blocks, quad = [], np.zeros(2)
    for k, z in enumerate(sp.nodes(y)):
        Z = np.array(sysm.trajectory(z, par, sp.h))
        quad += Z[-2:, -1]
        blocks.append(Z[:-2, : (None if k == sp.K - 1 else -1)])
    Z = np.concatenate(blocks, axis=1).T
    tau = np.linspace(0.0, sp.tau[-1], Z.shape[0])
    t = tau * T_bar
    dZ = np.array(sysm.rhs.map(Z.shape[0])(Z.T, par)).T / T_bar
    w = Z[:, 2 * n :]
    spline = CubicHermiteSpline(t, w, dZ[:, 2 * n :], axis=0)
    eps = float(par[0])
    Q = sysm.torque(w, eps)

    def torque(tt: float) -> np.ndarray:
        return sysm.torque(spline(np.clip(tt, 0.0, t[-1])), eps)[0]

    x = np.array([problem.model.unscale_state(zz[: 2 * n]) for zz in Z])
    return (Solution(t, x, Q, torque, "pmp"), Costate(t, w, "pmp"), quad)
