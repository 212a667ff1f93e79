"""PMP method: eqs. (37) and (39) against H of eq. (36); shooting in test_pmp_hybrid.py."""

import numpy as np
import pytest
from scipy.optimize import minimize

from gaitbench.methods.pmp.system import PMPSystem
from gaitbench.problems import paper_problem


@pytest.fixture(scope="module")
def table1_system():
    return PMPSystem(paper_problem("table1"), steps_per_interval=1)


def _random_point(problem, rng):
    xs = problem.model.scale_state(problem.x0) + 0.05 * rng.standard_normal(2 * problem.n)
    w = rng.standard_normal(2 * problem.n)
    return xs, w


def test_control_law_maximises_pontryagin_function(table1_system):
    """Eq. (39): Sat(w_{n+i} / (xi_i nu_i)) maximises H of eq. (36) over the box |u| <= 1."""
    sysm, problem = table1_system, table1_system.problem
    rng = np.random.default_rng(0)
    par = [0.0, problem.scenario.penalty.r]
    dH_du = sysm.pontryagin.factory("dH_du", ["xs", "u", "w", "par"], ["grad:H:u"])
    for _ in range(5):
        xs, w = _random_point(problem, rng)
        w[problem.n :] *= 1.5  # some components saturate

        def neg_h(u, xs=xs, w=w):
            return -float(sysm.pontryagin(xs, u, w, par))

        def neg_dh(u, xs=xs, w=w):
            return -np.array(dH_du(xs, u, w, par)).ravel()

        best = minimize(neg_h, np.zeros(problem.n), jac=neg_dh, bounds=[(-1, 1)] * problem.n,
                        method="L-BFGS-B", options={"ftol": 1e-15, "gtol": 1e-12})
        law = np.array(sysm.control(w, par)).ravel()
        np.testing.assert_allclose(law, best.x, atol=1e-6)
        assert -neg_h(law) >= -best.fun - 1e-12


def test_costate_equation_is_minus_gradient_of_h(table1_system):
    """Eq. (37): dw/dtau = -dH/dxs at the optimal u, against central differences of H."""
    sysm, problem = table1_system, table1_system.problem
    n = problem.n
    rng = np.random.default_rng(1)
    par = [1e-3, problem.scenario.penalty.r]
    xs, w = _random_point(problem, rng)
    u = np.array(sysm.control(w, par)).ravel()
    dz = np.array(sysm.rhs(np.concatenate([xs, w]), par)).ravel()
    d = 1e-6
    fd = np.array([
        (float(sysm.pontryagin(xs + d * e, u, w, par))
         - float(sysm.pontryagin(xs - d * e, u, w, par))) / (2 * d)
        for e in np.eye(2 * n)
    ])
    np.testing.assert_allclose(dz[2 * n :], -fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(fd)))


def test_smoothed_penalty_is_the_exact_penalty_at_eps_zero(table1_system):
    """smooth_max at eps = 0 gives back the exact penalty of eq. (32)."""
    problem = table1_system.problem
    rng = np.random.default_rng(2)
    for _ in range(5):
        qa = problem.x0[: problem.n] + 0.3 * rng.standard_normal(problem.n)
        exact = float(problem.penalty(qa))
        smooth = float(table1_system.penalty(qa, [0.0, problem.scenario.penalty.r]))
        assert smooth == pytest.approx(exact, rel=1e-12, abs=1e-12)


def test_blas_is_single_threaded_inside_the_block_and_restored_after():
    """``single_threaded_blas`` sets every loaded OpenBLAS to one thread, then restores it."""
    from gaitbench.methods.pmp.blas import _controls, single_threaded_blas

    np.linalg.solve(np.eye(3), np.ones(3))  # make sure NumPy's BLAS is loaded
    controls = _controls()
    before = [get() for _, get in controls]
    with single_threaded_blas():
        assert all(get() == 1 for _, get in controls)
    assert [get() for _, get in controls] == before
