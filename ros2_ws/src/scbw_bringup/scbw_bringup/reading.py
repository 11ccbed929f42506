"""Reading SCBW recordings (MCAP): the windows of each topic decoded into arrays."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from scbw_core import cdr
from scbw_core import messages as M


class RecordingError(ValueError):
    """The file is not a readable SCBW recording; the message says what is wrong."""


WINDOW_KINDS = {"/scbw/initial_state": cdr.BODY_STATE, "/scbw/body_state": cdr.BODY_STATE,
                "/scbw/muscle_state": cdr.MUSCLE_STATE, "/scbw/u_alpha": cdr.MUSCLE_COMMAND,
                "/scbw/u_desc": cdr.MUSCLE_COMMAND, "/scbw/spinal_state": cdr.SPINAL_STATE}


def check_recording(path: str | Path) -> Path:
    """path as a Path, or RecordingError saying why it is not a readable MCAP file."""
    path = Path(path)
    if not path.exists():
        raise RecordingError(f"{path}: no such file")
    if path.is_dir():
        raise RecordingError(f"{path}: is a directory, expected an MCAP file")
    try:
        with open(path, "rb") as fh:
            head = fh.read(8)
    except OSError as exc:
        raise RecordingError(f"{path}: cannot be read: {exc.strerror}") from None
    if head != b"\x89MCAP0\r\n":
        raise RecordingError(f"{path}: not an MCAP file")
    return path


def read_messages(path: str | Path, topics=None):
    """(topic, log_time_ns, data bytes) in file order; tolerates a file cut short or damaged (a
    chunk that does not decompress): returns what it holds, `truncated` set in the second value."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    path = check_recording(path)
    out, truncated, metadata = [], False, {}
    with open(path, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)        # damage inside a chunk is found, not read as data
        try:
            for schema, channel, message in reader.iter_messages(topics=topics, log_time_order=False):
                out.append((channel.topic, message.log_time, message.data))
        except (McapError, EOFError, ValueError, OSError, RuntimeError):     # RuntimeError: LZ4/zstd
            truncated = True
            if not out:
                out = _scan(path, topics)
        try:
            for m in reader.iter_metadata():
                metadata[m.name] = dict(m.metadata)
        except Exception:
            pass
    return out, truncated, metadata


def channel_types(path: str | Path) -> dict[str, tuple[str, str]]:
    """{topic: (message type name, its recorded definition)} of a recording's channels, from its
    summary or, in a file cut short or damaged, from the schema and channel records it holds."""
    from mcap.reader import make_reader
    from mcap.records import Channel, Schema
    from mcap.stream_reader import StreamReader

    path = check_recording(path)
    try:
        with open(path, "rb") as fh:
            summary = make_reader(fh).get_summary()
        if summary is not None:
            return {ch.topic: (summary.schemas[ch.schema_id].name, summary.schemas[ch.schema_id].data.decode())
                    for ch in summary.channels.values()}
    except Exception:                # no usable summary: read the records that are there
        pass
    schemas, types = {}, {}
    with open(path, "rb") as fh:
        try:
            for rec in StreamReader(fh, skip_magic=False).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = (rec.name, rec.data.decode())
                elif isinstance(rec, Channel) and rec.schema_id in schemas:
                    types[rec.topic] = schemas[rec.schema_id]
        except Exception:
            pass
    return types


def _scan(path: Path, topics):
    """Messages of a file cut short (no summary section): read records sequentially."""
    from mcap.stream_reader import StreamReader
    from mcap.records import Channel, Message
    from mcap.exceptions import McapError

    out, channels = [], {}
    with open(path, "rb") as fh:
        try:
            for rec in StreamReader(fh, skip_magic=False, validate_crcs=True).records:
                if isinstance(rec, Channel):
                    channels[rec.id] = rec.topic
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    topic = channels[rec.channel_id]
                    if topics is None or topic in topics:
                        out.append((topic, rec.log_time, rec.data))
        except (McapError, EOFError, ValueError, OSError, Exception):
            pass
    return out


def windows(messages, topic: str) -> list[dict]:
    """Decoded windows of one windowed topic, ordered by first step, without duplicates."""
    kind = WINDOW_KINDS[topic]
    seen = {}
    for t, _, data in messages:
        if t == topic:
            d = cdr.decode(kind, data)
            seen[d["first_step"]] = d
    return [seen[k] for k in sorted(seen)]


def body_run(messages) -> dict:
    """Concatenated body signals of a recording (see scbw_core.messages.body_arrays) plus dt."""
    ws = windows(messages, "/scbw/body_state")
    if not ws:
        raise RecordingError("the recording has no /scbw/body_state messages")
    samples = np.concatenate([w["samples"] for w in ws])
    out = M.body_arrays(samples)
    out["dt"] = ws[0]["dt"]
    out["step"] = samples["step"].astype(np.int64)
    out["last_window"] = bool(ws[-1]["last_window"])
    return out


def muscle_run(messages, topic: str, field: str = "samples") -> np.ndarray:
    ws = windows(messages, topic)
    return np.concatenate([cdr.muscle_values(w[field]) for w in ws]) if ws else np.zeros((0, 2, 9))
