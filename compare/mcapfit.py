"""The ``/compare/fit`` topic: the modal fit stored in a rollout's MCAP log.

A rollout log (:mod:`sim.mcaplog`) is written while the bicycle is simulated; the fit is
known only afterwards. :func:`add_fit` verifies the log (every CRC,
:func:`sim.mcaplog.verify_log`; an altered file raises and is never re-sealed with fresh
CRCs), then rewrites it with every record it holds plus one ``/compare/fit`` message
(with data-section, chunk and summary CRCs), into a temporary file that then replaces
the original atomically (``os.replace``), so an interruption leaves either the old or
the new file, never a broken one.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

from mcap.reader import make_reader
from mcap.writer import Writer

__all__ = ["FIT_TOPIC", "FIT_SCHEMA", "add_fit", "read_fit"]

FIT_TOPIC = "/compare/fit"

FIT_SCHEMA = {
    "title": "whipple.CompareFit",
    "description": (
        "Modal eigenvalues (1/s) fitted from the roll and steer traces of this rollout, beside "
        "the linear prediction; complex numbers as [re, im]."
    ),
    "type": "object",
    "properties": {
        "speed": {"type": "number", "description": "initial forward speed (m/s)"},
        "window": {
            "type": ["array", "null"],
            "items": {"type": "number"},
            "description": "fit window [t0, t1] (s)",
        },
        "refused": {"type": ["string", "null"], "description": "why no fit is reported"},
        "tolerance": {"type": "number", "description": "absolute tolerance (1/s)"},
        "rtol": {"type": "number", "description": "relative tolerance (times |lambda|)"},
        "passed": {"type": ["boolean", "null"]},
        "modes": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "name": {"type": "string"},
                    "linear": {"type": "array", "items": {"type": "number"}},
                    "varpro": {"type": ["array", "null"], "items": {"type": "number"}},
                    "varpro_sigma": {"type": ["array", "null"], "items": {"type": "number"}},
                    "pencil": {"type": ["array", "null"], "items": {"type": "number"}},
                    "pencil_sigma": {"type": ["array", "null"], "items": {"type": "number"}},
                    "error": {"type": ["array", "null"], "items": {"type": "number"}},
                    "methods_agree": {"type": ["boolean", "null"]},
                    "reason": {"type": ["string", "null"]},
                },
            },
        },
    },
    "required": ["speed", "modes"],
}


def add_fit(path: str | Path, fit: dict) -> None:
    """Store ``fit`` (a JSON-ready dict) as the ``/compare/fit`` message of a log.

    An earlier ``/compare/fit`` message is replaced. The log time of the message is that
    of the last record in the file.

    Parameters
    ----------
    path : str or Path
        A complete MCAP log.
    fit : dict
        Follows :data:`FIT_SCHEMA`.
    """
    from whipple.sim.mcaplog import verify_log

    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    data = verify_log(path)  # never rewrite (and so re-seal) a log that was altered
    try:
        _rewrite(io.BytesIO(data), tmp, fit)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _rewrite(src, tmp: Path, fit: dict) -> None:
    with open(tmp, "wb") as dst:
        reader = make_reader(src)
        header = reader.get_header()
        writer = Writer(dst, enable_data_crcs=True)
        writer.start(profile=header.profile, library=header.library)
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        last_time = 0
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.topic == FIT_TOPIC:
                continue
            if channel.id not in channel_ids:
                if schema is not None and schema.id not in schema_ids:
                    schema_ids[schema.id] = writer.register_schema(
                        schema.name, schema.encoding, schema.data
                    )
                channel_ids[channel.id] = writer.register_channel(
                    channel.topic,
                    channel.message_encoding,
                    schema_ids.get(schema.id, 0) if schema is not None else 0,
                    dict(channel.metadata),
                )
            writer.add_message(
                channel_ids[channel.id],
                message.log_time,
                message.data,
                message.publish_time,
                message.sequence,
            )
            last_time = max(last_time, message.log_time)
        for meta in reader.iter_metadata():
            writer.add_metadata(meta.name, dict(meta.metadata))
        sid = writer.register_schema(
            "whipple.CompareFit", "jsonschema", json.dumps(FIT_SCHEMA).encode()
        )
        cid = writer.register_channel(FIT_TOPIC, "json", sid)
        writer.add_message(cid, last_time, json.dumps(fit).encode(), last_time)
        writer.finish()


def read_fit(path: str | Path) -> dict | None:
    """The ``/compare/fit`` message of a log, or ``None`` if it has none or is unreadable.

    Parameters
    ----------
    path : str or Path
        The log.
    """
    try:
        with open(path, "rb") as f:
            for _, _, message in make_reader(f).iter_messages(topics=[FIT_TOPIC]):
                return json.loads(message.data)
    except Exception:  # a truncated or foreign file has no usable fit
        return None
    return None
