"""End conditions of the swing (paper eqs. 16-21): from a scenario's data to full states.

At toe-off the swing toe D is on the ground at x = x_O - L and still (eq. 16, the paper's
"C^i" in the sentence after it is a misprint for D^i); at heel-touch the swing heel C is on
the ground at x = x_O + L - l and still (eq. 17); x_O is where the paper's origin O lies
(``Scenario.origin``). The trunk has the absolute angle alpha and no
absolute rate at both ends (eq. 19); q1, q2, q6 and their rates are given (eqs. 20-21).
That leaves q3 (from eq. 19) and the swing hip and knee q4, q5, found by a two-link
inverse kinematics with a chosen knee branch, and their rates, from a 2x2 linear system.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import BoundaryError
from .model import FullModel

KNEE_BRANCHES = ("flexed", "counter")
"""The two solutions of the swing leg's inverse kinematics. ``flexed``: the smaller q5, the
knee bent as a human knee (shin behind the thigh's line); at toe-off this is the paper's
"heel up" configuration (section 5.1.3, "forward flexion"; Table III: q5 = -26.2 deg).
``counter``: the other solution, the larger q5, bent less or backwards; at toe-off it is the
paper's "heel down" configuration ("backward flexion"), the one of every paper case but
Table III. With the swing leg nearly straight at toe-off (4-13 mm short) it is a nearly
straight knee, on either side: q5 = -3.8 (Table I), -2.0 (II, obstacle), +4.6 (IV) and
+2.0 deg (V)."""

SINGULAR_DET = 1e-4
"""|det| (m^2) of the swing-leg velocity Jacobian below which an end posture is singular."""


@dataclass(frozen=True)
class EndData:
    """Data fixing one end of the swing. Angles in rad, rates in rad/s, lengths in m."""

    point: str
    """'D' (swing toe, toe-off) or 'C' (swing heel, heel-touch)."""
    x: float
    """Horizontal position of that point in the model frame, whose origin is under the
    stance ankle (eq. 16: x_O - L; eq. 17: x_O + L - l, x_O the paper's O,
    ``problem.origin_x``)."""
    q1: float
    dq1: float
    q2: float
    dq2: float
    q6: float
    dq6: float
    alpha: float
    """Absolute trunk angle q1 + q2 + q3 (eq. 19)."""
    knee_branch: str = "flexed"


@dataclass(frozen=True)
class EndState:
    """A fully specified end of the swing: joint angles and rates (6 each)."""

    q: np.ndarray
    dq: np.ndarray
    reach_margin: float
    """Max reach of the swing leg to the foot point minus the distance needed (m)."""


def _wrap(angle: float, low: float) -> float:
    """Angle shifted by multiples of 2 pi into [low, low + 2 pi)."""
    return (angle - low) % (2.0 * math.pi) + low


def solve_end(model: FullModel, data: EndData, where: str = "") -> EndState:
    """Solve eqs. (16)-(21) at one end.

    Args:
        model: the full 6-joint model.
        data: the given end data.
        where: text naming the scenario and end, for error messages.

    Returns:
        The joint angles and rates, meeting the conditions to round-off.

    Raises:
        BoundaryError: the point is out of the swing leg's reach or the posture is singular.
    """
    if data.point not in ("C", "D"):
        raise BoundaryError(f"{where}: end point must be 'C' or 'D', got {data.point!r}")
    if data.knee_branch not in KNEE_BRANCHES:
        raise BoundaryError(
            f"{where}: knee_branch must be one of {KNEE_BRANCHES}, got {data.knee_branch!r}"
        )
    hip, w0, d = _swing_leg_geometry(model, data)
    lw = float(np.hypot(*w0))
    delta = math.atan2(w0[1], w0[0])
    dist = float(np.hypot(*d))
    r4 = model.params.r[3]
    margin = r4 + lw - dist
    cos_g = (dist**2 - r4**2 - lw**2) / (2.0 * r4 * lw)
    if not -1.0 <= cos_g <= 1.0:
        raise BoundaryError(
            f"{where}: unreachable step: the swing leg must reach {dist:.4f} m from the hip "
            f"to point {data.point} at x = {data.x:.4f} m, but reaches only "
            f"{r4 - lw if cos_g < -1 else r4 + lw:.4f} m (check step.length_m, "
            "q1 (given, or from the hip travel step.mean_speed_kmh x step.duration_s), beta)"
        )
    gamma = math.acos(cos_g) * (-1.0 if data.knee_branch == "flexed" else 1.0)
    th4 = math.atan2(d[1], d[0]) - math.atan2(lw * math.sin(gamma), r4 + lw * math.cos(gamma))
    th5 = th4 + gamma - delta
    th3 = data.alpha
    q = np.array(
        [data.q1, data.q2, th3 - data.q1 - data.q2, _wrap(th4 - th3, -2 * math.pi), 0.0, data.q6]
    )
    q[4] = _wrap(th5 - th4, -math.pi)

    jac = _point_jacobian(model, q, data.point)
    known = np.array([data.dq1, data.dq2, -(data.dq1 + data.dq2), 0.0, 0.0, data.dq6])
    sub = jac[:, 3:5]
    det = float(np.linalg.det(sub))
    if abs(det) < SINGULAR_DET:
        raise BoundaryError(
            f"{where}: singular end posture (swing leg straight, det = {det:.2e}): "
            "the rates of eq. (16)/(17) are not determined"
        )
    rates = np.linalg.solve(sub, -jac @ known)
    dq = known.copy()
    dq[3:5] = rates
    return EndState(q=q, dq=dq, reach_margin=margin)


def _swing_leg_geometry(model: FullModel, data: EndData):
    """Hip position, knee-to-point vector in the shin frame, hip-to-target vector."""
    p = model.params
    h = model.ankle_height
    offset = model.heel_x if data.point == "C" else model.toe_x
    th1, th2 = data.q1, data.q1 + data.q2
    hip = np.array(
        [p.r[0] * math.cos(th1) + p.r[1] * math.cos(th2),
         h + p.r[0] * math.sin(th1) + p.r[1] * math.sin(th2)]
    )
    # Knee-to-point vector in the shin frame (X5 along the shin, Y5 ahead of it).
    c6, s6 = math.cos(data.q6), math.sin(data.q6)
    w0 = np.array([p.r[4] + c6 * h - s6 * offset, s6 * h + c6 * offset])
    return hip, w0, np.array([data.x, 0.0]) - hip


def reach_margin(model: FullModel, data: EndData) -> float:
    """Longest reach of the swing leg from the hip to the end's foot point minus the distance
    it must reach (m); negative when the end posture does not exist."""
    _, w0, d = _swing_leg_geometry(model, data)
    return float(model.params.r[3] + np.hypot(*w0) - np.hypot(*d))


def _point_jacobian(model: FullModel, q: np.ndarray, point: str) -> np.ndarray:
    jac_c, jac_d, _ = model.foot_jacobian(q)
    return np.array(jac_c if point == "C" else jac_d)


def end_residuals(model: FullModel, data: EndData, state: EndState) -> np.ndarray:
    """Residuals of eqs. (16)/(17), (19), (20), (21) at one end (all zero when met)."""
    _, _, C, D, _ = model.points(state.q)
    pos = np.array(C if data.point == "C" else D).ravel()
    vel = _point_jacobian(model, state.q, data.point) @ state.dq
    q, dq = state.q, state.dq
    return np.array(
        [
            pos[0] - data.x,
            pos[1],
            vel[0],
            vel[1],
            q[0] + q[1] + q[2] - data.alpha,
            dq[0] + dq[1] + dq[2],
            q[0] - data.q1,
            dq[0] - data.dq1,
            q[1] - data.q2,
            dq[1] - data.dq2,
            q[5] - data.q6,
            dq[5] - data.dq6,
        ]
    )
