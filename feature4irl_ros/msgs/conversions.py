"""FeatureSet <-> ``feature4irl_msgs/msg/FeatureSet`` (rclpy message, or the rosbags class for bags).

The message's plain fields carry what a reader needs at a glance; ``basis_json`` carries the rest of
the spec (basis parameters, normalisation mode, metadata), so the round trip rebuilds the identical
FeatureSet (same ``id``, same φ).
"""

from __future__ import annotations

import json
import time
from typing import Any

import numpy as np

from feature4irl_ros.core.bases import polynomial_parts
from feature4irl_ros.core.feature_set import SCHEMA_VERSION, FeatureSet, FeatureSetError


def _stamp_parts(stamp: Any) -> tuple[int, int]:
    """``(sec, nanosec)`` from None (now), integer nanoseconds, or an object with sec/nanosec."""
    if stamp is None:
        stamp = time.time_ns()
    if isinstance(stamp, int | np.integer):
        return int(stamp) // 1_000_000_000, int(stamp) % 1_000_000_000
    return int(stamp.sec), int(stamp.nanosec)


def _fields(fs: FeatureSet) -> dict[str, Any]:
    degree, constant = polynomial_parts(fs.basis)
    extra = {
        "schema": SCHEMA_VERSION,
        "basis": fs.basis.to_dict(),
        "normalization_mode": fs.normalization.mode,
        "metadata": dict(fs.metadata),
    }
    return {
        "id": fs.id,
        "env_id": fs.env_id,
        "state_dim": fs.state_dim,
        "state_names": list(fs.state_names),
        "basis_kind": fs.basis.kind,
        "degree": degree,
        "include_constant": constant,
        "norm_offset": list(fs.normalization.offset),
        "norm_scale": list(fs.normalization.scale),
        "basis_json": json.dumps(extra, sort_keys=True, allow_nan=False),
        "feature_names": list(fs.names),
        "feature_indices": list(fs.selected_indices),
        "feature_scores": list(fs.selected_scores),
        "candidate_names": list(fs.candidate_names),
        "candidate_scores": list(fs.candidate_scores),
        "num_trajectories": fs.num_trajectories,
        "selection_rule": fs.selection_rule,
    }


def feature_set_to_msg(fs: FeatureSet, stamp: Any = None, frame_id: str = "") -> Any:
    """An rclpy ``feature4irl_msgs.msg.FeatureSet``; ``stamp``: None (now), int ns, or a ``Time``."""
    from builtin_interfaces.msg import Time
    from feature4irl_msgs.msg import FeatureSet as FeatureSetMsg
    from std_msgs.msg import Header

    sec, nanosec = _stamp_parts(stamp)
    msg = FeatureSetMsg()
    msg.header = Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame_id)
    for name, value in _fields(fs).items():
        setattr(msg, name, value)
    return msg


def feature_set_to_rosbags(fs: FeatureSet, stamp: Any = None, frame_id: str = "") -> Any:
    """The same message as a rosbags typestore object (for :class:`BagWriter.write`)."""
    from feature4irl_ros.msgs.typestore import type_name, typestore

    store = typestore()
    sec, nanosec = _stamp_parts(stamp)
    header = store.types["std_msgs/msg/Header"](
        stamp=store.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame_id
    )
    values = _fields(fs)
    for name in ("norm_offset", "norm_scale", "feature_scores", "candidate_scores"):
        values[name] = np.asarray(values[name], dtype=np.float64)
    values["feature_indices"] = np.asarray(values["feature_indices"], dtype=np.uint32)
    return store.types[type_name("FeatureSet")](header=header, **values)


def feature_set_from_msg(msg: Any) -> FeatureSet:
    """Rebuild the FeatureSet from an rclpy or rosbags FeatureSet message; checks id and names."""
    try:
        extra = json.loads(msg.basis_json)
    except (TypeError, json.JSONDecodeError) as error:
        raise FeatureSetError(f"FeatureSet message {msg.id!r}: basis_json is not JSON ({error})") from error
    if not isinstance(extra, dict) or "basis" not in extra:
        raise FeatureSetError(f"FeatureSet message {msg.id!r}: basis_json lacks the basis spec")
    data = {
        "schema": extra.get("schema", SCHEMA_VERSION),
        "env_id": str(msg.env_id),
        "state_names": [str(n) for n in msg.state_names],
        "basis": extra["basis"],
        "normalization": {
            "mode": extra.get("normalization_mode", "none"),
            "offset": [float(v) for v in msg.norm_offset],
            "scale": [float(v) for v in msg.norm_scale],
        },
        "selected_indices": [int(i) for i in msg.feature_indices],
        "candidate_scores": [None if np.isnan(v) else float(v) for v in msg.candidate_scores],
        "num_trajectories": int(msg.num_trajectories),
        "selection_rule": str(msg.selection_rule),
        "metadata": extra.get("metadata", {}),
        "id": str(msg.id),
    }
    fs = FeatureSet.from_dict(data)
    if list(fs.names) != [str(n) for n in msg.feature_names]:
        raise FeatureSetError(
            f"FeatureSet message {msg.id}: feature_names {list(msg.feature_names)} do not match the spec {fs.names}"
        )
    if int(msg.state_dim) != fs.state_dim:
        raise FeatureSetError(f"FeatureSet message {msg.id}: state_dim {msg.state_dim} but the basis is {fs.state_dim}")
    return fs
