"""Benchmark of the collocation method: energies of the paper scenarios, and Table I timings
(cold and warm, paper and hard, trapezoidal and Hermite-Simpson, N = 25 .. 1000).

    python -m gaitbench.methods.collocation.bench [--quick] [--energies] [--formulation F]
        [--N 25 50 ...] [--schemes trapezoidal hermite-simpson] [--repeats 3]

Prints one line per (formulation, scheme, N). Times are wall-clock seconds on this machine
(medians over ``--repeats``; cpu = process CPU time of the same solves, less sensitive to
other processes on a shared machine), with the load average printed first:

- cold: the NLP cache cleared, then build + solve in this process (the compiled per-point
  functions come from the disk cache; ``compile`` is the one-off cost of compiling them for
  a new model, measured in a fresh temporary cache directory);
- warm: re-solve of the step length L + ``--warm-step`` (1 mm by default: neighbouring
  steps of a sweep) from the cold solution, same NLP, primal and dual start. Table I's cost
  is steep in L (J = 0.035 at L = 0.51 m, 0.051 at +5 mm, 0.197 at +1 cm, paper HS N = 100),
  so a 1 cm step is not a small perturbation; ``--warm-step 0.01`` shows it.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from dataclasses import replace

from gaitbench.problems import PAPER_SCENARIOS, Problem, paper_problem

from . import pointfuns
from .biped import point_model
from .method import clear_cache, run
from .options import CollocationOptions


def _energy(problem, res) -> float:
    try:
        from gaitbench.problems.evaluator import evaluate

        return evaluate(problem, res.solution).energy_J
    except Exception:  # the evaluator is optional here: report what we can
        return float("nan")


def energies(formulation: str) -> None:
    """E (J) of every paper scenario, Hermite-Simpson, N = 100."""
    print(f"# energies, {formulation}, hermite-simpson, N = 100")
    for name in PAPER_SCENARIOS:
        p = paper_problem(name)
        res = run(p, CollocationOptions(formulation=formulation))
        E = _energy(p, res) if res.solution is not None else float("nan")
        print(f"{name:20s} {res.status:32s} it {res.stats['iterations']:4d} "
              f"J {res.stats['objective']:.5f} E {E:7.2f} J  paper {p.scenario.paper.energy_J} J")


def compile_time(formulation: str) -> tuple[float, bool]:
    """Seconds to derive and compile the point functions of Table I in an empty cache."""
    fun = point_model(paper_problem("table1"), formulation).fun
    saved, old = dict(pointfuns._CACHE), os.environ.get("GAITBENCH_CACHE")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["GAITBENCH_CACHE"] = tmp
        pointfuns._CACHE.clear()
        t0 = time.perf_counter()
        pf = pointfuns.point_functions(fun)
        dt = time.perf_counter() - t0
    pointfuns._CACHE.clear()
    pointfuns._CACHE.update(saved)
    if old is None:
        os.environ.pop("GAITBENCH_CACHE", None)
    else:
        os.environ["GAITBENCH_CACHE"] = old
    return dt, pf.compiled


def _timed(f):
    t0, c0 = time.perf_counter(), time.process_time()
    out = f()
    return out, time.perf_counter() - t0, time.process_time() - c0


def timing_line(formulation: str, scheme: str, N: int, repeats: int, warm_step: float) -> str:
    """One benchmark line (see the module docstring)."""
    p = paper_problem("table1")
    opts = CollocationOptions(formulation=formulation, scheme=scheme, N=N)
    cold = []
    for _ in range(repeats):
        clear_cache()
        cold.append(_timed(lambda: run(p, opts)))
    res = cold[-1][0]
    near = Problem(replace(p.scenario, step_length=p.scenario.step_length + warm_step))
    warm = [_timed(lambda: run(near, opts, res)) for _ in range(repeats)]
    w = warm[-1][0]

    def med(rows, i):
        return statistics.median(r[i] for r in rows)

    st = res.stats
    its = max(st["iterations"], 1)
    return (f"{formulation:5s} {scheme:15s} {N:5d} | cold {med(cold, 1):7.3f} s cpu "
            f"{med(cold, 2):7.3f} (build {st['build_s']:.3f}, solve {st['solve_s']:.3f}, "
            f"{its:3d} it, {st['solve_s'] / its * 1e3:6.1f} ms/it) J {st['objective']:.6f} "
            f"{'ok' if res.success else res.status} | warm {med(warm, 1):6.3f} s cpu "
            f"{med(warm, 2):6.3f} {w.stats['iterations']:3d} it "
            f"{'ok' if w.success else w.status}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--formulation", nargs="+", default=["paper", "hard"],
                    choices=["hard", "paper"])
    ap.add_argument("--schemes", nargs="+", default=["trapezoidal", "hermite-simpson"],
                    choices=["trapezoidal", "hermite-simpson", "lgr"])
    ap.add_argument("--N", nargs="+", type=int, default=[25, 50, 100, 200, 400, 1000])
    ap.add_argument("--repeats", type=int, default=3,
                    help="repeats for N <= 200 (one above)")
    ap.add_argument("--warm-step", type=float, default=0.001, help="step length change (m)")
    ap.add_argument("--quick", action="store_true", help="HS N = 100 only, 3 repeats")
    ap.add_argument("--energies", action="store_true", help="also the paper scenarios' E")
    a = ap.parse_args(argv)
    if a.quick:
        a.schemes, a.N = ["hermite-simpson"], [100]
    load = os.getloadavg()
    print(f"# load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} on {os.cpu_count()} cpus")
    for form in a.formulation:
        dt, ok = compile_time(form)
        print(f"# {form}: point functions derived + compiled in {dt:.2f} s (compiled: {ok})")
    for form in a.formulation:
        for scheme in a.schemes:
            for N in a.N:
                line = timing_line(form, scheme, N, a.repeats if N <= 200 else 1, a.warm_step)
                print(line, flush=True)
    if a.energies:
        for form in a.formulation:
            energies(form)


if __name__ == "__main__":
    main()
