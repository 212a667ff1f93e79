"""Benchmark of the PMP method: hybrid start on every paper scenario, Table I timing,
and the paper-style continuation.

Figures in this module's docstrings measured before commit ``29322c4`` (2026-12-15)
are for O of eqs. (16)-(17) under the stance ankle
(docs/results_stance_ankle.md); the scenarios now read O as the stance toe.

    python -m gaitbench.methods.pmp.bench [--scenarios table1 ...] [--jit] [--continuation]

For each scenario it solves collocation ('paper' formulation, Hermite-Simpson, N = 200),
then PMP from its states and costates (``PMPOptions(guess='costate')``; K = 10, 200 RK4
steps for n = 4, K = 40, 400 steps for n = 5) and prints: success, Newton iterations,
scaled residual, J_r against collocation, the largest joint-angle and costate deviations,
min N_A / N_B of both solutions (the common evaluator), and the PMP solve time (wall clock,
this machine; with --jit the shooting maps are compiled once into the cache of
``compiled.cache_dir``, so the first run pays tens of seconds of gcc per scenario).

With --continuation it also runs the paper-style walk with no outside guess from the
shortest step >= --start-m (default 0.10 m: 0.17 m, the shortest with end postures; a
value >= the step length starts at the target step) with --schedule (walk_schedule,
default 'auto') and --end-rates (walk_end_rates, default 'scaled'), and prints its
outcome, embedding / length-walk / all steps, Newton iterations, residual, J_r and total
time (measured tables: ``solver``).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from gaitbench.methods import get, solve
from gaitbench.problems import PAPER_SCENARIOS, paper_problem

from .options import PMPOptions


def pmp_options(problem, jit: bool, guess: str = "costate") -> PMPOptions:
    """The options used for a scenario (see the module docstring)."""
    if problem.n <= 4:
        return PMPOptions(guess=guess, nodes=10, steps=200, jit=jit)
    return PMPOptions(guess=guess, nodes=40, steps=400, jit=jit)


def _at(t, source_t, values):
    return np.stack([np.interp(t, source_t, v) for v in values.T], axis=1)


def hybrid(name: str, jit: bool, repeats: int = 1) -> None:
    """One line of the hybrid comparison for a scenario (PMP solve time: median of
    ``repeats`` solves)."""
    CollocationOptions = get("collocation").options  # by name: methods don't import methods

    problem = paper_problem(name)
    t0 = time.perf_counter()
    coll = solve(problem, "collocation",
                 CollocationOptions(formulation="paper", scheme="hermite-simpson", N=200))
    coll_s = time.perf_counter() - t0
    opts = pmp_options(problem, jit)
    if jit:  # build (or load) the compiled maps outside the timed solve
        solve(problem, "pmp", opts, coll, evaluate=False)
    res = solve(problem, "pmp", opts, coll)
    times = [res.stats.get("solve_s", float("nan"))]
    times += [solve(problem, "pmp", opts, coll, evaluate=False).stats["solve_s"]
              for _ in range(repeats - 1)]
    st, n = res.stats, problem.n
    line = (f"{name:20s} {res.status:10s} it {st.get('newton_iterations', 0):3d} "
            f"res {st.get('boundary_residual', float('nan')):.1e}")
    if res.solution is not None:
        dq = np.max(np.abs(res.solution.x[:, :n]
                           - _at(res.solution.t, coll.solution.t, coll.solution.x[:, :n])))
        w = res.costate.w
        dw = np.max(np.abs(w - _at(res.costate.t, coll.costate.t, coll.costate.w)), axis=0)
        dw_rel = float(np.max(dw / np.max(np.abs(w), axis=0)))
        rel = st["objective"] / coll.stats["objective"] - 1
        ev, evc = res.evaluation, coll.evaluation
        line += (f" J_r {st['objective']:.6f} (coll {coll.stats['objective']:.6f}, "
                 f"{rel:+.1e}) |dq| {dq:.1e} rad |dw|/|w| {dw_rel:.1e}")
        if ev is not None and evc is not None:
            line += (f" N_A {ev.min_N_A:7.1f} N_B {ev.min_N_B:7.1f} (coll {evc.min_N_A:7.1f}"
                     f" / {evc.min_N_B:7.1f}) N E {ev.energy_J:.1f} J")
    line += f" pmp solve {statistics.median(times):.3f} s (coll {coll_s:.1f} s)"
    print(line, flush=True)


def continuation(name: str, jit: bool, start_m: float, schedule: str = "auto",
                 rates: str = "scaled") -> None:
    """The paper-style walk from a short step: outcome, steps, iterations, time."""
    import dataclasses

    problem = paper_problem(name)
    opts = dataclasses.replace(pmp_options(problem, jit, "continuation"),
                               continuation_start_m=start_m, walk_schedule=schedule,
                               walk_end_rates=rates)
    res = solve(problem, "pmp", opts, evaluate=False)
    st = res.stats
    print(f"{name:20s} continuation ({st.get('walk_schedule', schedule)}, end rates {rates}) "
          f"{res.status}: "
          f"{res.message} start {st.get('continuation_start_m', float('nan')):.2f} m, "
          f"embedding steps {st.get('embedding_steps')}, length-walk steps "
          f"{st.get('length_walk_steps')}, all steps {st.get('continuation_steps')}, "
          f"Newton it {st.get('newton_iterations')}, "
          f"res {st.get('boundary_residual', float('nan')):.1e}, "
          f"J_r {st.get('objective', float('nan')):.6f}, "
          f"total {st.get('total_s', float('nan')):.1f} s", flush=True)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="*", default=list(PAPER_SCENARIOS))
    ap.add_argument("--jit", action="store_true", help="compiled shooting maps")
    ap.add_argument("--continuation", action="store_true", help="also time the walk")
    ap.add_argument("--start-m", type=float, default=0.10,
                    help="continuation_start_m of the walk (>= step length: no step walk)")
    ap.add_argument("--schedule", choices=("auto", "joint", "staged"), default="auto",
                    help="walk_schedule of the walk from the short step")
    ap.add_argument("--end-rates", choices=("kept", "scaled"), default="scaled",
                    help="walk_end_rates of the walk's shorter steps")
    ap.add_argument("--repeats", type=int, default=1, help="PMP solves timed per scenario")
    a = ap.parse_args(argv)
    for name in a.scenarios:
        hybrid(name, a.jit, a.repeats)
    if a.continuation:
        for name in a.scenarios:
            continuation(name, a.jit, a.start_m, a.schedule, a.end_rates)


if __name__ == "__main__":
    main()
