"""Constraints of section 3, each written once.

Every inequality is a CasADi expression g <= 0; ``exact_penalty`` turns the state ones into
the h+ = max(0, h + b) terms of eq. (32), and methods may use the same g as hard constraints.
"""

from __future__ import annotations

import casadi as ca
import numpy as np


def obstacle_coefficients(span: float, peak: float, height: float) -> np.ndarray:
    """Coefficients a_2..a_5 of the collision curve phi of eq. (24).

    phi(x) = sum_k a_k (x - d)^k with a_0 = a_1 = 0 (phi(d) = phi'(d) = 0) and, as in the
    paper, [a2 a3 a4 a5]^T = B^-1 [0 0 h 0]^T: phi'(l) = 0, phi(l) = 0, phi(c) = h,
    phi'(c) = 0, with l the span and c the peak's abscissa (both relative to d).

    Args:
        span: l (m), length of the zone from D' to C'.
        peak: c (m), abscissa of the top point E.
        height: h (m), height of the zone.

    Returns:
        (a2, a3, a4, a5).
    """
    l, c = span, peak
    B = np.array(
        [
            [2 * l, 3 * l**2, 4 * l**3, 5 * l**4],
            [l**2, l**3, l**4, l**5],
            [c**2, c**3, c**4, c**5],
            [2 * c, 3 * c**2, 4 * c**3, 5 * c**4],
        ]
    )
    return np.linalg.solve(B, np.array([0.0, 0.0, height, 0.0]))


def collision_curve(x, start: float, span: float, coeffs: np.ndarray):
    """phi(x) of eq. (24): the polynomial over [start, start + span], 0 elsewhere.

    phi and phi' vanish at both ends of the span, so phi is C^1 on the whole line.
    """
    s = x - start
    poly = sum(coeffs[k] * s ** (k + 2) for k in range(4))
    inside = ca.logic_and(s > 0, s < span)
    return ca.if_else(inside, poly, 0.0)


def joint_bound_rows(bounds: dict[int, tuple[float, float]], active: tuple[int, ...]):
    """The rows of eq. (23) for the bounded active joints.

    Returns:
        list of (active index k, sign, limit, name): g = sign * (qa[k] - limit) <= 0.
    """
    rows = []
    for j, (lo, hi) in sorted(bounds.items()):
        if j not in active:
            continue
        k = active.index(j)
        rows.append((k, 1.0, hi, f"q{j + 1}_max"))
        rows.append((k, -1.0, lo, f"q{j + 1}_min"))
    return rows


def exact_penalty(h, margin, weight, r: float):
    """Penalty integrand r/2 sum zeta_i max(0, h_i + b_i)^2 of eq. (32)."""
    hp = ca.fmax(0, h + margin)
    return 0.5 * r * ca.sum1(weight * hp**2)
