"""IPOPT multipliers carried from one mesh (or scheme) to another, for warm starts.

A solution on N intervals re-sampled to N' gives IPOPT a primal start only; without
multipliers IPOPT starts its barrier afresh and walks about as far as from a cold start
(table1 hard Hermite-Simpson, 400 -> 1000 intervals: 135 iterations, 43 s, and to another
local optimum). The multipliers have a mesh-free meaning, so they can be carried along:

- a costate row of the defects (``SchemeTable.costate_rows``: multiplier / scale ~ w at
  the row's local time) is the costate, O(1) in h: w is interpolated in t / T and
  multiplied by the new row's scale;
- the other defect rows (the Hermite interpolation row of Hermite-Simpson) scale with h:
  re-sampled with the factor h' / h between meshes of the same scheme, set to 0 across
  schemes;
- a multiplier at a point (algebraic equations, path constraints, bounds on controls and
  states) is h times the point's quadrature weight times a density: the density is
  interpolated and multiplied by the new point's h' weight. Measured between table1 hard
  Hermite-Simpson solutions at N = 100 and 200 on the same local optimum: defect row 0
  ratio 1.00002, row 1 2.00004 (h ratio 2), node multipliers as the weight rule says;
- the multipliers of the fixed end states are w(0) and -w(T): copied.

Only the formulation and the point sizes must match (the same states, controls,
algebraic variables and constraint rows per point); the point functions may differ in a
constant (the obstacle height of ``continuation.obstacle_height_walk``), and on the same
mesh the transfer is a copy. The multipliers are a start, not a claim: IPOPT's warm start
from them is checked by IPOPT's own convergence like any other.
"""

from __future__ import annotations

import numpy as np

from .interpolant import SchemeInterpolant
from .transcription import Layout, Transcription


def source_layout(src: SchemeInterpolant, target: Layout) -> Layout | None:
    """The layout of ``src``'s NLP (point sizes from ``target``), or None when its vectors
    do not fit it (another formulation or model)."""
    t = target
    L = Layout(src.N, src.table.m, t.nx, t.nu, t.nz, src.table.A.shape[0], t.nalg, t.ng)
    extra = 0 if 0 in src.table.control_points else t.nu
    n_g = L.rows * L.nx * L.N + (L.nalg + L.ng) * L.K + extra
    if np.size(src.w) != L.nv * L.K or np.size(src.lam_g) != n_g:
        return None
    if np.size(src.lam_x) != L.nv * L.K:
        return None
    return L


def _columns(s_new, s_old, A: np.ndarray) -> np.ndarray:
    """Each column of A (at times s_old) linearly interpolated at s_new."""
    return np.column_stack([np.interp(s_new, s_old, A[:, i]) for i in range(A.shape[1])]) \
        if A.shape[1] else np.zeros((len(s_new), 0))


def _resample_points(A: np.ndarray, s_old, w_old, s_new, w_new) -> np.ndarray:
    """Point multipliers (K, n): density A / w interpolated in time, times the new weights.
    Points of zero weight carry no density (they are left out as sources and get 0)."""
    keep = w_old > 0
    return _columns(s_new, s_old[keep], A[keep] / w_old[keep, None]) * w_new[:, None]


def transfer(src: SchemeInterpolant, tr: Transcription) -> tuple[np.ndarray, np.ndarray] | None:
    """(lam_x, lam_g) for ``tr`` from the multipliers of ``src`` (solved on another mesh
    or scheme of the same formulation and model), or None when they cannot be mapped."""
    L = tr.layout
    S = source_layout(src, L)
    if S is None:
        return None
    t_old, t_new = src.table, tr.table
    lam_g = np.asarray(src.lam_g, dtype=float).ravel()
    lam_x = np.asarray(src.lam_x, dtype=float).ravel()
    # times t / T and quadrature weights in units of T (h = T / N) of both meshes' points
    s_old, s_new = t_old.point_times(S.N) / S.N, t_new.point_times(L.N) / L.N
    w_old, w_new = t_old.point_weights(S.N) / S.N, t_new.point_weights(L.N) / L.N

    rows_old = S.defect_multipliers(lam_g)
    ts, ws = [], []
    for r, at, scale in t_old.costate_rows:
        ts.append((np.arange(S.N) + at) / S.N)
        ws.append(rows_old[r] / scale)
    ts, ws = np.concatenate(ts), np.vstack(ws)
    order = np.argsort(ts, kind="stable")
    ts, ws = ts[order], ws[order]

    costate_new = {r: (at, scale) for r, at, scale in t_new.costate_rows}
    same_scheme = t_old.name == t_new.name and S.rows == L.rows
    out = []
    for r in range(L.rows):
        if r in costate_new:
            at, scale = costate_new[r]
            rows = _columns((np.arange(L.N) + at) / L.N, ts, ws) * scale
        elif same_scheme:
            mid_old = (np.arange(S.N) + 0.5) / S.N
            mid_new = (np.arange(L.N) + 0.5) / L.N
            rows = _columns(mid_new, mid_old, rows_old[r]) * (S.N / L.N)
        else:
            rows = np.zeros((L.N, L.nx))
        out.append(rows.ravel())
    nd = S.rows * S.nx * S.N
    alg = lam_g[nd : nd + S.nalg * S.K].reshape(S.K, S.nalg)
    out.append(_resample_points(alg, s_old, w_old, s_new, w_new).ravel())
    out.append(_resample_points(S.path_multipliers(lam_g), s_old, w_old, s_new,
                                w_new).ravel())
    if 0 not in t_new.control_points:
        out.append(np.zeros(L.nu))
    X, U, Z = S.unpack(lam_x)
    interior = X.copy()
    interior[0] = interior[-1] = 0.0
    X_new = _resample_points(interior, s_old, w_old, s_new, w_new)
    X_new[0], X_new[-1] = X[0], X[-1]
    lam_x_new = L.pack(X_new, _resample_points(U, s_old, w_old, s_new, w_new),
                       _resample_points(Z, s_old, w_old, s_new, w_new))
    lam_g_new = np.concatenate(out)
    if lam_g_new.size != tr.lbg.size or not (np.all(np.isfinite(lam_g_new))
                                             and np.all(np.isfinite(lam_x_new))):
        return None
    return lam_x_new, lam_g_new
