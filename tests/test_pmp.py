"""PMP method: eqs. (37) and (39) against H of eq. (36); shooting in test_pmp_hybrid.py."""

import numpy as np
import pytest
from scipy.optimize import minimize

from gaitbench.methods.pmp.system import PMPSystem, parameters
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
    par = parameters(0.0, problem.scenario.penalty.r)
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
    par = parameters(1e-3, problem.scenario.penalty.r)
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
        smooth = float(table1_system.penalty(qa, parameters(0.0, problem.scenario.penalty.r)))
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


def test_control_law_with_a_wider_torque_bound_maximises_h(table1_system):
    """With the torque-bound scale c of ``parameters`` the law c Sat(w / (c xi nu))
    maximises H over |u| <= c (the continuation's first problem uses c > 1)."""
    sysm, problem = table1_system, table1_system.problem
    rng = np.random.default_rng(4)
    c = 3.0
    par = parameters(0.0, problem.scenario.penalty.r, c)
    xs, w = _random_point(problem, rng)
    w[problem.n :] *= 4.0  # some components saturate at c
    best = minimize(lambda u: -float(sysm.pontryagin(xs, u, w, par)), np.zeros(problem.n),
                    bounds=[(-c, c)] * problem.n, method="L-BFGS-B",
                    options={"ftol": 1e-15, "gtol": 1e-12})
    law = np.array(sysm.control(w, par)).ravel()
    np.testing.assert_allclose(law, best.x, atol=1e-5)
    assert np.max(np.abs(law)) > 1.0  # beyond the paper's bound, inside c


def test_pseudo_arclength_passes_turning_points():
    """``embedding.follow_path`` on the S-curve lambda = 2y^3 - 3y^2 + 1.2y from (0, 0):
    lambda rises to 0.145, falls back to 0.056 (two turning points, where a walk in lambda
    alone stops) and then rises past 1; the chord point at lambda = 1 is on the curve."""
    from gaitbench.methods.pmp.embedding import follow_path

    def H(v):
        y, lam = v
        return (np.array([2 * y**3 - 3 * y**2 + 1.2 * y - lam]),
                np.array([[6 * y**2 - 6 * y + 1.2, -1.0]]))

    history: list[dict] = []
    path = follow_path(H, np.array([0.0, 0.0]), history, "toy", 0.0, ds=0.02,
                       max_steps=400, corrector_tol=1e-12)
    assert path.reason == ""
    lam = [row["alpha"] for row in history]
    assert any(b < a for a, b in zip(lam, lam[1:], strict=False))  # went back in lambda
    y1 = path.at_one()[0]
    assert y1 > 0.724  # on the last rising branch
    assert 2 * y1**3 - 3 * y1**2 + 1.2 * y1 == pytest.approx(1.0, abs=1e-2)


def test_residual_only_is_the_residual_of_the_jacobian_evaluation():
    """``ShootingProblem.residual_only`` (used for dH/ds of the arclength walk) gives the
    same residual as ``residual``."""
    from gaitbench.methods.pmp import PMPOptions
    from gaitbench.methods.pmp.embedding import passive_unknowns
    from gaitbench.methods.pmp.solver import shooting_problem

    sp = shooting_problem(paper_problem("table1"), PMPOptions(nodes=5, steps=50))
    par = parameters(0.05, 10.0, 2.0)
    y = passive_unknowns(sp, par) + 0.01
    np.testing.assert_allclose(sp.residual_only(y, par), sp.residual(y, par)[0],
                               rtol=1e-12, atol=1e-12)


def test_an_unwritable_compile_cache_falls_back_to_the_interpreted_maps(tmp_path,
                                                                        monkeypatch):
    """$GAITBENCH_CACHE on a read-only place (or a file there) raised NotADirectoryError
    out of the PMP setup: the run failed instead of running interpreted with the reason in
    jit_error, as it does without a compiler (fresh-eyes audit)."""
    from gaitbench.methods.pmp import PMPOptions
    from gaitbench.methods.pmp.solver import shooting_problem

    blocked = tmp_path / "cache"
    blocked.write_text("a file where the cache directory would go")
    monkeypatch.setenv("GAITBENCH_CACHE", str(blocked))
    sp = shooting_problem(paper_problem("table1"), PMPOptions(nodes=5, steps=50, jit=True))
    assert "cannot store" in sp.system.jit_error and str(blocked) in sp.system.jit_error
    par = parameters(0.05, 10.0, 2.0)
    assert np.all(np.isfinite(sp.residual_only(np.zeros(sp.size), par)))


def test_jit_auto_compiles_only_the_five_dof_systems():
    """jit='auto' compiles the 5-dof systems (Tables IV, V) and interprets the 4-dof ones;
    a value outside True, False, 'auto' is refused by name."""
    from gaitbench.methods.pmp.options import PMPOptions
    from gaitbench.methods.registry import MethodError

    auto = PMPOptions(jit="auto")
    assert [auto.compiles(n) for n in (4, 5)] == [False, True]
    assert PMPOptions(jit=True).compiles(4) and not PMPOptions().compiles(5)
    with pytest.raises(MethodError, match="PMPOptions.jit"):
        PMPOptions(jit="yes")
