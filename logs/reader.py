"""Read a gaitbench MCAP log back: metadata records, one DataFrame per topic, attachments."""

from __future__ import annotations

import contextlib
import json
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd
from mcap.exceptions import McapError
from mcap.reader import make_reader

from . import integrity
from .encoding import NS_PER_S, SCHEMA_VERSION, schema
from .errors import LogError
from .layout import FOXGLOVE_TOPICS, MESSAGE_ENCODING, TOPICS

MAGIC = b"\x89MCAP0\r\n"
"""First (and last) 8 bytes of every MCAP file."""


@dataclass(frozen=True)
class RunLog:
    """The content of one log file."""

    path: Path
    """The file read."""
    metadata: dict[str, dict[str, Any]]
    """Record name ('run', 'scenario', 'options', 'stats', 'evaluation') -> decoded values."""
    topics: dict[str, pd.DataFrame] = field(repr=False)
    """Topic -> one row per message, one column per scalar field, vector fields as columns
    name_1..name_k (q_1..q_6); null as NaN. Foxglove topics: columns log_time_ns, message."""
    attachments: dict[str, bytes] = field(repr=False)
    """Attachment name (the scenario file's name) -> its bytes."""
    schemas: dict[str, bytes] = field(default_factory=dict, repr=False)
    """Schema name -> the schema text embedded in the file (what it was written with)."""

    @property
    def run(self) -> dict[str, Any]:
        """The ``run`` metadata record."""
        return self.metadata["run"]

    @property
    def duration(self) -> float:
        """Motion duration (s) covered by /biped/state (nan if it has no messages)."""
        df = self.topics.get("/biped/state")
        if df is None or df.empty:
            return float("nan")
        return float(df["t"].max() - df["t"].min())


def _flatten(msg: dict[str, Any]) -> dict[str, Any]:
    row: dict[str, Any] = {}
    for key, value in msg.items():
        if isinstance(value, list):
            for i, v in enumerate(value, start=1):
                row[f"{key}_{i}"] = v
        else:
            row[key] = value
    return row


def _empty_columns(topic: str) -> list[str]:
    cols = []
    for key, prop in schema(TOPICS[topic]).get("properties", {}).items():
        n = prop.get("maxItems") if prop.get("type") == "array" else None
        cols.extend([f"{key}_{i}" for i in range(1, n + 1)] if n else [key])
    return cols


def _numeric(df: pd.DataFrame) -> pd.DataFrame:
    for col in df.columns:
        with contextlib.suppress(TypeError, ValueError):  # text columns stay text
            df[col] = pd.to_numeric(df[col])
    return df


def _frame(topic: str, rows: list[tuple[int, dict[str, Any]]]) -> pd.DataFrame:
    if topic in FOXGLOVE_TOPICS:
        return pd.DataFrame({"log_time_ns": [ns for ns, _ in rows],
                             "message": [m for _, m in rows]})
    if not rows:
        return pd.DataFrame(columns=_empty_columns(topic), dtype=float)
    return _numeric(pd.DataFrame([_flatten(m) for _, m in rows]))


def _decode_record(path: Path, name: str, data: dict[str, str]) -> dict[str, Any]:
    try:
        return {k: json.loads(v) for k, v in data.items()}
    except ValueError as exc:
        raise LogError(f"{path}: metadata record {name!r} is not JSON-valued ({exc})") from None


def read(path: str | Path) -> RunLog:
    """Read a log written by ``write_log``, after the checks of ``check`` (7 ms of about
    300 for a 1 MB log), so that a log ``read`` accepts is one a seeking reader such as
    Foxglove finds the same messages in.

    Raises:
        LogError: the file cannot be opened, is not MCAP, is truncated or corrupt (its CRCs,
            message indexes, chunk indexes or statistics disagree with its records), lacks
            the ``run`` record, or was written with another schema version (the message
            names the file).
    """
    path = Path(path)
    with _as_log_error(path), open(path, "rb") as stream:
        reader, metadata = _open(path, stream)
        _verify(path, stream, reader)
        rows: dict[str, list] = {t: [] for t in TOPICS}
        for _, channel, message in reader.iter_messages(log_time_order=True):
            if channel.message_encoding != MESSAGE_ENCODING:
                raise LogError(f"{path}: topic {channel.topic} has message encoding "
                               f"{channel.message_encoding!r}, expected 'json'")
            rows.setdefault(channel.topic, []).append(
                (message.log_time, json.loads(message.data)))
        attachments = {a.name: bytes(a.data) for a in reader.iter_attachments()}
        schemas = {sc.name: bytes(sc.data) for sc in reader.get_summary().schemas.values()}
    topics = {t: _frame(t, r) for t, r in rows.items()}
    return RunLog(path=path, metadata=metadata, topics=topics, attachments=attachments,
                  schemas=schemas)


FOOTER_BYTES = 1 + 8 + 8 + 8 + 4
"""An MCAP footer record: opcode, length, summary start, summary offset start, CRC."""


def _open(path: Path, stream):
    """(reader, metadata) of an open log after the checks that need no message: both
    magics, the summary section, the ``run`` record and its schema version."""
    head = stream.read(len(MAGIC))
    if head != MAGIC:
        raise LogError(f"{path}: not an MCAP file (it does not start with the MCAP magic)")
    size = stream.seek(0, 2)
    if size < 2 * len(MAGIC) + FOOTER_BYTES:
        raise LogError(f"{path}: truncated MCAP file ({size} bytes: too short to hold a "
                       "footer; the writer did not finish)")
    stream.seek(-len(MAGIC), 2)
    if stream.read(len(MAGIC)) != MAGIC:
        raise LogError(f"{path}: truncated MCAP file (no closing magic: the writer did "
                       "not finish)")
    stream.seek(0)
    reader = make_reader(stream, validate_crcs=True)
    if reader.get_summary() is None:
        raise LogError(f"{path}: incomplete MCAP file (no summary section)")
    metadata = {m.name: _decode_record(path, m.name, m.metadata)
                for m in reader.iter_metadata()}
    _check_version(path, metadata)
    return reader, metadata


def check(path: str | Path) -> dict[str, dict[str, Any]]:
    """The checks of ``read`` that need no message decoded: both magics, the summary, the
    run record and its schema version, the footer's CRC of the summary section, every
    chunk's CRC over its decompressed bytes, and the indexes and counts a seeking reader
    (Foxglove) finds the messages by: every message index against its chunk's messages, the
    summary's chunk indexes against the chunks and those message indexes, the statistics
    record against the file (``integrity``). About 8 ms for a 1 MB log (4 chunks, 9k
    messages, 2-core AMD EPYC guest), where ``read`` takes 0.25-0.35 s. Before 2026-12-21 a
    chunk damaged in the middle passed, so a resumed suite kept the run while ``plot`` and
    ``features`` refused its log (crash audit); before 2026-12-25 a damaged message index
    passed ``check`` and ``read`` alike, and Foxglove would have shown the messages it
    points at wrongly or not at all.

    Returns:
        The metadata records (as ``RunLog.metadata``), to tell whose run the log is.

    Raises:
        LogError: as ``read``.
    """
    path = Path(path)
    with _as_log_error(path), open(path, "rb") as stream:
        reader, metadata = _open(path, stream)
        _verify(path, stream, reader)
    return metadata


def _verify(path: Path, stream, reader) -> None:
    """The summary's CRC, then every record of the file against the others."""
    _check_summary_crc(path, stream)
    stream.seek(0)
    integrity.verify(path, stream.read(), reader.get_summary())


def _check_summary_crc(path: Path, stream) -> None:
    """The footer's CRC over the summary section (channels, schemas, chunk indexes, the
    metadata index: what ``read`` finds the messages by), as MCAP defines it: from the
    summary's start through the footer's summary_offset_start field. 0 means none written.
    A flipped bit there passed the chunk checks and then failed every ``read``."""
    size = stream.seek(0, 2)
    footer = size - len(MAGIC) - FOOTER_BYTES  # opcode, length, start, offset start, crc
    stream.seek(footer + 9)
    summary_start, _, crc = struct.unpack("<QQI", stream.read(20))
    if crc == 0 or summary_start == 0:
        return
    if not len(MAGIC) <= summary_start <= footer:
        raise LogError(f"{path}: corrupt MCAP file (its footer points outside the file)")
    stream.seek(summary_start)
    covered = stream.read(footer + 9 + 16 - summary_start)
    if zlib.crc32(covered) != crc:
        raise LogError(f"{path}: corrupt MCAP file (its summary section fails its CRC)")


@contextlib.contextmanager
def _as_log_error(path: Path):
    """Turn what opening and decoding a damaged file raises into one ``LogError``."""
    try:
        yield
    except LogError:
        raise
    except OSError as exc:
        raise LogError(f"{path}: cannot read log file ({exc.strerror or exc})") from None
    except (McapError, struct.error, EOFError, ValueError, KeyError) as exc:
        raise LogError(f"{path}: corrupt MCAP file ({type(exc).__name__}: {exc})") from None
    except Exception as exc:  # zstandard raises its own ZstdError on a damaged chunk
        if type(exc).__module__.startswith("zstandard"):
            raise LogError(f"{path}: corrupt compressed chunk ({exc})") from None
        raise


def _check_version(path: Path, metadata: dict[str, dict[str, Any]]):
    if "run" not in metadata:
        raise LogError(f"{path}: not a gaitbench log (no 'run' metadata record)")
    version = metadata["run"].get("schema_version")
    if version != SCHEMA_VERSION:
        raise LogError(f"{path}: unknown log schema version {version!r}; this gaitbench reads "
                       f"version {SCHEMA_VERSION}")


def time_range(df: pd.DataFrame) -> tuple[float, float] | None:
    """(first, last) time (s) of a topic's messages, None if it has none."""
    if df.empty:
        return None
    col = df["t"] if "t" in df.columns else df.get("log_time_ns", pd.Series(dtype=float)) / NS_PER_S
    if col.empty:
        return None
    return float(col.min()), float(col.max())
