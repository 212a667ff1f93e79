"""End conditions (paper eqs. 16-21) and the collision curve (eq. 24)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gaitbench.problems import BoundaryError, Problem
from gaitbench.problems.boundary import end_residuals
from gaitbench.problems.constraints import obstacle_coefficients
from gaitbench.problems.problem import hip_x, stance_angles


def test_end_states_meet_eqs_16_to_21(paper, full):
    for data, state in ((paper.start_data, paper.start), (paper.end_data, paper.end)):
        assert np.max(np.abs(end_residuals(full, data, state))) <= 1e-10


def test_toe_off_toe_and_heel_touch_heel_are_on_the_ground_at_the_right_place(paper):
    """Eqs. (16)-(17) with O at the stance toe B (the scenarios' origin = "stance_toe")."""
    L, l = paper.scenario.step_length, 0.2
    _, _, _, D, _ = paper.model.points(paper.x0[: paper.n])
    _, _, C, _, _ = paper.model.points(paper.xf[: paper.n])
    O = np.array([paper.model.full.toe_x, 0.0])  # the stance toe B in the model frame
    np.testing.assert_allclose(np.array(D).ravel() - O, [-L, 0.0], atol=1e-12)  # OD.X0 + L = 0
    np.testing.assert_allclose(np.array(C).ravel() - O, [L - l, 0.0], atol=1e-12)  # = L - l


def test_the_swing_foot_lands_as_far_ahead_of_the_stance_foot_as_it_started_behind(paper):
    """The symmetry that fixes O at the stance toe (docs/choices.md): the swing toe starts L
    behind the stance toe and the swing heel lands L ahead of the stance heel."""
    full = paper.model.full
    L = paper.scenario.step_length
    _, _, _, D, _ = paper.model.points(paper.x0[: paper.n])
    _, _, C, _, _ = paper.model.points(paper.xf[: paper.n])
    assert full.toe_x - float(D[0]) == pytest.approx(L, abs=1e-12)
    assert float(C[0]) - full.heel_x == pytest.approx(L, abs=1e-12)


def test_the_earlier_reading_puts_the_swing_toe_L_behind_the_stance_ankle(paper):
    """origin = "stance_ankle" (the reading before commit 29322c4) is kept selectable."""
    from dataclasses import replace

    from gaitbench.problems import Problem

    old = Problem(replace(paper.scenario, origin="stance_ankle"))
    L, l = paper.scenario.step_length, 0.2
    _, _, _, D, _ = old.model.points(old.x0[: old.n])
    _, _, C, _, _ = old.model.points(old.xf[: old.n])
    np.testing.assert_allclose(np.array(D).ravel(), [-L, 0.0], atol=1e-12)
    np.testing.assert_allclose(np.array(C).ravel(), [L - l, 0.0], atol=1e-12)


def test_end_momenta_are_p_equals_M_qdot(paper):
    """Eq. (12): p = M(q) q' at both ends."""
    idx = list(paper.scenario.active)
    for x, st in ((paper.x0, paper.start), (paper.xf, paper.end)):
        M = np.array(paper.model.mass_matrix(x[: paper.n]))
        np.testing.assert_allclose(x[paper.n :], M @ st.dq[idx], rtol=1e-12, atol=1e-12)


def test_stance_angles_give_the_papers_mean_hip_speed_with_equal_reach(paper):
    """The hip travels v-bar T (Tables I-V) and the swing leg reaches both ends equally."""
    sc = paper.scenario
    q1i, q1f = stance_angles(sc)
    travel = hip_x(q1f, sc.q2[1]) - hip_x(q1i, sc.q2[0])
    assert travel == pytest.approx(sc.paper.mean_speed_kmh / 3.6 * sc.duration, abs=1e-12)
    assert paper.start.reach_margin == pytest.approx(paper.end.reach_margin, abs=1e-9)
    assert paper.start.reach_margin > 0.004  # the swing leg is never quite straight


def test_end_postures_satisfy_every_state_constraint(paper):
    """The sole is on or above the ground at both ends, joints within their bounds: a hard
    formulation is not infeasible from its first or last node."""
    for x in (paper.x0, paper.xf):
        h = np.array(paper.state_constraints(x[: paper.n])).ravel()
        assert h.max() <= 1e-12, dict(zip(paper.h_names, h, strict=True))


def test_knee_branches_differ_and_flexed_bends_like_a_human_knee(table1):
    sc = replace(table1.scenario, knee=("flexed", "flexed"), bounds={})
    flexed = Problem(sc)
    assert flexed.start.q[4] < table1.start.q[4]  # 'flexed' is the smaller knee angle
    assert flexed.start.q[4] < 0  # bent like a human knee
    heel = lambda p: float(p.model.points(p.x0[: p.n])[2][1])  # noqa: E731
    assert heel(flexed) > heel(table1)  # 'heel up' versus 'heel down' at toe-off


def test_unreachable_step_is_an_error_naming_the_condition(table1):
    sc = replace(table1.scenario, step_length=1.5, source="long.toml")
    with pytest.raises(BoundaryError, match=r"long.toml: toe-off.*unreachable step"):
        Problem(sc)


def test_an_obstacle_no_sole_point_can_rise_over_is_an_error_naming_the_field(table1):
    """A 2 m obstacle was accepted (scenarios show: exit 0) and every method then spent
    its full iteration budget failing on it (fresh-eyes audit)."""
    sc = replace(table1.scenario, obstacle_height=2.0, source="tall.toml")
    with pytest.raises(BoundaryError, match=r"tall.toml: field 'clearance.obstacle_height_m'"
                       r" = 2 m: no point of the swing sole reaches higher than 1.88"):
        Problem(sc)
    Problem(replace(table1.scenario, obstacle_height=1.0))  # not ruled out by the geometry


def test_obstacle_polynomial_of_section_5_1_2():
    """Null value and slope at D' and C', peak h with null slope at the middle: with c = l/2
    the quintic reduces to 16 h s^2 (1 - s)^2, s = (x - d)/l."""
    l, h = 1.04, 0.1
    a2, a3, a4, a5 = obstacle_coefficients(l, l / 2, h)
    phi = lambda s: a2 * s**2 + a3 * s**3 + a4 * s**4 + a5 * s**5  # noqa: E731
    dphi = lambda s: 2 * a2 * s + 3 * a3 * s**2 + 4 * a4 * s**3 + 5 * a5 * s**4  # noqa: E731
    assert phi(l) == pytest.approx(0, abs=1e-12) and dphi(l) == pytest.approx(0, abs=1e-12)
    assert phi(l / 2) == pytest.approx(h) and dphi(l / 2) == pytest.approx(0, abs=1e-12)
    assert a5 == pytest.approx(0, abs=1e-9)
    for s in np.linspace(0, 1, 11):
        assert phi(s * l) == pytest.approx(16 * h * s**2 * (1 - s) ** 2, abs=1e-12)


def test_obstacle_scenario_constrains_the_sole_above_the_curve():
    from gaitbench.problems import paper_problem

    p = paper_problem("obstacle")
    mid = p.obstacle_start + p.obstacle_span / 2
    assert float(p.phi(mid)) == pytest.approx(0.1)
    assert float(p.phi(p.obstacle_start - 0.05)) == 0.0
