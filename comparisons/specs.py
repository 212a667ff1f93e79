"""Method labels: what a suite calls a method, mapped to (registry name, options).

A label such as ``collocation-hard-hs`` names one registered method with fixed options.
On the command line a label may override options: ``collocation-hard-hs:N=20,max_iter=50``.
Options classes are looked up in the registry (``methods.get(name).options``) when a run
is built, so this module imports no method package.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from dataclasses import dataclass, field
from typing import Any

from gaitbench.methods.registry import MethodError


@dataclass(frozen=True)
class MethodLabel:
    """One method with fixed options, as suites and reports name it."""

    label: str
    """Name in suites, results and reports."""
    method: str
    """Registry name ('collocation', 'pmp', 'scp')."""
    options: dict[str, Any] = field(default_factory=dict)
    """Options passed to the method's options dataclass (the rest keep their defaults)."""
    guess_from: str | None = None
    """Label whose result of the same scenario is this method's guess (run first)."""
    description: str = ""
    """One line for ``gaitbench run --help``."""

    @property
    def formulation(self) -> str:
        """Formulation for the results table ('' when the method has none)."""
        return str(self.options.get("formulation", ""))

    @property
    def scheme(self) -> str:
        """Discretisation scheme for the results table ('' when the method has none)."""
        return str(self.options.get("scheme", ""))


SPECS: dict[str, MethodLabel] = {
    s.label: s
    for s in (
        MethodLabel("collocation-paper", "collocation",
                    {"formulation": "paper", "scheme": "hermite-simpson"},
                    description="collocation of the paper's penalised problem (eq. 32), HS"),
        MethodLabel("pmp", "pmp", {"guess": "costate"}, "collocation-paper",
                    "PMP shooting (paper section 4) from collocation-paper's states and "
                    "multipliers (hybrid guess)"),
        MethodLabel("pmp-continuation", "pmp",
                    {"guess": "continuation", "jit": "auto"},
                    description="PMP shooting with no outside guess, the paper's route: "
                    "the shortest step >= 0.10 m with end postures (0.11 m) solved first "
                    "(passive-motion embedding, torque bounds widened 5x), then walked to "
                    "the target step, bounds, r, eps and obstacle height (5-dof systems "
                    "compiled)"),
        MethodLabel("collocation-hard-trap", "collocation",
                    {"formulation": "hard", "scheme": "trapezoidal"},
                    description="collocation, hard constraints, trapezoidal"),
        MethodLabel("collocation-hard-hs", "collocation",
                    {"formulation": "hard", "scheme": "hermite-simpson"},
                    description="collocation, hard constraints, Hermite-Simpson"),
        MethodLabel("collocation-hard-lgr", "collocation",
                    {"formulation": "hard", "scheme": "lgr"},
                    description="collocation, hard constraints, Legendre-Gauss-Radau"),
        MethodLabel("scp", "scp", {}, description="sequential convex programming"),
        MethodLabel("scp-soc", "scp", {"second_order_correction": True},
                    description="sequential convex programming with the second-order "
                    "correction (not in the paper suite: --methods scp-soc)"),
        MethodLabel("scp-osqp-soc", "scp",
                    {"solver": "OSQP", "second_order_correction": True},
                    description="sequential convex programming on OSQP, with the "
                    "second-order correction (the `scp` suite; 1.4-5.5x Clarabel's time on "
                    "Tables I, II, docs/scp_osqp.md)"),
    )
}
"""Every known label, in the order reports list them (``report.canonical_order``)."""


def guess_chain(label: MethodLabel, lookup: dict[str, MethodLabel] | None = None
                ) -> list[MethodLabel]:
    """``label`` and the labels its guess comes from (``guess_from``, followed to its end),
    in that order; ``lookup`` (default ``SPECS``) resolves the names."""
    lookup = SPECS if lookup is None else lookup
    chain = [label]
    while chain[-1].guess_from and chain[-1].guess_from not in {c.label for c in chain}:
        chain.append(lookup[chain[-1].guess_from])
    return chain


def _value(text: str) -> Any:
    low = text.lower()
    if low in ("true", "false"):
        return low == "true"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def parse_label(text: str) -> MethodLabel:
    """A label, optionally with option overrides ``LABEL:key=value,key=value``.

    The overridden label keeps the full text as its name, so its results stay apart.

    Raises:
        MethodError: unknown label (the message lists the valid ones) or bad override.
    """
    base, _, rest = text.strip().partition(":")
    if base not in SPECS:
        raise MethodError(f"unknown method label {base!r}; valid labels: {sorted(SPECS)}")
    spec = SPECS[base]
    if not rest:
        return spec
    extra = {}
    for item in rest.replace(";", ",").split(","):
        key, eq, val = item.partition("=")
        if not eq or not key.strip():
            raise MethodError(f"method label {text!r}: option override {item!r} is not key=value")
        value = _value(val.strip())
        if isinstance(value, float) and not math.isfinite(value):
            raise MethodError(f"method label {text!r}: option {key.strip()} = {val.strip()!r} "
                              "is not a finite number")
        extra[key.strip()] = value
    return dataclasses.replace(spec, label=text.strip(), options={**spec.options, **extra})


def split_labels(text: str) -> list[MethodLabel]:
    """Parse a ``--methods`` value: labels separated by spaces, or by commas between labels.

    Commas inside overrides (``a:N=20,x=1``) belong to the override unless the next item is
    a known label.
    """
    items: list[str] = []
    for word in text.replace(" ", ",").split(","):
        if not word:
            continue
        if items and word.split(":")[0] not in SPECS and "=" in word:
            items[-1] += "," + word
        else:
            items.append(word)
    return [parse_label(i) for i in items]


def _conforms(val: Any, typ: Any) -> bool:
    """Whether an override value (bool, int, float or str, as ``_value`` reads it) is of
    the option's annotated type; types it cannot judge pass (the options check them)."""
    origin = typing.get_origin(typ)
    if origin is typing.Literal:
        return any(val == a and type(val) is type(a) for a in typing.get_args(typ))
    if origin in (typing.Union, types.UnionType):
        return any(_conforms(val, a) for a in typing.get_args(typ))
    if typ is type(None):
        return val is None
    if typ is bool:
        return isinstance(val, bool)
    if typ is int:
        return isinstance(val, int) and not isinstance(val, bool)
    if typ is float:
        return isinstance(val, int | float) and not isinstance(val, bool)
    if typ is str:
        return isinstance(val, str)
    if isinstance(typ, type) and origin is None:
        return isinstance(val, typ)
    return True


def _describe(typ: Any) -> str:
    """An option's type as a user writes it: 'true or false', 'an integer', ..."""
    words = {bool: "true or false", int: "an integer", float: "a number", str: "a word",
             type(None): "none"}
    origin = typing.get_origin(typ)
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in typing.get_args(typ))
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_describe(a) for a in typing.get_args(typ))
    return words.get(typ, getattr(typ, "__name__", str(typ)))


def build_options(spec: MethodLabel):
    """The options dataclass of ``spec``'s method, with string choices coerced to Enums.

    Raises:
        MethodError: the method is not registered, or an option is unknown or invalid.
    """
    from gaitbench.methods.registry import get

    cls = get(spec.method).options
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = set(spec.options) - names
    if unknown:
        raise MethodError(
            f"method label {spec.label!r}: unknown option(s) {sorted(unknown)} for "
            f"{cls.__name__}; valid: {sorted(names)}"
        )
    try:
        hints = typing.get_type_hints(cls)
    except Exception:
        hints = {}
    kwargs = {}
    for key, val in spec.options.items():
        typ = hints.get(key)
        container = typing.get_origin(typ) or typ
        if container in (dict, list, tuple) and not isinstance(val, container):
            raise MethodError(
                f"method label {spec.label!r}: option {key} takes a {container.__name__} "
                f"({cls.__name__}.{key}), which a label override cannot give; got {val!r}")
        if isinstance(typ, type) and issubclass(typ, enum.Enum) and not isinstance(val, typ):
            try:
                val = typ(val)
            except ValueError:
                raise MethodError(
                    f"method label {spec.label!r}: {key}={val!r}; valid: "
                    f"{[m.value for m in typ]}"
                ) from None
        if typ is not None:
            if isinstance(val, str) and val.lower() == "none" and _conforms(None, typ):
                val = None
            if not _conforms(val, typ):
                raise MethodError(
                    f"method label {spec.label!r}: {key}={val!r}; {cls.__name__}.{key} takes "
                    f"{_describe(typ)}")
            if typ is float and isinstance(val, int):
                val = float(val)
        kwargs[key] = val
    try:
        return cls(**kwargs)
    except (TypeError, ValueError, MethodError) as exc:
        raise MethodError(f"method label {spec.label!r}: {exc}") from None
