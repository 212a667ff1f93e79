"""A log copied by the plain mcap writer (the tests' way to make a log as another writer,
or an older version of ours, would have written it)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer


def copy_log(src: Path, dst: Path, *, drop_records=(), drop_attachments=False,
             data_crcs=False, transform: Callable[[str, bytes], bytes] | None = None) -> Path:
    """``src`` rewritten to ``dst`` with the same schemas, channels, messages, attachments
    and metadata records, less ``drop_records`` (names) and, if ``drop_attachments``, the
    attachments; with the data section's CRC only if ``data_crcs`` (our writer writes it
    since 2026-12-25; the mcap writer's default is off); each message's data passed
    through ``transform(topic, data)`` if given."""
    with open(src, "rb") as f, open(dst, "wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        w = Writer(out, compression=CompressionType.ZSTD, enable_data_crcs=data_crcs)
        w.start(profile=reader.get_header().profile, library="test")
        sids = {i: w.register_schema(s.name, s.encoding, s.data)
                for i, s in summary.schemas.items()}
        cids = {i: w.register_channel(c.topic, c.message_encoding, sids[c.schema_id])
                for i, c in summary.channels.items()}
        for _, channel, m in reader.iter_messages(log_time_order=False):
            data = m.data if transform is None else transform(channel.topic, m.data)
            w.add_message(cids[channel.id], m.log_time, data, m.publish_time, m.sequence)
        if not drop_attachments:
            for a in reader.iter_attachments():
                w.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        for m in reader.iter_metadata():
            if m.name not in drop_records:
                w.add_metadata(m.name, m.metadata)
        w.finish()
    return Path(dst)
