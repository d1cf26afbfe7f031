"""Opening a bag: a rosbag2 directory (metadata.yaml + .mcap files) or a bare .mcap file."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from ruamel.yaml import YAML

from .errors import BagError
from .mcap_scan import McapContents, scan_mcap

CUSTOM_DATA_RECORD = "feature4irl"


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a bag: type and number of readable messages."""

    topic: str
    msgtype: str
    count: int


@dataclass
class Bag:
    """The readable contents of one bag (one or more MCAP files)."""

    path: Path
    files: list[McapContents]
    custom_data: dict[str, str] = field(default_factory=dict)
    metadata_yaml: dict[str, Any] | None = None
    problems: list[str] = field(default_factory=list)

    @property
    def damaged(self) -> bool:
        return bool(self.problems)

    def topics(self) -> dict[str, TopicInfo]:
        counts: dict[str, list[Any]] = {}
        for contents in self.files:
            ids, n = np.unique(contents.channel_id, return_counts=True)
            per_channel = dict(zip(ids.tolist(), n.tolist(), strict=True))
            for cid, channel in contents.channels.items():
                entry = counts.setdefault(channel.topic, [channel.msgtype, 0])
                entry[1] += per_channel.get(cid, 0)
        return {topic: TopicInfo(topic, t, c) for topic, (t, c) in sorted(counts.items())}

    def describe_topics(self) -> str:
        topics = self.topics()
        if not topics:
            return "(no topics)"
        return ", ".join(f"{t.topic} [{t.msgtype}, {t.count} msgs]" for t in topics.values())

    def messages(self, topics: set[str] | None = None) -> list[tuple[McapContents, NDArray[np.int64]]]:
        """Per file: the message rows on ``topics`` (all when None), in log-time order."""
        out = []
        for contents in self.files:
            ids = [cid for cid, ch in contents.channels.items() if topics is None or ch.topic in topics]
            out.append((contents, contents.messages_of(ids)))
        return out

    def time_range_ns(self) -> tuple[int, int]:
        times = [c.log_time for c in self.files if len(c.log_time)]
        if not times:
            return 0, 0
        return int(min(t.min() for t in times)), int(max(t.max() for t in times))


def _load_yaml(path: Path) -> dict[str, Any]:
    try:
        data = YAML(typ="safe").load(path.read_text())
    except Exception as error:  # ruamel raises many types; all mean the same here
        raise BagError(f"{path} is not valid YAML ({error}); restore it from the recording or delete it "
                       "(the .mcap files are then read directly)") from error
    info = data.get("rosbag2_bagfile_information") if isinstance(data, dict) else None
    if not isinstance(info, dict):
        raise BagError(f"{path} has no 'rosbag2_bagfile_information': not a rosbag2 metadata file")
    return info


def _custom_data(info: dict[str, Any] | None, files: list[McapContents]) -> dict[str, str]:
    if info is not None and isinstance(info.get("custom_data"), dict):
        return {str(k): str(v) for k, v in info["custom_data"].items()}
    for contents in files:
        serialized = contents.metadata.get("rosbag2", {}).get("serialized_metadata")
        if serialized:
            try:
                meta = YAML(typ="safe").load(serialized)
                if isinstance(meta, dict) and isinstance(meta.get("custom_data"), dict):
                    return {str(k): str(v) for k, v in meta["custom_data"].items()}
            except Exception:  # fall back to the record written at start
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
    """Scan a bag; damage (missing metadata.yaml, a cut-off .mcap) is listed in ``Bag.problems``."""
    path = Path(path)
    files, info, problems = _mcap_files(path)
    contents = [scan_mcap(f) for f in files]
    for c in contents:
        if c.damage:
            problems.append(f"{c.path.name}: {c.damage}")
    return Bag(path, contents, _custom_data(info, contents), info, problems)
