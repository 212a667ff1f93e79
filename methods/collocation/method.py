"""``run``: solve one problem by direct collocation and return the common result type.

The transcription of a (problem structure, options structure) pair is built once and
cached; a re-solve only sets bounds and a starting point and calls IPOPT.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import asdict

import numpy as np

from gaitbench.problems.problem import Problem
from gaitbench.problems.result import Costate, Solution, SolveResult

from .biped import algebraic_guess, point_model, structure_key
from .interpolant import SchemeInterpolant
from .options import CollocationOptions
from .schemes import scheme_table
from .transcription import IpoptOutcome, Transcription

METHOD = "collocation"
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
    )
    tr.key = key
    _CACHE[key] = tr
    while len(_CACHE) > CACHE_SIZE:
        _CACHE.popitem(last=False)
    return tr, True


def clear_cache() -> None:
    """Forget every built NLP (for cold-start timings)."""
    _CACHE.clear()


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
        options: transcription and IPOPT options.
        guess: an earlier result; its NLP vectors and multipliers are reused when it was
            solved on the same transcription, else its trajectory is re-sampled.

    Returns:
        The ``SolveResult``; success=False with IPOPT's status when IPOPT fails.
    """
    t_start = time.perf_counter()
    tr, built = transcription(problem, options)
    model = problem.model
    tau_f = problem.duration / model.scaling.time
    tau = tr.times(tau_f)
    lbx, ubx = tr.bounds(model.scale_state(problem.x0), model.scale_state(problem.xf))
    if not options.warm_start:
        guess = None
    prev = guess.solution.torque if guess is not None and guess.solution is not None else None
    lam_x0 = lam_g0 = None
    if isinstance(prev, SchemeInterpolant) and prev.key == tr.key:
        w0, lam_x0, lam_g0 = prev.w, prev.lam_x, prev.lam_g
        w0 = np.clip(w0, lbx, ubx)
        start = "warm (primal + dual)"
    else:
        Xs, U = _primal_guess(problem, options, tr, tau, guess)
        Xs[0], Xs[-1] = lbx[: Xs.shape[1]], model.scale_state(problem.xf)
        Z = algebraic_guess(problem, options.formulation, Xs, U)
        w0 = tr.layout.pack(Xs, U, Z)
        start = "primal from guess" if guess is not None else "neutral guess"
    setup_s = time.perf_counter() - t_start
    out = tr.solve(tau_f, lbx, ubx, w0, lam_x0, lam_g0)
    return _result(problem, options, tr, tau_f, tau, out, setup_s, built, start, t_start)


def _result(problem, options, tr: Transcription, tau_f, tau, out: IpoptOutcome, setup_s,
            built, start, t_start) -> SolveResult:
    model = problem.model
    Tb = model.scaling.time
    Xs, U, _ = tr.layout.unpack(out.w)
    t = tau * Tb
    t[-1] = problem.duration
    Q = U * problem.torque_max
    torque = SchemeInterpolant(t, Q, tr.table, tr.layout.N, tr.key, out.w, out.lam_x, out.lam_g)
    solution = Solution(
        t=t, x=model.unscale_state(Xs.T).T, Q=Q, torque=torque, interpolation=options.scheme
    )
    tw, w = tr.costate(tau_f, out.lam_x, out.lam_g)
    costate = Costate(t=tw * Tb, w=w, source="multipliers")
    st = out.stats
    its = st.get("iterations", {})
    keys = [k for k in ("obj", "inf_pr", "inf_du", "mu", "alpha_pr", "alpha_du") if k in its]
    history = [
        {"iter": float(i), **{("objective" if k == "obj" else k): float(its[k][i]) for k in keys}}
        for i in range(len(its.get("obj", [])))
    ]
    last = history[-1] if history else {}
    status = str(st.get("return_status", "unknown"))
    stats = {
        "iterations": int(st.get("iter_count", len(history))),
        "objective": out.objective,
        "inf_pr": last.get("inf_pr", float("nan")),
        "inf_du": last.get("inf_du", float("nan")),
        "build_s": tr.build_s if built else 0.0,
        "setup_s": setup_s,
        "solve_s": out.solve_s,
        "total_s": time.perf_counter() - t_start,
        "cached_nlp": not built,
        "start": start,
        "n_variables": int(out.w.size),
        "n_constraints": int(out.lam_g.size),
        "n_points": int(tr.layout.K),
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
