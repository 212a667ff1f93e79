"""A PMP result's warm start as plain arrays, and back (``MethodSpec.warm_pack``,
``warm_unpack``): beyond the solution, ``PMPOptions(guess='costate')`` reads the costate
(``solver.costate_unknowns``); ``guess='continuation'`` reads nothing of a guess."""

from __future__ import annotations

import numpy as np

from gaitbench.problems import Costate, Problem, SolveResult, linear_solution


def pack(result: SolveResult) -> dict[str, np.ndarray]:
    """The costate's times and values (none without a costate)."""
    c = result.costate
    if c is None:
        return {}
    return {"costate_t": np.asarray(c.t, dtype=float), "costate_w": np.asarray(c.w, dtype=float)}


def unpack(problem: Problem, options, arrays: dict[str, np.ndarray]) -> SolveResult:
    """The result ``pack`` came from, as far as a warm start reads it: the solution (its
    torques joined by straight lines, ``linear_solution``; no warm start reads them) and
    the costate.

    Raises:
        ValueError: the costate does not have one row of 2n values per time.
    """
    t, x, Q = (np.asarray(arrays[k], dtype=float) for k in ("t", "x", "Q"))
    costate = None
    if "costate_t" in arrays:
        ct = np.asarray(arrays["costate_t"], dtype=float)
        cw = np.asarray(arrays.get("costate_w"), dtype=float)
        if ct.ndim != 1 or cw.shape != (ct.size, 2 * problem.n):
            raise ValueError(f"its costate {cw.shape} does not have {2 * problem.n} values "
                             f"at each of {ct.size} times")
        costate = Costate(ct, cw, "pmp")

    return SolveResult(problem.name, "pmp", True, "warm data",
                       solution=linear_solution(t, x, Q), costate=costate)
