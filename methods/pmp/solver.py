"""The PMP method: guesses, continuation, and the result (paper sections 4.2 and 5).

Figures in this module's docstrings measured before commit ``29322c4`` (2026-12-15)
are for O of eqs. (16)-(17) under the stance ankle
(docs/results_stance_ankle.md); the scenarios now read O as the stance toe.

Continuation (guess='continuation'), the paper's way, with no outside guess. The paper
starts from a ~10 cm step. Intermediate steps keep the scenario's ratio P = hip travel /
step length (hip speed scaled with L), so that the end-posture rule of ``Problem`` applies
along the way, and with ``walk_end_rates='scaled'`` (default) also the end joint rates
dq1, dq2, dq6 are scaled by L / L_target (the paper: "solved iteratively for increasing
boundary values"), so that a short step starts and ends about as fast as it travels.
Even so a step shorter than about 0.2 m has no end posture (no q1 gives equal reach at
0.10 m; the toe-off posture leaves the joint bounds at 0.15 m: ``Problem`` raises), so the
walk starts at the shortest step length >= ``continuation_start_m``,
scanned down from the target in 1 cm steps, for which the end postures exist. The first
problem has the penalty multiplier r = ``continuation_r_start``, no obstacle and the
smoothing ``embedding_eps``; it is solved (``first_problem``) either by the end-state
embedding of the passive motion (``embedding.end_state_embedding``, default: the motion
from x0 with w = 0, hence u = 0, is an exact extremal for its own end state; its end target
is walked to x_f by pseudo-arclength continuation, which passes the fold where a plain walk
in the target stops) or by Newton from the neutral guess (``Problem.initial_guess`` states,
costates w_p = xi nu u of its holding torques, w_q = 0). Then one parameter s in [0, 1]
walks the data to the target: step length (and end rates) linearly, log r linearly,
obstacle height linearly from 0, eps linearly to ``smoothing[0]`` at s = ``eps_walk_end``;
each solution seeds the next through a secant predictor in s. With
``walk_schedule='staged'`` the step length (and end rates) is walked first alone, at the
first problem's c, r and eps (pseudo-arclength, ``_arclength_walk``), then the rest from the
target step as above. At the target the smoothing schedule is walked to its end.

The first problem of the walk (``first_problem='embedding'``) has its torque bounds widened
by ``embedding_torque_scale`` = c (|Q_i| <= c Q_max,i, the control law c Sat(w / (c xi nu)),
``system.parameters``); the walk lowers c geometrically to 1 by s = ``torque_walk_end``.
The walk itself (``walk``) is by pseudo-arclength continuation in (y, s) ('arclength',
``embedding.follow_path``; dH/ds by a forward difference) or, when an obstacle is walked
(its height is compiled into the system), by the natural walk above ('natural'; 'auto'
chooses). With ``jit`` only the systems equal to the target's are compiled.

Status (measured at d1d36e2 + this change; 2 cores shared with two other engineers'
jobs, so times are loaded; "jit": compiled maps from the disk cache, compile excluded
unless said; J_r of the hybrid route, collocation-paper N = 200 then guess='costate', in
brackets). Start at the target step (``continuation_start_m`` >= L, as the comparisons'
pmp-continuation spec sets; the default 0.10 starts from the short step, next table),
embedding of the passive motion at c = 5, r = 1, eps = 0.05; walk 'auto'.

  scenario        embedding  walk  Newton  time             residual  J_r (hybrid J_r)
  table1          36         7     150     26.5 s interp.   4e-14     0.034619 (0.069611)
  table2          37         12    198     38.1 s interp.   7e-12     0.063070 (0.118906)
  obstacle        37         20 n. 483     157.2 s interp.  2e-11     0.119114 (0.119114)
  table3_heel_up  224        46    1135    42.1 s jit       5e-12     1.461044 (1.461044)
  table4          fails in the embedding (below)
  table5          118        13    525     111.8 s jit      2e-13     0.199178 (0.218010)

(embedding: its arclength steps; walk: the walk's steps, arclength ones, "n.": natural
walk problems.) The obstacle step reaches the hybrid extremal (joint angles to 1e-12 rad).

table3_heel_up reaches the hybrid route's extremal (joint angles equal to 7.5e-13 rad,
costates to 1.7e-13 of their size); table1 and table2 reach the second, cheaper extremals
known before (table1 with the swing knee flexed; collocation seeded with it keeps it);
table5_flexed_knee (K = 40, 400 steps) reaches another cheaper extremal of the same kind
(swing knee -57 deg at mid-swing instead of +3 deg; joint angles up to 1.2 rad from the
hybrid one); with the natural walk it converged too (5 problems, 500 Newton iterations).
With ``embedding_start='neutral'`` (a Newton homotopy from the neutral guess)
table3_heel_up needs 26 embedding steps instead of 224 (47 problems, 281 Newton
iterations, 22 s jit, the same J_r 1.461044), but table1 fails (lambda 0.18 in 400 steps,
J_r 3e5: the path leaves the tame region), hence 'passive' stays the default.

From the short step (the paper's start; ``continuation_start_m`` = 0.10, i.e. the
shortest step with end postures, L0 = 0.17 m, 0.18 m on table3_heel_up; defaults
``walk_end_rates='scaled'``, ``walk_schedule='auto'``: 'staged' for the obstacle, 'joint'
otherwise; measured at ef6baf1 + this change under the load of two other engineers' jobs,
load average 2.4-4.6 on 2 cores; the target-step route of table1 rerun at that load: 36,
7, 150, 41.6 s):

  scenario        embedding  walk        Newton  time             residual  J_r
  table1          10         26          123     37.1 s interp.   1e-10     0.034619
  table2          10         31          146     44.5 s interp.   4e-13     0.063070
  obstacle        10         29 + 19 n.  477     246.1 s interp.  2e-11     0.119114
  table3_heel_up  15         27          141     15.8 s jit       7e-13     1.461044
  table4          fails in the embedding (lambda 1.4e-4 in 400 steps, 557 s jit)
  table5          185        32          889     340.9 s jit      4e-13     0.199178

(walk: its steps tried, as above; "29 + 19 n.": 29 arclength steps of the step length,
then 19 natural-walk problems at the target step; table1 rerun by ``bench.continuation``
at load average 1.5: the same 123 Newton iterations in 18.6 s.) Every converged run ends on the
extremal of the target-step route (J_r equal to the digits shown; on table1 to 4e-11
relative). The short, slow first step is closer to its passive motion than the target step
(10-15 embedding steps instead of 36-224), except on table5 (185 against 118); on table4
the passive short step whips the swing foot round even more (q6 = 4931 deg at t = T,
3526 deg for the target step).

Paired on a quiet machine (load average 0.2-1, the other jobs idle; same commit, default
options; short step against target step, Newton iterations in brackets):

  scenario        short step             target step
  table1          19.8 s interp. (123)   23.5 s interp. (150)
  table2          24.2 s interp. (146)   29.5 s interp. (198)
  obstacle        140.7 s interp. (477)  150.8 s interp. (483)
  table3_heel_up  5.6 s jit (141)        25.2 s jit (1135)
  table5          137.5 s jit (889)      88.1 s jit (525)

Schedules and end rates compared (the same start, load and commit):
- 'joint' with scaled rates on the obstacle (natural walk of L, c, eps, r and height
  together) stalls at s = 0.974 (c = 1, r ~ 7e4; 16 problems, 394 Newton, 269 s); hence
  'auto' stages it. 'staged' on the others: table1 10 + 26 + 7 steps (embedding, length
  walk, walk at the target step), 140 Newton, 44.2 s; table2 10 + 29 + 14, 192 Newton,
  67.5 s; table3_heel_up 15 + 21 + 46, 307 Newton, 27.8 s jit: the same extremals, more
  work than 'joint'.
- With the target's end rates (``walk_end_rates='kept'``) a short step starts and ends
  with the target's dq1: on table1 at L = 0.17 m the hip starts and ends at 1.2 m/s but
  travels at a mean 0.37 m/s (scaled: 0.40 m/s), so the walk's motions brake and
  reaccelerate the stance leg hard. The joint walk then fails on table1 from 0.17 m
  (below), 0.30 m (stalled at s = 0.19 after its 200 steps, J_r 5e4 there, 228 s) and
  0.35 m (stopped at s = 0.2500005, the arclength step below 1e-5 right at the kink of
  c(s) at s = ``torque_walk_end``, J_r 3e3 there, 97 walk steps, 178 s), and converges from
  0.40 m (27 embedding and 24 walk steps, 181 Newton, 55 s, the same J_r). The staged
  walk converges with kept rates: table1 from 0.17 m in 59 embedding, 73 length-walk (two
  turning points in s near s = 0.066) and 7 walk steps, 536 Newton, 112 s; table2 in 116,
  74 and 14 steps, 821 Newton, 188 s; both on the same extremals.

What fails, and why (measured):
- table3_heel_up at c = 1 (the paper's bounds in the first problem): the embedding path
  runs to the edge of the reachable set of the saturated controls (every control
  saturated, the costates growing to 4e6 as lambda -> 0.122, 120-400 steps). At c = 5 it
  passes (lambda = 1 in 224 steps). The natural walk then stalls (c reaching 1 at
  s = 0.5: stalled at s = 0.48; at s = 0.25: stalled at s = 0.60 with increments down to
  1/128, at s = 0.83 down to 1/1024 in 120 problems, Levenberg-Marquardt stagnating at
  1e-6..1e-3, as near a turning point in s; not checked which); the arclength walk gets
  through in 46 steps.
- table4_swing_ankle (n = 5, K = 40, 400 steps, jit): the passive motion whips the light
  swing foot round (q6 = 61 rad, ten turns, at t = T), and the end-state embedding from
  there makes no progress (lambda 3e-4 in 500 steps, 700 s). From the neutral guess
  (embedding_start='neutral') lambda reaches 0.10 in 400 steps at r = 1 (366 s), 0.65 at
  r = 100 (328 s; allowed 1000 steps it had not reached lambda = 1 after 840 s) and
  0.006 at r = 1000 (700 steps, 489 s). From the short step (0.17 m, scaled end rates)
  with the neutral start at r = 100, jit, 1000 embedding steps: lambda 0.74 when the steps
  ran out (4335 Newton iterations, 964 s, load ~1). So the no-guess route
  still fails there: the intermediate trajectories are far from any tame motion (J_r 1e5
  at r = 1 on the way) and the embedding runs out of steps.
- A short first step with the target's end rates (table1, ``continuation_start_m`` =
  0.17, ``walk_end_rates='kept'``, interpreted): at c = 5 the first problem converges (59
  embedding steps), but the joint arclength walk in L, c, eps and r runs out of its 200
  steps at s = 0.0875 (J_r 2e4 on the way: the intermediate motions go wild), 1026 Newton
  iterations, 204 s (the staged walk or scaled end rates get through, above). At c = 1 the
  first problem itself failed (L0 = 0.17 m and 0.30 m: lambda 0.42 / 0.56 in 120
  arclength steps).
- With eps walked to 0 only at s = 1 (``eps_walk_end`` = 1) table2 and obstacle stall at
  s = 0.99 (natural walk, c = 1); lowering eps at r = 1e5 diverges.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from gaitbench.problems.errors import GaitbenchError
from gaitbench.problems.interpolant import CostateLaw
from gaitbench.problems.problem import Problem
from gaitbench.problems.result import Costate, Solution, SolveResult

from .blas import single_threaded_blas
from .embedding import end_state_embedding, follow_path
from .options import PMPOptions
from .shooting import ShootingProblem, levenberg_marquardt, newton
from .system import PMPSystem, parameters, system_key

_SYSTEMS: dict[tuple, PMPSystem] = {}


def get_system(problem: Problem, steps_per_interval: int, jit: bool, extra: dict) -> PMPSystem:
    """The (cached) system of a problem; problems that differ only in end data share it."""
    key = (system_key(problem), steps_per_interval, jit)
    if key not in _SYSTEMS:
        if len(_SYSTEMS) > 16:
            _SYSTEMS.clear()
        _SYSTEMS[key] = PMPSystem(problem, steps_per_interval, jit, extra)
    return _SYSTEMS[key]


def shooting_problem(problem: Problem, options: PMPOptions,
                     target: Problem | None = None) -> ShootingProblem:
    """The shooting equations of ``problem`` with the options' K and RK4 steps.

    With ``target`` (a walk's intermediate problem) the functions are compiled
    (``options.jit``) only when they are the target's: a walked obstacle height changes
    the system at every step, and gcc would take ~80 s for each one.
    """
    nodes, steps = options.mesh(problem.n)
    same = target is None or system_key(problem) == system_key(target)
    jit = options.compiles(problem.n) and same
    sysm = get_system(problem, steps // nodes, jit, options.extra)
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


def _stages(sp, y, r, options, history, label, schedule, bound=1.0):
    """Newton through an eps schedule (torque-bound scale ``bound``); returns (outcome,
    iterations)."""
    its = 0
    out = None
    for i, eps in enumerate(schedule):
        last = i == len(schedule) - 1 and label == "target"
        tol = options.tol if last else options.stage_tol
        par, tag = parameters(eps, r, bound), f"{label} eps={eps:g}"
        if options.globalization == "line-search":
            out = newton(sp, y, par, tol, options.max_iter, options.min_alpha, history, tag)
        else:
            out = levenberg_marquardt(sp, y, par, tol, options.max_iter, history, tag)
        its += out.iterations
        if not out.converged:
            return out, its
        y = out.y
    return out, its


def _short_step(target, L: float, rates: str, **changes):
    """The target scenario with step length L and the hip travel scaled with it (the ratio
    P = hip travel / L kept, so that the end postures exist on the way); with rates='scaled'
    the end joint rates dq1, dq2, dq6 are scaled by L / L_target too
    (``PMPOptions.walk_end_rates``)."""
    a = L / target.step_length
    if rates == "scaled":
        changes.update(dq1=tuple(a * v for v in target.dq1), dq2=tuple(a * v for v in target.dq2),
                       dq6=tuple(a * v for v in target.dq6))
    return dataclasses.replace(target, step_length=L, hip_speed=target.hip_speed * a, **changes)


def _eps_at(options: PMPOptions, s: float) -> float:
    """Smoothing of the walk at s: from the first problem's eps to ``smoothing[0]``."""
    e0 = options.embedding_eps if options.first_problem == "embedding" else options.smoothing[0]
    a = min(1.0, s / options.eps_walk_end)
    return e0 + a * (options.smoothing[0] - e0)


def _bound_at(options: PMPOptions, s: float) -> float:
    """Torque-bound scale c of the walk at s: geometric from ``embedding_torque_scale``
    (first_problem='embedding') to 1 at s = ``torque_walk_end``."""
    c0 = options.embedding_torque_scale if options.first_problem == "embedding" else 1.0
    a = min(1.0, s / options.torque_walk_end)
    return math.exp((1.0 - a) * math.log(c0))


def _scenario_at(target, L0, r0, s, rates):
    if s == 1.0:
        return target
    pen = target.penalty
    r = math.exp(math.log(r0) + s * (math.log(pen.r) - math.log(r0)))
    return _short_step(
        target, L0 + s * (target.step_length - L0), rates,
        obstacle_height=s * target.obstacle_height,
        penalty=dataclasses.replace(pen, r=r),
    )


def _start_length(target, start_m: float, rates: str) -> float:
    L = target.step_length
    best = L
    k = 1
    while L - 0.01 * k >= start_m - 1e-12:
        try:
            Problem(_short_step(target, L - 0.01 * k, rates, obstacle_height=0.0))
        except GaitbenchError:
            break
        best = L - 0.01 * k
        k += 1
    return best


def continuation(problem: Problem, options: PMPOptions, history: list[dict], stats: dict):
    """The paper's walk from a short step; returns its outcome at the target data (the
    unknowns of ``shooting_problem(problem, options)``)."""
    target = problem.scenario
    rates = options.walk_end_rates
    L0 = _start_length(target, options.continuation_start_m, rates)
    r0 = min(options.continuation_r_start, target.penalty.r)
    stats["continuation_start_m"] = L0
    prob = _problem_of(problem, _scenario_at(target, L0, r0, 0.0, rates))
    sp = shooting_problem(prob, options, problem)
    stats["continuation_steps"] = 1
    par0 = parameters(_eps_at(options, 0.0), r0, _bound_at(options, 0.0))
    if options.first_problem == "embedding":
        start = neutral_unknowns(prob, sp) if options.embedding_start == "neutral" else None
        emb = end_state_embedding(sp, par0, options.stage_tol,
                                  options.max_iter, history,
                                  max_steps=options.embedding_max_steps, start=start)
        out = emb.outcome
        stats["embedding_steps"] = emb.steps
        stats["embedding_lambda"] = emb.lam
        stats["newton_iterations"] += emb.corrector_iterations
    else:
        out, its = _stages(sp, neutral_unknowns(prob, sp), r0, options, history, "s=0",
                           [_eps_at(options, 0.0)])
        stats["newton_iterations"] += its
    if not out.converged:
        return out
    walk = options.walk
    if walk == "auto":
        walk = "natural" if target.obstacle_height > 0 else "arclength"
    schedule = options.walk_schedule
    if schedule == "auto":
        schedule = "staged" if walk == "natural" else "joint"
    if schedule == "staged" and L0 < target.step_length:
        # First stage: the step length alone (with rates='scaled' the end rates too), at
        # the first problem's eps, r and torque-bound scale and no obstacle.
        def length(s):
            sc = _short_step(target, L0 + s * (target.step_length - L0), rates,
                             obstacle_height=0.0,
                             penalty=dataclasses.replace(target.penalty, r=r0))
            return sc, par0

        out = _arclength_walk(problem, options, length, out, history, stats,
                              "length walk", "length walk s=1")
        if not out.converged:
            return out
        L0 = target.step_length
    stats["walk"] = walk
    stats["walk_schedule"] = schedule

    def data(s):
        sc = _scenario_at(target, L0, r0, s, rates)
        return sc, parameters(_eps_at(options, s), sc.penalty.r, _bound_at(options, s))

    if walk == "arclength":
        return _arclength_walk(problem, options, data, out, history, stats, "walk", "s=1")
    return _natural_walk(problem, options, data, out, history, stats)


def _problem_of(problem: Problem, sc) -> Problem:
    """``problem`` itself for its own scenario (``_scenario_at`` returns it at s = 1 and at
    a first problem equal to the target), else the Problem of ``sc``."""
    return problem if sc == problem.scenario else problem.with_scenario(sc)


def _natural_walk(problem, options, data, out, history, stats):
    """The walk s: 0 -> 1 of ``data(s)`` = (scenario, par) by Newton at fixed s
    (``walk='natural'``), each solution seeding the next through a secant predictor in s;
    the increment halved on failure. Returns the outcome at s = 1."""
    s, ds = 0.0, options.continuation_ds
    pts = [(0.0, out.y)]
    while s < 1.0:
        if stats["continuation_steps"] >= options.max_continuation_steps:
            return dataclasses.replace(out, converged=False, reason="continuation_steps")
        s_new = min(1.0, s + ds)
        y_pred = pts[-1][1]
        if len(pts) > 1:
            (s_a, y_a), (s_b, y_b) = pts[-2], pts[-1]
            y_pred = y_b + (y_b - y_a) * (s_new - s_b) / (s_b - s_a)
        stats["continuation_steps"] += 1
        try:
            sc, par = data(s_new)
            sp_new = shooting_problem(_problem_of(problem, sc), options, problem)
            out_new, its = _stages(sp_new, y_pred, par[1], options, history,
                                   f"s={s_new:.4g}", [par[0]], par[2])
            stats["newton_iterations"] += its
        except GaitbenchError:
            out_new = None
        if out_new is None or not out_new.converged:
            ds *= 0.5
            if ds < options.continuation_min_ds:
                reason = out_new.reason if out_new else "no end posture"
                reason = f"continuation stalled at s={s:.4g}: {reason}"
                return dataclasses.replace(out, converged=False, reason=reason)
            continue
        s, out = s_new, out_new
        pts.append((s, out.y))
        if its <= 4:
            ds *= 1.5
    return out


S_MARGIN = 0.5
"""How far outside [0, 1] the arclength walk may evaluate its problems (turning points near
the ends): a corrector iterate beyond it counts as a failed step (halved), not as a problem
to build (the scenario and bound formulas overflow far outside, e.g. s = -1e3)."""


def _follow(problem, options, data, y0, history, label, max_steps):
    """Pseudo-arclength continuation in (y, s) of the shooting equations of the scenarios
    and parameters ``data(s)`` = (scenario, par) from (y0, 0) past s = 1
    (``embedding.follow_path``); dH/ds by a forward difference (step 1e-6) of the
    residual. Returns the ``PathOutcome`` and the (cached) map s -> (sp, par)."""
    problems: dict[float, tuple[ShootingProblem, np.ndarray]] = {}

    def at(s: float) -> tuple[ShootingProblem, np.ndarray]:
        if s not in problems:
            if len(problems) > 4:
                problems.clear()
            sc, par = data(s)
            problems[s] = (shooting_problem(_problem_of(problem, sc), options, problem), par)
        return problems[s]

    N = y0.size

    failed = (np.full(N, np.inf), np.zeros((N, N + 1)))  # the corrector halves the step

    def H(v):
        s = float(v[N])
        if not -S_MARGIN <= s <= 1.0 + S_MARGIN:  # a corrector step out of the walk's domain
            return failed
        try:
            sp, par = at(s)
            sp_d, par_d = at(s + 1e-6)
        except (GaitbenchError, OverflowError):
            return failed
        r, J = sp.residual(v[:N], par)
        dr = (sp_d.residual_only(v[:N], par_d) - r) / 1e-6
        return r, np.hstack([J, dr[:, None]])

    return follow_path(H, np.concatenate([y0, [0.0]]), history, label,
                       float(at(0.0)[1][0]), max_steps=max_steps), at


def _arclength_walk(problem, options, data, out, history, stats, label, tag):
    """The walk s: 0 -> 1 of ``data(s)`` = (scenario, par) by pseudo-arclength continuation
    in (y, s) (``walk='arclength'``, and the length stage of ``walk_schedule='staged'``),
    which passes turning points in s where the natural walk stops; at s = 1 Newton to
    ``stage_tol`` (history tag ``tag``). Stats: ``<label>_steps`` and ``<label>_s`` (the s
    reached). Returns the outcome at s = 1."""
    path, at = _follow(problem, options, data, out.y, history, label,
                       options.max_continuation_steps)
    key = label.replace(" ", "_")
    stats[f"{key}_steps"] = path.steps
    stats[f"{key}_s"] = path.lam
    stats["continuation_steps"] += path.steps
    stats["newton_iterations"] += path.iterations
    N = out.y.size
    if path.reason:
        what = "continuation" if label == "walk" else label
        back = (f" after turning back at s={path.lam:.4g}"
                if path.lam > float(path.v[N]) + 1e-3 else "")  # a fold in s: no way on
        reason = f"{what} stalled at s={path.v[N]:.4g}{back}: arclength {path.reason}"
        return dataclasses.replace(out, y=path.v[:N], converged=False, reason=reason)
    sp, par = at(1.0)
    res, its = _stages(sp, path.at_one(), par[1], options, history, tag, [par[0]], par[2])
    stats["newton_iterations"] += its
    return res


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
            out = continuation(problem, options, history, stats)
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
    solution, costate, quad = _trajectory(problem, sp, out.y, parameters(eps, r))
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
    eps = float(par[0])
    Q = sysm.torque(w, eps)
    x = np.array([problem.model.unscale_state(zz[: 2 * n]) for zz in Z])
    # eq. (39) along a cubic Hermite spline of the costates, written without the method
    # (problems.interpolant) so that a log's reader rebuilds it; it computes what
    # sysm.torque of the spline did, to the last bit (checked on the five paper scenarios)
    law = CostateLaw.of(t, w, dZ[:, 2 * n :], sysm.xi_nu, problem.torque_max, eps)
    torque = law.bind(t, Q)
    return (Solution(t, x, Q, torque, "pmp", law), Costate(t, w, "pmp"), quad)
