"""Torque interpolants described without their method (``problems.interpolant``)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitbench.methods.collocation.interpolant import SchemeInterpolant
from gaitbench.methods.collocation.schemes import scheme_table
from gaitbench.problems import InterpolantError, Solution, linear_solution
from gaitbench.problems.interpolant import (
    CostateLaw,
    PiecewiseLagrange,
    PiecewiseLinear,
    lagrange_coefficients,
    rule_from_record,
    rule_record,
)


def _nodes(table, N, T=0.6, n=4, seed=3):
    t = table.point_times(N) * (T / N)
    t[-1] = T
    Q = np.random.default_rng(seed).normal(scale=50.0, size=(t.size, n))
    return t, Q


@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite-simpson", "lgr"])
def test_the_scheme_interpolant_is_its_rule_bit_for_bit(scheme):
    """What collocation hands the evaluator is the rule bound to the nodes, so a reader of
    the nodes and the rule gets the same torques to the last bit, the rule's record
    read back included."""
    table = scheme_table(scheme)
    N = 7
    t, Q = _nodes(table, N)
    interp = SchemeInterpolant(t, Q, table, N, None, None, None, None)
    back = rule_from_record(rule_record(interp.rule, scheme), "test")
    assert back == interp.rule
    rebuilt = back.bind(t, Q)
    for s in np.linspace(-0.01, t[-1] + 0.01, 301):
        assert np.array_equal(interp(s), rebuilt(s))


@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite-simpson", "lgr"])
def test_each_polynomial_passes_through_its_nodes(scheme):
    """Q(t) at the time (k + c_j) h of node index[k][j] is that node's torque, within
    round-off of the Lagrange form (the property that makes it an interpolant)."""
    table = scheme_table(scheme)
    N = 5
    t, Q = _nodes(table, N)
    rule = table.torque_rule(N, t[-1])
    np.testing.assert_allclose(rule.node_times(), t[np.array(rule.index)], rtol=0,
                               atol=1e-15)
    f = rule.bind(t, Q)
    for k, row in enumerate(rule.index):
        for j, i in enumerate(row):
            s = (k + rule.local_nodes[j]) * rule.h
            if rule.local_nodes[j] == 1.0:  # the mesh point: the next interval's polynomial
                s = np.nextafter(s, 0.0)
            np.testing.assert_allclose(f(s), Q[i], rtol=1e-12, atol=1e-9)


def test_hermite_simpson_is_quadratic_and_lgr_jumps_at_mesh_points():
    hs = scheme_table("hermite-simpson").torque_rule(4, 1.0)
    assert hs.local_nodes == (0.0, 0.5, 1.0) and hs.index[1] == (2, 3, 4)
    t = np.linspace(0.0, 1.0, 9)
    Q = (3.0 * t**2 - t)[:, None]  # a quadratic is reproduced exactly between nodes
    f = hs.bind(t, Q)
    for s in (0.1, 0.33, 0.9):
        assert f(s)[0] == pytest.approx(3 * s**2 - s, abs=1e-13)
    lgr = scheme_table("lgr", 3).torque_rule(2, 1.0)
    assert lgr.local_nodes[-1] == 1.0 and 0.0 not in lgr.local_nodes


def test_lagrange_coefficients_are_the_basis():
    c = lagrange_coefficients([0.0, 0.5, 1.0])
    np.testing.assert_allclose(c @ np.array([0.0, 0.5, 1.0]) ** np.arange(2, -1, -1)[:, None],
                               np.eye(3), atol=1e-15)


def test_linear_solution_and_its_rule_are_numpy_interp():
    t = np.array([0.0, 0.1, 0.25, 0.6])
    Q = np.array([[1.0, -2.0], [3.0, 0.5], [-1.0, 4.0], [0.0, 1.0]])
    sol = linear_solution(t, np.zeros((4, 2)), Q)
    assert sol.torque_rule == PiecewiseLinear()
    for s in (-0.1, 0.0, 0.05, 0.25, 0.4, 0.6, 0.7):
        expect = np.array([np.interp(s, t, q) for q in Q.T])
        assert np.array_equal(sol.torque(s), expect)
    assert rule_from_record(rule_record(sol.torque_rule, "linear"), "x") == PiecewiseLinear()


def test_a_method_closure_has_no_rule_and_its_record_says_so():
    record = rule_record(None, "pmp")
    assert record["kind"] == "method" and "cannot be rebuilt" in record["definition"]
    assert rule_from_record(record, "log") is None


@pytest.mark.parametrize("record, words", [
    ({"kind": "spline"}, "unknown kind 'spline'"),
    ({"kind": "piecewise-lagrange", "span": 1.0, "intervals": 2, "local_nodes": [0, 1]},
     "needs field 'index'"),
    ({"kind": "piecewise-lagrange", "span": 1.0, "intervals": 2, "local_nodes": [0, 1],
      "index": [[0, 1]]}, "2 rows of 2 node numbers"),
    ({"kind": "piecewise-lagrange", "span": 1.0, "intervals": 1, "local_nodes": [0, 0],
      "index": [[0, 1]]}, "distinct local times"),
    ({"kind": "piecewise-lagrange", "span": "1", "intervals": 1, "local_nodes": [0, 1],
      "index": [[0, 1]]}, "must be numbers"),
    ({"kind": "piecewise-lagrange", "span": 1.0, "intervals": 1, "local_nodes": [0, 1],
      "index": [[0, 1.5]]}, "lists of node numbers"),
])
def test_a_bad_record_is_refused_by_name(record, words):
    with pytest.raises(InterpolantError, match="where: ") as exc:
        rule_from_record(record, "where")
    assert words in str(exc.value)


def test_a_rule_that_reads_past_the_nodes_is_refused():
    rule = PiecewiseLagrange(1.0, 1, (0.0, 1.0), ((0, 2),))
    t = np.array([0.0, 1.0])
    with pytest.raises(InterpolantError, match="reads node 2"):
        Solution(t, np.zeros((2, 2)), np.zeros((2, 1)), lambda s: np.zeros(1),
                 torque_rule=rule)
    with pytest.raises(InterpolantError, match="reads node 2"):
        rule.bind(t, np.zeros((2, 1)))


@pytest.mark.parametrize("scheme", ["hermite-simpson", "linear"])
def test_a_bound_rule_pickles_with_its_values(scheme):
    """A solution goes to and from worker processes: its torque must pickle."""
    import pickle

    table = scheme_table("hermite-simpson")
    t, Q = _nodes(table, 4)
    rule = PiecewiseLinear() if scheme == "linear" else table.torque_rule(4, t[-1])
    f = rule.bind(t, Q)
    back = pickle.loads(pickle.dumps(f))
    for s in np.linspace(0.0, t[-1], 41):
        assert np.array_equal(back(s), f(s))


def _law(eps=0.0, K=9, n=2, seed=5):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 0.4, K)
    return CostateLaw.of(t, rng.normal(scale=2.0, size=(K, 2 * n)),
                         rng.normal(scale=5.0, size=(K, 2 * n)), [0.8, 1.2], [150.0, 90.0],
                         eps)


def test_the_costate_law_saturates_at_the_torque_box_and_is_linear_inside_it():
    """Eq. (39) at eps = 0: Q_i = Q_max,i Sat(w_{n+i} / (xi_i nu_i)), at the nodes where
    the spline passes through the node costates."""
    law = _law()
    f = law.bind(law.t, np.zeros((len(law.t), 2)))
    w = np.asarray(law.w)
    for k, t in enumerate(law.t):
        x = w[k, 2:] / np.asarray(law.scale)
        want = np.asarray(law.torque_max) * np.clip(x, -1.0, 1.0)
        np.testing.assert_allclose(f(t), want, rtol=0, atol=1e-9)
    # beyond the ends the costates are held
    np.testing.assert_array_equal(f(-1.0), f(0.0))
    np.testing.assert_array_equal(f(9.0), f(law.t[-1]))


def test_the_costate_law_round_trips_through_its_record_bit_for_bit():
    law = _law(eps=0.05)
    back = rule_from_record(rule_record(law, "pmp"), "log")
    assert back == law
    f, g = law.bind(law.t, np.zeros((9, 2))), back.bind(law.t, np.zeros((9, 2)))
    for t in np.linspace(0.0, 0.4, 57):
        assert np.array_equal(f(t), g(t))


def test_a_costate_law_that_does_not_fit_is_refused():
    law = _law()
    with pytest.raises(InterpolantError, match="the law has 9 nodes of 2 joints"):
        law.bind(np.linspace(0, 0.4, 8), np.zeros((8, 2)))
    record = dict(rule_record(law, "pmp"), dw=[[1.0, 2.0]] * 9)
    with pytest.raises(InterpolantError, match=r"CostateLaw\.w, \.dw"):
        rule_from_record(record, "log")
