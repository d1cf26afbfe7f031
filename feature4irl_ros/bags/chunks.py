"""CDR payloads of chosen channels of a complete MCAP file in bulk, located by the chunks' message indexes.

Fast path beside rosbags' ``Reader.messages`` (benchmarks/bench_bags.py prints both in one run).
mcap's public readers give the structure (summary, chunk records, decompression); only the message
index entries and the fixed 31-byte message record head of the MCAP spec (https://mcap.dev/spec)
are read here, with numpy instead of one Python object per message.
"""

from __future__ import annotations

from collections.abc import Collection
from pathlib import Path

import numpy as np
from mcap.records import Chunk
from mcap.stream_reader import StreamReader, get_chunk_data_stream
from mcap.summary import Summary
from numpy.typing import NDArray

MESSAGE_HEAD = 1 + 8 + 2 + 4 + 8 + 8  # opcode, record length, channel id, sequence, log time, publish time
INDEX_HEAD = 1 + 8 + 2 + 4  # opcode, record length, channel id, length of the (log time, offset) entries
OP_MESSAGE, OP_MESSAGE_INDEX = 0x05, 0x07

IndexedPayloads = tuple[NDArray[np.uint8], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                        NDArray[np.int64]]  # buf, channel id, log time, payload start, payload size


def indexed_payloads(path: Path, summary: Summary, channel_ids: Collection[int]) -> IndexedPayloads | None:
    """The messages of ``channel_ids`` in file order: payload i is ``buf[start[i]:start[i] + size[i]]``.

    None when the indexes do not match the chunks or miss messages (read the file another way then).
    """
    parts: list[NDArray[np.uint8]] = []
    rows: list[tuple[NDArray[np.int64], ...]] = []
    base = 0
    with path.open("rb") as handle:
        for index in summary.chunk_indexes:
            wanted = sorted(c for c in index.message_index_offsets if c in channel_ids)
            if not wanted:
                continue
            handle.seek(index.chunk_start_offset)
            chunk = next(StreamReader(handle, skip_magic=True, emit_chunks=True).records)
            if not isinstance(chunk, Chunk):
                return None
            stream, size = get_chunk_data_stream(chunk)
            content = np.frombuffer(stream.read(size), dtype=np.uint8)
            for cid in wanted:
                handle.seek(index.message_index_offsets[cid])
                head = handle.read(INDEX_HEAD)
                if len(head) < INDEX_HEAD or head[0] != OP_MESSAGE_INDEX or \
                        int.from_bytes(head[9:11], "little") != cid:
                    return None
                entries = np.frombuffer(handle.read(int.from_bytes(head[11:15], "little")), dtype="<u8")
                if len(entries) % 2:
                    return None
                log_time, offset = entries.reshape(-1, 2).astype(np.int64).T
                if np.any(offset + MESSAGE_HEAD > size) or np.any(content[offset] != OP_MESSAGE):
                    return None
                length = np.ascontiguousarray(content[offset[:, None] + np.arange(1, 9)]).view("<u8").ravel()
                payload_size = length.astype(np.int64) - (MESSAGE_HEAD - 9)
                if np.any(payload_size < 0) or np.any(offset + MESSAGE_HEAD + payload_size > size):
                    return None
                rows.append((np.full(len(offset), cid, dtype=np.int64), log_time, base + offset + MESSAGE_HEAD,
                             payload_size))
            parts.append(content)
            base += size
    counts = summary.statistics.channel_message_counts if summary.statistics is not None else None
    if counts is not None and sum(len(r[0]) for r in rows) != sum(counts.get(c, 0) for c in channel_ids):
        return None  # messages outside the indexes (unindexed chunks or records)
    if not rows:
        empty = np.zeros(0, dtype=np.int64)
        return np.zeros(0, dtype=np.uint8), empty, empty, empty, empty
    channel, log_time, start, payload_size = (np.concatenate(column) for column in zip(*rows, strict=True))
    order = np.argsort(start, kind="stable")
    return np.concatenate(parts), channel[order], log_time[order], start[order], payload_size[order]
