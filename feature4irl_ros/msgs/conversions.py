"""FeatureSet <-> ``feature4irl_msgs/msg/FeatureSet`` (rclpy message, or the rosbags class for bags).

One source: ``basis_json`` carries the whole spec, :meth:`FeatureSet.to_json` (the very text a FeatureSet
file holds and its ``id`` hashes), so file and message share one serialiser and the round trip
rebuilds the identical FeatureSet. The plain fields are a summary of that spec for readers without
the Python package (``ros2 topic echo``, bag tools); :func:`feature_set_from_msg` checks they agree.
Messages written before 2026-12-16 held only the basis, normalisation mode and metadata in
``basis_json`` and the rest in the plain fields; they still load (docs/selection.md, "Migration").
"""

from __future__ import annotations

import json
import time
from typing import Any

import numpy as np

from feature4irl_ros.core.bases import polynomial_parts
from feature4irl_ros.core.feature_set import SCHEMA_VERSION, FeatureSet, FeatureSetError

_FLOAT_ARRAYS = ("norm_offset", "norm_scale", "feature_scores", "candidate_scores")


def _stamp_parts(stamp: Any) -> tuple[int, int]:
    """``(sec, nanosec)`` from None (now), integer nanoseconds, or an object with sec/nanosec."""
    if stamp is None:
        stamp = time.time_ns()
    if isinstance(stamp, int | np.integer):
        return int(stamp) // 1_000_000_000, int(stamp) % 1_000_000_000
    return int(stamp.sec), int(stamp.nanosec)


def _summary(fs: FeatureSet) -> dict[str, Any]:
    """The plain message fields: derived from the spec, never read back as the source."""
    degree, constant = polynomial_parts(fs.basis)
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
    for name, value in {**_summary(fs), "basis_json": fs.to_json()}.items():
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
    values = {**_summary(fs), "basis_json": fs.to_json()}
    for name in _FLOAT_ARRAYS:
        values[name] = np.asarray(values[name], dtype=np.float64)
    values["feature_indices"] = np.asarray(values["feature_indices"], dtype=np.uint32)
    return store.types[type_name("FeatureSet")](header=header, **values)


def _spec_before_2026_12_16(msg: Any, extra: dict[str, Any]) -> dict[str, Any]:
    """The spec of a message whose ``basis_json`` held only basis, normalisation mode and metadata."""
    return {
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


def _agrees(got: Any, expected: Any) -> bool:
    if isinstance(expected, list):
        got = list(got)
        if len(got) != len(expected):
            return False
        if expected and isinstance(expected[0], float):
            return bool(np.array_equal(np.asarray(got, dtype=np.float64), expected, equal_nan=True))
        return [type(e)(g) for g, e in zip(got, expected, strict=True)] == expected
    return bool(type(expected)(got) == expected)


def feature_set_from_msg(msg: Any) -> FeatureSet:
    """Rebuild the FeatureSet from an rclpy or rosbags FeatureSet message (either layout); checks that
    the id matches the spec and the plain fields agree with it."""
    try:
        spec = json.loads(msg.basis_json)
    except (TypeError, json.JSONDecodeError) as error:
        raise FeatureSetError(f"FeatureSet message {msg.id!r}: basis_json is not JSON ({error})") from error
    if not isinstance(spec, dict) or "basis" not in spec:
        raise FeatureSetError(f"FeatureSet message {msg.id!r}: basis_json lacks the basis spec")
    fs = FeatureSet.from_dict(spec if "selected_indices" in spec else _spec_before_2026_12_16(msg, spec))
    for name, expected in _summary(fs).items():
        if not _agrees(getattr(msg, name), expected):
            raise FeatureSetError(f"FeatureSet message {msg.id}: {name} {getattr(msg, name)!r} does not match "
                                  f"the spec in basis_json ({expected!r}): publish it with feature_set_to_msg")
    return fs
