"""How the energy E of a paper scenario moves with the values the paper leaves unstated (a
diagnosis for docs/results.md, not a scenario change).

    python -m gaitbench.methods.collocation.sensitivity [--scenarios NAME ...]
        [--q1 DEG ...] [--beta DEG ...] [--xi1 W ...] [--formulation hard|paper]

Each line is one solve, with the options of the `paper` suite's `collocation-hard-hs`
label (hard, Hermite-Simpson, N = 100, the default start; ``--formulation paper`` for
`collocation-paper`), of the scenario with one value changed through
``dataclasses.replace``:

- ``--q1``: both q1 ends moved by DEG from where the hip-travel rule puts them
  (docs/choices.md, the q1 row);
- ``--beta``: the locked swing-ankle angle (q6 at both ends and throughout) set to DEG;
- ``--xi1``: the weight xi_1 of the stance-ankle torque in eq. (31) set to W.

Columns: the solver's status, IPOPT iterations, wall time, the cost J, and from the common
evaluator E, the largest fine-grid violation and its family, the smallest normal force
and the dynamic-consistency error; "no end posture" when eqs. (16)-(17) cannot be met.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace

from gaitbench.problems import Problem, paper_problem
from gaitbench.problems.errors import GaitbenchError
from gaitbench.problems.problem import stance_angles

from .options import CollocationOptions


def q1_shifted(sc, delta_deg: float):
    """The scenario with both q1 ends moved by ``delta_deg`` from its own rule's."""
    q = stance_angles(sc)
    d = math.radians(delta_deg)
    return replace(sc, q1=(q[0] + d, q[1] + d))


def with_beta(sc, beta_deg: float):
    """The scenario with the swing ankle held at ``beta_deg`` at both ends (and, where it
    is locked, throughout)."""
    b = math.radians(beta_deg)
    return replace(sc, q6=(b, b))


def with_xi1(sc, xi1: float):
    """The scenario with the cost weight of the stance-ankle torque set to ``xi1``."""
    return replace(sc, xi=(float(xi1),) + tuple(sc.xi[1:]))


def line(label: str, sc, options: CollocationOptions) -> str:
    """One solve of a variant (columns: module docstring)."""
    from gaitbench.methods import solve

    try:
        problem = Problem(sc)
    except GaitbenchError as exc:
        return f"{label:30s} no end posture ({type(exc).__name__})"
    t0 = time.perf_counter()
    res = solve(problem, "collocation", options)
    wall = time.perf_counter() - t0
    head = (f"{label:30s} {res.status:28s} it {res.stats.get('iterations', 0):5d} "
            f"{wall:6.1f} s")
    ev = res.evaluation
    if ev is None:
        return head
    worst = max(ev.violations, key=ev.violations.get)
    return (f"{head}  J {res.stats.get('objective', float('nan')):.5f}  E {ev.energy_J:7.1f} J"
            f"  viol {ev.max_violation:.2g} {worst}  min N {min(ev.min_N_A, ev.min_N_B):7.1f}"
            f"  dyn {ev.dyn_consistency:.1e} m")


def variants(names, q1s, betas, xi1s):
    """(label, scenario) of every requested change, scenario by scenario."""
    for name in names:
        sc = paper_problem(name).scenario
        yield f"{name} as is", sc
        for d in q1s:
            yield f"{name} q1 {d:+.2f} deg", q1_shifted(sc, d)
        for b in betas:
            yield f"{name} beta {b:+.1f} deg", with_beta(sc, b)
        for w in xi1s:
            yield f"{name} xi1 {w:g}", with_xi1(sc, w)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="+", default=["table1"])
    ap.add_argument("--q1", nargs="*", type=float, default=[], metavar="DEG")
    ap.add_argument("--beta", nargs="*", type=float, default=[], metavar="DEG")
    ap.add_argument("--xi1", nargs="*", type=float, default=[], metavar="W")
    ap.add_argument("--formulation", choices=["hard", "paper"], default="hard")
    args = ap.parse_args(argv)
    options = CollocationOptions(formulation=args.formulation)
    print(f"# {time.strftime('%Y-%m-%d %H:%M')} {args.formulation} Hermite-Simpson N = "
          f"{options.N}", flush=True)
    for label, sc in variants(args.scenarios, args.q1, args.beta, args.xi1):
        print(line(label, sc, options), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
