"""``check`` and ``read`` verify the indexes a seeking reader (Foxglove) finds messages by.

MCAP's Message Index records (after each chunk: channel -> (log_time, offset in the
decompressed chunk) of each message) carry no CRC, and the summary's CRC covers what was
written, not whether it was right. A garbled index passed ``check`` and ``read`` alike,
since our reader walks the chunks linearly (measured 2026-12-25), while Foxglove reads a
chunk's messages through it. Each test below writes a real log, damages one index field
in place, recomputes the CRCs the damage would break, and expects the error that names it.
"""

from __future__ import annotations

import io
import re
import struct
import subprocess
import sys
import zlib
from dataclasses import replace
from pathlib import Path

import pytest
from logcopy import copy_log
from mcap.reader import make_reader
from test_logs import guess_result

from gaitbench.logs import LogError, check, read, write_log
from gaitbench.problems import paper_problem
from gaitbench.problems.evaluator import evaluate

MESSAGE_INDEX, CHUNK_INDEX, STATISTICS, DATA_END = 0x07, 0x08, 0x0B, 0x0F
FOOTER_BYTES = 9 + 8 + 8 + 4


@pytest.fixture(scope="module")
def log(tmp_path_factory) -> Path:
    """A log of the obstacle guess with the evaluator's fine grid (9k messages, 4 chunks:
    the size of a real run's log)."""
    problem = paper_problem("obstacle")
    r = guess_result(problem)
    r = replace(r, evaluation=evaluate(problem, r.solution))
    return write_log(tmp_path_factory.mktemp("logs") / "good.mcap", problem, r)


class Layout:
    """Where a log's records are, found with the MCAP record framing alone (opcode,
    uint64 length, content), so as not to rely on the code under test."""

    def __init__(self, data: bytes):
        self.data = bytearray(data)
        self.records: list[tuple[int, int, int]] = []  # (offset, opcode, content length)
        pos = 8
        while pos < len(data) - 8:
            op, n = struct.unpack_from("<BQ", data, pos)
            self.records.append((pos, op, n))
            pos += 9 + n
        summary = make_reader(io.BytesIO(bytes(data))).get_summary()
        self.topics = {cid: ch.topic for cid, ch in summary.channels.items()}
        self.chunk_times = [ci.message_start_time for ci in summary.chunk_indexes]

    def all(self, opcode: int) -> list[int]:
        return [pos for pos, op, _ in self.records if op == opcode]

    def indexes_after(self, chunk: int) -> list[int]:
        """Offsets of the message index records after the chunk-th chunk."""
        runs, run = [], None
        for pos, op, _ in self.records:
            if op == 0x06:
                run = []
                runs.append(run)
            elif op == MESSAGE_INDEX and run is not None:
                run.append(pos)
            else:
                run = None
        return runs[chunk]

    def index(self, pos: int) -> tuple[int, list[tuple[int, int]]]:
        """(channel_id, [(log_time, offset), ...]) of the message index at pos."""
        cid, nbytes = struct.unpack_from("<HI", self.data, pos + 9)
        flat = struct.unpack_from(f"<{nbytes // 8}Q", self.data, pos + 15)
        return cid, list(zip(flat[::2], flat[1::2], strict=True))

    def index_of(self, chunk: int, cid: int) -> int:
        return next(p for p in self.indexes_after(chunk) if self.index(p)[0] == cid)

    def put(self, fmt: str, pos: int, *values) -> None:
        struct.pack_into(fmt, self.data, pos, *values)

    def written(self, path: Path) -> Path:
        """The damaged bytes, with the data section's and the summary's CRCs made right
        again wherever the writer wrote them, so that only the damage is wrong."""
        data = self.data
        (end,) = self.all(DATA_END)
        if struct.unpack_from("<I", data, end + 9)[0]:
            self.put("<I", end + 9, zlib.crc32(data[:end]))
        footer = len(data) - 8 - FOOTER_BYTES
        start, _, crc = struct.unpack_from("<QQI", data, footer + 9)
        if crc:
            self.put("<I", footer + 25, zlib.crc32(data[start:footer + 25]))
        path.write_bytes(bytes(data))
        return path


def fails(path: Path, what: str) -> None:
    """Both ``check`` and ``read`` refuse ``path`` with exactly this problem."""
    expected = re.escape(f"{path}: corrupt MCAP file ({what})")
    with pytest.raises(LogError, match=f"^{expected}$"):
        check(path)
    with pytest.raises(LogError, match=f"^{expected}$"):
        read(path)


STATE = "channel 1 '/biped/state'"


def garble_an_index_entry(path: Path, out: Path) -> str:
    """Point /biped/state's 6th entry after the 2nd chunk at a /biped/torque message
    (what a flipped bit or a buggy writer could do); return the expected problem."""
    lay = Layout(path.read_bytes())
    pos = lay.index_of(1, 1)
    _, entries = lay.index(pos)
    _, torque = lay.index(lay.index_of(1, 2))
    lay.put("<Q", pos + 15 + 16 * 5 + 8, torque[5][1])
    lay.written(out)
    return (f"the message index of {STATE} after the chunk at log time {lay.chunk_times[1]} "
            f"ns points at offset {torque[5][1]} where no message of that channel is")


def test_an_undamaged_log_passes_and_its_indexes_are_what_the_test_expects(log):
    lay = Layout(log.read_bytes())
    assert len(lay.all(0x06)) >= 2 and len(lay.all(MESSAGE_INDEX)) > len(lay.all(0x06))
    assert len(lay.all(STATISTICS)) == 1  # the mcap writer writes one
    check(log)
    listed = sum(len(lay.index(lay.index_of(k, 1))[1]) for k in range(len(lay.chunk_times)))
    assert listed == len(read(log).topics["/biped/state"])


def test_an_entry_pointing_at_another_channels_message(log, tmp_path):
    bad = tmp_path / "bad.mcap"
    fails(bad, garble_an_index_entry(log, bad))


def test_an_entry_with_the_wrong_log_time(log, tmp_path):
    """Foxglove orders a chunk's messages by the index's log times: this one would be
    played 1 ns late, and a wilder value moves it anywhere."""
    lay = Layout(log.read_bytes())
    pos = lay.index_of(2, 1)
    _, entries = lay.index(pos)
    t, offset = entries[3]
    lay.put("<Q", pos + 15 + 16 * 3, t + 1)
    fails(lay.written(tmp_path / "bad.mcap"),
          f"the message index of {STATE} after the chunk at log time {lay.chunk_times[2]} ns "
          f"gives log time {t + 1} ns to the message at offset {offset}, whose log time is "
          f"{t} ns")


def test_an_entry_left_out(log, tmp_path):
    """The records array one entry shorter, the record's length unchanged (the 16 bytes
    left are padding a reader skips): that message is missing from Foxglove's plots."""
    lay = Layout(log.read_bytes())
    pos = lay.index_of(0, 3)
    cid, entries = lay.index(pos)
    lay.put("<I", pos + 11, 16 * (len(entries) - 1))
    fails(lay.written(tmp_path / "bad.mcap"),
          f"the message index of channel 3 '/biped/contact' after the chunk at log time 0 ns "
          f"lists {len(entries) - 1} of the channel's {len(entries)} messages in the chunk: "
          f"not the one at offset {entries[-1][1]}, log time {entries[-1][0]} ns")


def test_an_entry_listed_twice(log, tmp_path):
    lay = Layout(log.read_bytes())
    pos = lay.index_of(0, 1)
    _, entries = lay.index(pos)
    lay.put("<QQ", pos + 15 + 16, *entries[0])
    fails(lay.written(tmp_path / "bad.mcap"),
          f"the message index of {STATE} after the chunk at log time 0 ns lists the message "
          f"at offset {entries[0][1]} twice")


def test_a_channel_left_without_its_index(log, tmp_path):
    """The last index after a chunk turned into a record type readers skip (0x80, the
    private range): that channel's messages in the chunk are unreachable by the index."""
    lay = Layout(log.read_bytes())
    pos = lay.indexes_after(1)[-1]
    cid, entries = lay.index(pos)
    lay.data[pos] = 0x80
    fails(lay.written(tmp_path / "bad.mcap"),
          f"the chunk at log time {lay.chunk_times[1]} ns holds {len(entries)} messages of "
          f"channel {cid} '{lay.topics[cid]}' and no message index of that channel follows it")


def _chunk_index(lay: Layout, k: int) -> tuple[int, dict[int, tuple[int, int]], int]:
    """(record offset, channel -> (field offset, value) of message_index_offsets, offset of
    message_index_length) of the k-th chunk index."""
    pos = lay.all(CHUNK_INDEX)[k]
    p = pos + 9 + 32
    (nbytes,) = struct.unpack_from("<I", lay.data, p)
    offsets = {}
    for q in range(p + 4, p + 4 + nbytes, 10):
        cid, value = struct.unpack_from("<HQ", lay.data, q)
        offsets[cid] = (q + 2, value)
    return pos, offsets, p + 4 + nbytes


def test_a_chunk_index_pointing_past_a_message_index(log, tmp_path):
    """The summary CRC is recomputed: it covers the chunk index as it was written."""
    lay = Layout(log.read_bytes())
    _, offsets, _ = _chunk_index(lay, 1)
    field_at, value = offsets[1]
    lay.put("<Q", field_at, value + 16)
    fails(lay.written(tmp_path / "bad.mcap"),
          f"the chunk index of the chunk at log time {lay.chunk_times[1]} ns points at the "
          f"message index of {STATE} at offset {value + 16} where it is at offset {value}")


def test_a_chunk_index_with_the_wrong_message_index_length(log, tmp_path):
    """Foxglove reads message_index_length bytes from the first index and refuses a
    chunk whose indexes do not fill them exactly."""
    lay = Layout(log.read_bytes())
    _, _, length_at = _chunk_index(lay, 0)
    (length,) = struct.unpack_from("<Q", lay.data, length_at)
    lay.put("<Q", length_at, length - 16)
    fails(lay.written(tmp_path / "bad.mcap"),
          f"the chunk index of the chunk at log time 0 ns gives message_index_length "
          f"{length - 16} where the chunk has {length}")


def _statistics(lay: Layout) -> int:
    (pos,) = lay.all(STATISTICS)
    return pos + 9


@pytest.mark.parametrize(("field", "fmt", "at"), [
    ("message_count", "<Q", 0), ("chunk_count", "<I", 22)])
def test_statistics_counts_that_disagree_with_the_file(log, tmp_path, field, fmt, at):
    lay = Layout(log.read_bytes())
    p = _statistics(lay) + at
    (n,) = struct.unpack_from(fmt, lay.data, p)
    lay.put(fmt, p, n + 1)
    fails(lay.written(tmp_path / "bad.mcap"),
          f"the statistics record gives {field} {n + 1} where the file has {n}")


def test_a_statistics_channel_count_that_disagrees_with_the_file(log, tmp_path):
    """What Foxglove shows as the number of messages of a topic."""
    lay = Layout(log.read_bytes())
    p = _statistics(lay) + 42  # channel_message_counts: uint32 bytes, (uint16, uint64)...
    (nbytes,) = struct.unpack_from("<I", lay.data, p)
    counts = {struct.unpack_from("<H", lay.data, q)[0]: q + 2
              for q in range(p + 4, p + 4 + nbytes, 10)}
    (n,) = struct.unpack_from("<Q", lay.data, counts[1])
    lay.put("<Q", counts[1], n - 1)
    fails(lay.written(tmp_path / "bad.mcap"),
          f"the statistics record counts {n - 1} messages of {STATE} where the file holds {n}")


def test_the_data_section_crc_covers_the_metadata_records(log, tmp_path):
    """A letter changed in the run record ("converged" -> "konverged") is caught by the data
    section's CRC, which our writer writes; a log written without it (before 2026-12-25)
    still reads, and there nothing protects the metadata."""
    old = copy_log(log, tmp_path / "old.mcap")
    for source, crc in ((log, True), (old, False)):
        check(source)
        data = bytearray(source.read_bytes())
        at = data.find(b'"converged"')
        data[at + 1] = ord("k")
        bad = tmp_path / f"bad-{crc}.mcap"
        bad.write_bytes(bytes(data))
        if crc:
            fails(bad, "its data section fails its CRC")
        else:
            assert check(bad)["run"]["status"] == "konverged"


def test_inspect_names_a_damaged_index_and_exits_2_without_a_traceback(log, tmp_path):
    bad = tmp_path / "bad.mcap"
    what = garble_an_index_entry(log, bad)
    for extra in ([], ["--recheck"]):
        done = subprocess.run([sys.executable, "-m", "gaitbench.comparisons.cli", "inspect",
                               *extra, str(bad)], capture_output=True, text=True, timeout=300)
        assert done.returncode == 2, done.stderr
        assert done.stderr == f"gaitbench: error: {bad}: corrupt MCAP file ({what})\n"
        assert done.stdout == ""
