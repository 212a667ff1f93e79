"""Torque interpolants described without their method: how a ``Solution``'s torques between
its nodes follow from its node torques ``Solution.Q`` (and times ``Solution.t``) alone.

A method that joins its node torques by one of these rules gives the rule as
``Solution.torque_rule``, and its ``Solution.torque`` is ``rule.bind(t, Q)``: the same
arithmetic on the same numbers, so anyone holding the nodes and the rule (a log's
/solver/nodes and its ``interpolant`` record) rebuilds the torque at any time bit for bit.
A method whose torque is its own closure (PMP's costate law through a spline of the
costates and their derivatives, eqs. 37 and 39) has no rule: ``torque_rule`` is None.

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


TorqueRule = PiecewiseLagrange | PiecewiseLinear
"""A torque interpolant described without its method."""

_DEFINITIONS = (
    "h = span / intervals; k = min(max(floor(t / h), 0), intervals - 1); s = t / h - k; "
    "Q(t) = sum_j l_j(s) Q[index[k][j]], l_j the Lagrange basis polynomials of local_nodes "
    "(coefficients by gaitbench.problems.interpolant.lagrange_coefficients, evaluated by "
    "Horner's rule); Q the /solver/nodes torques Q of the active joints, node i the i-th "
    "message in time order",
    "each joint's torque by numpy.interp(t, node times, node torques): straight lines "
    "between consecutive /solver/nodes messages, the first and last value held beyond them",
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
                           f"{PiecewiseLagrange.kind!r}, {PiecewiseLinear.kind!r} and "
                           f"{METHOD_CLOSURE!r}")
