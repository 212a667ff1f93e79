"""An MCAP log's records checked against each other, for ``reader.check``.

MCAP puts a CRC on each chunk's records and on the summary section, not on the records a
seeking reader finds the messages by: the Message Index records after each chunk (channel
-> (log_time, offset of the Message record inside the decompressed chunk)), through which
Foxglove reads a chunk's messages, in the order of those log_times. Our own reader walks
the chunks linearly and never looks at them, so a damaged index read back fine here and
showed wrong or missing data there. ``verify`` walks the data section once and checks,
with the record layouts of the MCAP specification (mcap.dev/spec):

- every chunk: its CRC over the decompressed records, its size, and the log-time span its
  header gives against its messages;
- the Message Index records right after it: one per channel with messages in the chunk
  (Foxglove's indexed reader refuses a chunk with messages and no index), every entry
  pointing at a Message record of that channel with that log_time, every message listed
  once;
- the summary's Chunk Index records: one per chunk, with the chunk's offset, length, sizes
  and span, and message_index_offsets / message_index_length pointing at exactly those
  Message Index records;
- the Statistics record, if any: messages in all and per channel, chunks, schemas,
  channels, attachments, metadata records and the log-time span, against the file;
- the Data End record's CRC of the data section, when the writer wrote one (ours does not).

Each mismatch is a ``LogError`` naming the file and the record at fault.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.opcode import Opcode
from mcap.summary import Summary

from .errors import LogError

_HEAD = struct.Struct("<BQ").unpack_from  # every record: opcode, content length
_MESSAGE = struct.Struct("<H4xQ").unpack_from  # a message's channel_id, (sequence), log_time
_MESSAGE_BYTES = 22  # channel_id, sequence, log_time, publish_time
_CHUNK = struct.Struct("<QQQI").unpack_from  # start, end, uncompressed size, uncompressed CRC
_INDEX = struct.Struct("<HI").unpack_from  # a message index's channel_id, bytes of entries
_U16 = struct.Struct("<H").unpack_from
_U32 = struct.Struct("<I").unpack_from
_U64 = struct.Struct("<Q").unpack_from
_MAGIC_BYTES = 8
_NONE = np.zeros(0, dtype=np.uint64)


@dataclass
class _Chunk:
    """One chunk record as found in the file, with its messages and the indexes after it."""

    offset: int
    """Of the chunk record (its opcode) from the start of the file."""
    length: int
    """Of the chunk record, opcode and length prefix included."""
    start_time: int
    end_time: int
    compression: str
    compressed_size: int
    uncompressed_size: int
    readable: bool = True
    """False for a compression this check cannot undo: its messages go unchecked."""
    offsets: np.ndarray = field(default_factory=lambda: _NONE)
    """Of each message record inside the decompressed chunk, in chunk order."""
    channels: np.ndarray = field(default_factory=lambda: _NONE)
    times: np.ndarray = field(default_factory=lambda: _NONE)
    counts: dict[int, int] = field(default_factory=dict)
    """Channel -> messages in the chunk."""
    indexes: dict[int, int] = field(default_factory=dict)
    """Channel -> offset in the file of its Message Index record after the chunk."""
    index_length: int = 0
    """Bytes of the Message Index records after the chunk, prefixes included."""

    @property
    def name(self) -> str:
        return f"the chunk at log time {self.start_time} ns"


@dataclass
class _Found:
    """What the data section holds, for the chunk indexes and the statistics."""

    chunks: list[_Chunk] = field(default_factory=list)
    counts: dict[int, int] = field(default_factory=dict)
    """Channel -> messages in the file."""
    times: list[int] = field(default_factory=list)
    """First and last log_time of every chunk's messages and of every message outside."""
    channels: set[int] = field(default_factory=set)
    schemas: set[int] = field(default_factory=set)
    attachments: int = 0
    metadata: int = 0
    readable: bool = True
    """False if a chunk could not be decompressed: the message counts are unknown."""


class _Log:
    """The file's bytes, its summary, and how to word an error about them."""

    def __init__(self, path: Path, data: bytes, summary: Summary):
        self.path, self.data, self.summary = path, data, summary

    def error(self, what: str) -> LogError:
        return LogError(f"{self.path}: corrupt MCAP file ({what})")

    def channel(self, cid: int) -> str:
        ch = self.summary.channels.get(cid)
        return f"channel {cid} {ch.topic!r}" if ch is not None else f"channel {cid}"


def verify(path: Path, data: bytes, summary: Summary) -> None:
    """Check the records of a whole MCAP file against each other (see the module's text).

    Args:
        path: the file, for the messages.
        data: its bytes, both magics already checked.
        summary: its summary section as ``mcap`` parsed it (the footer's CRC of it already
            checked, so what is wrong in it was written so).

    Raises:
        LogError: a record disagrees with what it describes; the message names the file,
            the record and what differs.
    """
    log = _Log(path, data, summary)
    found = _walk(log)
    _check_chunk_indexes(log, found)
    _check_statistics(log, found)


def _walk(log: _Log) -> _Found:
    """Every record of the data section; each chunk and the message indexes after it."""
    data, found = log.data, _Found()
    end = len(data) - _MAGIC_BYTES
    pos = _MAGIC_BYTES
    after: _Chunk | None = None  # the chunk whose run of message indexes may go on here
    while True:
        if pos + 9 > end:
            raise log.error(f"the data section has no Data End record before offset {pos}")
        op, n = _HEAD(data, pos)
        body, nxt = pos + 9, pos + 9 + n
        if nxt > end:
            raise log.error(f"the record at offset {pos} runs past the end of the file")
        if op == Opcode.MESSAGE_INDEX:
            if after is None:
                raise log.error(f"the message index at offset {pos} follows no chunk")
            _message_index(log, after, pos, body, nxt)
            after.index_length = nxt - (after.offset + after.length)
            pos = nxt
            continue
        if after is not None:
            _every_channel_indexed(log, after)
            after = None
        if op == Opcode.CHUNK:
            after = _chunk(log, found, pos, body, nxt)
            found.chunks.append(after)
        elif op == Opcode.MESSAGE:  # outside any chunk: counted, and not indexable
            cid, t = _MESSAGE(data, body)
            found.counts[cid] = found.counts.get(cid, 0) + 1
            found.times.append(t)
        elif op == Opcode.CHANNEL:
            found.channels.add(_U16(data, body)[0])
        elif op == Opcode.SCHEMA:
            found.schemas.add(_U16(data, body)[0])
        elif op == Opcode.ATTACHMENT:
            found.attachments += 1
        elif op == Opcode.METADATA:
            found.metadata += 1
        elif op == Opcode.DATA_END:
            crc = _U32(data, body)[0]
            if crc and zlib.crc32(memoryview(data)[:pos]) != crc:
                raise log.error("its data section fails its CRC")
            return found
        pos = nxt


def _chunk(log: _Log, found: _Found, pos: int, body: int, nxt: int) -> _Chunk:
    """A chunk record: header, CRC, size, and its messages listed."""
    data = log.data
    start, stop, size, crc = _CHUNK(data, body)
    p = body + 28
    (clen,) = _U32(data, p)
    compression = bytes(data[p + 4:p + 4 + clen]).decode("utf-8", "replace")
    p += 4 + clen
    (rlen,) = _U64(data, p)
    p += 8
    if p + rlen > nxt:
        raise log.error(f"the chunk at offset {pos} holds more bytes than its record")
    chunk = _Chunk(pos, nxt - pos, start, stop, compression, rlen, size)
    records = _decompressed(compression, memoryview(data)[p:p + rlen], size)
    if records is None:
        chunk.readable = found.readable = False
        return chunk
    if crc and zlib.crc32(records) != crc:
        raise log.error(f"a chunk at log time {start} ns fails its CRC")
    if len(records) != size:
        raise log.error(f"{chunk.name} decompresses to {len(records)} bytes where its header "
                        f"says {size}")
    _messages(log, chunk, records, found)
    ids, counts = np.unique(chunk.channels, return_counts=True)
    chunk.counts = dict(zip(ids.tolist(), counts.tolist(), strict=True))
    for cid, k in chunk.counts.items():
        found.counts[cid] = found.counts.get(cid, 0) + k
    span = (int(chunk.times.min()), int(chunk.times.max())) if len(chunk.times) else (0, 0)
    if len(chunk.times):
        found.times.extend(span)
    if (start, stop) != span:
        raise log.error(f"{chunk.name} gives its messages the log times {start} to {stop} ns "
                        f"where they are {span[0]} to {span[1]} ns")
    return chunk


def _messages(log: _Log, chunk: _Chunk, records, found: _Found) -> None:
    """Walk a decompressed chunk: offset, channel and log_time of each message record,
    and the ids of the schemas and channels it defines."""
    offsets, channels, times = [], [], []
    pos, size = 0, len(records)
    while pos < size:
        if pos + 9 > size:
            raise log.error(f"{chunk.name} ends inside a record")
        op, n = _HEAD(records, pos)
        body = pos + 9
        if body + n > size:
            raise log.error(f"a record inside {chunk.name} runs past the chunk's end")
        if op == Opcode.MESSAGE:
            if n < _MESSAGE_BYTES:
                raise log.error(f"the message at offset {pos} of {chunk.name} is too short")
            cid, t = _MESSAGE(records, body)
            offsets.append(pos)
            channels.append(cid)
            times.append(t)
        elif op == Opcode.CHANNEL:
            found.channels.add(_U16(records, body)[0])
        elif op == Opcode.SCHEMA:
            found.schemas.add(_U16(records, body)[0])
        pos = body + n
    chunk.offsets = np.array(offsets, dtype=np.uint64)
    chunk.channels = np.array(channels, dtype=np.uint64)
    chunk.times = np.array(times, dtype=np.uint64)


def _message_index(log: _Log, chunk: _Chunk, pos: int, body: int, nxt: int) -> None:
    """One Message Index record after ``chunk``: its entries, sorted by offset, must be
    the offsets and log_times of exactly that channel's messages in the chunk."""
    cid, nbytes = _INDEX(log.data, body)
    where = f"the message index of {log.channel(cid)} after {chunk.name}"
    if nbytes % 16 or body + 6 + nbytes > nxt:
        raise log.error(f"{where} is malformed ({nbytes} bytes of entries in a record of "
                        f"{nxt - body})")
    if cid in chunk.indexes:
        raise log.error(f"{where} is there twice")
    chunk.indexes[cid] = pos
    if not chunk.readable:
        return
    entries = np.frombuffer(log.data, dtype="<u8", count=nbytes // 8,
                            offset=body + 6).reshape(-1, 2)
    mine = chunk.channels == cid
    offsets, times = chunk.offsets[mine], chunk.times[mine]
    order = np.argsort(entries[:, 1], kind="stable")
    if not (len(order) == len(offsets) and np.array_equal(entries[order, 1], offsets)
            and np.array_equal(entries[order, 0], times)):
        raise log.error(f"{where} {_index_fault(chunk, cid, entries)}")


def _index_fault(chunk: _Chunk, cid: int, entries: np.ndarray) -> str:
    """What is wrong with a message index that does not list its channel's messages (the
    first entry at fault, or the first message it leaves out)."""
    at = dict(zip(chunk.offsets.tolist(), zip(chunk.channels.tolist(), chunk.times.tolist(),
                                              strict=True), strict=True))
    listed: set[int] = set()
    for t, offset in entries.tolist():
        message = at.get(offset)
        if message is None or message[0] != cid:
            return f"points at offset {offset} where no message of that channel is"
        if message[1] != t:
            return (f"gives log time {t} ns to the message at offset {offset}, whose log time "
                    f"is {message[1]} ns")
        if offset in listed:
            return f"lists the message at offset {offset} twice"
        listed.add(offset)
    mine = chunk.channels == cid
    for offset, t in zip(chunk.offsets[mine].tolist(), chunk.times[mine].tolist(), strict=True):
        if offset not in listed:
            return (f"lists {len(listed)} of the channel's {int(mine.sum())} messages in the "
                    f"chunk: not the one at offset {offset}, log time {t} ns")
    return "does not match the chunk's messages"  # not reached: one of the above holds


def _every_channel_indexed(log: _Log, chunk: _Chunk) -> None:
    for cid, k in chunk.counts.items():
        if cid not in chunk.indexes:
            raise log.error(f"{chunk.name} holds {k} messages of {log.channel(cid)} and no "
                            "message index of that channel follows it")


def _check_chunk_indexes(log: _Log, found: _Found) -> None:
    """Each chunk has one Chunk Index in the summary, which describes it and points at the
    message indexes after it (a file without any is not indexed: readers scan it)."""
    if not log.summary.chunk_indexes:
        return
    chunks = {c.offset: c for c in found.chunks}
    seen: set[int] = set()
    for ci in log.summary.chunk_indexes:
        chunk = chunks.get(ci.chunk_start_offset)
        if chunk is None:
            raise log.error(f"a chunk index points at offset {ci.chunk_start_offset} where no "
                            "chunk is")
        name = f"the chunk index of {chunk.name}"
        if chunk.offset in seen:
            raise log.error(f"{name} is there twice")
        seen.add(chunk.offset)
        for label, stated, actual in (
                ("chunk_length", ci.chunk_length, chunk.length),
                ("compression", ci.compression, chunk.compression),
                ("compressed_size", ci.compressed_size, chunk.compressed_size),
                ("uncompressed_size", ci.uncompressed_size, chunk.uncompressed_size),
                ("message_start_time", ci.message_start_time, chunk.start_time),
                ("message_end_time", ci.message_end_time, chunk.end_time),
                ("message_index_length", ci.message_index_length, chunk.index_length)):
            if stated != actual:
                raise log.error(f"{name} gives {label} {stated!r} where the chunk has "
                                f"{actual!r}")
        if ci.message_index_offsets != chunk.indexes:
            raise log.error(f"{name} {_offsets_fault(log, ci.message_index_offsets, chunk)}")
    for chunk in found.chunks:
        if chunk.offset not in seen:
            raise log.error(f"{chunk.name} has no chunk index in the summary")


def _offsets_fault(log: _Log, stated: dict[int, int], chunk: _Chunk) -> str:
    for cid in sorted(set(stated) | set(chunk.indexes)):
        s, actual = stated.get(cid), chunk.indexes.get(cid)
        if s == actual:
            continue
        channel = log.channel(cid)
        if actual is None:
            return (f"points at a message index of {channel} at offset {s}, where the chunk "
                    "has none")
        if s is None:
            return f"does not point at the message index of {channel} (at offset {actual})"
        return (f"points at the message index of {channel} at offset {s} where it is at "
                f"offset {actual}")
    return "does not point at its message indexes"  # not reached


def _check_statistics(log: _Log, found: _Found) -> None:
    """The Statistics record, if the writer wrote one (the mcap writer does), against the
    file."""
    st = log.summary.statistics
    if st is None:
        return
    # The summary's copies count: the mcap writer keeps the schemas and channels of a log
    # with no messages (a failed solve) only there, in a chunk it never writes.
    channels = found.channels | set(log.summary.channels)
    schemas = (found.schemas | set(log.summary.schemas)) - {0}  # 0: no schema
    fields = [("chunk_count", st.chunk_count, len(found.chunks)),
              ("channel_count", st.channel_count, len(channels)),
              ("schema_count", st.schema_count, len(schemas)),
              ("attachment_count", st.attachment_count, found.attachments),
              ("metadata_count", st.metadata_count, found.metadata)]
    if found.readable:
        span = (min(found.times), max(found.times)) if found.times else (0, 0)
        fields += [("message_count", st.message_count, sum(found.counts.values())),
                   ("message_start_time", st.message_start_time, span[0]),
                   ("message_end_time", st.message_end_time, span[1])]
    for label, stated, actual in fields:
        if stated != actual:
            raise log.error(f"the statistics record gives {label} {stated} where the file has "
                            f"{actual}")
    if not (found.readable and st.channel_message_counts):  # empty: not counted
        return
    for cid in sorted(set(st.channel_message_counts) | set(found.counts)):
        stated, actual = st.channel_message_counts.get(cid, 0), found.counts.get(cid, 0)
        if stated != actual:
            raise log.error(f"the statistics record counts {stated} messages of "
                            f"{log.channel(cid)} where the file holds {actual}")


def _decompressed(compression: str, data, size: int):
    """A chunk's records as bytes (None for a compression this check cannot undo)."""
    if compression == "":
        return data
    if compression == "zstd":
        import zstandard

        return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
    if compression == "lz4":
        try:
            import lz4.frame
        except ImportError:
            return None
        return lz4.frame.decompress(data)
    return None
