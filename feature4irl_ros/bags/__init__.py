"""Demonstrations in and out of rosbag2 MCAP bags (rosbags + numpy; only ``bags.play`` needs rclpy)."""

from __future__ import annotations

from .errors import BagDamageWarning, BagError
from .reader import read_demonstrations
from .writer import BagWriter, EnvStateRecorder, write_demonstrations

__all__ = ["BagDamageWarning", "BagError", "BagWriter", "EnvStateRecorder", "read_demonstrations",
           "write_demonstrations"]
