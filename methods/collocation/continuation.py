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
    make: Callable[..., Problem] = Problem,
) -> list[SolveResult]:
    """Continuation in the step length L of ``base``'s scenario (other data unchanged)."""
    return continuation(
        (make(replace(base.scenario, step_length=L)), options) for L in lengths
    )
