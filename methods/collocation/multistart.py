"""Is the suite's optimum the best one collocation finds? Many starts of one scenario (a
diagnosis for docs/results.md, not a method and not a scenario change).

    python -m gaitbench.methods.collocation.multistart [--scenarios NAME ...]
        [--starts K] [--seed S] [--amplitude DEG] [--scheme NAME] [--N N] [--csv FILE]

Each scenario is solved K + 1 times by the `paper` suite's `collocation-hard-hs` problem
(hard formulation, Hermite-Simpson, N = 100 unless changed), each time by one IPOPT call
(``start='direct'``, so no homotopy is tried after a failure):

- start 0 from the problem's neutral guess (``Problem.initial_guess``, the suite's cold
  start, whose first attempt this is);
- starts 1..K from the neutral guess with every active joint angle moved by
  sum_{m=1..3} a_m sin(m pi t / T), a_m drawn uniformly from [-A / m, A / m] (A the
  amplitude, 15 deg by default), which keeps the end postures; the rates are the
  derivative, the momenta p = M(q) q', the torques those that hold each posture against
  gravity (clipped to the box), as in the neutral guess.

The draws come from ``numpy.random.default_rng(seed)`` per scenario (seed, scenario
index), so a run is reproducible. Columns: start, IPOPT's status and iterations, wall time,
the NLP's objective J, and from the common evaluator the fine-grid cost J, the energy E,
fine-grid feasibility, the largest violation and the smallest normal force. The summary
line of each scenario gives the lowest feasible J found and its E beside start 0's, and
how many distinct optima (J to 1e-6 relative) the converged starts reached.

The starts are drawn from a rule fixed before any result was seen; the best J, never the
energy, is what picks an optimum.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import dataclass, replace

import numpy as np

from gaitbench.problems import Problem, paper_problem
from gaitbench.problems.evaluator import feasible
from gaitbench.problems.guess import neutral_motion
from gaitbench.problems.result import SolveResult, linear_solution

from .options import CollocationOptions

MODES = 3
"""Sine modes added per joint."""
DEFAULT_AMPLITUDE_DEG = 15.0
"""A of the module docstring: the first mode's largest amplitude."""
SAMPLES = 201
"""Uniform nodes on which a start is handed to the transcription."""


def perturbed_start(problem: Problem, amplitudes: np.ndarray) -> SolveResult:
    """The neutral guess with ``amplitudes`` (MODES, n) rad of sine modes added to every
    active joint, as a start for ``solve(..., guess=...)`` (a trajectory, no multipliers)."""
    K, T = SAMPLES, problem.duration
    qa0, dqa0 = neutral_motion(problem, problem.guess_info, K)
    s = np.linspace(0.0, 1.0, K)
    m = np.arange(1, amplitudes.shape[0] + 1)
    qa = qa0 + np.sin(np.outer(s, m) * math.pi) @ amplitudes
    dqa = dqa0 + (np.cos(np.outer(s, m) * math.pi) * (m * math.pi / T)) @ amplitudes
    x, Q = problem.motion_guess(qa, dqa)
    sol = linear_solution(s * T, x, Q)
    return SolveResult(problem.name, "multistart", True, "start", solution=sol)


def draws(rng: np.random.Generator, starts: int, n: int, amplitude_deg: float) -> list:
    """``starts`` amplitude arrays (MODES, n): mode m uniform in [-A/m, A/m]."""
    scale = math.radians(amplitude_deg) / np.arange(1, MODES + 1)[:, None]
    return [rng.uniform(-1.0, 1.0, size=(MODES, n)) * scale for _ in range(starts)]


@dataclass(frozen=True)
class StartRow:
    """One start's outcome (module docstring, columns)."""

    scenario: str
    start: int
    status: str
    iterations: int
    wall_s: float
    objective: float
    cost: float
    energy_J: float
    feasible: bool
    max_violation: float
    min_N: float


def run_start(problem: Problem, options: CollocationOptions, k: int,
              guess: SolveResult | None) -> StartRow:
    """Solve ``problem`` once from ``guess`` (None: the neutral guess)."""
    from gaitbench.methods import solve

    t0 = time.perf_counter()
    res = solve(problem, "collocation", options, guess=guess)
    wall = time.perf_counter() - t0
    ev = res.evaluation
    nan = math.nan
    return StartRow(
        problem.name, k, res.status if res.success else f"FAIL {res.status}",
        int(res.stats.get("iterations", 0)), wall,
        float(res.stats.get("objective", nan)),
        ev.cost if ev else nan, ev.energy_J if ev else nan,
        bool(res.success and ev is not None
             and feasible(ev.violations, ev.dyn_consistency)),
        ev.max_violation if ev else nan, min(ev.min_N_A, ev.min_N_B) if ev else nan)


def distinct(values: list[float], rel: float = 1e-6) -> int:
    """How many values differ from each other by more than ``rel`` relative."""
    out: list[float] = []
    for v in sorted(values):
        if not out or abs(v - out[-1]) > rel * max(abs(v), abs(out[-1])):
            out.append(v)
    return len(out)


def summary(rows: list[StartRow]) -> str:
    """One line per scenario: start 0 against the lowest feasible cost found."""
    first = rows[0]
    ok = [r for r in rows if r.feasible]
    conv = [r.cost for r in rows if not r.status.startswith("FAIL")]
    head = (f"# {first.scenario}: {len(conv)}/{len(rows)} converged, {len(ok)} feasible, "
            f"{distinct(conv)} distinct optima; start 0 J {first.cost:.6f} E "
            f"{first.energy_J:.1f} J ({'feasible' if first.feasible else 'not feasible'})")
    if not ok:
        return head + "; no feasible start"
    best = min(ok, key=lambda r: r.cost)
    return (head + f"; lowest feasible J {best.cost:.6f} (start {best.start}) E "
            f"{best.energy_J:.1f} J, reached by "
            f"{sum(abs(r.cost - best.cost) <= 1e-6 * best.cost for r in ok)} starts")


def fmt(r: StartRow) -> str:
    return (f"{r.scenario:20s} {r.start:3d} {r.status:32s} it {r.iterations:5d} "
            f"{r.wall_s:6.1f} s  J {r.cost:.6f}  E {r.energy_J:7.1f} J  "
            f"{'feasible' if r.feasible else 'not feas'}  viol {r.max_violation:.2g}  "
            f"min N {r.min_N:7.1f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["table1"])
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--amplitude", type=float, default=DEFAULT_AMPLITUDE_DEG, metavar="DEG")
    ap.add_argument("--scheme", default="hermite-simpson")
    ap.add_argument("--N", type=int, default=100)
    ap.add_argument("--max-iter", type=int, default=1000)
    ap.add_argument("--csv", default=None, help="also write every row to this CSV file")
    args = ap.parse_args(argv)
    if args.starts < 0 or not args.amplitude >= 0:
        ap.error("--starts and --amplitude must be >= 0")
    options = replace(CollocationOptions(scheme=args.scheme, N=args.N, start="direct"),
                      max_iter=args.max_iter)
    print(f"# {time.strftime('%Y-%m-%d %H:%M')} hard {args.scheme} N = {args.N}, "
          f"{args.starts} starts + the neutral one, A = {args.amplitude:g} deg, seed "
          f"{args.seed}, max_iter {args.max_iter}", flush=True)
    rows: list[StartRow] = []
    for i, name in enumerate(args.scenarios):
        problem = paper_problem(name)
        rng = np.random.default_rng([args.seed, i])
        these = [run_start(problem, options, 0, None)]
        print(fmt(these[0]), flush=True)
        for k, a in enumerate(draws(rng, args.starts, problem.n, args.amplitude), start=1):
            these.append(run_start(problem, options, k, perturbed_start(problem, a)))
            print(fmt(these[-1]), flush=True)
        print(summary(these), flush=True)
        rows += these
    if args.csv:
        with open(args.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(StartRow.__dataclass_fields__)
            w.writerows([list(vars(r).values()) for r in rows])


if __name__ == "__main__":
    main(sys.argv[1:])
