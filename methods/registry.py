"""Methods chosen by name. Each method package registers itself on import.

A method is a function ``solve(problem, options, guess) -> SolveResult`` plus a frozen
options dataclass. ``solve`` below is what callers use: it looks the method up, runs it,
turns any exception into a failed result, and attaches the common evaluator's verdict.
"""

from __future__ import annotations

import importlib
import time
import traceback
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from gaitbench.problems.errors import GaitbenchError
from gaitbench.problems.problem import Problem
from gaitbench.problems.result import SolveResult, linear_solution

from .interrupts import honour_stop, interrupts_kept, sigterm_at_once

_PACKAGES = ("collocation", "pmp", "scp")


class MethodError(GaitbenchError, KeyError):
    """Unknown method name or bad options for a method."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else "method error"


@dataclass(frozen=True)
class MethodSpec:
    """A registered method."""

    name: str
    """Registry name."""
    options: type
    """Frozen dataclass of its options (constructible with no arguments)."""
    run: Callable[..., SolveResult]
    """run(problem, options, guess) -> SolveResult without evaluation."""
    description: str = ""
    """One line for ``gaitbench --help`` and reports."""
    warm_pack: Callable[[SolveResult], dict[str, np.ndarray]] | None = None
    """The arrays beyond the solution's t, x, Q that this method's warm start reads of a
    result (``warm_arrays``); None: nothing beyond them."""
    warm_unpack: Callable[[Problem, Any, dict[str, np.ndarray]], SolveResult] | None = None
    """(problem, options, arrays) -> the result ``warm_result`` rebuilds from what
    ``warm_pack`` gave (raises ValueError for arrays that do not fit); None: the solution
    alone, its torques joined by straight lines."""


_REGISTRY: dict[str, MethodSpec] = {}


def register(spec: MethodSpec) -> MethodSpec:
    """Add a method to the registry (called by each method package on import)."""
    _REGISTRY[spec.name] = spec
    return spec


def _load_all() -> None:
    for pkg in _PACKAGES:
        try:
            importlib.import_module(f"gaitbench.methods.{pkg}")
        except ImportError as exc:  # a method whose dependencies are missing is not offered
            if f"gaitbench.methods.{pkg}" in str(exc) or exc.name is None:
                raise
            continue


def available() -> list[str]:
    """Names of the registered methods."""
    _load_all()
    return sorted(_REGISTRY)


def get(name: str) -> MethodSpec:
    """The method registered as ``name``.

    Raises:
        MethodError: unknown name; the message lists the valid ones.
    """
    _load_all()
    if name not in _REGISTRY:
        raise MethodError(f"unknown method {name!r}; valid methods: {sorted(_REGISTRY)}")
    return _REGISTRY[name]


def solve(
    problem: Problem,
    method: str,
    options: Any = None,
    guess: SolveResult | None = None,
    evaluate: bool = True,
) -> SolveResult:
    """Solve ``problem`` with the named method and judge the result.

    Never raises for a solver failure: an exception inside the method becomes a result with
    ``success=False``, ``status='error'`` and the exception text in ``message``.

    Args:
        problem: the problem to solve.
        method: registry name.
        options: the method's options dataclass (None: its defaults).
        guess: an earlier result to start from (methods use what they can of it).
        evaluate: attach the common evaluator's verdict (its wall time goes in
            ``stats['evaluate_s']``, apart from the method's ``total_s``).

    Raises:
        MethodError: unknown method or options of the wrong type.
        KeyboardInterrupt: Ctrl-C during the solve, even where the solver's callbacks
            swallowed it (``_interrupts_kept``): its result is not returned.
    """
    spec = get(method)
    if options is None:
        options = spec.options()
    if not isinstance(options, spec.options):
        raise MethodError(
            f"method {method!r} takes {spec.options.__name__} options, got {type(options).__name__}"
        )
    honour_stop()  # a stop noted where its KeyboardInterrupt was swallowed
    t0 = time.perf_counter()
    try:
        with interrupts_kept(f"{method} on {problem.name}"), sigterm_at_once():
            result = spec.run(problem, options, guess)
    except Exception as exc:  # a failure is a result, never a crash of the suite
        honour_stop()  # ... unless the interrupt caused it
        result = SolveResult(
            scenario=problem.name,
            method=method,
            success=False,
            status="error",
            message=f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=5)}",
            options=_plain(options),
            stats={"total_s": time.perf_counter() - t0},
        )
    # which neutral guess the problem's cold starts used (logged with the run's stats)
    made = problem.guess_summary()
    if made is not None:
        result = replace(result, stats={**result.stats, "neutral_guess": made})
    if evaluate and result.solution is not None:
        from gaitbench.problems.evaluator import evaluate as judge

        t_eval = time.perf_counter()
        try:
            result = replace(result, evaluation=judge(problem, result.solution),
                             stats={**result.stats, "evaluate_s": time.perf_counter() - t_eval})
        except Exception as exc:
            result = replace(
                result,
                message=(result.message + f"\nevaluator failed: {type(exc).__name__}: {exc}"),
            )
    honour_stop()
    return result


def warm_arrays(result: SolveResult) -> dict[str, np.ndarray] | None:
    """What a warm start of ``result.method`` reads of ``result``, as named float arrays
    that can be stored without pickling: the solution's ``t`` (K,), ``x`` (K, 2n) and
    ``Q`` (K, n), and the method's own (``MethodSpec.warm_pack``: IPOPT's primal and dual
    vectors for collocation, the costate for PMP). None when there is no solution."""
    sol = result.solution
    if sol is None:
        return None
    out = {"t": np.asarray(sol.t, dtype=float), "x": np.asarray(sol.x, dtype=float),
           "Q": np.asarray(sol.Q, dtype=float)}
    spec = get(result.method)
    if spec.warm_pack is not None:
        out.update({k: np.asarray(v, dtype=float) for k, v in spec.warm_pack(result).items()})
    return out


def warm_result(problem: Problem, method: str, options: Any,
                arrays: dict[str, np.ndarray]) -> SolveResult:
    """The result a warm start of ``method`` on ``problem`` with ``options`` reads, rebuilt
    from ``warm_arrays`` of an earlier result: started from, it gives the same solve.

    Raises:
        ValueError: the arrays do not fit (a shape, or the method's NLP).
    """
    t, x, Q = (np.asarray(arrays[k], dtype=float) for k in ("t", "x", "Q"))
    n = problem.n
    if x.shape != (t.size, 2 * n) or Q.shape != (t.size, n):
        raise ValueError(f"x {x.shape} and Q {Q.shape} do not fit {t.size} nodes of a "
                         f"{n}-joint problem")
    spec = get(method)
    if spec.warm_unpack is not None:
        return spec.warm_unpack(problem, options, arrays)
    return SolveResult(problem.name, method, True, "warm data", solution=linear_solution(t, x, Q))


def _plain(options: Any) -> dict[str, Any]:
    from dataclasses import asdict, is_dataclass
    from enum import Enum

    if not is_dataclass(options):
        return {}
    out = {}
    for k, v in asdict(options).items():
        out[k] = v.value if isinstance(v, Enum) else v
    return out
