"""The optimal control problem of one scenario (paper section 4), method-agnostic.

``Problem`` holds the scenario's model, its full end states (eqs. 16-21) and the cost and
constraint functions as CasADi ``Function``s. Methods read these; they never re-type an
equation. Units: SI state x = (qa, p) and torques Q unless a name says 'scaled'.
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from .boundary import EndData, EndState, reach_margin, solve_end
from .constraints import collision_curve, exact_penalty, joint_bound_rows, obstacle_coefficients
from .errors import BoundaryError, ScenarioError
from .guess import GUESS_KINDS, GuessInfo, clearing_modes, neutral_motion, straight_info
from .model import BipedModel, full_model
from .scenario import Scenario


def origin_x(scenario: Scenario) -> float:
    """Horizontal position (m, model frame: 0 under the stance ankle) of the origin O of
    eqs. (16)-(17) that ``scenario.origin`` names."""
    foot = full_model().params.foot
    return {"stance_toe": foot.toe_x, "stance_ankle": 0.0}[scenario.origin]


def end_data(scenario: Scenario, q1: tuple[float, float]) -> tuple[EndData, EndData]:
    """The data of eqs. (16)-(21) at toe-off and heel-touch for given stance-ankle angles:
    the swing toe D at x_O - L, the swing heel C at x_O + L - l (x_O: ``origin_x``)."""
    sc = scenario
    foot_length = full_model().params.foot.length
    x0 = origin_x(sc)
    start = EndData(
        "D", x0 - sc.step_length, q1[0], sc.dq1[0], sc.q2[0], sc.dq2[0], sc.q6[0], sc.dq6[0],
        sc.alpha, sc.knee[0],
    )
    end = EndData(
        "C", x0 + sc.step_length - foot_length, q1[1], sc.dq1[1], sc.q2[1], sc.dq2[1], sc.q6[1],
        sc.dq6[1], sc.alpha, sc.knee[1],
    )
    return start, end


def hip_x(q1: float, q2: float) -> float:
    """Horizontal position of the hip O3 for stance-ankle and stance-knee angles (m)."""
    r = full_model().params.r
    return r[0] * math.cos(q1) + r[1] * math.cos(q1 + q2)


def stance_angles(scenario: Scenario) -> tuple[float, float]:
    """q1 at toe-off and heel-touch (rad).

    Unless the scenario gives them, the rule of docs/choices.md: the hip travels
    v-bar T during the swing (the paper chooses the end rates "to respect a given mean value
    of the hip velocity", eq. 20, and tabulates v-bar), and the travel is placed so that the
    swing leg has the same reach margin at toe-off (hip to toe D) as at heel-touch (hip to
    heel C).

    Raises:
        BoundaryError: no placement reaches both ends.
    """
    if scenario.q1 is not None:
        return scenario.q1
    f = full_model()
    travel = scenario.hip_speed * scenario.duration
    label = scenario.source or scenario.name

    def q1_at(x: float, q2: float) -> float:
        # hip_x decreases monotonically in q1 on (0, pi) for the stance knee angles we allow
        lo, hi = 0.2, math.pi - 0.2
        if not hip_x(hi, q2) < x < hip_x(lo, q2):
            raise BoundaryError(
                f"{label}: the hip cannot be at x = {x:.3f} m (field step.mean_speed_kmh)"
            )
        return brentq(lambda q: hip_x(q, q2) - x, lo, hi, xtol=1e-15)

    def angles(centre: float) -> tuple[float, float]:
        return (q1_at(centre - travel / 2, scenario.q2[0]),
                q1_at(centre + travel / 2, scenario.q2[1]))

    def gap(centre: float) -> float:
        start, end = end_data(scenario, angles(centre))
        return reach_margin(f, start) - reach_margin(f, end)

    lo, hi = -0.4, 0.4
    try:
        signs = gap(lo) * gap(hi)
    except BoundaryError:
        signs = 1.0
    if signs > 0:
        raise BoundaryError(
            f"{label}: no stance-ankle angles q1 reach both ends of the step with the hip "
            f"travelling {travel:.3f} m (fields step.length_m, step.mean_speed_kmh); give "
            "joints.q1_initial_deg and joints.q1_final_deg"
        )
    return angles(brentq(gap, lo, hi, xtol=1e-14))


class Problem:
    """Scenario + model + end states + cost and constraint functions.

    Attributes:
        scenario, model (BipedModel), n (active joints), guess_kind ('clearing' | 'straight')
        start, end: EndState (full q, dq); x0, xf: SI states (qa, p) of eq. (12)
        state_constraints: Function qa -> h (N_h), h <= 0: joint bounds (23), clearance (25)
        h_names, h_margin (b_i), h_weight (zeta_i): per row of h
        penalty: Function qa -> r/2 sum zeta h+^2 (integrand of eq. 32, per unit tau)
        lagrangian_scaled: Function u -> 1/2 sum xi nu^2 u^2 (eq. 31, per unit tau)
        stage_cost: Function Q -> the same per unit t, for torques in N m
        torque_box: Function Q -> (Q - Q_max, -Q - Q_max) <= 0 (eq. 26, N m)
        contact_constraints: Function (qa, dqa, ddqa, Q) -> (-N_A, -N_B) <= 0 (eq. 29, N)
        torque_max: (n,) limits of the active joints
    """

    def __init__(self, scenario: Scenario, guess: str = "clearing"):
        if not isinstance(scenario, Scenario):
            hint = f" (get_scenario({scenario!r}) loads one)" if isinstance(scenario, str) else ""
            raise TypeError(f"Problem needs a Scenario{hint}, got {type(scenario).__name__}")
        if guess not in GUESS_KINDS:
            raise ValueError(f"Problem(guess={guess!r}); allowed: {GUESS_KINDS}")
        self.guess_kind = guess
        """'clearing' (default) or 'straight': how ``initial_guess`` joins the end postures."""
        self.scenario = sc = scenario
        f = full_model()
        self.model = BipedModel(
            sc.active, sc.locked, tuple(sc.torque_max[j] for j in sc.active)
        )
        self.n = self.model.n
        self.torque_max = np.array(self.model.torque_max)
        self.xi = np.array([sc.xi[j] for j in sc.active])
        self.start_data, self.end_data = end_data(sc, stance_angles(sc))
        label = sc.source or sc.name
        self.start: EndState = solve_end(f, self.start_data, f"{label}: toe-off (eq. 16)")
        self.end: EndState = solve_end(f, self.end_data, f"{label}: heel-touch (eq. 17)")
        idx = list(sc.active)
        self.x0 = self._state(self.start.q[idx], self.start.dq[idx])
        self.xf = self._state(self.end.q[idx], self.end.dq[idx])
        self._check_bounds(label)

        # Collision zone from D^i to C^f (section 5.1.2); flat ground when h = 0.
        self.obstacle_start = self.start_data.x
        self.obstacle_span = self.end_data.x - self.start_data.x
        if self.obstacle_span <= 0.0:
            raise BoundaryError(
                f"{label}: field 'step.length_m' = {sc.step_length:g} m: eqs. (16)-(17) put "
                f"the heel-touch heel 2 L - l = {self.obstacle_span:.4f} m ahead of the "
                f"toe-off toe; the step must be longer than half the foot, "
                f"{f.params.foot.length / 2:g} m"
            )
        foot = f.params.foot  # no sole point rises above: both legs straight, upright
        reach = foot.ankle_height + sum(f.params.r) + max(foot.ankle_to_heel, foot.ankle_to_toe)
        if sc.obstacle_height >= reach:
            raise BoundaryError(
                f"{label}: field 'clearance.obstacle_height_m' = {sc.obstacle_height:g} m: "
                f"no point of the swing sole reaches higher than {reach:.3f} m (both "
                "legs straight and upright), so the swing foot cannot clear the obstacle"
            )
        self.obstacle_coeffs = obstacle_coefficients(
            self.obstacle_span, sc.obstacle_peak * self.obstacle_span, sc.obstacle_height
        )
        self._build_functions()

    def _state(self, qa: np.ndarray, dqa: np.ndarray) -> np.ndarray:
        M = np.array(self.model.mass_matrix(qa))
        return np.concatenate([qa, M @ dqa])

    def _check_bounds(self, label: str):
        for j, (lo, hi) in self.scenario.bounds.items():
            for end, st in (("toe-off", self.start), ("heel-touch", self.end)):
                if not lo - 1e-12 <= st.q[j] <= hi + 1e-12:
                    raise ScenarioError(
                        f"{label}: field 'limits.bounds_deg.q{j + 1}': the {end} posture has "
                        f"q{j + 1} = {math.degrees(st.q[j]):.2f} deg, outside "
                        f"[{math.degrees(lo):.1f}, {math.degrees(hi):.1f}]"
                    )

    def phi(self, x):
        """Collision curve phi(x) of eq. (24) for this scenario (0 on flat ground)."""
        if self.scenario.obstacle_height == 0.0:
            return 0.0 * x
        return collision_curve(x, self.obstacle_start, self.obstacle_span, self.obstacle_coeffs)

    def _build_functions(self):
        sc, n, m = self.scenario, self.n, self.model
        qa = ca.SX.sym("qa", n)
        rows, names, margin, weight = [], [], [], []
        for k, sign, limit, name in joint_bound_rows(sc.bounds, sc.active):
            rows.append(sign * (qa[k] - limit))
            names.append(name)
            margin.append(sc.penalty.b_joint)
            weight.append(sc.penalty.zeta_joint)
        _, _, C, D, M = m.points(qa)
        pts = {"C": C, "D": D, "M": M}
        for name in sc.clearance_points:
            P = pts[name]
            rows.append(self.phi(P[0]) - P[1])
            names.append(f"clearance_{name}")
            margin.append(sc.penalty.b_clearance_m)
            weight.append(sc.penalty.zeta_clearance)
        h = ca.vertcat(*rows)
        self.h_names = tuple(names)
        self.h_margin = np.array(margin)
        self.h_weight = np.array(weight)
        self.state_constraints = ca.Function("state_constraints", [qa], [h], ["qa"], ["h"])
        self.penalty = ca.Function(
            "penalty",
            [qa],
            [exact_penalty(h, ca.DM(self.h_margin), ca.DM(self.h_weight), sc.penalty.r)],
            ["qa"],
            ["P"],
        )
        u = ca.SX.sym("u", n)
        nu = np.array(m.scaling.nu)
        Lu = 0.5 * ca.sum1(ca.DM(self.xi * nu**2) * u**2)
        self.lagrangian_scaled = ca.Function("lagrangian_scaled", [u], [Lu], ["u"], ["L"])
        Q = ca.SX.sym("Q", n)
        LQ = self.lagrangian_scaled(Q / ca.DM(self.torque_max)) / m.scaling.time
        self.stage_cost = ca.Function("stage_cost", [Q], [LQ], ["Q"], ["L"])
        Qmax = ca.DM(self.torque_max)
        self.torque_box = ca.Function(
            "torque_box", [Q], [ca.vertcat(Q - Qmax, -Q - Qmax)], ["Q"], ["g"]
        )
        dqa, ddqa = ca.SX.sym("dqa", n), ca.SX.sym("ddqa", n)
        NA, NB, _ = m.contact(qa, dqa, ddqa, Q)
        self.contact_constraints = ca.Function(
            "contact_constraints", [qa, dqa, ddqa, Q], [ca.vertcat(-NA, -NB)],
            ["qa", "dqa", "ddqa", "Q"], ["g"],
        )

    @property
    def duration(self) -> float:
        """Swing time T (s)."""
        return self.scenario.duration

    @property
    def name(self) -> str:
        """Scenario name."""
        return self.scenario.name

    def hip_x(self, qa) -> float:
        """Horizontal position of the hip O3 (m)."""
        O = np.array(self.model.points(qa)[0])
        return float(O[0, 2])

    def with_scenario(self, scenario: Scenario) -> Problem:
        """The problem of another scenario (a continuation step, a variant) with this one's
        neutral-guess kind."""
        return Problem(scenario, guess=self.guess_kind)

    @functools.cached_property
    def guess_info(self) -> GuessInfo:
        """How ``initial_guess`` joins the end postures (``guess.py``; solved on first use)."""
        return clearing_modes(self) if self.guess_kind == "clearing" else straight_info(self)

    def guess_summary(self) -> str | None:
        """``guess_info.summary()`` if the neutral guess has been made (by a cold start),
        else None; never makes it (a warm solve should not pay for it)."""
        info = self.__dict__.get("guess_info")
        return None if info is None else info.summary()

    def initial_guess(self, K: int) -> tuple[np.ndarray, np.ndarray]:
        """A method-neutral guess on K uniform nodes: the end postures joined by the least
        bending swing that clears the ground and the obstacle (``guess.py``; the straight
        interpolation of the joint angles if that small NLP fails, ``guess_info``, or with
        ``Problem(..., guess='straight')``, the only guess before 2026-12-15), momenta
        from its rates, torques that hold each posture against gravity.

        Returns:
            (x (K, 2n), Q (K, n)).
        """
        return self.motion_guess(*neutral_motion(self, self.guess_info, K))

    def motion_guess(self, qa: np.ndarray, dqa: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """States and torques of a guess given by its joint angles ``qa`` and rates ``dqa``
        (K, n): momenta p = M(q) qa', torques that hold each posture against gravity,
        clipped to the box (``initial_guess``'s rule for any motion).

        Returns:
            (x (K, 2n), Q (K, n)).
        """
        K, n = qa.shape[0], self.n
        # one mapped call per function over the K nodes: M (n, K n) side by side, dV/dq (n, K)
        M = np.array(self.model.mass_matrix.map(K)(qa.T)).reshape(n, K, n)
        p = np.einsum("ikj,kj->ki", M, dqa)
        Q = np.array(self.model.potential_gradient.map(K)(qa.T)).T
        return np.hstack([qa, p]), np.clip(Q, -self.torque_max, self.torque_max)


@functools.lru_cache(maxsize=32)
def _cached(name: str) -> Problem:
    from .scenario import paper_scenario

    return Problem(paper_scenario(name))


def paper_problem(name: str) -> Problem:
    """The (cached) problem of a bundled paper scenario."""
    return _cached(name)
