"""``run``: solve one problem by direct collocation and return the common result type.

Costate convention (``SolveResult.costate``, source "multipliers"): the defects are written
x_{k+1} - x_k - h (...) = 0 in the scaled state xs = (qa, p / momentum unit) of eq. (14)
and reduced time tau = t / T-bar (h = tau_f / N), and CasADi's Lagrangian is
f + lam_g' g. Then the multiplier of the Simpson (Hermite-Simpson), trapezoidal or Radau
defect approximates the maximum-principle costate w of H = w' (dxs/dtau) - L - penalty
(eq. 36; L of eq. 31 per unit tau), i.e. dw/dtau = -dH/dxs, with no factor T-bar, and the
control law u_i = Sat(w_{n+i} / (xi_i nu_i)) of eq. (39) holds where no hard constraint is
active. Times: ``Costate.t`` is in seconds (tau T-bar) and covers the whole grid: t = 0
(w = multiplier of the fixed initial state), the interval midpoints (trapezoidal,
Hermite-Simpson: k + 1/2; LGR: the Radau points), t = T (w = minus the multiplier of the
fixed final state). For 'hard', w is the costate of the constrained problem: along arcs
where contact, torque or state constraints are active it also carries their multipliers,
so the PMP equations (36)-(40), which know only the penalty, do not reproduce it there.

The transcription of a (problem structure, options structure) pair is built once and
cached; a re-solve only sets bounds and a starting point and calls IPOPT. IPOPT's
derivatives are assembled from per-point Jacobians and Hessians (``pointfuns.py``,
``assembly.py``; compiled C cached on disk), so a build takes tens of milliseconds; the
figures are in ``bench.py``.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from dataclasses import asdict, replace

import numpy as np

from gaitbench.problems.problem import Problem
from gaitbench.problems.result import Costate, Solution, SolveResult

from . import mesh_transfer
from .biped import algebraic_guess, contact_relaxed_ub, point_model, structure_key
from .blas import blas_threads, set_blas_threads
from .interpolant import SchemeInterpolant
from .options import CollocationOptions
from .schemes import scheme_table
from .transcription import IpoptOutcome, Transcription

METHOD = "collocation"
CARRIED = "mesh transfer (primal + dual)"
"""``stats['start']`` of a solve started from a guess on another NLP with its multipliers
carried over (``mesh_transfer``)."""
_CACHE: OrderedDict[tuple, Transcription] = OrderedDict()
CACHE_SIZE = 24
"""Transcriptions kept (each holds compiled IPOPT solvers)."""


def transcription(problem: Problem, options: CollocationOptions) -> tuple[Transcription, bool]:
    """The cached NLP for this problem structure and these options.

    Returns:
        (transcription, True if it was just built).
    """
    key = (
        structure_key(problem),
        options.structure_key,
        tuple(sorted((k, repr(v)) for k, v in options.ipopt_options().items())),
    )
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return _CACHE[key], False
    tr = Transcription(
        point_model(problem, options.formulation),
        scheme_table(options.scheme, options.degree),
        options.N,
        options.ipopt_options(),
        expand=options.expand,
        cache_key=key if options.disk_cache else None,
        derivatives=options.derivatives,
        compile=options.compile,
    )
    tr.key = key
    _CACHE[key] = tr
    while len(_CACHE) > CACHE_SIZE:
        _CACHE.popitem(last=False)
    return tr, True


def clear_cache() -> None:
    """Forget every built NLP (for cold-start timings)."""
    _CACHE.clear()


def _ipopt_stats(options: CollocationOptions) -> dict:
    """The IPOPT options a result records as IPOPT got them: the barrier update, and
    MUMPS's ordering and permutation (7 = IPOPT's default; None under another linear
    solver), and the thread count MUMPS's BLAS reports (None without casadi's OpenBLAS)."""
    opts, mumps = options.ipopt_options(), options.linear_solver == "mumps"
    return {"mu_strategy": opts["mu_strategy"], "blas_threads": blas_threads(),
            **{k: opts.get(k, 7) if mumps else None
               for k in ("mumps_pivot_order", "mumps_permuting_scaling")}}


def _primal_guess(problem, options, tr, tau, guess):
    """Scaled states and controls at the points: from ``guess`` when it has a solution,
    else the problem's neutral guess; both re-sampled in normalised time t / T."""
    n = problem.n
    s = tau / tau[-1]
    if guess is not None and guess.solution is not None:
        sol = guess.solution
        s_src = np.asarray(sol.t) / sol.t[-1]
        X_src = problem.model.scale_state(np.asarray(sol.x).T).T
        U_src = np.asarray(sol.Q) / problem.torque_max
    else:
        K = max(2 * options.N + 1, 101)
        X_si, Q = problem.initial_guess(K)
        s_src = np.linspace(0.0, 1.0, K)
        X_src = problem.model.scale_state(X_si.T).T
        U_src = Q / problem.torque_max
    Xs = np.column_stack([np.interp(s, s_src, X_src[:, i]) for i in range(2 * n)])
    U = np.column_stack([np.interp(s, s_src, U_src[:, i]) for i in range(n)])
    U = np.clip(U, -1.0, 1.0)
    return Xs, U


def run(problem: Problem, options: CollocationOptions, guess: SolveResult | None = None
        ) -> SolveResult:
    """Solve ``problem`` by collocation (registry entry point; no evaluation).

    Args:
        problem: the swing problem.
        options: transcription, start strategy (``options.start``) and IPOPT options.
        guess: an earlier result; its NLP vectors and multipliers are reused when it was
            solved on the same transcription, else its trajectory is re-sampled (with its
            multipliers when it was solved on another mesh or scheme of the same
            formulation, ``mesh_transfer.py``).

    Returns:
        The ``SolveResult``; success=False with IPOPT's status when IPOPT fails.
    """
    t_start = time.perf_counter()
    if options.blas_threads is not None:
        set_blas_threads(options.blas_threads)
    if not options.warm_start:
        guess = None
    tr, _ = transcription(problem, options)
    if options.formulation == "paper" or options.start == "direct":
        res = _run_direct(problem, options, guess, t_start)
        if res.success or res.stats["start"] != CARRIED:
            return res
        return _run_direct(problem, options, guess, t_start, transfer=False, prior=res)
    prior = None
    if options.start == "auto" and (_same_nlp(guess, tr) or _transferable(guess, tr)
                                    or options.cold_direct_first):
        prior = _run_direct(problem, options, guess, t_start)
        if prior.success:
            return prior
    res = homotopy(problem, options, guess, t_start, prior=prior)
    if res.success or not 0.0 < problem.scenario.obstacle_height < options.obstacle_walk_from:
        return res
    return _obstacle_walk(problem, options, res, t_start)


OBSTACLE_WALK_STEP = 0.02
"""Largest change of the obstacle height (m) between two solves of ``_obstacle_walk``."""


def _obstacle_walk(problem: Problem, options: CollocationOptions, failed: SolveResult,
                   t_start: float) -> SolveResult:
    """``CollocationOptions.obstacle_walk_from``: the hard problem at that height (its own
    homotopy), then walked down to the scenario's obstacle, each solve from the last. The
    result is the last solve's, with every solve of the run (the failed homotopy first)
    counted in its iterations, solve time and history; if the walk fails, ``failed`` with
    the walk's cost added and the height it stopped at in its message."""
    top, low = options.obstacle_walk_from, problem.scenario.obstacle_height
    heights = np.linspace(top, low, max(1, math.ceil((top - low) / OBSTACLE_WALK_STEP)) + 1)

    def at(h):
        return problem if h == heights[-1] else problem.with_scenario(
            replace(problem.scenario, obstacle_height=float(h)))

    runs, log = [failed], []
    prev = None
    for k, h in enumerate(heights):
        res = (homotopy(at(h), options) if k == 0
               else _run_direct(at(h), options, prev, time.perf_counter()))
        runs.append(res)
        log.append(f"h={h:.3g} {res.status} {res.stats['iterations']} it")
        if not res.success:
            break
        prev = res
    last = runs[-1] if runs[-1].success and len(runs) == len(heights) + 1 else failed
    history = _chain_history([r.history for r in runs])
    stats = {**last.stats,
             "iterations": sum(int(r.stats["iterations"]) for r in runs),
             "solve_s": sum(float(r.stats["solve_s"]) for r in runs),
             "total_s": time.perf_counter() - t_start,
             "obstacle_walk": "; ".join(log)}
    message = last.message if last is not failed else (
        f"{failed.message}; obstacle walk from {top:g} m stopped: {log[-1]}")
    return replace(last, stats=stats, history=history, message=message)


def _same_nlp(guess, tr) -> bool:
    prev = guess.solution.torque if guess is not None and guess.solution is not None else None
    return isinstance(prev, SchemeInterpolant) and prev.key == tr.key


def _transferable(guess, tr) -> bool:
    """The guess was solved by collocation on another NLP of the same formulation and
    point sizes (another mesh or scheme, or a problem whose point functions differ in a
    constant, e.g. the obstacle height): its multipliers can be carried over
    (``mesh_transfer``; on the same mesh that is a copy)."""
    prev = guess.solution.torque if guess is not None and guess.solution is not None else None
    return (isinstance(prev, SchemeInterpolant) and prev.key != tr.key
            and prev.key[1][0] == tr.key[1][0]
            and mesh_transfer.source_layout(prev, tr.layout) is not None)


def _start_point(problem, options, tr, tau, lbx, ubx, guess, transfer=True):
    """(w0, lam_x0, lam_g0, description): the guess's own NLP vectors when it was solved on
    this NLP; else its re-sampled trajectory (or the neutral guess), with its multipliers
    carried over (``mesh_transfer``) when it was solved on another mesh or scheme of the
    same formulation and ``transfer``, else without multipliers."""
    model = problem.model
    if _same_nlp(guess, tr):
        prev = guess.solution.torque
        return np.clip(prev.w, lbx, ubx), prev.lam_x, prev.lam_g, "warm (primal + dual)"
    Xs, U = _primal_guess(problem, options, tr, tau, guess)
    Xs[0], Xs[-1] = lbx[: Xs.shape[1]], model.scale_state(problem.xf)
    Z = algebraic_guess(problem, options.formulation, Xs, U)
    w0 = tr.layout.pack(Xs, U, Z)
    if transfer and _transferable(guess, tr):
        lam = mesh_transfer.transfer(guess.solution.torque, tr)
        if lam is not None:
            return np.clip(w0, lbx, ubx), lam[0], lam[1], CARRIED
    start = "primal from guess" if guess is not None else "neutral guess"
    return w0, None, None, start


def _prepare(problem, options, guess, transfer=True):
    """The cached NLP, its time grid, the end-state bounds and the starting point."""
    tr, built = transcription(problem, options)
    model = problem.model
    tau_f = problem.duration / model.scaling.time
    tau = tr.times(tau_f)
    lbx, ubx = tr.bounds(model.scale_state(problem.x0), model.scale_state(problem.xf))
    w0, lam_x0, lam_g0, start = _start_point(problem, options, tr, tau, lbx, ubx, guess,
                                             transfer)
    return tr, built, tau_f, tau, lbx, ubx, w0, lam_x0, lam_g0, start


def _spent(prior: SolveResult | None) -> tuple[int, float, list[str], list[dict]]:
    """Iterations, solve time, a log entry and the history of a failed first attempt,
    counted in the result of the attempt that follows it."""
    if prior is None:
        return 0, 0.0, [], []
    return (int(prior.stats["iterations"]), float(prior.stats["solve_s"]),
            [f"{prior.stats['start']} {prior.status} {prior.stats['iterations']} it"],
            list(prior.history))


def _run_direct(problem, options, guess, t_start, transfer=True, prior=None) -> SolveResult:
    tr, built, tau_f, tau, lbx, ubx, w0, lam_x0, lam_g0, start = _prepare(
        problem, options, guess, transfer
    )
    pre_it, pre_s, log, pre_hist = _spent(prior)
    setup_s = time.perf_counter() - t_start - pre_s
    out = tr.solve(tau_f, lbx, ubx, w0, lam_x0, lam_g0)
    res = _result(problem, options, tr, tau_f, tau, [out], setup_s, built, start, t_start,
                  extra_iterations=pre_it, extra_solve_s=pre_s, extra_history=pre_hist)
    if log:
        res.stats.update(first_attempt=log[0])
    return res


def homotopy(problem: Problem, options: CollocationOptions, guess: SolveResult | None = None,
             t_start: float | None = None, prior: SolveResult | None = None) -> SolveResult:
    """The 'homotopy' start of ``CollocationOptions.start`` (see there) for 'hard'.

    Args:
        prior: a failed warm attempt before this one; its iterations and solve time are
            counted in the result.

    Returns:
        The result of the last step (s = 0 when it succeeded); stats add the walk:
        ``homotopy`` (text: s, status, iterations per step) and ``homotopy_s_reached``
        (the smallest s solved, inf if none); iterations and times are totals.
    """
    t_start = time.perf_counter() if t_start is None else t_start
    pre_it, pre_s, log, pre_hist = _spent(prior)
    if guess is None or guess.solution is None:
        soft = _run_direct(problem, replace(options, formulation="paper", start="direct",
                                              mu_strategy=options.resolved_mu_strategy),
                           None, t_start)
        log.append(f"paper {soft.status} {soft.stats['iterations']} it")
        pre_s += soft.stats["solve_s"]
        pre_it += soft.stats["iterations"]
        pre_hist += soft.history
        guess = soft if soft.solution is not None else None
    tr, built, tau_f, tau, lbx, ubx, w0, lam_x0, lam_g0, start = _prepare(
        problem, options, guess, transfer=False
    )
    setup_s = time.perf_counter() - t_start - pre_s
    todo = [*options.homotopy_s, 0.0]
    outs, reached, retried = [], math.inf, set()
    if options.homotopy_direct_first and prior is not None and prior.stats["start"] == start:
        # the failed first attempt was this very IPOPT call (the same NLP, start point and
        # options; IPOPT is deterministic here), so it is not repeated
        log.append("direct = the first attempt, not repeated")
    elif options.homotopy_direct_first:
        out = tr.solve(tau_f, lbx, ubx, w0, lam_x0, lam_g0)
        outs.append(out)
        log.append(f"direct {out.stats.get('return_status')} {out.stats.get('iter_count')} it")
        if out.stats.get("success", False):
            todo, reached = [], 0.0
    while todo:
        s = todo[0]
        lbg, ubg = tr.path_bounds(None, contact_relaxed_ub(tr.model.g_ub, s))
        out = tr.solve(tau_f, lbx, ubx, w0, lam_x0, lam_g0, lbg, ubg)
        outs.append(out)
        log.append(f"s={s:g} {out.stats.get('return_status')} {out.stats.get('iter_count')} it")
        if out.stats.get("success", False):
            w0, lam_x0, lam_g0, reached = out.w, out.lam_x, out.lam_g, s
            todo.pop(0)
        elif s not in retried and math.isfinite(reached):
            retried.add(s)
            todo.insert(0, math.sqrt(reached * s) if s > 0 else reached / 10)
        else:
            break
    res = _result(problem, options, tr, tau_f, tau, outs, setup_s, built,
                  f"homotopy from {start}", t_start, extra_iterations=pre_it,
                  extra_solve_s=pre_s, extra_history=pre_hist)
    res.stats.update(homotopy="; ".join(log), homotopy_s_reached=float(reached))
    if not res.success:
        walk = (f"homotopy solved down to s = {reached:g}" if math.isfinite(reached)
                else "the homotopy solved no step")
        res = replace(res, message=f"{res.message}; {walk} ({'; '.join(log)})")
    return res


def _chain_history(parts: list[list[dict]]) -> list[dict]:
    """Histories of consecutive solves as one: ``iter`` counts the rows, ``solve`` numbers
    the IPOPT calls across the parts (each part's own numbering shifted past the last)."""
    history, offset = [], 0
    for part in parts:
        for row in part:
            history.append({**row, "iter": float(len(history)),
                            "solve": float(offset + int(row.get("solve", 0)))})
        offset = 1 + max((int(h["solve"]) for h in history), default=-1)
    return history


def _result(problem, options, tr: Transcription, tau_f, tau, outs: list[IpoptOutcome],
            setup_s, built, start, t_start, extra_iterations=0, extra_solve_s=0.0,
            extra_history=()) -> SolveResult:
    """The common result of the last IPOPT call of ``outs`` (iterations, solve time and
    history summed over all of them, after the ``extra_*`` of earlier solves: the
    homotopy's 'paper' solve, a failed first attempt).

    History rows: IPOPT's per-iteration record of every solve in order, iteration 0 of
    each included (a solve of k iterations gives k + 1 rows, more when IPOPT entered its
    restoration phase, whose iterations it records too), ``iter`` counting rows
    and ``solve`` numbering the IPOPT calls (0 first; ``stats['homotopy']`` says what
    each was)."""
    out = outs[-1]
    model = problem.model
    Tb = model.scaling.time
    Xs, U, _ = tr.layout.unpack(out.w)
    t = tau * Tb
    t[-1] = problem.duration
    Q = U * problem.torque_max
    torque = SchemeInterpolant(t, Q, tr.table, tr.layout.N, tr.key, out.w, out.lam_x, out.lam_g)
    solution = Solution(
        t=t, x=model.unscale_state(Xs.T).T, Q=Q, torque=torque, interpolation=options.scheme,
        torque_rule=torque.rule,
    )
    tw, w = tr.costate(tau_f, out.lam_x, out.lam_g)
    costate = Costate(t=tw * Tb, w=w, source="multipliers")
    st = out.stats
    own = []
    for n, o in enumerate(outs):
        its = o.stats.get("iterations", {})
        keys = [k for k in ("obj", "inf_pr", "inf_du", "mu", "alpha_pr", "alpha_du") if k in its]
        own += [{"solve": float(n),
                 **{("objective" if k == "obj" else k): float(its[k][i]) for k in keys}}
                for i in range(len(its.get("obj", [])))]
    history = _chain_history([list(extra_history), own])
    last = history[-1] if history else {}
    status = str(st.get("return_status", "unknown"))
    fresh = built or tr.built_at >= t_start
    stats = {
        "iterations": extra_iterations + sum(
            int(o.stats.get("iter_count", 0)) for o in outs),
        "objective": out.objective,
        "inf_pr": last.get("inf_pr", float("nan")),
        "inf_du": last.get("inf_du", float("nan")),
        "build_s": tr.build_s if fresh else 0.0,
        "setup_s": setup_s,
        "solve_s": extra_solve_s + sum(o.solve_s for o in outs),
        "total_s": time.perf_counter() - t_start,
        "cached_nlp": not fresh,
        "compiled": bool(tr.points is not None and tr.points.compiled),
        "start": start,
        "n_variables": int(out.w.size),
        "n_constraints": int(out.lam_g.size),
        "n_points": int(tr.layout.K),
        **_ipopt_stats(options),
    }
    success = bool(st.get("success", False))
    return SolveResult(
        scenario=problem.name,
        method=METHOD,
        success=success,
        status=status,
        message="" if success else f"IPOPT: {status}",
        options=asdict(options),
        solution=solution,
        costate=costate,
        stats=stats,
        history=history,
    )
