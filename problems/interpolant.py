"""Torque interpolants described without their method: how a ``Solution``'s torques between
its nodes follow from its node torques ``Solution.Q`` (and times ``Solution.t``) alone.

A method that joins its node torques by one of these rules gives the rule as
``Solution.torque_rule``, and its ``Solution.torque`` is ``rule.bind(t, Q)``: the same
arithmetic on the same numbers, so anyone holding the nodes and the rule (a log's
/solver/nodes and its ``interpolant`` record) rebuilds the torque at any time bit for bit.
A method whose torque is its own closure with no rule here gives ``torque_rule`` None.

- ``CostateLaw``: the maximum principle's control law (eq. 39) along a cubic Hermite
  spline of the costates and their rates (eq. 37) at the nodes (PMP). The rule holds
  those arrays itself. PMP's torque is this rule; it gives what PMP's CasADi control law
  of the spline gave before, to the last bit (3001 times on each of the five paper
  scenarios PMP solves, 2026-12-25).

- ``PiecewiseLagrange``: a uniform mesh of N intervals; on each, the Lagrange polynomial
  through the node torques at fixed local times (collocation: Hermite-Simpson's
  quadratics, trapezoidal's straight lines, LGR's polynomials through the Radau points).
- ``PiecewiseLinear``: straight lines between consecutive nodes by ``numpy.interp``, held
  beyond the first and last (SCP, ``linear_solution``). It is the degree-1 case of the
  first on the nodes' own, possibly uneven, mesh, but kept apart: ``numpy.interp``
  computes ``slope * (t - t_k) + Q_k`` and the Lagrange form ``(1 - s) Q_k + s Q_k+1``,
  which differ in the last bits, and each rule must give back its method's numbers
  exactly.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .errors import InterpolantError


@functools.lru_cache(maxsize=64)
def _basis_of(nodes: tuple[float, ...]) -> tuple[np.poly1d, ...]:
    """The Lagrange polynomials of ``nodes``, built once per node set: building them took
    ~1.2 ms, and the evaluator calls a torque interpolant thousands of times per run
    (table1 paper HS N = 200: 8801 calls, 10.8 of its 11.9 s)."""
    basis = []
    for j, cj in enumerate(nodes):
        p = np.poly1d([1.0])
        for k, ck in enumerate(nodes):
            if k != j:
                p *= np.poly1d([1.0, -ck]) / (cj - ck)
        basis.append(p)
    return tuple(basis)


def lagrange_basis(nodes) -> tuple[np.poly1d, ...]:
    """The Lagrange basis polynomials of the distinct points ``nodes``, one per node."""
    return _basis_of(tuple(float(c) for c in np.asarray(nodes, dtype=float)))


def lagrange_coefficients(nodes) -> np.ndarray:
    """(len(nodes), len(nodes)) coefficients of the Lagrange basis on ``nodes``, highest
    power first, one row per basis polynomial (zeros in front where one is of lower degree):
    evaluated by Horner's rule, a row gives what the ``np.poly1d`` of ``lagrange_basis``
    gives, bit for bit."""
    basis = lagrange_basis(nodes)
    m = len(basis)
    out = np.zeros((m, m))
    for j, b in enumerate(basis):
        out[j, m - len(b.coeffs):] = b.coeffs
    return out


def _node_table(t, Q, where: str) -> tuple[np.ndarray, np.ndarray]:
    t, Q = np.asarray(t, dtype=float), np.asarray(Q, dtype=float)
    if t.ndim != 1 or Q.ndim != 2 or Q.shape[0] != t.size:
        raise InterpolantError(f"{where}: needs node times (K,) and torques (K, n), got "
                               f"{t.shape} and {Q.shape}")
    return t, Q


class _LagrangeTorque:
    """``PiecewiseLagrange.bind``'s function: a class, not a closure, so that a solution
    holding it pickles (to a worker process and back)."""

    def __init__(self, h: float, last: int, coef: np.ndarray, index: np.ndarray,
                 Q: np.ndarray):
        self.h, self.last, self.coef, self.index, self.Q = h, last, coef, index, Q
        self.m = coef.shape[1]

    def __call__(self, t: float) -> np.ndarray:
        h = self.h
        k = int(np.clip(np.floor(t / h), 0, self.last))
        s = t / h - k
        # the basis at s by Horner's rule, as numpy's polyval evaluates each polynomial
        # (coef: one row per power, highest first; the evaluator calls this ~5000 times a
        # run, and a matrix of poly1d calls took 30 us a call)
        ell = np.zeros(self.m)
        for row in self.coef:
            ell = ell * s + row
        return ell @ self.Q[self.index[k]]


class _LinearTorque:
    """``PiecewiseLinear.bind``'s function (a class, to pickle)."""

    def __init__(self, t: np.ndarray, columns: list[np.ndarray]):
        self.t, self.columns = t, columns

    def __call__(self, t: float) -> np.ndarray:
        return np.array([np.interp(t, self.t, q) for q in self.columns])


@dataclass(frozen=True)
class PiecewiseLagrange:
    """Torques on a uniform mesh of ``intervals`` intervals of [0, ``span``], h = span /
    intervals. At time t: the interval k = floor(t / h), clipped to 0 .. intervals - 1
    (so t outside [0, span] extends the first or last polynomial), its local time
    s = t / h - k, and

        Q(t) = sum_j l_j(s) Q[index[k][j]],

    l_j the Lagrange basis of ``local_nodes`` (``lagrange_coefficients``, evaluated by
    Horner's rule), Q the node torques (K, n). The node index[k][j] lies at time
    (k + local_nodes[j]) h (``node_times``). Between mesh points the torque is smooth; at
    one it takes the next interval's polynomial, which need not meet the last one's (LGR,
    whose polynomials pass through its Radau points in (0, 1] only)."""

    span: float
    """Length of the mesh (s): the last node's time, the swing's duration."""
    intervals: int
    """Number of mesh intervals N (>= 1)."""
    local_nodes: tuple[float, ...]
    """Local times in [0, 1] of the nodes an interval's polynomial passes through, distinct
    (its degree is one less than their number)."""
    index: tuple[tuple[int, ...], ...]
    """Per interval, the row of ``Solution.Q`` (the node, 0-based) at each local node."""

    kind: ClassVar[str] = "piecewise-lagrange"
    """The name of this rule in a log's ``interpolant`` record."""

    def __post_init__(self):
        where = "PiecewiseLagrange"
        if not (isinstance(self.span, float | int) and math.isfinite(self.span)
                and self.span > 0):
            raise InterpolantError(f"{where}.span = {self.span!r}: a finite time > 0 (s)")
        if not isinstance(self.intervals, int) or isinstance(self.intervals, bool) \
                or self.intervals < 1:
            raise InterpolantError(f"{where}.intervals = {self.intervals!r}: an integer >= 1")
        c = np.asarray(self.local_nodes, dtype=float)
        if (c.ndim != 1 or c.size < 1 or not np.all(np.isfinite(c)) or np.any(c < 0)
                or np.any(c > 1) or np.unique(c).size != c.size):
            raise InterpolantError(f"{where}.local_nodes = {self.local_nodes!r}: distinct "
                                   "local times in [0, 1]")
        if (len(self.index) != self.intervals
                or any(len(row) != c.size for row in self.index)
                or any(not isinstance(i, int) or isinstance(i, bool) or i < 0
                       for row in self.index for i in row)):
            raise InterpolantError(f"{where}.index: {self.intervals} rows of {c.size} node "
                                   "numbers >= 0, one row per interval")

    @property
    def h(self) -> float:
        """The interval length span / intervals (s)."""
        return self.span / self.intervals

    def node_times(self) -> np.ndarray:
        """(intervals, len(local_nodes)) the time (k + local_nodes[j]) h (s) at which the
        polynomial of interval k takes the node torque Q[index[k][j]]."""
        k = np.arange(self.intervals)[:, None]
        return (k + np.asarray(self.local_nodes, dtype=float)[None, :]) * self.h

    def bind(self, t, Q) -> Callable[[float], np.ndarray]:
        """The torque function t -> (n,) (N m) of node times ``t`` (K,) and torques ``Q``
        (K, n) (the times are not read: the mesh is the rule's own).

        Raises:
            InterpolantError: the nodes do not fit the rule (shapes, an index past K).
        """
        t, Q = _node_table(t, Q, "PiecewiseLagrange.bind")
        index = np.array(self.index, dtype=np.intp)
        if int(index.max()) >= Q.shape[0]:
            raise InterpolantError(f"PiecewiseLagrange.bind: the rule reads node "
                                   f"{int(index.max())}, the solution has {Q.shape[0]}")
        return _LagrangeTorque(self.h, self.intervals - 1,
                               lagrange_coefficients(self.local_nodes).T, index, Q)

    def record(self) -> dict[str, Any]:
        """The rule as plain JSON values (a log's ``interpolant`` record)."""
        return {"kind": self.kind, "span": float(self.span), "intervals": self.intervals,
                "local_nodes": [float(c) for c in self.local_nodes],
                "index": [list(row) for row in self.index], "definition": _DEFINITIONS[0]}


@dataclass(frozen=True)
class PiecewiseLinear:
    """Torques joined by straight lines between consecutive nodes, held constant beyond
    the first and the last: ``numpy.interp`` of each joint's node torques at the node times,
    exactly as it computes it."""

    kind: ClassVar[str] = "linear"
    """The name of this rule in a log's ``interpolant`` record."""

    def bind(self, t, Q) -> Callable[[float], np.ndarray]:
        """The torque function t -> (n,) (N m) of node times ``t`` (K,), increasing, and
        torques ``Q`` (K, n).

        Raises:
            InterpolantError: the shapes do not fit.
        """
        t, Q = _node_table(t, Q, "PiecewiseLinear.bind")
        return _LinearTorque(t, [np.ascontiguousarray(q) for q in Q.T])

    def record(self) -> dict[str, Any]:
        """The rule as plain JSON values (a log's ``interpolant`` record)."""
        return {"kind": self.kind, "definition": _DEFINITIONS[1]}


TINY = 1.0e-200
"""Added under the square roots of the saturation (as the PMP method's law adds it), so
that its derivative exists at eps = 0."""


class _CostateTorque:
    """``CostateLaw.bind``'s function (a class, to pickle)."""

    def __init__(self, law: CostateLaw):
        from scipy.interpolate import CubicHermiteSpline

        w, dw = np.asarray(law.w, dtype=float), np.asarray(law.dw, dtype=float)
        self.n = w.shape[1] // 2
        self.t_end = float(law.t[-1])
        self.spline = CubicHermiteSpline(np.asarray(law.t, dtype=float), w, dw, axis=0)
        self.scale = np.asarray(law.scale, dtype=float)
        self.torque_max = np.asarray(law.torque_max, dtype=float)
        self.eps2 = float(law.eps) ** 2

    def __call__(self, t: float) -> np.ndarray:
        w = self.spline(np.clip(t, 0.0, self.t_end))
        x = w[self.n:] / self.scale
        u = 0.5 * (np.sqrt((x + 1) ** 2 + self.eps2 + TINY)
                   - np.sqrt((x - 1) ** 2 + self.eps2 + TINY))
        return u * self.torque_max


@dataclass(frozen=True)
class CostateLaw:
    """Torques of the maximum principle's control law (paper eq. 39) along costates joined
    by a cubic Hermite spline: at time t (clipped to [0, t_end]), w(t) the spline through
    the node costates ``w`` with the node rates ``dw`` (the costate equation (37) there),
    x_i = w_{n+i}(t) / scale_i, and

        Q_i(t) = torque_max_i Sat_eps(x_i),
        Sat_eps(x) = (sqrt((x + 1)^2 + eps^2 + TINY) - sqrt((x - 1)^2 + eps^2 + TINY)) / 2,

    the maximiser of the Pontryagin function over |Q_i| <= torque_max_i (exact saturation at
    eps = 0, up to TINY). The costates are the PMP method's scaled ones (``Costate.w``);
    scale_i = xi_i nu_i of eqs. (31) and (13). The node torques are not read: they are the
    law at the nodes."""

    t: tuple[float, ...]
    """Node times (s), increasing: the solution's."""
    w: tuple[tuple[float, ...], ...]
    """(K, 2n) scaled costates at the nodes."""
    dw: tuple[tuple[float, ...], ...]
    """(K, 2n) their time derivatives (per second) at the nodes."""
    scale: tuple[float, ...]
    """(n,) xi_i nu_i."""
    torque_max: tuple[float, ...]
    """(n,) Q_max,i (N m)."""
    eps: float = 0.0
    """Smoothing of Sat (0: the exact law)."""

    kind: ClassVar[str] = "costate-law"
    """The name of this rule in a log's ``interpolant`` record."""

    def __post_init__(self):
        where = "CostateLaw"
        t = np.asarray(self.t, dtype=float)
        w, dw = np.asarray(self.w, dtype=float), np.asarray(self.dw, dtype=float)
        n = len(self.scale)
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
            raise InterpolantError(f"{where}.t: increasing finite times, at least 2")
        if w.shape != (t.size, 2 * n) or dw.shape != w.shape:
            raise InterpolantError(f"{where}.w, .dw: ({t.size}, {2 * n}) arrays, got "
                                   f"{w.shape} and {dw.shape}")
        if len(self.torque_max) != n or not all(
                math.isfinite(v) and v > 0 for v in (*self.scale, *self.torque_max)):
            raise InterpolantError(f"{where}.scale, .torque_max: {n} finite numbers > 0 each")
        if not (math.isfinite(self.eps) and self.eps >= 0):
            raise InterpolantError(f"{where}.eps = {self.eps!r}: a finite number >= 0")

    @classmethod
    def of(cls, t, w, dw, scale, torque_max, eps: float = 0.0) -> CostateLaw:
        """The law of arrays (numpy or lists)."""
        def rows(a):
            return tuple(tuple(float(v) for v in r) for r in np.asarray(a, dtype=float))

        return cls(tuple(float(v) for v in np.asarray(t, dtype=float)), rows(w), rows(dw),
                   tuple(float(v) for v in np.ravel(scale)),
                   tuple(float(v) for v in np.ravel(torque_max)), float(eps))

    def bind(self, t, Q) -> Callable[[float], np.ndarray]:
        """The torque function t -> (n,) (N m); ``t`` and ``Q`` (the solution's nodes) are
        checked against the law's nodes but not read (the law has its own).

        Raises:
            InterpolantError: the nodes are not the law's (count or joints).
        """
        t, Q = _node_table(t, Q, "CostateLaw.bind")
        if t.size != len(self.t) or Q.shape[1] != len(self.scale):
            raise InterpolantError(f"CostateLaw.bind: the law has {len(self.t)} nodes of "
                                   f"{len(self.scale)} joints, the solution {t.size} of "
                                   f"{Q.shape[1]}")
        return _CostateTorque(self)

    def record(self) -> dict[str, Any]:
        """The law as plain JSON values (a log's ``interpolant`` record)."""
        return {"kind": self.kind, "t": list(self.t), "w": [list(r) for r in self.w],
                "dw": [list(r) for r in self.dw], "scale": list(self.scale),
                "torque_max": list(self.torque_max), "eps": self.eps,
                "definition": _DEFINITIONS[2]}


TorqueRule = PiecewiseLagrange | PiecewiseLinear | CostateLaw
"""A torque interpolant described without its method."""

_DEFINITIONS = (
    "h = span / intervals; k = min(max(floor(t / h), 0), intervals - 1); s = t / h - k; "
    "Q(t) = sum_j l_j(s) Q[index[k][j]], l_j the Lagrange basis polynomials of local_nodes "
    "(coefficients by gaitbench.problems.interpolant.lagrange_coefficients, evaluated by "
    "Horner's rule); Q the /solver/nodes torques Q of the active joints, node i the i-th "
    "message in time order",
    "each joint's torque by numpy.interp(t, node times, node torques): straight lines "
    "between consecutive /solver/nodes messages, the first and last value held beyond them",
    "w(t) = the cubic Hermite spline (scipy.interpolate.CubicHermiteSpline) through the "
    "node costates w with node rates dw at times t, t clipped to [t[0], t[-1]]; n = "
    "len(scale); x_i = w_{n+i}(t) / scale_i; Q_i(t) = torque_max_i (sqrt((x_i + 1)^2 + "
    "eps^2 + 1e-200) - sqrt((x_i - 1)^2 + eps^2 + 1e-200)) / 2 (paper eq. 39)",
)

METHOD_CLOSURE = "method"
"""``kind`` of the ``interpolant`` record of a solution without a rule: the torque is the
method's own closure (the record names it by ``Solution.interpolation``)."""


def no_rule_record(interpolation: str) -> dict[str, Any]:
    """The ``interpolant`` record of a solution whose torque has no ``torque_rule``."""
    return {"kind": METHOD_CLOSURE, "interpolation": interpolation,
            "definition": f"the method's own torque function ({interpolation!r}), not "
                          "described by its nodes: it cannot be rebuilt from the log"}


def rule_record(rule: TorqueRule | None, interpolation: str) -> dict[str, Any]:
    """The ``interpolant`` record of a solution's ``torque_rule`` (``no_rule_record`` for
    None)."""
    return no_rule_record(interpolation) if rule is None else rule.record()


def _int_rows(value: Any, where: str) -> tuple[tuple[int, ...], ...]:
    if not isinstance(value, Sequence) or isinstance(value, str):
        raise InterpolantError(f"{where}: 'index' must be a list of lists of node numbers")
    rows = []
    for row in value:
        if (not isinstance(row, Sequence) or isinstance(row, str)
                or any(not isinstance(i, int) or isinstance(i, bool) for i in row)):
            raise InterpolantError(f"{where}: 'index' must be a list of lists of node "
                                   "numbers")
        rows.append(tuple(row))
    return tuple(rows)


def rule_from_record(record: dict[str, Any], where: str) -> TorqueRule | None:
    """The rule of an ``interpolant`` record (``rule_record``); None for a method's
    closure (kind 'method').

    Raises:
        InterpolantError: an unknown kind, a field missing, of the wrong type or out of
            range (the message starts with ``where``).
    """
    kind = record.get("kind")
    try:
        if kind == METHOD_CLOSURE:
            return None
        if kind == PiecewiseLinear.kind:
            return PiecewiseLinear()
        if kind == CostateLaw.kind:
            fields = {k: record[k] for k in ("t", "w", "dw", "scale", "torque_max", "eps")}
            try:
                return CostateLaw.of(**fields)
            except (TypeError, ValueError) as exc:
                raise InterpolantError(f"{where}: the costate law's fields must be numbers "
                                       f"and arrays of numbers ({exc})") from None
        if kind == PiecewiseLagrange.kind:
            span, intervals = record["span"], record["intervals"]
            nodes = record["local_nodes"]
            if (not isinstance(span, float | int) or isinstance(span, bool)
                    or not isinstance(nodes, list)
                    or any(not isinstance(c, float | int) or isinstance(c, bool)
                           for c in nodes)):
                raise InterpolantError(f"{where}: 'span' and 'local_nodes' must be numbers")
            return PiecewiseLagrange(float(span), intervals, tuple(float(c) for c in nodes),
                                     _int_rows(record["index"], where))
    except KeyError as exc:
        raise InterpolantError(f"{where}: kind {kind!r} needs field {exc}") from None
    except InterpolantError as exc:
        text = str(exc)
        raise InterpolantError(text if text.startswith(where) else f"{where}: {text}") \
            from None
    raise InterpolantError(f"{where}: unknown kind {kind!r}; the kinds are "
                           f"{PiecewiseLagrange.kind!r}, {PiecewiseLinear.kind!r}, "
                           f"{CostateLaw.kind!r} and {METHOD_CLOSURE!r}")
