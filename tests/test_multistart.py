"""The multistart diagnosis: its starts keep the end states, its draws are reproducible."""

import math

import numpy as np
import pytest

from gaitbench.methods.collocation import multistart
from gaitbench.problems import paper_problem


@pytest.fixture(scope="module")
def table1():
    return paper_problem("table1")


def test_a_perturbed_start_keeps_the_end_postures_and_p_is_M_times_the_rates(table1):
    rng = np.random.default_rng(3)
    (a,) = multistart.draws(rng, 1, table1.n, 15.0)
    sol = multistart.perturbed_start(table1, a).solution
    n = table1.n
    x_neutral, _ = table1.initial_guess(multistart.SAMPLES)
    np.testing.assert_allclose(sol.x[[0, -1], :n], x_neutral[[0, -1], :n], atol=1e-12)
    # the modes move the middle of the swing: somewhere by more than a degree
    assert np.max(np.abs(sol.x[:, :n] - x_neutral[:, :n])) > math.radians(1.0)
    # p = M(q) q' at a middle node, q' the neutral rates plus the modes' derivative
    k = multistart.SAMPLES // 2
    s, T = k / (multistart.SAMPLES - 1), table1.duration
    m = np.arange(1, multistart.MODES + 1)
    M = np.array(table1.model.mass_matrix(x_neutral[k, :n]))
    dq_neutral = np.linalg.solve(M, x_neutral[k, n:])
    dq = dq_neutral + (np.cos(m * math.pi * s) * m * math.pi / T) @ a
    M_k = np.array(table1.model.mass_matrix(sol.x[k, :n]))
    np.testing.assert_allclose(sol.x[k, n:], M_k @ dq, rtol=1e-9, atol=1e-12)
    assert np.all(np.abs(sol.Q) <= table1.torque_max + 1e-12)


def test_draws_are_bounded_by_A_over_m_and_repeat_with_the_seed():
    a = multistart.draws(np.random.default_rng([0, 1]), 50, 4, 15.0)
    b = multistart.draws(np.random.default_rng([0, 1]), 50, 4, 15.0)
    assert all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))
    bound = math.radians(15.0) / np.arange(1, multistart.MODES + 1)[:, None]
    assert all(np.all(np.abs(x) <= bound) for x in a)


def test_distinct_counts_optima_apart_by_more_than_the_relative_tolerance():
    assert multistart.distinct([1.0, 1.0 + 1e-8, 2.0, 2.0000001, 3.0]) == 3
    assert multistart.distinct([]) == 0
