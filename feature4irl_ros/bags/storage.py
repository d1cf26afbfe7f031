"""The one seam under rosbags' rosbag2 ``Writer``: an MCAP storage that can flush and write custom_data at once.

rosbags' ``Writer`` (connections, counts, ``metadata.yaml``) takes its storage from the public
``Writer.STORAGE_PLUGINS`` table; its own MCAP storage keeps every message in memory until a 1 MiB
chunk is full and writes custom_data only at close, so a recorder killed with SIGKILL would lose both.
:class:`McapStorage` implements that storage interface (``add_msgtype``, ``add_connection``, ``write``,
``close``, ``abort``) on mcap's public ``mcap.writer.Writer``, whose ``flush()`` writes the pending
chunk and whose ``add_metadata()`` writes a record immediately. The records are those rosbags' storage
writes (``ros2`` profile, ``ros2msg`` schemas, ``cdr`` channels with ``offered_qos_profiles``, the
``rosbag2`` metadata record at close), so rosbags, mcap and ``ros2 bag`` read the files.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any, cast

from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Connection, ConnectionExtRosbag2, MessageDefinitionFormat
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionMode, StoragePlugin

from feature4irl_ros import __version__


class McapStorage:
    """rosbags' storage interface on ``mcap.writer.Writer`` (zstd chunks) plus :meth:`flush`, :meth:`add_metadata`."""

    def __init__(self, path: Path, compression: CompressionMode) -> None:
        self.path = path / f"{path.name}.mcap"
        self._file = self.path.open("xb")
        chunks = CompressionType.ZSTD if compression == CompressionMode.STORAGE else CompressionType.NONE
        self._mcap = McapWriter(self._file, compression=chunks)
        self._mcap.start(profile="ros2", library=f"feature4irl_ros-{__version__}")
        self._schemas: dict[str, int] = {}
        self._channels: dict[int, int] = {}  # rosbags connection id -> MCAP channel id

    def add_msgtype(self, connection: Connection) -> None:
        encoding = "ros2msg" if connection.msgdef.format == MessageDefinitionFormat.MSG else "ros2idl"
        self._schemas[connection.msgtype] = self._mcap.register_schema(
            connection.msgtype, encoding, connection.msgdef.data.encode())

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        ext = cast(ConnectionExtRosbag2, connection.ext)
        self._channels[connection.id] = self._mcap.register_channel(
            connection.topic, ext.serialization_format, self._schemas[connection.msgtype],
            {"offered_qos_profiles": offered_qos_profiles})

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        self._mcap.add_message(self._channels[connection.id], timestamp, cast(bytes, data), timestamp)

    def add_metadata(self, name: str, values: Mapping[str, str]) -> None:
        """Write an MCAP metadata record now (it survives a SIGKILL of the recorder)."""
        self._mcap.add_metadata(name, dict(values))
        self._file.flush()

    def flush(self) -> None:
        """Write the pending chunk (if it holds messages) and hand everything to the OS."""
        self._mcap.flush()

    def close(self, version: int, metadata: str) -> None:
        """Finish the file: rosbag2's own metadata record, summary and footer (called by ``Writer.close``)."""
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": metadata})
        self._mcap.finish()
        self._file.close()

    def abort(self) -> None:
        self._file.close()


class RosbagWriter(Writer):
    """rosbags' rosbag2 ``Writer`` with :class:`McapStorage` as its MCAP storage (everything else is rosbags')."""

    STORAGE_PLUGINS: Mapping[StoragePlugin, Any] = {StoragePlugin.MCAP: McapStorage}

    def __init__(self, path: Path) -> None:
        super().__init__(path, version=9, storage_plugin=StoragePlugin.MCAP)

    @property
    def mcap(self) -> McapStorage:
        """The open storage (after :meth:`open`)."""
        return cast(McapStorage, self.storage)
