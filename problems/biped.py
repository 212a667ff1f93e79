"""The biped BIP: dimensions and inertia data of the paper's appendix.

Frames (paper eq. 1 and Fig. 1): X0 is the forward horizontal, Y0 the upward vertical,
Z0 = X0 x Y0 points out of the sagittal plane. Link L_i carries the unit vector X_i;
Y_i = Z0 x X_i is X_i turned by +90 deg. Links L1..L5 point from joint O_i to O_{i+1}
(stance shin and thigh upward, trunk upward, swing thigh and shin downward); the foot
axis X6 points from the ankle O6 towards the sole, so that the appendix's centre of mass
O6G6 = a6 X6 + b6 Y6 = (0.004, 0.08) m lies 8 cm ahead of the ankle, as it must for a foot.
With q6 = 0 the sole is perpendicular to the shin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

GRAVITY = 9.81
"""Gravitational acceleration (m/s^2); the paper does not state it, 9.81 is the usual value."""

JOINT_NAMES = (
    "stance_ankle", "stance_knee", "hip_stance", "hip_swing", "swing_knee", "swing_ankle"
)
"""Joint i (1-based in the paper) is JOINT_NAMES[i-1]; q_i = angle(X_{i-1}, X_i)."""


@dataclass(frozen=True)
class FootGeometry:
    """The foot triangle of the appendix: ankle O, heel A, toe B (the same for both feet).

    The heel/toe offsets and the ankle height follow from the three side lengths.
    """

    ankle_to_heel: float = 0.12
    """|O1A| (m)."""
    ankle_to_toe: float = 0.165
    """|O1B| (m)."""
    length: float = 0.2
    """|AB| = l (m), the foot length of eq. (17)."""

    @property
    def heel_x(self) -> float:
        """Signed offset of the heel along the sole from the ankle's foot point (m, < 0)."""
        sum_xb_xa = (self.ankle_to_toe**2 - self.ankle_to_heel**2) / self.length
        return 0.5 * (sum_xb_xa - self.length)

    @property
    def toe_x(self) -> float:
        """Signed offset of the toe along the sole (m, > 0)."""
        return self.heel_x + self.length

    @property
    def ankle_height(self) -> float:
        """Height of the ankle axis above the sole (m)."""
        return math.sqrt(self.ankle_to_heel**2 - self.heel_x**2)


@dataclass(frozen=True)
class BipedParameters:
    """Dimensional characteristics of the biped BIP (paper, appendix).

    Index k of each 6-tuple is link L_{k+1}. The stance foot L0 has the swing foot's
    mass and shape (``m[5]``, ``a[5]``, ``b[5]``) and stays flat and still.
    """

    r: tuple[float, ...] = (0.4, 0.41, 0.0, 0.41, 0.4)
    """Link lengths r_1..r_5 (m): O_i O_{i+1} = r_i X_i."""
    a: tuple[float, ...] = (0.24, 0.27, 0.33, 0.14, 0.163, 0.004)
    """Centre of mass coordinates a_i along X_i (m)."""
    b: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.08)
    """Centre of mass coordinates b_i along Y_i (m)."""
    m: tuple[float, ...] = (6.4, 8.6, 55.0, 8.6, 6.4, 1.1)
    """Link masses m_i (kg)."""
    inertia: tuple[float, ...] = (0.44, 0.69, 7.0, 0.23, 0.25, 0.015)
    """Moments of inertia I_i^zz about the joint axis (O_i, Z0) (kg m^2)."""
    foot: FootGeometry = field(default_factory=FootGeometry)
    """Foot triangle shared by the stance foot L0 and the swing foot L6."""
    gravity: float = GRAVITY
    """Gravitational acceleration (m/s^2)."""

    @property
    def stance_foot_mass(self) -> float:
        """Mass of L0 (kg): the swing foot's, as the paper states."""
        return self.m[5]

    @property
    def total_mass(self) -> float:
        """Mass of L0..L6 (kg)."""
        return sum(self.m) + self.stance_foot_mass

    @property
    def leg_length(self) -> float:
        """Ankle-to-hip length of a straight leg r1 + r2 (m)."""
        return self.r[0] + self.r[1]

    def inertia_about_com(self, i: int) -> float:
        """Moment of inertia of link L_{i+1} about its centre of mass (kg m^2)."""
        return self.inertia[i] - self.m[i] * (self.a[i] ** 2 + self.b[i] ** 2)


BIP = BipedParameters()
"""The appendix data."""
