"""A result's warm start as stored arrays and back (``methods.warm_arrays``,
``warm_result``): what a method's warm start reads survives the round trip exactly, so a
solve started from the rebuilt result is the solve started from the original."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gaitbench.methods import solve
from gaitbench.methods.collocation import CollocationOptions
from gaitbench.methods.pmp import PMPOptions
from gaitbench.methods.registry import warm_arrays, warm_result
from gaitbench.problems import Costate, Problem, Solution, SolveResult, paper_scenario


@pytest.fixture(scope="module")
def table1():
    return Problem(paper_scenario("table1"))


def test_a_collocation_warm_start_from_stored_arrays_is_the_same_solve(table1):
    options = CollocationOptions(scheme="hermite-simpson", N=20)
    first = solve(table1, "collocation", options)
    assert first.success
    arrays = warm_arrays(first)
    assert set(arrays) == {"t", "x", "Q", "w", "lam_x", "lam_g"}
    assert all(a.dtype == np.float64 for a in arrays.values())
    rebuilt = warm_result(table1, "collocation", options, arrays)
    old, new = first.solution.torque, rebuilt.solution.torque
    assert new.key == old.key
    for k in ("w", "lam_x", "lam_g"):
        np.testing.assert_array_equal(getattr(new, k), np.ravel(getattr(old, k)))
    # the neighbouring step, once from each: the same iterations to the last digit
    step = Problem(dataclasses.replace(table1.scenario, step_length=0.515))
    a = solve(step, "collocation", options, first)
    b = solve(step, "collocation", options, rebuilt)
    assert a.success and b.success
    assert a.stats["iterations"] == b.stats["iterations"]
    assert a.history == b.history
    np.testing.assert_array_equal(a.solution.x, b.solution.x)


def test_collocation_vectors_of_another_nlp_are_refused(table1):
    options = CollocationOptions(scheme="trapezoidal", N=20)
    arrays = warm_arrays(solve(table1, "collocation", options))
    with pytest.raises(ValueError, match="do not fit the NLP"):
        warm_result(table1, "collocation", dataclasses.replace(options, N=21), arrays)


def _result(problem, method, K=5, costate=True) -> SolveResult:
    n = problem.n
    t = np.linspace(0.0, problem.duration, K)
    x, Q = np.arange(K * 2 * n, dtype=float).reshape(K, 2 * n), np.ones((K, n))
    c = Costate(t, np.full((K, 2 * n), 0.5), "pmp") if costate else None
    return SolveResult(problem.name, method, True, "ok",
                       solution=Solution(t, x, Q, lambda s: Q[0], "linear"), costate=c)


def test_a_pmp_warm_start_keeps_its_costate_and_refuses_a_misshapen_one(table1):
    r = _result(table1, "pmp")
    arrays = warm_arrays(r)
    back = warm_result(table1, "pmp", PMPOptions(), arrays)
    np.testing.assert_array_equal(back.costate.t, r.costate.t)
    np.testing.assert_array_equal(back.costate.w, r.costate.w)
    np.testing.assert_array_equal(back.solution.x, r.solution.x)
    arrays["costate_w"] = arrays["costate_w"][:, :-1]
    with pytest.raises(ValueError, match="costate"):
        warm_result(table1, "pmp", PMPOptions(), arrays)


def test_a_method_without_its_own_arrays_stores_the_solution_and_joins_its_torques(table1):
    from gaitbench.methods.scp import SCPOptions

    r = _result(table1, "scp", costate=False)
    arrays = warm_arrays(r)
    assert set(arrays) == {"t", "x", "Q"}
    back = warm_result(table1, "scp", SCPOptions(), arrays)
    np.testing.assert_array_equal(back.solution.Q, r.solution.Q)
    np.testing.assert_allclose(back.solution.torque(0.5 * table1.duration), r.solution.Q[2])
    arrays["x"] = arrays["x"][:, :-1]
    with pytest.raises(ValueError, match="do not fit"):
        warm_result(table1, "scp", SCPOptions(), arrays)
    assert warm_arrays(dataclasses.replace(r, solution=None)) is None
