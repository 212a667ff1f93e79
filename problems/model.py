"""The BIP model written once as CasADi ``Function``s (paper section 2).

Everything is derived from the absolute link angles theta = A q (A lower-triangular ones,
eq. 1 summed), in which the planar chain has the closed form

    M_theta[j, k] = C_jk cos(theta_j - theta_k) - S_jk sin(theta_j - theta_k)

with constant C, S; the joint-space mass matrix is M = A^T M_theta A (eq. 3). This keeps
expression graphs small, which matters because the methods differentiate them twice.

``FullModel`` has all six joints. ``BipedModel`` is the model of a scenario: some joints
locked at constant values (q = q_lock + S qa), the Hamiltonian state x = (qa, p) (eqs. 5-10)
and the paper's scaling (eqs. 13-15). Methods only use the ``Function`` attributes.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .biped import BIP, BipedParameters

NQ = 6


def _e(theta):
    return ca.vertcat(ca.cos(theta), ca.sin(theta))


def _e_perp(theta):
    return ca.vertcat(-ca.sin(theta), ca.cos(theta))


class FullModel:
    """Kinematics and dynamics of the 6-joint chain standing on the flat stance foot.

    The frame's origin is the ground point under the stance ankle (the paper's O of eqs.
    16-17 is placed in it by ``Scenario.origin``, docs/choices.md), so
    O1 = (0, h) with h the ankle height, the stance heel A = (heel_x, 0), toe B = (toe_x, 0).

    Functions (all SX, inputs named as listed):
        points(q) -> O (2x6: O1..O6), G (2x6: G1..G6), C, D, M (swing heel, toe, sole middle)
        foot_jacobian(q) -> J_C, J_D, J_M (2x6 each: d(point)/dq)
        velocities(q, dq) -> vO, vG, vC, vD, vM (velocities of the same points)
        mass_matrix(q) -> M (6x6), potential(q) -> V, kinetic(q, dq) -> T,
        lagrangian(q, dq) -> L = T - V (eq. 2)
        bias(q, dq) -> h = dM/dt dq - dT/dq + dV/dq, so that Q = M ddq + h (eq. 4)
        contact(q, dq, ddq, Q1) -> N_A, N_B, F_X (eqs. 27-28, by Newton-Euler)
    """

    def __init__(self, params: BipedParameters = BIP):
        self.params = params
        p = params
        foot = p.foot
        self.ankle_height = foot.ankle_height
        self.heel_x = foot.heel_x
        self.toe_x = foot.toe_x

        q = ca.SX.sym("q", NQ)
        dq = ca.SX.sym("dq", NQ)
        ddq = ca.SX.sym("ddq", NQ)
        th = ca.cumsum(q)

        origin = ca.DM([0.0, self.ankle_height])
        joints = [origin]
        for i in range(5):
            joints.append(joints[-1] + p.r[i] * _e(th[i]))
        coms = [joints[i] + p.a[i] * _e(th[i]) + p.b[i] * _e_perp(th[i]) for i in range(NQ)]
        # Swing sole points: the sole lies at distance h along X6, heel/toe along Y6.
        sole = joints[5] + self.ankle_height * _e(th[5])
        heel = sole + self.heel_x * _e_perp(th[5])
        toe = sole + self.toe_x * _e_perp(th[5])
        mid = 0.5 * (heel + toe)

        self.foot_jacobian = ca.Function(
            "foot_jacobian",
            [q],
            [ca.jacobian(heel, q), ca.jacobian(toe, q), ca.jacobian(mid, q)],
            ["q"],
            ["J_C", "J_D", "J_M"],
        )
        O = ca.horzcat(*joints)
        G = ca.horzcat(*coms)
        self.velocities = ca.Function(
            "velocities",
            [q, dq],
            [ca.jtimes(O, q, dq), ca.jtimes(G, q, dq), ca.jtimes(heel, q, dq),
             ca.jtimes(toe, q, dq), ca.jtimes(mid, q, dq)],
            ["q", "dq"],
            ["vO", "vG", "vC", "vD", "vM"],
        )
        self.points = ca.Function(
            "points", [q], [O, G, heel, toe, mid], ["q"], ["O", "G", "C", "D", "M"]
        )

        M = self._mass_matrix_closed_form(q)
        V = sum(p.m[i] * p.gravity * coms[i][1] for i in range(NQ))
        T = 0.5 * ca.dot(dq, ca.mtimes(M, dq))
        self.mass_matrix = ca.Function("mass_matrix", [q], [M], ["q"], ["M"])
        self.potential = ca.Function("potential", [q], [V], ["q"], ["V"])
        self.kinetic = ca.Function("kinetic", [q, dq], [T], ["q", "dq"], ["T"])
        self.lagrangian = ca.Function("lagrangian", [q, dq], [T - V], ["q", "dq"], ["L"])

        Mdq = ca.mtimes(M, dq)
        bias = ca.jtimes(Mdq, q, dq) - ca.gradient(T, q) + ca.gradient(V, q)
        self.bias = ca.Function("bias", [q, dq], [bias], ["q", "dq"], ["h"])
        self.dT_dq = ca.Function("dT_dq", [q, dq], [ca.gradient(T, q)], ["q", "dq"], ["dTdq"])
        self.dV_dq = ca.Function("dV_dq", [q], [ca.gradient(V, q)], ["q"], ["dVdq"])

        Q1 = ca.SX.sym("Q1")
        # Force exerted by the stance foot on the shin: whole-chain Newton (eq. 28).
        R = ca.DM.zeros(2)
        for i in range(NQ):
            vel = ca.jtimes(coms[i], q, dq)
            acc = ca.jtimes(vel, q, dq) + ca.jtimes(coms[i], q, ddq)
            R = R + p.m[i] * (acc + ca.DM([0.0, p.gravity]))
        m0 = p.stance_foot_mass
        g0x = p.b[5]  # stance foot's centre of mass is b6 ahead of its ankle
        weight = R[1] + m0 * p.gravity
        # Moment balance of the still stance foot about O1 (eq. 27 in our sign convention).
        N_B = (Q1 + g0x * m0 * p.gravity - self.ankle_height * R[0] - self.heel_x * weight) / (
            foot.length
        )
        N_A = weight - N_B
        self.contact = ca.Function(
            "contact",
            [q, dq, ddq, Q1],
            [N_A, N_B, R[0]],
            ["q", "dq", "ddq", "Q1"],
            ["N_A", "N_B", "F_X"],
        )

    def _mass_matrix_closed_form(self, q):
        p = self.params
        lam = np.zeros((NQ, NQ))  # lam[i, j]: lever of theta_j' in the velocity of G_i
        delta = np.zeros((NQ, NQ))
        for i in range(NQ):
            for j in range(i):
                lam[i, j] = p.r[j]
            lam[i, i] = math.hypot(p.a[i], p.b[i])
            delta[i, i] = math.atan2(p.b[i], p.a[i])
        C = np.zeros((NQ, NQ))
        S = np.zeros((NQ, NQ))
        for j in range(NQ):
            for k in range(NQ):
                for i in range(max(j, k), NQ):
                    d = delta[i, j] - delta[i, k]
                    C[j, k] += p.m[i] * lam[i, j] * lam[i, k] * math.cos(d)
                    S[j, k] += p.m[i] * lam[i, j] * lam[i, k] * math.sin(d)
            C[j, j] += p.inertia_about_com(j)
        th = ca.cumsum(q)
        Mth = ca.SX.zeros(NQ, NQ)
        for j in range(NQ):
            for k in range(NQ):
                if C[j, k] == 0.0 and S[j, k] == 0.0:
                    continue
                dth = th[j] - th[k]
                Mth[j, k] = C[j, k] * ca.cos(dth) - S[j, k] * ca.sin(dth)
        A = np.tril(np.ones((NQ, NQ)))
        return ca.mtimes([A.T, Mth, A])


@functools.lru_cache(maxsize=4)
def full_model(params: BipedParameters = BIP) -> FullModel:
    """The cached full model for ``params``."""
    return FullModel(params)


@dataclass(frozen=True)
class Scaling:
    """Reference quantities of eq. (13) and the torque normalisation of eq. (15)."""

    length: float
    """L-bar (m)."""
    mass: float
    """M-bar (kg): mean link mass."""
    torque: float
    """Q-bar (N m): mean of the active joints' torque limits."""
    nu: tuple[float, ...]
    """nu_i = Q_i^max / Q-bar per active joint."""

    @property
    def inertia(self) -> float:
        """I-bar = M-bar L-bar^2 (kg m^2)."""
        return self.mass * self.length**2

    @property
    def time(self) -> float:
        """T-bar = sqrt(I-bar / Q-bar) (s)."""
        return math.sqrt(self.inertia / self.torque)

    @property
    def momentum(self) -> float:
        """Momentum unit M-bar L-bar^2 / T-bar of eq. (14) (kg m^2/s)."""
        return self.inertia / self.time


class BipedModel:
    """The model of one scenario: active joints, locked joints, torque limits, scaling.

    State layout (SI): x = (qa, p), qa the n active joint angles in increasing joint order,
    p = M_r qa' their conjugate momenta (eq. 5), M_r = S^T M S. Scaled state (eq. 14):
    xs = (qa, p / momentum unit); normalised torque u = Q / Q_max (eq. 15); reduced time
    tau = t / T-bar.

    Functions:
        q_full(qa) -> q (6)
        points(qa) -> O, G, C, D, M as in ``FullModel``
        mass_matrix(qa) -> M_r; hamiltonian(x) -> H (eq. 6)
        velocity(x) -> dqa = M_r^-1 p (eq. 8, first line)
        rhs(x, Q) -> dx/dt (SI, eq. 10); rhs_scaled(xs, u) -> dxs/dtau (eq. 10 scaled)
        forward_dynamics(qa, dqa, Q) -> ddqa; inverse_dynamics(qa, dqa, ddqa) -> Q
        contact(qa, dqa, ddqa, Q) -> N_A, N_B, F_X (Q1 is the stance-ankle torque Q[0])
        contact_state(x, Q) -> N_A, N_B, F_X along the Hamiltonian state
    """

    def __init__(
        self,
        active: tuple[int, ...],
        locked: dict[int, float],
        torque_max: tuple[float, ...],
        params: BipedParameters = BIP,
        length_unit: float | None = None,
    ):
        if 0 not in active:
            raise ValueError("the stance ankle (joint 1) must be active")
        if sorted(set(active) | set(locked)) != list(range(NQ)) or set(active) & set(locked):
            raise ValueError(f"active {active} and locked {sorted(locked)} must partition 0..5")
        if len(torque_max) != len(active) or min(torque_max) <= 0:
            raise ValueError("torque_max needs one positive limit per active joint")
        self.active = tuple(active)
        self.locked = dict(locked)
        self.n = len(active)
        self.torque_max = tuple(float(t) for t in torque_max)
        self.full = full_model(params)
        self.params = params
        qbar = sum(self.torque_max) / self.n
        self.scaling = Scaling(
            length=length_unit if length_unit is not None else params.leg_length,
            mass=sum(params.m) / NQ,
            torque=qbar,
            nu=tuple(t / qbar for t in self.torque_max),
        )
        self._build()

    @property
    def selection(self) -> np.ndarray:
        """S (6, n): the full joint vector's rates from the active ones, dq = S dqa."""
        S = np.zeros((NQ, self.n))
        for k, j in enumerate(self.active):
            S[j, k] = 1.0
        return S

    def expand(self, qa):
        """Full joint vector from the active one (works on numbers and CasADi symbols)."""
        S = self.selection
        q0 = np.zeros(NQ)
        for j, v in self.locked.items():
            q0[j] = v
        return q0 + ca.mtimes(S, qa) if isinstance(qa, ca.SX | ca.MX) else q0 + S @ np.asarray(qa)

    def _build(self):
        n, f = self.n, self.full
        qa = ca.SX.sym("qa", n)
        dqa = ca.SX.sym("dqa", n)
        ddqa = ca.SX.sym("ddqa", n)
        p = ca.SX.sym("p", n)
        Q = ca.SX.sym("Q", n)
        S = self.selection
        q = self.expand(qa)
        dq = ca.mtimes(S, dqa)
        ddq = ca.mtimes(S, ddqa)
        M = ca.mtimes([S.T, f.mass_matrix(q), S])
        V = f.potential(q)
        dTdq = ca.mtimes(S.T, f.dT_dq(q, dq))
        dVdq = ca.mtimes(S.T, f.dV_dq(q))
        bias = ca.mtimes(S.T, f.bias(q, dq))
        x = ca.vertcat(qa, p)

        self.q_full = ca.Function("q_full", [qa], [q], ["qa"], ["q"])
        self.points = ca.Function(
            "points", [qa], list(f.points(q)), ["qa"], ["O", "G", "C", "D", "M"]
        )
        self.mass_matrix = ca.Function("mass_matrix", [qa], [M], ["qa"], ["M"])
        self.potential = ca.Function("potential", [qa], [V], ["qa"], ["V"])
        self.kinetic_gradient = ca.Function(
            "kinetic_gradient", [qa, dqa], [dTdq], ["qa", "dqa"], ["dTdq"]
        )
        self.potential_gradient = ca.Function(
            "potential_gradient", [qa], [dVdq], ["qa"], ["dVdq"]
        )
        Mx = ca.substitute(M, qa, x[:n])
        vel = ca.solve(Mx, x[n:])
        self.velocity = ca.Function("velocity", [x], [vel], ["x"], ["dqa"])
        H = 0.5 * ca.dot(x[n:], vel) + ca.substitute(V, qa, x[:n])
        self.hamiltonian = ca.Function("hamiltonian", [x], [H], ["x"], ["H"])
        # eq. (9): p' = dT/dq at fixed velocity G = M^-1 p, minus dV/dq, plus Q.
        dp = ca.substitute(dTdq - dVdq, ca.vertcat(qa, dqa), ca.vertcat(x[:n], vel)) + Q
        self.rhs = ca.Function("rhs", [x, Q], [ca.vertcat(vel, dp)], ["x", "Q"], ["dx"])

        sc = self.scaling
        xs = ca.SX.sym("xs", 2 * n)
        u = ca.SX.sym("u", n)
        x_si = ca.vertcat(xs[:n], xs[n:] * sc.momentum)
        Q_si = u * ca.DM(self.torque_max)
        dx_si = self.rhs(x_si, Q_si)
        dxs = ca.vertcat(dx_si[:n], dx_si[n:] / sc.momentum) * sc.time
        self.rhs_scaled = ca.Function("rhs_scaled", [xs, u], [dxs], ["xs", "u"], ["dxs"])

        self.inverse_dynamics = ca.Function(
            "inverse_dynamics",
            [qa, dqa, ddqa],
            [ca.mtimes(M, ddqa) + bias],
            ["qa", "dqa", "ddqa"],
            ["Q"],
        )
        acc = ca.solve(M, Q - bias)
        self.forward_dynamics = ca.Function(
            "forward_dynamics", [qa, dqa, Q], [acc], ["qa", "dqa", "Q"], ["ddqa"]
        )
        NA, NB, FX = f.contact(q, dq, ddq, Q[0])
        self.contact = ca.Function(
            "contact",
            [qa, dqa, ddqa, Q],
            [NA, NB, FX],
            ["qa", "dqa", "ddqa", "Q"],
            ["N_A", "N_B", "F_X"],
        )
        dq_x = self.velocity(x)
        ddq_x = self.forward_dynamics(x[:n], dq_x, Q)
        self.contact_state = ca.Function(
            "contact_state",
            [x, Q],
            list(self.contact(x[:n], dq_x, ddq_x, Q)),
            ["x", "Q"],
            ["N_A", "N_B", "F_X"],
        )

    def scale_state(self, x):
        """SI state (qa, p) -> scaled state of eq. (14). Works along axis 0 of arrays."""
        x = np.array(x, dtype=float)
        x[self.n :] /= self.scaling.momentum
        return x

    def unscale_state(self, xs):
        """Scaled state -> SI state (qa, p)."""
        xs = np.array(xs, dtype=float)
        xs[self.n :] *= self.scaling.momentum
        return xs
