"""A streaming MCAP writer that encodes a whole block of messages at once.

:class:`mcap.writer.Writer` builds every message record in Python, field by field
(about 5 µs a message here), which is most of the cost of logging a cheap rollout. This
writer packs the fixed part of all message records of a block with one NumPy structured
array, joins them with the JSON payloads, and writes the block as one chunk followed by
its message indexes; every other record (header, schemas, channels, metadata, chunk,
summary, footer) is serialised by the ``mcap`` package's own record classes. The layout
is the MCAP v0 specification's (https://mcap.dev/spec):

    magic, Header, Schema*, Channel*, Metadata, then per block: Chunk, MessageIndex*,
    ..., Metadata, DataEnd, summary (Schema*, Channel*, Statistics, ChunkIndex*,
    MetadataIndex*), SummaryOffset*, Footer, magic

CRCs: each chunk carries the CRC-32 of its uncompressed records, the ``DataEnd`` record
the CRC-32 of the whole data section (magic included) and the footer the CRC-32 of the
summary section and the footer's own leading fields, so every byte of a finished file
is covered (:func:`sim.mcaplog.verify_log` checks them all). Files are read by
``mcap.reader.make_reader`` (indexed) and ``mcap.reader.StreamReader`` (record by
record, also a file cut short by SIGKILL) and are tested that way.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence
from typing import BinaryIO

import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Header,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

__all__ = ["BlockWriter", "MAGIC"]

#: The eight bytes that open and close an MCAP file.
MAGIC = b"\x89MCAP0\r\n"

# Opcode, record length, channel id, sequence, log time, publish time: 31 bytes.
_MESSAGE_HEAD = np.dtype(
    [
        ("op", "u1"),
        ("length", "<u8"),
        ("channel", "<u2"),
        ("sequence", "<u4"),
        ("log_time", "<u8"),
        ("publish_time", "<u8"),
    ]
)
_INDEX_ENTRY = np.dtype([("log_time", "<u8"), ("offset", "<u8")])


def _compressor():
    try:
        import zstandard
    except ImportError:  # pragma: no cover - depends on the environment
        return "", None
    return "zstd", zstandard.ZstdCompressor(level=1)  # faster than 3, as small on traces


class BlockWriter:
    """Write an MCAP file whose messages arrive in blocks, one chunk per block.

    Parameters
    ----------
    stream : binary file
        Open for writing; not closed by :meth:`finish`.
    library : str
        Written in the header.
    compress : bool
        Compress chunks with zstd when the ``zstandard`` package is installed.
    """

    def __init__(self, stream: BinaryIO, library: str = "", *, compress: bool = True):
        self._f = stream
        self._compression, self._zstd = _compressor() if compress else ("", None)
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_index: list[ChunkIndex] = []
        self._metadata_index: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._n_messages = 0
        self._t_start: int | None = None
        self._t_end = 0
        self._crc = 0  # running CRC-32 of the data section
        self._out(MAGIC)
        self._write(Header(profile="", library=library))

    def _out(self, data: bytes) -> None:
        self._crc = zlib.crc32(data, self._crc)
        self._f.write(data)

    def _write(self, record: McapRecord) -> tuple[int, int]:
        """Serialise one record at the end of the file; return its offset and length."""
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        offset = self._f.tell()
        self._out(data)
        return offset, len(data)

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Add a schema; return its id (1, 2, ...).

        Parameters
        ----------
        name : str
            The schema's name.
        encoding : str
            Its encoding (``jsonschema``, ...).
        data : bytes
            The schema.
        """
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._write(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        """Add a channel; return its id (1, 2, ...).

        Parameters
        ----------
        topic : str
            The channel's topic.
        message_encoding : str
            Encoding of its messages (``json``, ...).
        schema_id : int
            Id of its schema (:meth:`register_schema`; 0 for none).
        """
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata={},
        )
        self._channels.append(channel)
        self._counts[channel.id] = 0
        self._write(channel)
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Add a metadata record (string keys and values).

        Parameters
        ----------
        name : str
            The record's name.
        data : dict of str to str
            Its keys and values.
        """
        offset, length = self._write(Metadata(name=name, metadata=data))
        self._metadata_index.append(MetadataIndex(offset=offset, length=length, name=name))

    def write_block(
        self,
        channel_id: int,
        log_times: np.ndarray,
        payloads: Sequence[bytes],
        first_sequence: int = 0,
    ) -> None:
        """Write messages of one channel as one chunk with its message index, and flush.

        Parameters
        ----------
        channel_id : int
        log_times : ndarray of int, shape (n,)
            Log (and publish) times in nanoseconds, non-decreasing.
        payloads : sequence of bytes, length n
            Encoded messages.
        first_sequence : int
            Sequence number of the first message; the others count up from it.
        """
        n = len(payloads)
        if n == 0:
            return
        times = np.asarray(log_times, dtype=np.uint64)
        sizes = np.fromiter(map(len, payloads), dtype=np.uint64, count=n)
        head = np.empty(n, dtype=_MESSAGE_HEAD)
        head["op"] = int(Opcode.MESSAGE)
        head["length"] = sizes + np.uint64(22)
        head["channel"] = channel_id
        head["sequence"] = np.arange(first_sequence, first_sequence + n, dtype=np.uint32)
        head["log_time"] = times
        head["publish_time"] = times
        raw = head.tobytes()
        step = _MESSAGE_HEAD.itemsize
        parts: list[bytes] = [b""] * (2 * n)
        parts[0::2] = [raw[i : i + step] for i in range(0, n * step, step)]
        parts[1::2] = payloads
        records = b"".join(parts)
        offsets = np.zeros(n, dtype=np.uint64)
        np.cumsum(sizes[:-1] + np.uint64(step), out=offsets[1:])
        data = self._zstd.compress(records) if self._zstd is not None else records
        t0, t1 = int(times[0]), int(times[-1])
        chunk_offset, chunk_length = self._write(
            Chunk(
                message_start_time=t0,
                message_end_time=t1,
                uncompressed_size=len(records),
                uncompressed_crc=zlib.crc32(records),
                compression=self._compression,
                data=data,
            )
        )
        entries = np.empty(n, dtype=_INDEX_ENTRY)
        entries["log_time"] = times
        entries["offset"] = offsets
        body = entries.tobytes()
        index_offset = self._f.tell()
        # MessageIndex: opcode, length, channel id (u16), entries' byte length (u32), entries.
        self._out(
            bytes([int(Opcode.MESSAGE_INDEX)])
            + (6 + len(body)).to_bytes(8, "little")
            + channel_id.to_bytes(2, "little")
            + len(body).to_bytes(4, "little")
            + body
        )
        self._chunk_index.append(
            ChunkIndex(
                message_start_time=t0,
                message_end_time=t1,
                chunk_start_offset=chunk_offset,
                chunk_length=chunk_length,
                message_index_offsets={channel_id: index_offset},
                message_index_length=self._f.tell() - index_offset,
                compression=self._compression,
                compressed_size=len(data),
                uncompressed_size=len(records),
            )
        )
        self._counts[channel_id] += n
        self._n_messages += n
        self._t_start = t0 if self._t_start is None else min(self._t_start, t0)
        self._t_end = max(self._t_end, t1)
        self._f.flush()

    def finish(self) -> None:
        """Write the summary section and the footer (the file is then complete)."""
        self._write(DataEnd(data_section_crc=self._crc))
        summary_start = self._f.tell()
        self._crc = 0  # from here: the summary CRC
        offsets: list[SummaryOffset] = []
        groups: list[tuple[int, list[McapRecord]]] = [
            (Opcode.SCHEMA, list(self._schemas)),
            (Opcode.CHANNEL, list(self._channels)),
            (
                Opcode.STATISTICS,
                [
                    Statistics(
                        message_count=self._n_messages,
                        schema_count=len(self._schemas),
                        channel_count=len(self._channels),
                        attachment_count=0,
                        metadata_count=len(self._metadata_index),
                        chunk_count=len(self._chunk_index),
                        message_start_time=self._t_start or 0,
                        message_end_time=self._t_end,
                        channel_message_counts=dict(self._counts),
                    )
                ],
            ),
            (Opcode.CHUNK_INDEX, list(self._chunk_index)),
            (Opcode.METADATA_INDEX, list(self._metadata_index)),
        ]
        for opcode, records in groups:
            if not records:
                continue
            start = self._f.tell()
            for record in records:
                self._write(record)
            offsets.append(
                SummaryOffset(
                    group_opcode=int(opcode),
                    group_start=start,
                    group_length=self._f.tell() - start,
                )
            )
        offsets_start = self._f.tell()
        for offset in offsets:
            self._write(offset)
        head = struct.pack("<BQQQ", int(Opcode.FOOTER), 8 + 8 + 4, summary_start, offsets_start)
        crc = zlib.crc32(head, self._crc)
        self._f.write(head + struct.pack("<I", crc))
        self._f.write(MAGIC)
        self._f.flush()
