"""The method-neutral starting motion: the end postures joined by a swing that clears the
ground (and the obstacle), for every method's cold start.

Joint angles, with s = t / T:

    qa(s) = qa^i + s (qa^f - qa^i) + sum_{k=1..M} a_k sin(k pi s)    on the swing leg's
                                                                     active hip, knee, ankle,

the straight interpolation between the end postures of eqs. (16)-(21) plus sine modes,
which vanish at both ends and so keep the end postures. The amplitudes a are the least
bending ones, min sum_k (k pi)^4 |a_k|^2 (the integral of the added |qa''|^2 over s, up to
a factor), under every state constraint of the problem at ``NODES`` - 2 interior points:

    h(qa(s)) <= 0 (joint bounds (23)),   clearance rows of h (25) <= -MARGIN sin^2(pi s).

This small NLP (15 or fewer unknowns) is solved once per problem by IPOPT from a knee
flexion of ``KNEE_START_DEG`` in the first mode. Rates are the derivative of qa(s); momenta
p = M(q) qa'; torques hold the posture against gravity (clipped to the box), as before.

Why (measured 2026-12-15, 2-core machine): the straight interpolation alone puts the swing
foot 1-2 cm into flat ground and 11-12 cm through the 0.1 m obstacle. From it SCP stopped
'infeasible' on the obstacle (a stationary point of its l1 penalty with the foot inside the
bump). From this guess SCP converges there (381 iterations), and hard Hermite-Simpson
collocation N = 100 needs 18 / 44 / 19 IPOPT iterations instead of 31 / 251 / 60 on Tables
I, obstacle and V, ending at lower costs J (Table I 0.0528 against 0.0668, Table V 0.2314
against 0.2630). From zero amplitudes IPOPT finds a hyper-extended knee (Table I: q5 at its
+20 deg bound, the hip swinging 50-80 deg); from -20 or -40 deg of flexion it finds the
same human-like swing (Table I: hip +14 deg, knee -40 deg at mid-swing). None of these
values is fitted to a scenario or to the paper's energies (docs/choices.md).

If the small NLP fails, the straight interpolation is used and ``GuessInfo`` says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

GUESS_KINDS = ("clearing", "straight")
"""``Problem(..., guess=...)``: the sine-mode swing of this module, or the interpolation alone
(the only guess before 2026-12-15; tests measured from it pin it)."""
SWING_JOINTS = (3, 4, 5)
"""Full-model indices of the swing hip q4, knee q5 and ankle q6 (the ones that get modes)."""
MODES = 3
"""Sine modes per joint."""
NODES = 41
"""Points (ends included) at which the constraints are imposed."""
MARGIN = 0.01
"""Clearance (m) asked of the foot points at mid-swing, times sin^2(pi s)."""
KNEE_START_DEG = -30.0
"""First-mode knee amplitude IPOPT starts from (flexion is negative)."""


@dataclass(frozen=True)
class GuessInfo:
    """How the starting motion was made."""

    kind: str
    """'clearing' (the sine modes above) or 'straight' (the interpolation alone)."""
    status: str
    """IPOPT's return status of the small NLP."""
    iterations: int
    """Its IPOPT iterations."""
    worst_clearance_m: float
    """Largest clearance row (h <= 0 is clear) of the used motion at the interior points."""
    amplitudes: np.ndarray
    """(MODES, swing joints) amplitudes a_k (rad); zeros for 'straight'."""

    def summary(self) -> str:
        """One line for logs: kind, the small NLP's status and iterations, clearance."""
        return (f"{self.kind} ({self.status}, {self.iterations} it, worst clearance row "
                f"{self.worst_clearance_m:.4f} m)")


def _swing_columns(active: tuple[int, ...]) -> list[int]:
    return [active.index(j) for j in SWING_JOINTS if j in active]


def _straight(problem, s: np.ndarray) -> np.ndarray:
    n = problem.n
    qa0, qaf = problem.x0[:n], problem.xf[:n]
    return qa0[None, :] + s[:, None] * (qaf - qa0)[None, :]


def _worst_clearance(problem, qa: np.ndarray) -> float:
    ncl = len(problem.scenario.clearance_points)
    if ncl == 0 or qa.shape[0] == 0:
        return -math.inf
    H = np.array(problem.state_constraints.map(qa.shape[0])(ca.DM(qa.T)))
    return float(H[-ncl:, :].max())


def straight_info(problem) -> GuessInfo:
    """The straight interpolation, asked for (``guess='straight'``)."""
    s = np.linspace(0.0, 1.0, NODES)[1:-1]
    cols = _swing_columns(tuple(problem.scenario.active))
    return GuessInfo("straight", "asked for", 0, _worst_clearance(problem, _straight(problem, s)),
                     np.zeros((MODES, len(cols))))


def clearing_modes(problem) -> GuessInfo:
    """Solve the small NLP of the module docstring for ``problem``."""
    cols = _swing_columns(tuple(problem.scenario.active))
    s = np.linspace(0.0, 1.0, NODES)[1:-1]
    k = np.arange(1, MODES + 1)
    bend = (k * math.pi) ** 2
    zeros = np.zeros((MODES, len(cols)))
    straight = _straight(problem, s)
    if not cols:
        return GuessInfo("straight", "no swing joint", 0, _worst_clearance(problem, straight),
                         zeros)
    # unknowns c = bend * a, so that the objective is |c|^2
    c = ca.SX.sym("c", MODES, len(cols))
    added = ca.mtimes(ca.DM(np.sin(np.outer(s, k) * math.pi) / bend[None, :]), c)
    qa = ca.DM(straight.T)
    rows = [qa[i, :] + (added[:, cols.index(i)].T if i in cols else 0) for i in range(problem.n)]
    H = problem.state_constraints.map(len(s))(ca.vertcat(*rows))
    ncl = len(problem.scenario.clearance_points)
    margin = np.zeros(H.shape)
    if ncl:
        margin[-ncl:, :] = MARGIN * np.sin(math.pi * s)[None, :] ** 2
    solver = ca.nlpsol("neutral_guess", "ipopt",
                       {"x": ca.vec(c), "f": ca.sumsqr(c), "g": ca.vec(H + ca.DM(margin))},
                       {"ipopt": {"print_level": 0, "sb": "yes", "max_iter": 500},
                        "print_time": False, "error_on_fail": False})
    c0 = zeros.copy()
    if 4 in problem.scenario.active:
        c0[0, cols.index(problem.scenario.active.index(4))] = math.radians(KNEE_START_DEG) * bend[0]
    sol = solver(x0=ca.vec(ca.DM(c0)), ubg=0.0)
    st = solver.stats()
    amps = np.array(ca.reshape(sol["x"], MODES, len(cols))) / bend[:, None]
    if not st["success"] or not np.all(np.isfinite(amps)):
        return GuessInfo("straight", st["return_status"], int(st["iter_count"]),
                         _worst_clearance(problem, straight), zeros)
    moved = straight.copy()
    moved[:, cols] += np.sin(np.outer(s, k) * math.pi) @ amps
    return GuessInfo("clearing", st["return_status"], int(st["iter_count"]),
                     _worst_clearance(problem, moved), amps)


def neutral_motion(problem, info: GuessInfo, K: int) -> tuple[np.ndarray, np.ndarray]:
    """(qa (K, n), dqa (K, n)) of the starting motion on K uniform nodes (dqa in rad/s)."""
    s = np.linspace(0.0, 1.0, K)
    qa = _straight(problem, s)
    n = problem.n
    dqa = np.repeat(((problem.xf[:n] - problem.x0[:n]) / problem.duration)[None, :], K, axis=0)
    cols = _swing_columns(tuple(problem.scenario.active))
    if cols:
        k = np.arange(1, info.amplitudes.shape[0] + 1)
        qa[:, cols] += np.sin(np.outer(s, k) * math.pi) @ info.amplitudes
        dqa[:, cols] += (np.cos(np.outer(s, k) * math.pi) * (k * math.pi / problem.duration)
                         ) @ info.amplitudes
    return qa, dqa
