"""A finished run's result read back from its MCAP log, to serve as another run's guess.

When PMP's guess label (collocation-paper) has already finished in a results directory,
its motion and costate are taken from its log instead of solving it again. The log holds
the evaluator's fine grid, not the method's own nodes, so the guess is the same motion
sampled more densely: x = (q_a, p_a) from /biped/state (p_a = (M q')_a is the momentum
conjugate to the active joints), Q = tau_a from /biped/torque, w from /biped/costate.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitbench.problems import Costate, Problem, SolveResult, linear_solution


def _columns(df, prefix: str, index: list[int]) -> np.ndarray:
    return df[[f"{prefix}_{j + 1}" for j in index]].to_numpy(dtype=float)


def result_from_log(path: str | Path, problem: Problem) -> SolveResult | None:
    """The logged run as a ``SolveResult`` usable as a guess (no evaluation attached).

    Args:
        path: the run's MCAP log.
        problem: the problem of the run that takes the guess (same scenario).

    Returns:
        The result, or None when the log holds no motion (a run that produced none).

    Raises:
        LogError: the file is not a readable gaitbench log.
    """
    from gaitbench.logs import read

    log = read(path)
    state = log.topics.get("/biped/state")
    torque = log.topics.get("/biped/torque")
    if state is None or state.empty or torque is None or torque.empty:
        return None
    active = list(problem.model.active)
    t = state["t"].to_numpy(dtype=float)
    x = np.hstack([_columns(state, "q", active), _columns(state, "p", active)])
    Q = _columns(torque, "tau", active)
    keep = np.concatenate([[True], np.diff(t) > 0])  # a grid must be strictly increasing
    t, x, Q = t[keep], x[keep], Q[keep]

    costate = None
    cs = log.topics.get("/biped/costate")
    run = log.run
    if cs is not None and not cs.empty:
        w = cs[[f"w_{i}" for i in range(1, 2 * problem.n + 1)]].to_numpy(dtype=float)
        source = "pmp" if run.get("method") == "pmp" else "multipliers"
        costate = Costate(cs["t"].to_numpy(dtype=float), w, source)
    return SolveResult(
        scenario=str(run.get("scenario", problem.name)), method=str(run.get("method", "")),
        success=bool(run.get("success")), status=str(run.get("status", "")),
        message=f"read back from {Path(path).name}", options=dict(log.metadata.get("options", {})),
        solution=linear_solution(t, x, Q), costate=costate,
        stats=dict(log.metadata.get("stats", {})),
    )
