"""A collocation result's warm start as plain arrays, and back (``MethodSpec.warm_pack``,
``warm_unpack``): what ``method._start_point`` reads of a guess beyond its solution is its
torque interpolant's IPOPT vectors (``SchemeInterpolant``: the primal ``w``, the bound
multipliers ``lam_x`` and the constraint multipliers ``lam_g``) and the transcription key
they belong to. The key and the scheme table are not stored: they are rebuilt from the
problem and options, as the solve that made them built them (``transcription``, cached)."""

from __future__ import annotations

import numpy as np

from gaitbench.problems import Problem, Solution, SolveResult, linear_solution

from .interpolant import SchemeInterpolant
from .method import transcription
from .options import CollocationOptions

VECTORS = ("w", "lam_x", "lam_g")
"""The arrays stored beyond the solution."""


def pack(result: SolveResult) -> dict[str, np.ndarray]:
    """IPOPT's vectors of ``result`` (none when its torques are not a collocation
    interpolant, e.g. a result rebuilt without them)."""
    torque = result.solution.torque if result.solution is not None else None
    if not isinstance(torque, SchemeInterpolant):
        return {}
    return {k: np.asarray(getattr(torque, k), dtype=float).ravel() for k in VECTORS}


def unpack(problem: Problem, options: CollocationOptions, arrays: dict[str, np.ndarray]
           ) -> SolveResult:
    """The result ``pack`` came from, as far as a warm start reads it.

    Raises:
        ValueError: the vectors do not fit the NLP of ``problem`` and ``options``.
    """
    t, x, Q = (np.asarray(arrays[k], dtype=float) for k in ("t", "x", "Q"))
    if not all(k in arrays for k in VECTORS):  # a primal guess only
        return SolveResult(problem.name, "collocation", True, "warm data",
                           solution=linear_solution(t, x, Q))
    tr, _ = transcription(problem, options)
    L = tr.layout
    w, lam_x, lam_g = (np.asarray(arrays[k], dtype=float).ravel() for k in VECTORS)
    if w.size != L.nv * L.K or lam_x.size != w.size or lam_g.size != tr.lbg.size:
        raise ValueError(f"its NLP vectors ({w.size}, {lam_x.size}, {lam_g.size}) do not "
                         f"fit the NLP ({L.nv * L.K}, {L.nv * L.K}, {tr.lbg.size})")
    torque = SchemeInterpolant(t, Q, tr.table, L.N, tr.key, w, lam_x, lam_g)
    return SolveResult(problem.name, "collocation", True, "warm data",
                       solution=Solution(t, x, Q, torque, options.scheme, torque.rule))
