"""Continuation: walk a parameter, warm-starting each solve from the previous solution."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import replace

from gaitbench.problems.problem import Problem
from gaitbench.problems.result import SolveResult

from .method import run
from .options import CollocationOptions


def continuation(
    steps: Iterable[tuple[Problem, CollocationOptions]],
    guess: SolveResult | None = None,
) -> list[SolveResult]:
    """Solve a sequence of (problem, options), each from the last successful result.

    Problems of one structure and options of one mesh share the NLP, so after the first
    step only IPOPT runs, from the previous primal and dual solution. A change of N or of
    the scheme re-samples the previous trajectory and carries its multipliers over
    (``mesh_transfer.py``): table1 hard Hermite-Simpson N = 25, 50, 100, 200, 400, 1000
    then takes 48, 10, 8, 18, 8, 16 IPOPT iterations on one branch (J 0.070879, 0.070979,
    0.070995, 0.070985, 0.070986, 0.070986).

    Args:
        steps: the (problem, options) pairs in walking order.
        guess: a result to start the first step from.

    Returns:
        One result per step (failed steps included; they are not used as guesses).
    """
    results = []
    for problem, options in steps:
        res = run(problem, options, guess)
        results.append(res)
        if res.success:
            guess = res
    return results


def step_length_walk(
    base: Problem, lengths: Iterable[float], options: CollocationOptions,
    make: Callable[..., Problem] | None = None,
) -> list[SolveResult]:
    """Continuation in the step length L of ``base``'s scenario (other data unchanged;
    ``make`` builds each step's problem, by default ``base.with_scenario``)."""
    make = make or base.with_scenario
    return continuation(
        (make(replace(base.scenario, step_length=L)), options) for L in lengths
    )


def obstacle_height_walk(
    base: Problem, heights: Iterable[float], options: CollocationOptions,
    make: Callable[..., Problem] | None = None,
) -> list[SolveResult]:
    """Continuation in the obstacle height of ``base``'s scenario (m; other data unchanged;
    ``make`` as in ``step_length_walk``).

    Each height has its own NLP (the height is a constant of the point functions) of the
    same layout, so each solve starts from the last one's primal and dual solution
    (``mesh_transfer``, a copy on the same mesh). Walk down from a height that solves:
    measured on the obstacle scenario, hard, trapezoidal N = 50, the walk 0.1, 0.08,
    0.06, 0.04, 0.02, 0.01 m solves every height in 77 (cold), 16, 14, 14, 17, 10 IPOPT
    iterations (J 0.1208 down to 0.0656), while the walk up from flat ground fails at
    0.02 m: the flat optimum moves the foot below 2 cm at mid-swing, and from there the
    low bump is a local infeasibility (the homotopy alone fails at 0.01 and 0.02 m, and the
    penalised formulation converges there with the foot under the bump, J 0.58 and
    1.98)."""
    make = make or base.with_scenario
    return continuation(
        (make(replace(base.scenario, obstacle_height=h)), options) for h in heights
    )


def mesh_walk(problem: Problem, sizes: Iterable[int], options: CollocationOptions
              ) -> list[SolveResult]:
    """Continuation in the mesh size N: each mesh starts from the last solution, its
    trajectory re-sampled and its multipliers carried over (``mesh_transfer.py``), so the
    walk refines one local optimum."""
    return continuation((problem, replace(options, N=int(N))) for N in sizes)
