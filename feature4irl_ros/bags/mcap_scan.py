"""A linear, damage-tolerant MCAP scanner: every message's channel, log time and data position.

Reads the file front to back (the summary at the end is not needed, so a file cut short by a killed
recorder reads up to its last complete record; a cut chunk is decompressed as far as it goes).
Message positions come from the chunks' message index records (vectorised) when present, otherwise
from walking the records. Record layouts: https://mcap.dev/spec.
"""

from __future__ import annotations

import struct
import sys
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .errors import BagError

if sys.version_info >= (3, 14):
    from compression import zstd
else:
    from backports import zstd

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE, OP_CHUNK, OP_MESSAGE_INDEX = 1, 2, 3, 4, 5, 6, 7
OP_METADATA, OP_DATA_END = 0x0C, 0x0F
MESSAGE_PREFIX = 9 + 2 + 4 + 8 + 8  # opcode, record length, channel id, sequence, log time, publish time

_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQ")


@dataclass(frozen=True)
class Channel:
    """One MCAP channel (a rosbag2 topic connection) with its schema."""

    id: int
    topic: str
    msgtype: str
    message_encoding: str
    schema_encoding: str
    schema_text: str
    metadata: dict[str, str] = field(default_factory=dict)


@dataclass
class McapContents:
    """Everything readable in one MCAP file.

    ``buf`` holds the decompressed records; message ``i`` has its CDR data at
    ``buf[data_start[i]:data_start[i] + data_size[i]]``; messages are in file order.
    """

    path: Path
    channels: dict[int, Channel]
    buf: NDArray[np.uint8]
    channel_id: NDArray[np.int64]
    log_time: NDArray[np.int64]
    data_start: NDArray[np.int64]
    data_size: NDArray[np.int64]
    metadata: dict[str, dict[str, str]]
    complete: bool
    damage: str = ""
    unreadable_bytes: int = 0

    def data(self, index: int) -> bytes:
        start = int(self.data_start[index])
        return self.buf[start:start + int(self.data_size[index])].tobytes()

    def messages_of(self, channel_ids: set[int] | list[int]) -> NDArray[np.int64]:
        """Indices of the messages on ``channel_ids``, ordered by log time (file order on ties)."""
        rows = np.flatnonzero(np.isin(self.channel_id, list(channel_ids)))
        return rows[np.argsort(self.log_time[rows], kind="stable")]


def _string(data: bytes | memoryview, pos: int) -> tuple[str, int]:
    (n,) = _U32.unpack_from(data, pos)
    return bytes(data[pos + 4:pos + 4 + n]).decode("utf-8", "replace"), pos + 4 + n


def _string_map(data: bytes | memoryview, pos: int) -> tuple[dict[str, str], int]:
    (n,) = _U32.unpack_from(data, pos)
    end, pos, out = pos + 4 + n, pos + 4, {}
    while pos < end:
        key, pos = _string(data, pos)
        value, pos = _string(data, pos)
        out[key] = value
    return out, end


class _Scanner:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.schemas: dict[int, tuple[str, str, str]] = {}
        self.channel_records: dict[int, tuple[int, str, str, dict[str, str]]] = {}
        self.metadata: dict[str, dict[str, str]] = {}
        self.segments: list[bytes] = []
        self.base = 0
        self.columns: list[tuple[NDArray[np.int64], ...]] = []
        self.loose = bytearray()  # messages outside chunks, copied here
        self.loose_rows: list[tuple[int, int, int, int]] = []

    # -- records that may appear anywhere ------------------------------------------------------
    def other_record(self, op: int, body: bytes | memoryview) -> None:
        if op == OP_SCHEMA:
            (sid,) = _U16.unpack_from(body, 0)
            name, pos = _string(body, 2)
            encoding, pos = _string(body, pos)
            (n,) = _U32.unpack_from(body, pos)
            self.schemas[sid] = (name, encoding, bytes(body[pos + 4:pos + 4 + n]).decode("utf-8", "replace"))
        elif op == OP_CHANNEL:
            cid, sid = struct.unpack_from("<HH", body, 0)
            topic, pos = _string(body, 4)
            encoding, pos = _string(body, pos)
            meta, _ = _string_map(body, pos)
            self.channel_records[cid] = (sid, topic, encoding, meta)
        elif op == OP_METADATA:
            name, pos = _string(body, 0)
            self.metadata[name], _ = _string_map(body, pos)

    def walk(self, data: bytes, start: int, stop: int, *, partial: bool = False) -> list[tuple[int, int, int, int]]:
        """Records in ``data[start:stop]``; returns (channel, log_time, data_start, data_size) of messages."""
        rows = []
        pos = start
        while pos + 9 <= stop:
            op, length = _REC.unpack_from(data, pos)
            end = pos + 9 + length
            if end > stop:
                if partial:
                    break
                raise BagError(f"{self.path}: corrupt record at byte {pos} inside a chunk (length {length} "
                               "runs past the chunk): the file is damaged; re-record or re-copy it")
            if op == OP_MESSAGE:
                cid, _seq, log_time = _MSG.unpack_from(data, pos + 9)
                rows.append((cid, log_time, pos + MESSAGE_PREFIX, length - (MESSAGE_PREFIX - 9)))
            else:
                self.other_record(op, memoryview(data)[pos + 9:end])
            pos = end
        return rows

    # -- chunks ---------------------------------------------------------------------------------
    def add_segment(self, content: bytes, index: dict[int, NDArray[np.uint64]], *, partial: bool) -> int:
        """Register one decompressed chunk; returns the number of messages found in it."""
        rows_np: tuple[NDArray[np.int64], ...] | None = None
        if index and not partial and sum(len(pairs) for pairs in index.values()):
            rows_np = self._rows_from_index(content, index)
        if rows_np is None:
            rows = self.walk(content, 0, len(content), partial=partial)
            arr = np.array(rows, dtype=np.int64).reshape(-1, 4)
            rows_np = (arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3])
        cid, log_time, start, size = rows_np
        self.columns.append((cid, log_time, start + self.base, size))
        self.segments.append(content)
        self.base += len(content)
        return len(cid)

    def _rows_from_index(
        self, content: bytes, index: dict[int, NDArray[np.uint64]]
    ) -> tuple[NDArray[np.int64], ...] | None:
        buf = np.frombuffer(content, dtype=np.uint8)
        cids = np.concatenate([np.full(len(p), c, dtype=np.int64) for c, p in index.items()])
        offsets = np.concatenate([p[:, 1] for p in index.values()]).astype(np.int64)
        order = np.argsort(offsets, kind="stable")
        cids, offsets = cids[order], offsets[order]
        if np.any(offsets + MESSAGE_PREFIX > len(content)) or np.any(buf[offsets] != OP_MESSAGE):
            return None  # index does not match the records: walk instead
        lengths = np.ascontiguousarray(buf[offsets[:, None] + 1 + np.arange(8)]).view("<u8").ravel().astype(np.int64)
        ends = offsets + 9 + lengths
        if np.any(ends > len(content)) or np.any(ends[:-1] > offsets[1:]):
            return None
        # Non-message records (schemas, channels) sit in the gaps between indexed messages.
        gap_starts = np.concatenate([[0], ends])
        gap_ends = np.concatenate([offsets, [len(content)]])
        for gs, ge in zip(gap_starts[gap_starts < gap_ends], gap_ends[gap_starts < gap_ends], strict=True):
            if self.walk(content, int(gs), int(ge)):
                return None  # unindexed messages present
        log_time = np.ascontiguousarray(buf[offsets[:, None] + 15 + np.arange(8)]).view("<u8").ravel()
        return cids, log_time.astype(np.int64), offsets + MESSAGE_PREFIX, lengths - (MESSAGE_PREFIX - 9)

    def chunk(self, body: memoryview, *, truncated: bool) -> tuple[bytes, str]:
        """Decompressed records of a chunk record body (as far as it goes when ``truncated``)."""
        _start, _end, size, crc = struct.unpack_from("<QQQI", body, 0)
        compression, pos = _string(body, 28)
        (records_len,) = _U64.unpack_from(body, pos)
        records = body[pos + 8:pos + 8 + records_len]
        if compression == "":
            content = bytes(records)
        elif compression == "zstd":
            if truncated:
                content = zstd.ZstdDecompressor().decompress(bytes(records))
            else:
                content = zstd.decompress(bytes(records))
        elif compression == "lz4":
            if truncated:
                return b"", "lz4"
            import lz4.frame

            content = lz4.frame.decompress(bytes(records))
        else:
            raise BagError(f"{self.path}: chunk compression '{compression}' is not supported (zstd, lz4 or none); "
                           "re-compress the bag, e.g. with `mcap convert`")
        if not truncated and crc and zlib.crc32(content) != crc:
            raise BagError(f"{self.path}: a chunk fails its CRC check: the file is corrupt; re-copy or re-record it")
        if not truncated and len(content) != size:
            raise BagError(f"{self.path}: a chunk decompresses to {len(content)} bytes, expected {size}: file corrupt")
        return content, compression

    def finish(self, complete: bool, damage: str, unreadable: int) -> McapContents:
        if self.loose_rows:
            arr = np.array(self.loose_rows, dtype=np.int64)
            self.columns.append((arr[:, 0], arr[:, 1], arr[:, 2] + self.base, arr[:, 3]))
            self.segments.append(bytes(self.loose))
        channels = {}
        for cid, (sid, topic, encoding, meta) in self.channel_records.items():
            name, schema_encoding, text = self.schemas.get(sid, ("", "", ""))
            channels[cid] = Channel(cid, topic, name, encoding, schema_encoding, text, meta)
        cols = [np.concatenate(parts) if parts else np.zeros(0, np.int64) for parts in zip(*self.columns, strict=True)]
        if not cols:
            cols = [np.zeros(0, np.int64)] * 4
        return McapContents(
            path=self.path, channels=channels,
            buf=np.frombuffer(b"".join(self.segments), dtype=np.uint8),
            channel_id=cols[0], log_time=cols[1], data_start=cols[2], data_size=cols[3],
            metadata=self.metadata, complete=complete, damage=damage, unreadable_bytes=unreadable,
        )


def scan_mcap(path: Path) -> McapContents:
    """Scan one ``.mcap`` file; damage (a cut-off end) is reported in the result, not raised."""
    raw = path.read_bytes()
    if not raw.startswith(MAGIC):
        what = "is empty" if not raw else "does not start with the MCAP magic bytes"
        raise BagError(f"{path} {what}: not an MCAP file (or cut before its first byte was flushed); "
                       "pass a rosbag2 directory or a .mcap written by rosbag2/rosbags/this project")
    scanner = _Scanner(path)
    view = memoryview(raw)
    pos, size = len(MAGIC), len(raw)
    complete, damage, unreadable = False, "", 0
    pending: tuple[bytes, dict[int, NDArray[np.uint64]]] | None = None

    def flush_pending() -> None:
        nonlocal pending
        if pending is not None:
            scanner.add_segment(pending[0], pending[1], partial=False)
            pending = None

    while pos < size:
        if pos + 9 > size:
            damage, unreadable = f"file ends inside a record header at byte {pos}", size - pos
            break
        op, length = _REC.unpack_from(raw, pos)
        end = pos + 9 + length
        body = view[pos + 9:min(end, size)]
        if end > size:
            flush_pending()
            recovered = 0
            if op == OP_CHUNK:
                try:
                    content, _ = scanner.chunk(body, truncated=True)
                except (struct.error, zstd.ZstdError):
                    content = b""
                recovered = scanner.add_segment(content, {}, partial=True)
            damage = (f"file ends inside a {'chunk' if op == OP_CHUNK else f'op-{op:#04x}'} record at byte {pos} "
                      f"of {size} (the writer was stopped before closing); {recovered} messages recovered "
                      "from the cut record")
            unreadable = size - pos
            break
        if op == OP_MESSAGE_INDEX:
            if pending is not None:
                (cid,) = _U16.unpack_from(body, 0)
                (nbytes,) = _U32.unpack_from(body, 2)
                pending[1][cid] = np.frombuffer(body[6:6 + nbytes], dtype="<u8").reshape(-1, 2)
        else:
            flush_pending()
            if op == OP_CHUNK:
                pending = (scanner.chunk(body, truncated=False)[0], {})
            elif op == OP_MESSAGE:
                cid, _seq, log_time = _MSG.unpack_from(raw, pos + 9)
                start = len(scanner.loose)
                scanner.loose += raw[pos + MESSAGE_PREFIX:end]
                scanner.loose_rows.append((cid, log_time, start, end - pos - MESSAGE_PREFIX))
            elif op == OP_FOOTER:
                complete = True
                break
            else:
                scanner.other_record(op, body)
        pos = end
    flush_pending()
    if not complete and not damage:
        damage = "file has no footer (the writer was stopped before closing)"
    return scanner.finish(complete, damage, unreadable)
