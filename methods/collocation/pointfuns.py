"""Per-point derivative functions of a ``PointModel`` (built once, optionally compiled).

Every NLP function of the transcription is a sum over mesh points of one point's functions
(the defects are linear in the point states and in f). So IPOPT's derivatives are assembled
from small SX functions of one point v = (x, u, z) (nv variables):

    fun(x, u, z)                      -> f, alg, L, g                  (the model's own)
    grad(x, u, z)                     -> dL/dv
    jac(x, u, z)                      -> df/dv, dalg/dv, dg/dv
    hess(x, u, z, sL, mu, la, lg)     -> triu d2/dv2 (sL L + mu'f + la'alg + lg'g)

mapped over the points. The point Hessian is derived symbolically on one point only; the
NLP Hessian is then block diagonal (one nv x nv block per point).

With ``compile=True`` fun, grad, jac and hess are written as C by CasADi's code generator
(fun with its reverse derivative ``adj1_point_fun``, which nlpsol needs to build its
``nlp_grad`` and finds in the library by that name),
compiled by gcc (``-O1``) into a shared library kept in ``$GAITBENCH_CACHE/collocation`` or
``~/.cache/gaitbench/collocation`` (never in the source tree), named by a hash of the
functions' serialisation, the CasADi version and the compiler flags; a later process loads
the library instead of compiling. Without a working compiler (or with
``GAITBENCH_CACHE=off``) the interpreted SX functions are used and ``compiled`` is False.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from .diskcache import cache_dir

CFLAGS = ("-O1", "-fPIC", "-shared")
"""gcc flags of the compiled point functions (-O1: a fraction of -O2's compile time for
nearly the same speed on these straight-line functions)."""
COMPILER = os.environ.get("CC", "gcc")
"""Compiler command (``$CC`` or gcc)."""


@dataclass(frozen=True)
class PointFunctions:
    """The per-point functions of one model (see the module docstring)."""

    fun: ca.Function
    """(x, u, z) -> (f, alg, L, g). Compiled too: interpreted, it took ~75 % of IPOPT's
    function time (it is inside nlp_f, nlp_g, grad_f and jac_g; table1 paper HS N = 100,
    60 ms of a 0.22 s solve, 25 ms compiled)."""
    grad: ca.Function
    """(x, u, z) -> gL = dL/dv (1 x nv)."""
    jac: ca.Function
    """(x, u, z) -> (Jf (nx x nv), Jalg (nalg x nv), Jg (ng x nv))."""
    hess: ca.Function
    """(x, u, z, sL (1), mu (nx), la (nalg), lg (ng)) -> upper triangle of the point
    Lagrangian's Hessian (nv x nv)."""
    compiled: bool
    """True when the functions are compiled C, False when interpreted SX."""
    note: str = ""
    """Why compilation was not used (empty when compiled or not asked)."""


def _symbolic(fun: ca.Function) -> tuple[ca.Function, ...]:
    if not fun.is_a("SXFunction"):
        fun = fun.expand()
    x, u, z = (ca.SX.sym(nm, fun.size1_in(i)) for i, nm in enumerate("xuz"))
    f, alg, L, g = fun(x, u, z)
    v = ca.vertcat(x, u, z)
    grad = ca.Function("point_grad", [x, u, z], [ca.jacobian(L, v)], ["x", "u", "z"], ["gL"])
    jac = ca.Function(
        "point_jac", [x, u, z],
        [ca.jacobian(f, v), ca.jacobian(alg, v), ca.jacobian(g, v)],
        ["x", "u", "z"], ["Jf", "Jalg", "Jg"],
    )
    sL = ca.SX.sym("sL")
    mu = ca.SX.sym("mu", f.shape[0])
    la = ca.SX.sym("la", alg.shape[0])
    lg = ca.SX.sym("lg", g.shape[0])
    lag = sL * L + ca.dot(mu, f) + ca.dot(la, alg) + ca.dot(lg, g)
    H = ca.triu(ca.hessian(lag, v)[0])
    hess = ca.Function(
        "point_hess", [x, u, z, sL, mu, la, lg], [H],
        ["x", "u", "z", "sL", "mu", "la", "lg"], ["H"],
    )
    fun = ca.Function("point_fun", [x, u, z], [f, alg, L, g], ["x", "u", "z"],
                      ["f", "alg", "L", "g"])
    return fun, grad, jac, hess


def _library(funs: tuple[ca.Function, ...]) -> tuple[Path | None, str]:
    """The compiled shared library of ``funs`` (cached on disk), or (None, why not)."""
    d = cache_dir()
    if d is None:
        return None, "disk cache disabled (GAITBENCH_CACHE=off)"
    if shutil.which(COMPILER) is None:
        return None, f"no compiler {COMPILER!r}"
    h = hashlib.sha256((ca.__version__ + COMPILER + " ".join(CFLAGS)).encode())
    for f in funs:
        h.update(f.serialize().encode())
    so = d / f"points_{h.hexdigest()[:24]}.so"
    if so.exists():
        return so, ""
    try:
        d.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=d) as tmp:
            cg = ca.CodeGenerator("points.c", {"with_header": False})
            for f in funs:
                cg.add(f)
            cg.generate(tmp + os.sep)
            out = Path(tmp) / "points.so"
            subprocess.run([COMPILER, *CFLAGS, str(Path(tmp) / "points.c"), "-o", str(out),
                            "-lm"], check=True, capture_output=True, timeout=600)
            os.replace(out, so)
    except (OSError, subprocess.SubprocessError, RuntimeError) as e:
        return None, f"compilation failed: {type(e).__name__}: {str(e)[:200]}"
    return so, ""


_CACHE: dict[str, PointFunctions] = {}


def point_functions(fun: ca.Function, compile: bool = True) -> PointFunctions:
    """The per-point functions of ``fun`` (cached per process by its serialisation)."""
    key = f"{compile}:{fun.serialize()}"
    if key in _CACHE:
        return _CACHE[key]
    sym = _symbolic(fun)
    pf = PointFunctions(*sym, compiled=False)
    if compile:
        so, why = _library((*sym, sym[0].reverse(1)))
        if so is not None:
            try:
                ext = tuple(ca.external(f.name(), str(so)) for f in sym)
                pf = PointFunctions(*ext, compiled=True)
            except RuntimeError as e:
                why = f"loading {so} failed: {str(e)[:200]}"
        if not pf.compiled:
            pf = PointFunctions(*sym, compiled=False, note=why)
    _CACHE[key] = pf
    return pf
