"""The sensitivity diagnosis changes exactly the one unstated value it names."""

import math

import pytest

from gaitbench.methods.collocation import sensitivity
from gaitbench.methods.collocation.options import CollocationOptions
from gaitbench.problems import Problem, paper_problem
from gaitbench.problems.problem import stance_angles


@pytest.fixture(scope="module")
def table1():
    return paper_problem("table1")


def test_q1_shift_moves_both_stance_angles_by_the_same_angle(table1):
    moved = Problem(sensitivity.q1_shifted(table1.scenario, -0.5))
    q = stance_angles(table1.scenario)
    assert moved.start.q[0] == pytest.approx(q[0] - math.radians(0.5), abs=1e-12)
    assert moved.end.q[0] == pytest.approx(q[1] - math.radians(0.5), abs=1e-12)


def test_beta_sets_the_swing_ankle_at_both_ends(table1):
    moved = Problem(sensitivity.with_beta(table1.scenario, 5.0))
    assert moved.start.q[5] == pytest.approx(math.radians(5.0))
    assert moved.end.q[5] == pytest.approx(math.radians(5.0))


def test_xi1_changes_only_the_stance_ankle_weight(table1):
    sc = sensitivity.with_xi1(table1.scenario, 30)
    assert sc.xi[0] == 30.0 and tuple(sc.xi[1:]) == tuple(table1.scenario.xi[1:])


def test_an_unreachable_variant_is_a_line_not_a_crash(table1):
    """+2 deg leaves Table I's swing leg 8 mm short at heel-touch (no end posture)."""
    text = sensitivity.line("t1", sensitivity.q1_shifted(table1.scenario, 2.0),
                            CollocationOptions())
    assert "no end posture" in text
