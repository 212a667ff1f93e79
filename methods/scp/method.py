"""``run``: the registry entry of the SCP method on a ``Problem``."""

from __future__ import annotations

import functools
import time
from dataclasses import asdict

import numpy as np

from gaitbench.problems.interpolant import PiecewiseLinear
from gaitbench.problems.problem import Problem
from gaitbench.problems.result import Solution, SolveResult

from .ocp import Mesh, biped_ocp
from .options import SCPOptions
from .scvx import scvx
from .subproblem import Subproblem


@functools.lru_cache(maxsize=8)
def subproblem(problem: Problem, N: int) -> Subproblem:
    """The parametrised subproblem of ``problem`` on N intervals, built once and cached."""
    return Subproblem(Mesh(biped_ocp(problem), N))


def starting_point(
    problem: Problem, N: int, guess: SolveResult | None
) -> tuple[np.ndarray, np.ndarray, str]:
    """Scaled (X, U) on the SCP mesh: ``guess.solution`` resampled linearly if there is
    one, else ``problem.initial_guess``. Returns (X, U, source)."""
    K = N + 1
    if guess is not None and guess.solution is not None:
        sol = guess.solution
        t = np.linspace(0.0, problem.duration, K)
        s = np.asarray(sol.t, dtype=float) * problem.duration / float(sol.t[-1])
        x = np.column_stack([np.interp(t, s, c) for c in np.asarray(sol.x).T])
        Q = np.column_stack([np.interp(t, s, c) for c in np.asarray(sol.Q).T])
        source = f"guess:{guess.method}"
    else:
        x, Q = problem.initial_guess(K)
        source = "initial_guess"
    return problem.model.scale_state(x.T).T, Q / problem.torque_max, source


def run(problem: Problem, options: SCPOptions, guess: SolveResult | None) -> SolveResult:
    """Solve the ``hard`` formulation of ``problem`` by SCvx (see ``scvx``)."""
    t0 = time.perf_counter()
    sub = subproblem(problem, options.N)
    setup_s = time.perf_counter() - t0
    X0, U0, source = starting_point(problem, options.N, guess)
    t1 = time.perf_counter()
    out = scvx(sub, X0, U0, options)
    solve_s = time.perf_counter() - t1
    t = np.linspace(0.0, problem.duration, options.N + 1)
    x = problem.model.unscale_state(out.X.T).T
    Q = out.U * problem.torque_max
    rule = PiecewiseLinear()  # straight lines between the trapezoidal nodes

    stats = dict(out.stats)
    # cvxpy canonicalises on the first solve of a fresh subproblem: counted as setup.
    canon = out.stats["canonicalisation_s"]
    stats.update(setup_s=setup_s + canon, solve_s=solve_s - canon,
                 total_s=time.perf_counter() - t0, start=source)
    return SolveResult(
        scenario=problem.name,
        method="scp",
        success=out.converged,
        status=out.status,
        message=out.message,
        options=asdict(options),
        solution=Solution(t, x, Q, rule.bind(t, Q), "linear", rule),
        stats=stats,
        history=out.history,
    )
