"""Block-assembled derivatives (per-point Jacobians and Lagrangian Hessians mapped over the
mesh) against the ones nlpsol derives from the whole NLP, and the compiled point functions
with their interpreted fallback."""

import casadi as ca
import numpy as np
import pytest

from gaitbench.methods.collocation import CollocationOptions, clear_cache, pointfuns, run
from gaitbench.methods.collocation.biped import point_model
from gaitbench.methods.collocation.schemes import scheme_table
from gaitbench.methods.collocation.transcription import Transcription
from gaitbench.problems import paper_problem

IPOPT = {"print_level": 0, "sb": "yes"}


def _pair(formulation, scheme, N, compile=False):
    pm = point_model(paper_problem("table1"), formulation)
    table = scheme_table(scheme, 3)
    ref = Transcription(pm, table, N, IPOPT, derivatives="casadi")
    blk = Transcription(pm, table, N, IPOPT, derivatives="blocks", compile=compile)
    return ref, blk


@pytest.mark.parametrize("scheme", ["trapezoidal", "hermite-simpson", "lgr"])
def test_block_derivatives_equal_nlpsol_derivatives(scheme):
    """grad f, the constraint Jacobian and the upper triangle of the Lagrangian Hessian
    sigma grad^2 f + sum lam_i grad^2 g_i agree entry by entry at a random point."""
    ref, blk = _pair("hard", scheme, 4)
    rng = np.random.default_rng(3)
    w = 0.3 * rng.normal(size=blk.layout.nv * blk.layout.K)
    lam = rng.normal(size=blk.lbg.size)
    for name, args in [("nlp_grad_f", [w, 1.3]), ("nlp_jac_g", [w, 1.3]),
                       ("nlp_hess_l", [w, 1.3, 0.7, lam])]:
        a = ref._solver(False).get_function(name)(*args)
        b = blk._solver(False).get_function(name)(*args)
        for x, y in zip(a if isinstance(a, tuple) else (a,), b if isinstance(b, tuple) else (b,),
                        strict=True):
            x, y = np.array(ca.densify(x)), np.array(ca.densify(y))
            assert np.max(np.abs(x - y)) <= 1e-12 * max(1.0, np.max(np.abs(x))), name


def test_block_and_nlpsol_derivatives_give_the_same_iterates():
    problem = paper_problem("table1")
    a = run(problem, CollocationOptions(formulation="paper", N=20, derivatives="casadi"))
    b = run(problem, CollocationOptions(formulation="paper", N=20, derivatives="blocks"))
    assert a.success and b.success
    assert b.stats["iterations"] == a.stats["iterations"]
    assert b.stats["objective"] == pytest.approx(a.stats["objective"], rel=1e-10)
    assert np.allclose(b.solution.x, a.solution.x, atol=1e-8)


def test_compiled_point_functions_equal_interpreted(tmp_path, monkeypatch):
    monkeypatch.setenv("GAITBENCH_CACHE", str(tmp_path))
    monkeypatch.setattr(pointfuns, "_CACHE", {})
    pf = pointfuns.point_functions(point_model(paper_problem("table1"), "hard").fun)
    if not pf.compiled:
        pytest.skip(f"no compiled point functions here: {pf.note}")
    assert list(tmp_path.rglob("points_*.so"))
    assert all(f.class_name() == "External" for f in (pf.fun, pf.grad, pf.jac, pf.hess))
    sym = pointfuns.point_functions(point_model(paper_problem("table1"), "hard").fun,
                                    compile=False)
    rng = np.random.default_rng(5)
    args = [rng.normal(size=sym.hess.size1_in(i)) for i in range(sym.hess.n_in())]
    adj_c, adj_s = pf.fun.reverse(1), sym.fun.reverse(1)
    outs = [np.array(o) for o in sym.fun(*args[:3])]
    seeds = [rng.normal(size=o.shape) for o in outs]
    for x, y in zip(adj_c(*args[:3], *outs, *seeds), adj_s(*args[:3], *outs, *seeds),
                    strict=True):
        assert np.allclose(np.array(x), np.array(y), rtol=1e-12, atol=1e-12)
    for f, g in ((pf.fun, sym.fun), (pf.jac, sym.jac), (pf.hess, sym.hess),
                 (pf.grad, sym.grad)):
        for x, y in zip(f(*args[: f.n_in()]), g(*args[: g.n_in()]), strict=True) \
                if f.n_out() > 1 else [(f(*args[: f.n_in()]), g(*args[: g.n_in()]))]:
            assert np.allclose(np.array(x), np.array(y), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("compiler", ["no-such-compiler-gaitbench", "false"])
def test_without_a_working_compiler_the_interpreted_functions_are_used(
        compiler, tmp_path, monkeypatch):
    """A missing compiler and one that fails ('false' exits 1) both fall back."""
    monkeypatch.setenv("GAITBENCH_CACHE", str(tmp_path))
    monkeypatch.setattr(pointfuns, "COMPILER", compiler)
    monkeypatch.setattr(pointfuns, "_CACHE", {})
    clear_cache()
    pf = pointfuns.point_functions(point_model(paper_problem("table1"), "paper").fun)
    assert not pf.compiled
    assert pf.note
    res = run(paper_problem("table1"), CollocationOptions(formulation="paper", N=20))
    assert res.success
    clear_cache()
    assert not res.stats["compiled"]
