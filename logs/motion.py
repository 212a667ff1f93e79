"""The motion a log records, as arrays on one time grid.

Preferred source: the common evaluator's fine grid (``result.evaluation.fine``), the same for
every method. Without an evaluation (a failed evaluator, or a result built by hand) the
method's own nodes are used, completed with the model's functions exactly as the evaluator
does: full q from the locked values, dq = M_r^-1 p, momenta M(q) dq of all six coordinates,
locked joints' holding torques (M(q) ddq + h(q, dq))_j, and the stance-foot reactions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gaitbench.problems import Problem, SolveResult

FIELDS = ("t", "q", "dq", "p", "tau", "N_A", "N_B", "F_X")
"""Keys of a motion dict (the evaluator's ``fine`` keys)."""


@dataclass(frozen=True)
class Motion:
    """Samples of one swing motion."""

    samples: dict[str, np.ndarray]
    """t (K,), q, dq, p, tau (K, 6), N_A, N_B, F_X (K,)."""
    source: str
    """'evaluator' (fine grid) or 'nodes' (the method's own nodes)."""
    resim: dict[str, np.ndarray] | None
    """The evaluator's re-simulation: t (K,), q, dq (K, 6); None without an evaluation."""


def _from_nodes(problem: Problem, result: SolveResult) -> dict[str, np.ndarray]:
    m = problem.model
    full = m.full
    sol = result.solution
    n = m.n
    S = m.selection
    rows = {k: [] for k in FIELDS if k != "t"}
    for x, Q in zip(np.asarray(sol.x, float), np.asarray(sol.Q, float), strict=True):
        qa = x[:n]
        dqa = np.array(m.velocity(x)).ravel()
        ddqa = np.array(m.forward_dynamics(qa, dqa, Q)).ravel()
        q6 = np.array(m.q_full(qa)).ravel()
        dq6, ddq6 = S @ dqa, S @ ddqa
        M6 = np.array(full.mass_matrix(q6))
        hold = M6 @ ddq6 + np.array(full.bias(q6, dq6)).ravel()
        tau = np.array([Q[m.active.index(j)] if j in m.active else hold[j] for j in range(6)])
        NA, NB, FX = (float(v) for v in m.contact_state(x, Q))
        for key, v in (("q", q6), ("dq", dq6), ("p", M6 @ dq6), ("tau", tau), ("N_A", NA),
                       ("N_B", NB), ("F_X", FX)):
            rows[key].append(v)
    out = {k: np.asarray(v, dtype=float) for k, v in rows.items()}
    out["t"] = np.asarray(sol.t, dtype=float)
    return out


def motion_of(problem: Problem, result: SolveResult) -> Motion | None:
    """The motion of ``result`` (None when the method produced no solution)."""
    ev = result.evaluation
    resim = None
    if ev is not None and ev.resim and "t" in ev.resim:
        resim = {k: np.asarray(v, dtype=float) for k, v in ev.resim.items()}
    if ev is not None and ev.fine and all(k in ev.fine for k in FIELDS):
        samples = {k: np.asarray(ev.fine[k], dtype=float) for k in FIELDS}
        return Motion(samples, "evaluator", resim)
    if result.solution is None:
        return None
    return Motion(_from_nodes(problem, result), "nodes", resim)
