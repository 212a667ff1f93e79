"""Direct transcription of a generic optimal control problem on a uniform mesh.

The problem is given per point, in reduced time tau, by one ``PointModel`` function

    fun(x, u, z) -> (f, alg, L, g):   dx/dtau = f,  alg = 0,  running cost L,  g in [g_lb, g_ub]

with z algebraic variables (e.g. velocities defined implicitly by M(q) v = p). The scheme
table (``schemes.py``) says where the points of an interval are and how the defects read.
The NLP is built once (per-point functions mapped over all points) and reused: the end
states, bounds and the horizon tau_f are inputs of each solve, not part of the structure.

Decision vector layout (K = N m + 1 points, point k m + j is local point j of interval k),
point by point so that the Lagrangian Hessian is block diagonal:

    w = [ x_0 u_0 z_0 | x_1 u_1 z_1 | ... ]   (nv = nx + nu + nz per point),

``Layout.unpack`` inverts it. Constraint vector layout:

    g = [ defect row 0 (nx N) | ... | defect row rows-1 | alg (nalg K) | path (ng K) | c0 ]

with c0 the control extrapolation at tau = 0 when the scheme has no control there (LGR).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import assembly, diskcache, pointfuns
from .schemes import SchemeTable, lagrange_matrix


@dataclass(frozen=True)
class PointModel:
    """Per-point functions of an OCP in the solver's coordinates and reduced time."""

    fun: ca.Function
    """(x, u, z) -> (f (nx), alg (nalg), L (1), g (ng))."""
    u_lb: np.ndarray
    """(nu,) lower bounds of the controls."""
    u_ub: np.ndarray
    """(nu,) upper bounds of the controls."""
    g_lb: np.ndarray
    """(ng,) lower bounds of the path constraints."""
    g_ub: np.ndarray
    """(ng,) upper bounds of the path constraints."""

    @property
    def sizes(self) -> tuple[int, int, int, int, int]:
        """(nx, nu, nz, nalg, ng)."""
        f = self.fun
        return f.size1_in(0), f.size1_in(1), f.size1_in(2), f.size1_out(1), f.size1_out(3)


@dataclass(frozen=True)
class Layout:
    """Where things are in the decision and constraint vectors."""

    N: int
    """Mesh intervals."""
    m: int
    """Points per interval (not counting the shared end point)."""
    nx: int
    """States per point."""
    nu: int
    """Controls per point."""
    nz: int
    """Algebraic variables per point."""
    rows: int
    """Defect rows per interval."""
    nalg: int
    """Algebraic equations per point."""
    ng: int
    """Path constraints per point."""

    @property
    def K(self) -> int:
        """Number of points."""
        return self.N * self.m + 1

    @property
    def nv(self) -> int:
        """Decision variables per point."""
        return self.nx + self.nu + self.nz

    def unpack(self, w) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Decision vector -> X (K, nx), U (K, nu), Z (K, nz)."""
        P = np.asarray(w, dtype=float).reshape(self.K, self.nv)
        a, b = self.nx, self.nx + self.nu
        return P[:, :a].copy(), P[:, a:b].copy(), P[:, b:].copy()

    def pack(self, X, U, Z) -> np.ndarray:
        """Inverse of ``unpack``."""
        K = self.K
        return np.hstack([np.reshape(X, (K, self.nx)), np.reshape(U, (K, self.nu)),
                          np.reshape(Z, (K, self.nz))]).ravel()

    def defect_multipliers(self, lam_g) -> list[np.ndarray]:
        """Per defect row, the (N, nx) multipliers."""
        lam_g = np.asarray(lam_g, dtype=float).ravel()
        size = self.nx * self.N
        return [lam_g[r * size : (r + 1) * size].reshape(self.N, self.nx) for r in range(self.rows)]

    def path_multipliers(self, lam_g) -> np.ndarray:
        """(K, ng) multipliers of the path constraints."""
        lam_g = np.asarray(lam_g, dtype=float).ravel()
        start = self.rows * self.nx * self.N + self.nalg * self.K
        return lam_g[start : start + self.ng * self.K].reshape(self.K, self.ng)


@dataclass
class IpoptOutcome:
    """Raw output of one IPOPT call."""

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    objective: float
    stats: dict
    solve_s: float


class Transcription:
    """The NLP of a ``PointModel`` on N intervals of a scheme, with its IPOPT solvers.

    derivatives='blocks' (default): IPOPT's gradient, constraint Jacobian and Lagrangian
    Hessian are assembled from the mapped per-point functions of ``pointfuns.py`` (exact,
    block sparse, nothing derived on the whole NLP); ``compile`` uses their compiled C.
    derivatives='casadi': nlpsol derives them from the mapped graph (expanded to SX when
    ``expand``), the reference implementation (slower to build and to evaluate).
    """

    def __init__(self, model: PointModel, table: SchemeTable, N: int, ipopt: dict,
                 expand: bool = True, cache_key=None, derivatives: str = "blocks",
                 compile: bool = True):
        t0 = time.perf_counter()
        self.model, self.table = model, table
        nx, nu, nz, nalg, ng = model.sizes
        m = table.m
        self.layout = L = Layout(N, m, nx, nu, nz, table.A.shape[0], nalg, ng)
        K, nv = L.K, L.nv
        w = ca.MX.sym("w", nv * K)
        tau_f = ca.MX.sym("tau_f")
        V = ca.reshape(w, nv, K)
        X, U, Z = V[:nx, :], V[nx : nx + nu, :], V[nx + nu :, :]
        self.points = None
        if derivatives == "blocks":
            self.points = pointfuns.point_functions(model.fun, compile)
            fun = self.points.fun
        elif derivatives == "casadi":
            fun = model.fun
        else:
            raise ValueError(f"unknown derivatives {derivatives!r}")
        F, ALG, Lc, G = fun.map(K, "serial")(X, U, Z)
        h = tau_f / N

        def cols(M, j):
            return M[:, j : j + m * (N - 1) + 1 : m]

        defects = []
        for r in range(L.rows):
            d = 0
            for j in range(m + 1):
                if table.A[r, j] != 0.0:
                    d = d + table.A[r, j] * cols(X, j)
                if table.B[r, j] != 0.0:
                    d = d - h * table.B[r, j] * cols(F, j)
            defects.append(ca.vec(d))
        qw = table.point_weights(N)
        self._qw = qw
        J = h * ca.mtimes(Lc, ca.DM(qw))
        g = [*defects, ca.vec(ALG), ca.vec(G)]
        lbg = [np.zeros(L.rows * nx * N), np.zeros(nalg * K), np.tile(model.g_lb, K),
               ]
        ubg = [np.zeros(L.rows * nx * N), np.zeros(nalg * K), np.tile(model.g_ub, K)]
        self._c0 = None
        if 0 not in table.control_points:
            cp = list(table.control_points)
            ell = lagrange_matrix(table.c[cp], 0.0).ravel()
            self._c0 = (cp, ell)
            g.append(U[:, 0] - sum(ell[i] * U[:, cp[i]] for i in range(len(cp))))
            lbg.append(np.zeros(nu))
            ubg.append(np.zeros(nu))
        self.lbg = np.concatenate(lbg)
        self.ubg = np.concatenate(ubg)
        g = ca.vertcat(*g)
        nlp = {"x": w, "p": tau_f, "f": J, "g": g}
        self._nlp = nlp
        self._expand = expand and derivatives == "casadi"
        self._derivative_opts = {}
        if self.points is not None:
            self._derivative_opts = self._block_derivatives(w, tau_f, X, U, Z, J, g)
        self._ipopt = dict(ipopt)
        self._solvers: dict[bool, ca.Function] = {}
        self._cache_key = cache_key if derivatives == "casadi" else None
        self.points_local = table.c
        self._solver(False)
        self.built_at = time.perf_counter()
        self.build_s = self.built_at - t0

    def _block_derivatives(self, w, tau_f, X, U, Z, J, g) -> dict:
        """nlpsol options grad_f, jac_g, hess_lag assembled from the mapped point
        functions (see ``assembly.py``)."""
        L, pf = self.layout, self.points
        K, nv, N = L.K, L.nv, L.N
        h = tau_f / N
        Jf, Jalg, Jg = pf.jac.map(K, "serial")(X, U, Z)
        gL = pf.grad.map(K, "serial")(X, U, Z)
        grad = h * ca.DM(np.repeat(self._qw, nv)) * ca.vec(ca.densify(gL))
        src = ca.vertcat(*(ca.sparsity_cast(M, ca.Sparsity.dense(M.nnz(), 1))
                           for M in (Jf, Jalg, Jg)), ca.DM.ones(1))
        A1, Ah, sp_jac = assembly.jacobian_maps(
            L, self.table, [pf.jac.sparsity_out(i) for i in range(3)], self._c0)
        jac_nz = ca.mtimes(A1, src) + h * ca.mtimes(Ah, src)
        jac = ca.MX(sp_jac, jac_nz) if sp_jac.nnz() else ca.MX(sp_jac)
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", g.shape[0])
        nd = L.rows * L.nx * N
        Mmu = assembly.force_weights(L, self.table)
        MU = ca.reshape(-h * ca.mtimes(Mmu, lam_g[:nd]), L.nx, K)
        LA = ca.reshape(lam_g[nd : nd + L.nalg * K], L.nalg, K)
        LG = ca.reshape(lam_g[nd + L.nalg * K : nd + (L.nalg + L.ng) * K], L.ng, K)
        SL = lam_f * h * ca.DM(self._qw).T
        Hb = pf.hess.map(K, "serial")(X, U, Z, SL, MU, LA, LG)
        sp_h = assembly.block_diagonal(pf.hess.sparsity_out(0), K)
        H = ca.sparsity_cast(Hb, sp_h) if sp_h.nnz() else ca.MX(sp_h)
        names = (["x", "p"], ["x", "p", "lam_f", "lam_g"])
        return {
            "grad_f": ca.Function("grad_f", [w, tau_f], [J, grad], names[0],
                                  ["f", "grad_f_x"]),
            "jac_g": ca.Function("jac_g", [w, tau_f], [g, jac], names[0], ["g", "jac_g_x"]),
            "hess_lag": ca.Function("hess_lag", [w, tau_f, lam_f, lam_g], [H], names[1],
                                    ["triu_hess_gamma_x_x"]),
        }

    def _solver(self, warm: bool) -> ca.Function:
        if warm not in self._solvers and self._cache_key is not None:
            loaded = diskcache.load((self._cache_key, warm))
            if loaded is not None:
                self._solvers[warm] = loaded
        if warm not in self._solvers:
            opts = dict(self._ipopt)
            if warm:
                opts.update({
                    "warm_start_init_point": "yes",
                    "warm_start_bound_push": 1e-9,
                    "warm_start_bound_frac": 1e-9,
                    "warm_start_slack_bound_push": 1e-9,
                    "warm_start_slack_bound_frac": 1e-9,
                    "warm_start_mult_bound_push": 1e-9,
                    "mu_init": 1e-6,
                })
            self._solvers[warm] = ca.nlpsol(
                "collocation", "ipopt", self._nlp,
                {"ipopt": opts, "expand": self._expand, "error_on_fail": False,
                 "print_time": False, **self._derivative_opts,
                 **({"calc_lam_p": False} if self.points is not None else {})},
            )
            if self._cache_key is not None:
                diskcache.save((self._cache_key, warm), self._solvers[warm])
        return self._solvers[warm]

    def times(self, tau_f: float) -> np.ndarray:
        """(K,) reduced times of the points."""
        t = self.table.point_times(self.layout.N) * (tau_f / self.layout.N)
        t[-1] = tau_f
        return t

    def bounds(self, x_start, x_end, x_lb=None, x_ub=None) -> tuple[np.ndarray, np.ndarray]:
        """lbx, ubx: exact end states, control box, optional state bounds."""
        L, mdl = self.layout, self.model
        K = L.K
        xl = np.full((K, L.nx), -np.inf) if x_lb is None else np.tile(x_lb, (K, 1))
        xu = np.full((K, L.nx), np.inf) if x_ub is None else np.tile(x_ub, (K, 1))
        xl[0] = xu[0] = x_start
        xl[-1] = xu[-1] = x_end
        ul, uu = np.tile(mdl.u_lb, (K, 1)), np.tile(mdl.u_ub, (K, 1))
        zl, zu = np.full((K, L.nz), -np.inf), np.full((K, L.nz), np.inf)
        return L.pack(xl, ul, zl), L.pack(xu, uu, zu)

    def path_bounds(self, g_lb=None, g_ub=None) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg with the path constraint bounds (ng,) replaced at every point (e.g. a
        relaxed contact bound of a homotopy); None keeps the model's."""
        L = self.layout
        lbg, ubg = self.lbg.copy(), self.ubg.copy()
        start = L.rows * L.nx * L.N + L.nalg * L.K
        sl = slice(start, start + L.ng * L.K)
        if g_lb is not None:
            lbg[sl] = np.tile(g_lb, L.K)
        if g_ub is not None:
            ubg[sl] = np.tile(g_ub, L.K)
        return lbg, ubg

    def solve(self, tau_f: float, lbx, ubx, w0, lam_x0=None, lam_g0=None, lbg=None, ubg=None
              ) -> IpoptOutcome:
        """One IPOPT call; a warm start (multipliers given) uses the warm solver. lbg, ubg
        default to the model's bounds (see ``path_bounds``)."""
        warm = lam_x0 is not None and lam_g0 is not None
        solver = self._solver(warm)
        args = {"x0": w0, "p": tau_f, "lbx": lbx, "ubx": ubx,
                "lbg": self.lbg if lbg is None else lbg, "ubg": self.ubg if ubg is None else ubg}
        if warm:
            args.update(lam_x0=lam_x0, lam_g0=lam_g0)
        t0 = time.perf_counter()
        sol = solver(**args)
        solve_s = time.perf_counter() - t0
        stats = dict(solver.stats())
        if not stats.get("iterations", {}).get("obj"):
            # IPOPT stopped before its first iterate (e.g. Invalid_Option): no per-iteration
            # record, and CasADi's iter_count is then uninitialised memory
            stats["iter_count"] = 0
        return IpoptOutcome(
            w=np.array(sol["x"]).ravel(),
            lam_x=np.array(sol["lam_x"]).ravel(),
            lam_g=np.array(sol["lam_g"]).ravel(),
            objective=float(sol["f"]),
            stats=stats,
            solve_s=solve_s,
        )

    def costate(self, tau_f: float, lam_x, lam_g) -> tuple[np.ndarray, np.ndarray]:
        """Maximum-principle costate estimates from the multipliers.

        Returns:
            (tau (M,), w (M, nx)): w(0) = lam_x of x(0), w(tau_f) = -lam_x of x(tau_f), and
            between them each defect row's multiplier / scale at the row's local time.
        """
        L = self.layout
        h = tau_f / L.N
        X_lam, _, _ = L.unpack(lam_x)
        rows = L.defect_multipliers(lam_g)
        ts, ws = [0.0], [X_lam[0]]
        for r, at, scale in self.table.costate_rows:
            for k in range(L.N):
                if k == L.N - 1 and at == 1.0:
                    continue
                ts.append((k + at) * h)
                ws.append(rows[r][k] / scale)
        ts.append(tau_f)
        ws.append(-X_lam[-1])
        order = np.argsort(ts, kind="stable")
        return np.asarray(ts)[order], np.asarray(ws)[order]
