"""Costate estimates from IPOPT multipliers, checked against an analytic costate.

Double integrator x1' = x2, x2' = u, min int 1/2 u^2 dt, x(0) = (0, 0), x(1) = (1, 0).
The maximum principle with H = w'f - L gives u = w2, w1' = 0, w2' = -w1, hence
u = 6 - 12 t and w = (12, 6 - 12 t): w is linear in time and the cost is 6.
"""

import casadi as ca
import numpy as np
import pytest

from gaitbench.methods.collocation.schemes import scheme_table
from gaitbench.methods.collocation.transcription import PointModel, Transcription


def _double_integrator() -> PointModel:
    x = ca.SX.sym("x", 2)
    u = ca.SX.sym("u", 1)
    z = ca.SX.sym("z", 0)
    fun = ca.Function(
        "double_integrator", [x, u, z], [ca.vertcat(x[1], u), ca.SX(0, 1), 0.5 * u**2, ca.SX(0, 1)]
    )
    return PointModel(fun, np.array([-np.inf]), np.array([np.inf]), np.zeros(0), np.zeros(0))


def _solve(scheme: str, N: int):
    tr = Transcription(_double_integrator(), scheme_table(scheme, 3), N,
                       {"print_level": 0, "sb": "yes", "tol": 1e-12})
    lbx, ubx = tr.bounds([0.0, 0.0], [1.0, 0.0])
    out = tr.solve(1.0, lbx, ubx, np.zeros(tr.layout.K * 3))
    t, w = tr.costate(1.0, out.lam_x, out.lam_g)
    exact = np.column_stack([np.full_like(t, 12.0), 6.0 - 12.0 * t])
    return out, float(np.max(np.abs(w - exact)))


@pytest.mark.parametrize("scheme", ["hermite-simpson", "lgr"])
def test_multipliers_are_the_pmp_costate(scheme):
    out, err = _solve(scheme, 10)
    assert out.stats["success"]
    assert out.objective == pytest.approx(6.0, rel=1e-9)
    assert err < 1e-6


def test_trapezoidal_costate_converges_at_second_order():
    _, e20 = _solve("trapezoidal", 20)
    _, e40 = _solve("trapezoidal", 40)
    assert e40 < e20 / 3.5


def test_an_ipopt_call_that_never_starts_reports_zero_iterations():
    """An HSL solver this IPOPT cannot load stops it with Invalid_Option before its first
    iterate (``CollocationOptions`` refuses the request; here it goes to the transcription
    directly). CasADi's iter_count is then uninitialised memory (it read 1033588048 for
    'ma57', 2026-12-15); the outcome must say 0."""
    tr = Transcription(_double_integrator(), scheme_table("trapezoidal", 3), 4,
                       {"print_level": 0, "sb": "yes", "linear_solver": "ma57"})
    lbx, ubx = tr.bounds([0.0, 0.0], [1.0, 0.0])
    out = tr.solve(1.0, lbx, ubx, np.zeros(tr.layout.K * 3))
    assert out.stats["return_status"] == "Invalid_Option"
    assert out.stats["iter_count"] == 0
