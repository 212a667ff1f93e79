"""Direct transcription of a generic optimal control problem on a uniform mesh.

The problem is given per point, in reduced time tau, by one ``PointModel`` function

    fun(x, u, z) -> (f, alg, L, g):   dx/dtau = f,  alg = 0,  running cost L,  g in [g_lb, g_ub]

with z algebraic variables (e.g. velocities defined implicitly by M(q) v = p). The scheme
table (``schemes.py``) says where the points of an interval are and how the defects read.
The NLP is built once (per-point functions mapped over all points) and reused: the end
states, bounds and the horizon tau_f are inputs of each solve, not part of the structure.

Decision vector layout (K = N m + 1 points, point k m + j is local point j of interval k):

    w = [ vec(X) (nx K) | vec(U) (nu K) | vec(Z) (nz K) ],   vec = column by column,

so X[:, i] = w[i nx:(i+1) nx]. ``Layout.unpack`` inverts it. Constraint vector layout:

    g = [ defect row 0 (nx N) | ... | defect row rows-1 | alg (nalg K) | path (ng K) | c0 ]

with c0 the control extrapolation at tau = 0 when the scheme has no control there (LGR).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from . import diskcache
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

    def unpack(self, w) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Decision vector -> X (K, nx), U (K, nu), Z (K, nz)."""
        w = np.asarray(w, dtype=float).ravel()
        K, a, b = self.K, self.nx * self.K, (self.nx + self.nu) * self.K
        return (
            w[:a].reshape(K, self.nx),
            w[a:b].reshape(K, self.nu),
            w[b:].reshape(K, self.nz),
        )

    def pack(self, X, U, Z) -> np.ndarray:
        """Inverse of ``unpack``."""
        return np.concatenate([np.ravel(X), np.ravel(U), np.ravel(Z)])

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
    """The NLP of a ``PointModel`` on N intervals of a scheme, with its IPOPT solvers."""

    def __init__(self, model: PointModel, table: SchemeTable, N: int, ipopt: dict,
                 expand: bool = True, cache_key=None):
        t0 = time.perf_counter()
        self.model, self.table = model, table
        nx, nu, nz, nalg, ng = model.sizes
        m = table.m
        self.layout = L = Layout(N, m, nx, nu, nz, table.A.shape[0], nalg, ng)
        K = L.K
        w = ca.MX.sym("w", (nx + nu + nz) * K)
        tau_f = ca.MX.sym("tau_f")
        X = ca.reshape(w[: nx * K], nx, K)
        U = ca.reshape(w[nx * K : (nx + nu) * K], nu, K)
        Z = ca.reshape(w[(nx + nu) * K :], nz, K)
        F, ALG, Lc, G = model.fun.map(K, "serial")(X, U, Z)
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
        qw = np.zeros(K)
        for k in range(N):
            qw[k * m : k * m + m + 1] += table.weights
        J = h * ca.mtimes(Lc, ca.DM(qw))
        g = [*defects, ca.vec(ALG), ca.vec(G)]
        lbg = [np.zeros(L.rows * nx * N), np.zeros(nalg * K), np.tile(model.g_lb, K),
               ]
        ubg = [np.zeros(L.rows * nx * N), np.zeros(nalg * K), np.tile(model.g_ub, K)]
        if 0 not in table.control_points:
            cp = list(table.control_points)
            ell = lagrange_matrix(table.c[cp], 0.0).ravel()
            g.append(U[:, 0] - sum(ell[i] * U[:, cp[i]] for i in range(len(cp))))
            lbg.append(np.zeros(nu))
            ubg.append(np.zeros(nu))
        self.lbg = np.concatenate(lbg)
        self.ubg = np.concatenate(ubg)
        nlp = {"x": w, "p": tau_f, "f": J, "g": ca.vertcat(*g)}
        self._nlp = nlp
        self._expand = expand
        self._ipopt = dict(ipopt)
        self._solvers: dict[bool, ca.Function] = {}
        self._cache_key = cache_key
        self.points_local = table.c
        self._solver(False)
        self.build_s = time.perf_counter() - t0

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
                 "print_time": False},
            )
            if self._cache_key is not None:
                diskcache.save((self._cache_key, warm), self._solvers[warm])
        return self._solvers[warm]

    def times(self, tau_f: float) -> np.ndarray:
        """(K,) reduced times of the points."""
        N, m = self.layout.N, self.layout.m
        h = tau_f / N
        local = self.table.c[:m]
        t = (np.arange(N)[:, None] + local[None, :]).ravel() * h
        return np.append(t, tau_f)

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
        return IpoptOutcome(
            w=np.array(sol["x"]).ravel(),
            lam_x=np.array(sol["lam_x"]).ravel(),
            lam_g=np.array(sol["lam_g"]).ravel(),
            objective=float(sol["f"]),
            stats=solver.stats(),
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
