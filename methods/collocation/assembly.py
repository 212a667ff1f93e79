"""Sparse assembly of the NLP derivatives from per-point blocks (constant index maps).

With the point-by-point decision layout of ``transcription.py`` and the defects

    d_{r,k} = sum_j A[r, j] x_{km+j} - h sum_j B[r, j] f(v_{km+j}),

every nonzero of the constraint Jacobian is a constant plus h times one nonzero of a
point's df/dv, or one nonzero of a point's dalg/dv or dg/dv. So the Jacobian's nonzeros are

    nz = A1 s + h Ah s,    s = [nz(Jf_0..Jf_{K-1}); nz(Jalg_0..); nz(Jg_0..); 1],

with A1, Ah constant sparse matrices built here once per layout. The Lagrangian Hessian is
block diagonal with point p's block the Hessian of

    sigma h qw_p L_p + mu_p' f_p + la_p' alg_p + lg_p' g_p,   mu_p = -h sum B[r, j] lam_{r,k}

over the (r, k, j) with km + j = p (``force_weights``).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import scipy.sparse as sps


def _dm(M: sps.spmatrix) -> ca.DM:
    M = sps.csc_matrix(M)
    M.sum_duplicates()
    M.eliminate_zeros()
    M.sort_indices()
    sp = ca.Sparsity(M.shape[0], M.shape[1], M.indptr.tolist(), M.indices.tolist())
    return ca.DM(sp, M.data)


def _triplet(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    r, c = sp.get_triplet()
    return np.asarray(r, dtype=np.int64), np.asarray(c, dtype=np.int64)


def block_diagonal(block: ca.Sparsity, K: int) -> ca.Sparsity:
    """K copies of ``block`` on the diagonal (nonzeros in the order of the horizontal
    concatenation of the blocks, i.e. the order of a mapped function's output)."""
    r, c = _triplet(block)
    n1, n2 = block.shape
    p = np.arange(K)[:, None]
    rows, cols = (p * n1 + r).ravel(), (p * n2 + c).ravel()
    colind = np.searchsorted(cols, np.arange(n2 * K + 1))
    return ca.Sparsity(n1 * K, n2 * K, colind.tolist(), rows.tolist())


def jacobian_maps(L, table, sps_point, c0) -> tuple[ca.DM, ca.DM, ca.Sparsity]:
    """(A1, Ah, sparsity of the constraint Jacobian) for the layout ``L``.

    Args:
        L: the ``Layout``.
        table: the ``SchemeTable`` (A, B).
        sps_point: sparsities of a point's (df/dv, dalg/dv, dg/dv).
        c0: None, or (control points, Lagrange weights) of the LGR control row at tau = 0.
    """
    N, m, K, nv, nx, nu = L.N, L.m, L.K, L.nv, L.nx, L.nu
    (rf, cf), (ra, ca_), (rg, cg) = (_triplet(s) for s in sps_point)
    nnz = [len(rf), len(ra), len(rg)]
    off_a, off_g = K * nnz[0], K * (nnz[0] + nnz[1])
    one = K * sum(nnz)
    rows, cols, srcs, v1, vh = [], [], [], [], []

    def add(r, c, s, a1, ah):
        r, c, s = (np.asarray(x, dtype=np.int64).ravel() for x in (r, c, s))
        rows.append(r)
        cols.append(c)
        srcs.append(s)
        v1.append(np.full(r.size, a1, dtype=float))
        vh.append(np.full(r.size, ah, dtype=float))

    k = np.arange(N)[:, None]
    eye = np.arange(nx)[None, :]
    for r in range(L.rows):
        base = r * nx * N
        for j in range(m + 1):
            p = k * m + j
            if table.B[r, j] != 0.0:
                add(base + k * nx + rf, p * nv + cf, p * nnz[0] + np.arange(nnz[0]),
                    0.0, -table.B[r, j])
            if table.A[r, j] != 0.0:
                add(base + k * nx + eye, p * nv + eye, np.full((N, nx), one),
                    table.A[r, j], 0.0)
    base = L.rows * nx * N
    p = np.arange(K)[:, None]
    add(base + p * L.nalg + ra, p * nv + ca_, off_a + p * nnz[1] + np.arange(nnz[1]), 1.0, 0.0)
    base += L.nalg * K
    add(base + p * L.ng + rg, p * nv + cg, off_g + p * nnz[2] + np.arange(nnz[2]), 1.0, 0.0)
    base += L.ng * K
    nrow = base
    if c0 is not None:
        cp, ell = c0
        i = np.arange(nu)
        add(base + i, nx + i, np.full(nu, one), 1.0, 0.0)
        for q, e in zip(cp, ell, strict=True):
            add(base + i, q * nv + nx + i, np.full(nu, one), -e, 0.0)
        nrow += nu
    rows, cols, srcs = (np.concatenate(x) for x in (rows, cols, srcs))
    v1, vh = np.concatenate(v1), np.concatenate(vh)
    ncol = nv * K
    uniq, inv = np.unique(cols * nrow + rows, return_inverse=True)
    ur, uc = uniq % nrow, uniq // nrow
    colind = np.searchsorted(uc, np.arange(ncol + 1))
    sp = ca.Sparsity(nrow, ncol, colind.tolist(), ur.tolist())
    shape = (uniq.size, one + 1)
    A1 = _dm(sps.coo_matrix((v1, (inv, srcs)), shape=shape))
    Ah = _dm(sps.coo_matrix((vh, (inv, srcs)), shape=shape))
    return A1, Ah, sp


def force_weights(L, table) -> ca.DM:
    """(nx K, rows nx N) matrix M with mu = -h M lam_defects (vec of mu point by point)."""
    N, m, nx = L.N, L.m, L.nx
    k = np.arange(N)[:, None]
    i = np.arange(nx)[None, :]
    rows, cols, vals = [], [], []
    for r in range(L.rows):
        for j in range(m + 1):
            if table.B[r, j] != 0.0:
                rows.append(((k * m + j) * nx + i).ravel())
                cols.append((r * nx * N + k * nx + i).ravel())
                vals.append(np.full(N * nx, table.B[r, j]))
    shape = (nx * L.K, L.rows * nx * N)
    if not rows:
        return ca.DM(*shape)
    return _dm(sps.coo_matrix((np.concatenate(vals), (np.concatenate(rows),
                                                      np.concatenate(cols))), shape=shape))
