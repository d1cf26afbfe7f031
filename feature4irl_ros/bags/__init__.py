"""Demonstrations in and out of rosbag2 MCAP bags (rosbags; no rclpy needed except for ``play``)."""

from __future__ import annotations

from .errors import BagDamageWarning, BagError

__all__ = ["BagDamageWarning", "BagError"]
