"""JSON encoding of log messages and metadata, and the schema files of the topics.

Every number that is not finite (nan, inf) is written as JSON ``null``: JSON has no such
numbers, and a reader that meets ``NaN`` in a file is not reading JSON any more.
"""

from __future__ import annotations

import functools
import json
import math
from importlib import resources
from typing import Any

import numpy as np

SCHEMA_VERSION = 1
"""Version of the file layout (topics, fields, metadata records). Readers refuse others."""

NS_PER_S = 1_000_000_000


def plain(value: Any) -> Any:
    """``value`` as plain JSON values: numpy to lists and floats, non-finite to None,
    tuples to lists, dict keys to strings."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return plain(value.tolist())
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else None
    if value is None or isinstance(value, str):
        return value
    return str(value)


def _default(value: Any) -> Any:
    if isinstance(value, np.ndarray | np.generic):
        return value.tolist()
    return str(value)


def dumps(value: Any) -> str:
    """Compact JSON text of ``value`` as ``plain`` makes it (never NaN or Infinity)."""
    try:  # fast path: nothing to replace (json refuses non-finite numbers here)
        return json.dumps(value, separators=(",", ":"), allow_nan=False, default=_default)
    except ValueError:
        return json.dumps(plain(value), separators=(",", ":"), allow_nan=False)


def encode(value: Any) -> bytes:
    """UTF-8 JSON bytes of a message."""
    return dumps(value).encode("utf-8")


def to_ns(t: float) -> int:
    """Motion time (s) -> integer nanoseconds (MCAP log_time)."""
    return int(round(float(t) * NS_PER_S))


def stamp(t: float) -> dict[str, int]:
    """Motion time (s) as a Foxglove ``time`` {sec, nsec}."""
    ns = to_ns(t)
    return {"sec": ns // NS_PER_S, "nsec": ns % NS_PER_S}


@functools.cache
def schema_text(name: str) -> str:
    """Text of the bundled JSON schema ``name`` (e.g. 'foxglove.SceneUpdate')."""
    return (resources.files("gaitbench.logs") / "schemas" / f"{name}.json").read_text("utf-8")


def _admit_null(node: Any) -> Any:
    if isinstance(node, dict):
        out = {k: _admit_null(v) for k, v in node.items()}
        if out.get("type") == "number":
            out["type"] = ["number", "null"]
        return out
    if isinstance(node, list):
        return [_admit_null(v) for v in node]
    return node


def schema(name: str, nullable: bool = False) -> dict[str, Any]:
    """The bundled JSON schema ``name`` as a dict.

    The files say ``"type": "number"`` (Foxglove's schema parser accepts one type name per
    field, not a list), while messages carry null for non-finite numbers; ``nullable=True``
    gives the schema to validate messages with: null allowed wherever a number is.
    """
    data = json.loads(schema_text(name))
    return _admit_null(data) if nullable else data
