"""Benchmark of the collocation method: energies of the paper scenarios, cold and warm
timings of Table I, and the N-scaling of the solve time.

    python -m gaitbench.methods.collocation.bench [--formulation hard|paper] [--quick]

Prints one line per solve. Timings are wall-clock seconds on this machine; 'cold' clears
the NLP cache first (build + solve), 'warm' re-solves from the solution of a neighbouring
step length (same NLP, primal and dual start).
"""

from __future__ import annotations

import argparse
import statistics
from dataclasses import replace

from gaitbench.problems import PAPER_SCENARIOS, Problem, paper_problem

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


def timings(formulation: str, repeats: int, Ns: tuple[int, ...]) -> None:
    """Cold (build + solve) and warm re-solve of Table I, and solve time against N."""
    p = paper_problem("table1")
    opts = CollocationOptions(formulation=formulation)
    cold = []
    for _ in range(repeats):
        clear_cache()
        res = run(p, opts)
        cold.append((res.stats["total_s"], res.stats["build_s"], res.stats["solve_s"]))
    med = [statistics.median(c[i] for c in cold) for i in range(3)]
    print(f"# table1 {formulation} HS N=100 cold: median total {med[0]:.3f} s"
          f" (build {statistics.median(c[1] for c in cold):.3f}, solve "
          f"{statistics.median(c[2] for c in cold):.3f}), it {res.stats['iterations']}")
    near = Problem(replace(p.scenario, step_length=p.scenario.step_length + 0.01))
    warm = [run(near, opts, res) for _ in range(repeats)]
    print(f"# warm re-solve (step +0.01 m): median total "
          f"{statistics.median(w.stats['total_s'] for w in warm):.3f} s, solve "
          f"{statistics.median(w.stats['solve_s'] for w in warm):.3f} s, it "
          f"{warm[-1].stats['iterations']}, {warm[-1].status}")
    for N in Ns:
        r = run(p, replace(opts, N=N))
        print(f"N {N:5d} {r.status:28s} it {r.stats['iterations']:4d} build "
              f"{r.stats['build_s']:.2f} s solve {r.stats['solve_s']:.2f} s "
              f"({r.stats['solve_s'] / max(r.stats['iterations'], 1) * 1e3:.1f} ms/it)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--formulation", default="hard", choices=["hard", "paper"])
    ap.add_argument("--quick", action="store_true", help="1 repeat, N up to 200")
    ap.add_argument("--skip-energies", action="store_true")
    a = ap.parse_args(argv)
    if not a.skip_energies:
        energies(a.formulation)
    timings(a.formulation, 1 if a.quick else 3, (50, 100, 200) if a.quick else
            (50, 100, 200, 500, 1000))


if __name__ == "__main__":
    main()
