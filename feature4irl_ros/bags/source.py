"""Opening a bag: a rosbag2 directory (metadata.yaml + .mcap files) or a bare .mcap file.

A complete .mcap is opened with rosbags' ``Reader`` (topics, counts, time range) and mcap's
``make_reader`` (metadata records, summary); its messages come in bulk through :mod:`.chunks`. A file
rosbags cannot open (no footer or summary: a killed recorder, a cut copy), or one without usable
message indexes, is read front to back with mcap's ``StreamReader``, up to its last complete record.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap.exceptions import EndOfFile, InvalidMagic
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.records import Channel as McapChannel
from mcap.records import Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.summary import Summary
from numpy.typing import NDArray
from rosbags.rosbag2 import Reader, ReaderError

from .chunks import indexed_payloads
from .errors import BagError

CUSTOM_DATA_RECORD = "feature4irl"


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag: type and number of readable messages."""

    topic: str
    msgtype: str
    count: int


@dataclass(frozen=True)
class Messages:
    """Messages of some topics in log-time order (file order on ties).

    Row i: topic ``topics[topic_index[i]]``, ``log_time[i]`` (ns), CDR bytes ``buf[starts[i]:starts[i] + sizes[i]]``.
    """

    topics: list[str]
    topic_index: NDArray[np.int64]
    log_time: NDArray[np.int64]
    buf: NDArray[np.uint8]
    starts: NDArray[np.int64]
    sizes: NDArray[np.int64]

    def __len__(self) -> int:
        return len(self.log_time)

    def joined(self) -> tuple[NDArray[np.uint8], NDArray[np.int64], NDArray[np.int64]]:
        return self.buf, self.starts, self.sizes

    @property
    def payloads(self) -> list[bytes]:
        return [self.buf[a:a + n].tobytes() for a, n in zip(self.starts.tolist(), self.sizes.tolist(), strict=True)]

    @property
    def topic(self) -> list[str]:
        return [self.topics[k] for k in self.topic_index.tolist()]


def _messages(topics: list[str], rows: list[tuple[int, int, bytes]]) -> Messages:
    """Messages from (topic index, log time, CDR) rows, sorted by log time."""
    sizes = np.fromiter((len(d) for _, _, d in rows), dtype=np.int64, count=len(rows))
    return Messages(topics, np.array([k for k, _, _ in rows], dtype=np.int64).reshape(-1),
                    np.array([t for _, t, _ in rows], dtype=np.int64).reshape(-1),
                    np.frombuffer(b"".join(d for _, _, d in rows), dtype=np.uint8),
                    np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64), sizes)


@dataclass
class McapFile:
    """One .mcap file: channels (id -> (topic, type)), message counts per channel, metadata records.

    ``damage`` is empty for a complete file; a damaged file's readable messages are in ``recovered``.
    """

    path: Path
    channels: dict[int, tuple[str, str]]
    counts: dict[int, int]
    metadata: dict[str, dict[str, str]]
    time_range_ns: tuple[int, int]
    damage: str = ""
    unreadable_bytes: int = 0
    recovered: list[tuple[int, int, bytes]] = field(default_factory=list)  # (channel id, log time, CDR)
    summary: Summary | None = None

    @property
    def complete(self) -> bool:
        return not self.damage

    def read(self, topics: list[str]) -> Messages:
        """Every message on ``topics`` (``topic_index`` into that list), in file order."""
        index = {cid: topics.index(topic) for cid, (topic, _) in self.channels.items() if topic in topics}
        found = indexed_payloads(self.path, self.summary, index) if self.summary is not None else None
        if found is None:  # damaged, or no usable message index: every record, front to back
            rows = self.recovered if not self.complete else _stream_read(self.path).recovered
            return _messages(topics, [(index[c], t, d) for c, t, d in rows if c in index])
        buf, channel, log_time, starts, sizes = found
        lookup = np.zeros(max(index, default=0) + 1, dtype=np.int64)
        lookup[list(index)] = list(index.values())
        return Messages(topics, lookup[channel], log_time, buf, starts, sizes)


def _complete_file(path: Path) -> McapFile:
    """A file with footer and summary (rosbags opens it; raises ReaderError otherwise)."""
    with Reader(path) as reader:
        channels = {c.id: (c.topic, c.msgtype) for c in reader.connections}
        counts = {c.id: c.msgcount for c in reader.connections}
        span = (reader.start_time, reader.end_time - 1) if reader.message_count else (0, 0)
    with path.open("rb") as handle:
        mcap_reader = make_reader(handle)
        metadata = {m.name: dict(m.metadata) for m in mcap_reader.iter_metadata()}
        summary = mcap_reader.get_summary()
    return McapFile(path, channels, counts, metadata, span, summary=summary)


def _stream_read(path: Path) -> McapFile:
    """Every record up to the first unreadable one, with mcap's StreamReader; what stopped it is ``damage``."""
    size = path.stat().st_size
    if size == 0:
        raise BagError(f"{path} is empty: not an MCAP file (or cut before its first byte was flushed); "
                       "pass a rosbag2 directory or a .mcap written by rosbag2/rosbags/this project")
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    metadata: dict[str, dict[str, str]] = {}
    rows: list[tuple[int, int, bytes]] = []
    damage, unreadable = "", 0
    with path.open("rb") as handle:
        records = StreamReader(handle).records
        while True:
            start = handle.tell()  # where the next top-level record begins
            try:
                record = next(records)
            except StopIteration:
                break
            except Exception as error:  # a cut record: EndOfFile, struct, decompressor or mcap errors alike
                if isinstance(error, InvalidMagic) or size < 8:  # 8: the MCAP magic
                    raise BagError(f"{path} does not start with the MCAP magic bytes: not an MCAP file; pass a "
                                   "rosbag2 directory or a .mcap written by rosbag2/rosbags/this project") from error
                if isinstance(error, EndOfFile) and start == size:
                    damage = "file has no footer (the writer was stopped before closing)"
                else:
                    damage, unreadable = _cut_record(handle, start, size, error), size - start
                break
            if isinstance(record, Message):
                rows.append((record.channel_id, record.log_time, record.data))
            elif isinstance(record, Schema):
                schemas[record.id] = record.name
            elif isinstance(record, McapChannel):
                channels[record.id] = (record.topic, schemas.get(record.schema_id, ""))
            elif isinstance(record, Metadata):
                metadata[record.name] = dict(record.metadata)
            elif isinstance(record, Footer):
                break
    counts = dict.fromkeys(channels, 0)
    for cid, _, _ in rows:
        counts[cid] = counts.get(cid, 0) + 1
    times = [t for _, t, _ in rows]
    span = (min(times), max(times)) if times else (0, 0)
    return McapFile(path, channels, counts, metadata, span, damage, unreadable, rows)


def _cut_record(handle: Any, start: int, size: int, error: Exception) -> str:
    handle.seek(start)
    head = handle.read(9)
    if len(head) < 9:
        return f"file ends inside a record header at byte {start}"
    opcode, length = head[0], int.from_bytes(head[1:], "little")
    try:
        name = Opcode(opcode).name.lower().replace("_", " ")
    except ValueError:
        name = f"op-{opcode:#04x}"
    if start + 9 + length <= size:
        return f"corrupt {name} record at byte {start} ({error})"
    return (f"file ends inside a {name} record at byte {start} of {size} (the writer was stopped before "
            "closing); its messages are lost")


def read_mcap(path: Path) -> McapFile:
    """One .mcap file, complete or damaged (damage is reported in the result, not raised)."""
    try:
        return _complete_file(path)
    except ReaderError:
        return _stream_read(path)


@dataclass
class Bag:
    """The readable contents of one bag (one or more MCAP files)."""

    path: Path
    files: list[McapFile]
    custom_data: dict[str, str] = field(default_factory=dict)
    metadata_yaml: dict[str, Any] | None = None
    problems: list[str] = field(default_factory=list)

    @property
    def damaged(self) -> bool:
        return bool(self.problems)

    @property
    def message_count(self) -> int:
        return sum(sum(f.counts.values()) for f in self.files)

    def topics(self) -> dict[str, TopicInfo]:
        counts: dict[str, list[Any]] = {}
        for contents in self.files:
            for cid, (topic, msgtype) in contents.channels.items():
                entry = counts.setdefault(topic, [msgtype, 0])
                entry[1] += contents.counts.get(cid, 0)
        return {topic: TopicInfo(topic, t, c) for topic, (t, c) in sorted(counts.items())}

    def describe_topics(self) -> str:
        topics = self.topics()
        if not topics:
            return "(no topics)"
        return ", ".join(f"{t.topic} [{t.msgtype}, {t.count} msgs]" for t in topics.values())

    def read(self, topics: set[str]) -> Messages:
        """Every message on ``topics`` (all files), in log-time order (file order on ties)."""
        names = sorted(topics)
        parts = [contents.read(names) for contents in self.files]
        bases = np.cumsum([0] + [len(p.buf) for p in parts])
        log_time = np.concatenate([p.log_time for p in parts])
        order = np.argsort(log_time, kind="stable")
        return Messages(names, np.concatenate([p.topic_index for p in parts])[order], log_time[order],
                        np.concatenate([p.buf for p in parts]),
                        np.concatenate([p.starts + base for p, base in zip(parts, bases, strict=False)])[order],
                        np.concatenate([p.sizes for p in parts])[order])

    def time_range_ns(self) -> tuple[int, int]:
        spans = [f.time_range_ns for f in self.files if sum(f.counts.values())]
        if not spans:
            return 0, 0
        return min(s for s, _ in spans), max(e for _, e in spans)


def _load_yaml(path: Path) -> dict[str, Any]:
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise BagError(f"{path} is not valid YAML ({error}); restore it from the recording or delete it "
                       "(the .mcap files are then read directly)") from error
    info = data.get("rosbag2_bagfile_information") if isinstance(data, dict) else None
    if not isinstance(info, dict):
        raise BagError(f"{path} has no 'rosbag2_bagfile_information': not a rosbag2 metadata file")
    return info


def _custom_data(info: dict[str, Any] | None, files: list[McapFile]) -> dict[str, str]:
    if info is not None and isinstance(info.get("custom_data"), dict):
        return {str(k): str(v) for k, v in info["custom_data"].items()}
    for contents in files:
        serialized = contents.metadata.get("rosbag2", {}).get("serialized_metadata")
        if serialized:
            try:
                meta = yaml.safe_load(serialized)
                if isinstance(meta, dict) and isinstance(meta.get("custom_data"), dict):
                    return {str(k): str(v) for k, v in meta["custom_data"].items()}
            except yaml.YAMLError:  # fall back to the record written at start
                pass
        if CUSTOM_DATA_RECORD in contents.metadata:
            return dict(contents.metadata[CUSTOM_DATA_RECORD])
    return {}


def _mcap_files(path: Path) -> tuple[list[Path], dict[str, Any] | None, list[str]]:
    """The .mcap files of ``path``, its metadata (if any) and problems found on the way."""
    if not path.exists():
        raise BagError(f"{path} does not exist: pass a rosbag2 bag directory (with metadata.yaml) or a .mcap file")
    if path.is_file():
        if path.name == "metadata.yaml":
            return _mcap_files(path.parent)
        if path.suffix == ".db3":
            raise BagError(f"{path} is a sqlite3 rosbag2 file: only MCAP storage is supported; convert it with "
                           "`ros2 bag convert` or `rosbags-convert --dst-storage mcap`")
        if path.suffix != ".mcap":
            raise BagError(f"{path} is not a bag: expected a rosbag2 directory or a .mcap file")
        return [path], None, []
    meta_path = path / "metadata.yaml"
    problems: list[str] = []
    if meta_path.is_file():
        info = _load_yaml(meta_path)
        storage = info.get("storage_identifier", "")
        if storage != "mcap":
            raise BagError(f"{path} uses storage '{storage}': only MCAP bags are supported; convert it with "
                           "`ros2 bag convert` (storage_id: mcap)")
        if info.get("compression_mode") in ("file", "message"):
            raise BagError(f"{path} uses rosbag2 {info['compression_mode']}-level compression: decompress it first "
                           "(`ros2 bag convert`), or record with MCAP chunk compression")
        files = [path / str(name) for name in info.get("relative_file_paths", [])]
        missing = [f.name for f in files if not f.is_file()]
        if missing:
            raise BagError(f"{path}: files listed in metadata.yaml are missing: {', '.join(missing)}; "
                           "copy the whole bag directory")
        return files, info, problems
    files = sorted(path.glob("*.mcap"))
    if not files:
        if any(path.glob("*.db3")):
            raise BagError(f"{path} holds a sqlite3 bag: only MCAP storage is supported; convert it with "
                           "`ros2 bag convert` or `rosbags-convert --dst-storage mcap`")
        listing = ", ".join(sorted(p.name for p in path.iterdir())[:10]) or "empty"
        raise BagError(f"folder {path} is not a bag: no metadata.yaml and no .mcap file (contains: {listing}); "
                       "pass the bag directory `ros2 bag record`/this project wrote")
    problems.append(f"{path}: no metadata.yaml (recording not closed); reading {len(files)} .mcap file(s) directly")
    return files, None, problems


def open_bag(path: Path | str) -> Bag:
    """Open a bag; damage (missing metadata.yaml, a cut-off .mcap) is listed in ``Bag.problems``."""
    path = Path(path)
    files, info, problems = _mcap_files(path)
    contents = [read_mcap(f) for f in files]
    problems += [f"{c.path.name}: {c.damage}" for c in contents if c.damage]
    return Bag(path, contents, _custom_data(info, contents), info, problems)
