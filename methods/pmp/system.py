"""The state-costate system (40) of the maximum principle, built from the shared model.

Coordinates (those of ``gaitbench.problems.result.Costate``): scaled state xs = (qa, p/p-bar)
of eq. (14), reduced time tau = t / T-bar, normalised control u = Q / Q_max, and

    H(xs, u, w) = w' rhs_scaled(xs, u) - L(u) - P(qa)                      (eq. 36 with J_r)

with L = ``problem.lagrangian_scaled`` (eq. 31) and P the exact penalty of eq. (32). The
costate equation (37) dw/dtau = -dH/dxs is obtained by CasADi AD at fixed u; the control
law (39) u_i = Sat(w_{n+i} / (xi_i nu_i)) follows from dH/du = 0 because rhs_scaled enters
u through nu_i u_i in dp/dtau.

Layout of the augmented vector z (4n): z = (xs (2n), w (2n)).

Smoothing (see ``PMPOptions``): Sat and max are replaced by

    smooth_sat(x)  = (sqrt((x + 1)^2 + eps^2) - sqrt((x - 1)^2 + eps^2)) / 2
    smooth_max(s)  = (s + sqrt(s^2 + eps^2)) / 2

which equal clip(x, -1, 1) and max(0, s) at eps = 0. A tiny constant inside the roots keeps
their AD derivative finite at a kink when eps = 0 (it does not change any value above
1e-100 in magnitude).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from gaitbench.problems.problem import Problem

from .compiled import CompileError, compiled

_TINY = 1.0e-200


def smooth_sat(x, eps):
    """eps-smooth saturation onto [-1, 1] (exact at eps = 0)."""
    return 0.5 * (ca.sqrt((x + 1) ** 2 + eps**2 + _TINY) - ca.sqrt((x - 1) ** 2 + eps**2 + _TINY))


def smooth_max(s, eps):
    """eps-smooth max(0, s) (exact at eps = 0)."""
    return 0.5 * (s + ca.sqrt(s**2 + eps**2 + _TINY))


def parameters(eps: float, r: float, bound: float = 1.0) -> np.ndarray:
    """The parameter vector par = (eps, r, c) of the functions of ``PMPSystem``.

    eps is the smoothing of Sat and max, r the penalty multiplier of eq. (32), c the scale
    of the torque bounds: |Q_i| <= c Q_max,i, i.e. the control law (39) becomes
    u_i = c Sat(w_{n+i} / (c xi_i nu_i)), the maximiser of H over |u_i| <= c. The paper's
    problem is c = 1; c > 1 widens the reachable set for the continuation's first problem
    (``PMPOptions.embedding_torque_scale``).
    """
    return np.array([eps, r, bound], dtype=float)


def system_key(problem: Problem) -> tuple:
    """The scenario data the functions below depend on (not the end states, T, nor r)."""
    sc = problem.scenario
    geometry = (sc.step_length, sc.obstacle_peak) if sc.obstacle_height > 0 else ()
    pen = sc.penalty
    return (
        sc.active, tuple(sorted(sc.locked.items())), tuple(problem.torque_max),
        tuple(problem.xi), tuple(sorted(sc.bounds.items())), sc.clearance_points,
        (pen.b_clearance_m, pen.b_joint_deg, pen.zeta_clearance, pen.zeta_joint),
        sc.obstacle_height, geometry,
    )


class PMPSystem:
    """CasADi functions of eqs. (36)-(40) for one problem and the RK4 shooting maps.

    Functions (par = (eps, r, c) of ``parameters``: smoothing, penalty multiplier and
    torque-bound scale, so that the continuation can walk them without rebuilding; h: RK4
    step in tau):
        pontryagin(xs, u, w, par) -> H
        control(w, par) -> u                    (eq. 39; |u_i| <= c)
        rhs(z, par) -> dz/dtau                  (eq. 40)
        rhs_jacobian(z, par) -> d(dz/dtau)/dz   (4n x 4n)
        interval(z, par, h) -> z_end, dz_end/dz (4n x 4n) over M RK4 steps (variational eqs.)
        interval_w(z, par, h) -> z_end, dz_end/dw (4n x 2n), for single shooting
        flow(z, par, h) -> z_end                (the same M RK4 steps, no derivatives)
        trajectory(z, par, h) -> Z (4n + 2, M + 1): z and the quadratures (J, J_r) at every
            RK4 node of one interval, starting from z and zero quadratures.
    """

    def __init__(self, problem: Problem, steps_per_interval: int, jit: bool = False,
                 extra: dict | None = None):
        self.problem = problem
        self.n = n = problem.n
        self.nz = 4 * n
        self.steps_per_interval = M = steps_per_interval
        self.key = system_key(problem)
        self.integration_s = 0.0
        """Wall time spent in the shooting maps (reset by the solver for each run)."""
        self.jit_error = ""
        """Why jit=True fell back to the interpreted functions (empty when it did not)."""
        model = problem.model
        nu = np.array(model.scaling.nu)
        self.xi_nu = problem.xi * nu

        xs = ca.SX.sym("xs", 2 * n)
        w = ca.SX.sym("w", 2 * n)
        u = ca.SX.sym("u", n)
        par = ca.SX.sym("par", 3)  # (eps, r, c): see ``parameters``
        eps, r, c = par[0], par[1], par[2]
        qa = xs[:n]
        h = problem.state_constraints(qa)
        hp = smooth_max(h + ca.DM(problem.h_margin), eps)
        P = 0.5 * r * ca.sum1(ca.DM(problem.h_weight) * hp**2)
        self.penalty = ca.Function("penalty_smooth", [qa, par], [P], ["qa", "par"], ["P"])

        f = model.rhs_scaled(xs, u)
        H = ca.dot(w, f) - problem.lagrangian_scaled(u) - P
        self.pontryagin = ca.Function(
            "pontryagin", [xs, u, w, par], [H], ["xs", "u", "w", "par"], ["H"]
        )
        law = c * smooth_sat(w[n:] / (c * ca.DM(self.xi_nu)), eps)
        self.control = ca.Function("control", [w, par], [law], ["w", "par"], ["u"])
        dw = -ca.gradient(H, xs)  # eq. (37) at fixed u, then u from eq. (39)
        z = ca.vertcat(xs, w)
        dz = ca.substitute(ca.vertcat(f, dw), u, law)
        self.rhs = ca.Function("rhs", [z, par], [dz], ["z", "par"], ["dz"])
        quad = ca.substitute(
            ca.vertcat(problem.lagrangian_scaled(u), problem.lagrangian_scaled(u) + P), u, law
        )
        self.quadrature = ca.Function("quadrature", [z, par], [quad], ["z", "par"], ["dq"])

        hs = ca.SX.sym("h")
        za = ca.SX.sym("za", self.nz + 2)
        aug = ca.Function(
            "aug_rhs", [za, par],
            [ca.vertcat(self.rhs(za[: self.nz], par), self.quadrature(za[: self.nz], par))],
        )
        step_aug = ca.Function("rk4_aug", [za, par, hs], [self._rk4(aug, za, par, hs)])
        Z = ca.MX.sym("z", self.nz)
        E = ca.MX.sym("par", 3)
        Hm = ca.MX.sym("h")
        ZA = ca.vertcat(Z, ca.MX.zeros(2))
        path = step_aug.mapaccum(M)(ZA, E, Hm)
        self.trajectory = ca.Function(
            "trajectory", [Z, E, Hm], [ca.horzcat(ZA, path)], ["z", "par", "h"], ["Z"]
        )
        step = ca.Function("rk4", [z, par, hs], [self._rk4(self.rhs, z, par, hs)])
        self.flow = ca.Function("flow", [Z, E, Hm], [step.fold(M)(Z, E, Hm)],
                                ["z", "par", "h"], ["z_end"])
        # Variational equations: each RK4 step carries z and Phi = dz/d(unknowns), the
        # step's own derivative (chain rule through its four stages), so the Jacobian is
        # exact for the discrete map.
        self.rhs_jacobian = ca.Function("rhs_jacobian", [z, par], [ca.jacobian(dz, z)],
                                        ["z", "par"], ["A"])
        self.interval = self._sensitivity_map(z, par, hs, self.nz, jit, extra)
        self.interval_w = self._sensitivity_map(z, par, hs, 2 * n, jit, extra)

    def _rk4_variational(self, z, Phi, par, h):
        """One RK4 step of z and its derivative Phi: (z_next, dz_next/dz Phi).

        Each stage's derivative is the rhs Jacobian times the stage's Phi, the forward
        derivative of ``_rk4`` written out: the same z_next, and the same Phi to rounding
        (1e-16 measured) as ``jtimes`` of the step, in half the SX instructions (the
        Jacobian of the rhs is formed once per stage instead of pushing nz directions
        through it: table1 96k against 184k instructions per step, table5 183k against
        340k; interpreted 20 steps 8.1 against 16.9 ms, 14.2 against 30.8 ms).
        """
        f, A = self.rhs, self.rhs_jacobian

        def stage(zs, P):
            return f(zs, par), ca.mtimes(A(zs, par), P)

        k1, P1 = stage(z, Phi)
        k2, P2 = stage(z + 0.5 * h * k1, Phi + 0.5 * h * P1)
        k3, P3 = stage(z + 0.5 * h * k2, Phi + 0.5 * h * P2)
        k4, P4 = stage(z + h * k3, Phi + h * P3)
        return (z + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4),
                Phi + h / 6.0 * (P1 + 2 * P2 + 2 * P3 + P4))

    def _sensitivity_map(self, z, par, hs, k, jit, extra):
        nz, M = self.nz, self.steps_per_interval
        Phi = ca.SX.sym("Phi", nz, k)
        zn, Pn = self._rk4_variational(z, Phi, par, hs)
        body = ca.Function(
            f"rk4_var{k}", [ca.vertcat(z, ca.vec(Phi)), par, hs],
            [ca.vertcat(zn, ca.vec(Pn))],
        )
        if jit:
            try:
                body = compiled(body, extra)
            except CompileError as exc:  # no compiler: the interpreted map gives the same numbers
                self.jit_error = str(exc)
        A = ca.MX.sym("a", nz + nz * k)
        E = ca.MX.sym("par", 3)
        Hm = ca.MX.sym("h")
        out = body.fold(M)(A, E, Hm) if M > 1 else body(A, E, Hm)
        seed = np.eye(nz)[:, nz - k:]
        Z = ca.MX.sym("z", nz)
        res = ca.Function("var", [A, E, Hm], [out])(ca.vertcat(Z, ca.DM(seed.ravel(order="F"))),
                                                     E, Hm)
        return ca.Function(
            f"interval{k}", [Z, E, Hm], [res[:nz], ca.reshape(res[nz:], nz, k)],
            ["z", "par", "h"], ["z_end", "J"],
        )

    @staticmethod
    def _rk4(f, z, par, h):
        k1 = f(z, par)
        k2 = f(z + 0.5 * h * k1, par)
        k3 = f(z + 0.5 * h * k2, par)
        k4 = f(z + h * k3, par)
        return z + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)

    def torque(self, w: np.ndarray, eps: float = 0.0) -> np.ndarray:
        """Torques Q (N m) of eq. (39) for costates w (..., 2n)."""
        w = np.atleast_2d(w)
        u = np.array(self.control.map(w.shape[0])(w.T, parameters(eps, 0.0))).T
        return u * self.problem.torque_max
