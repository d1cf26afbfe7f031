"""Deterministic sample values for every feature4irl_msgs message, as plain dicts.

Both the compiled rclpy classes and the rosbags typestore classes are filled from the same dict,
so tests can compare them field by field.
"""

from __future__ import annotations

import importlib
import math
import random
from typing import Any

from feature4irl_ros.msgs.typestore import MSG_NAMES

INT_RANGES = {"uint8": (0, 255), "uint32": (0, 2**32 - 1), "int32": (-(2**31), 2**31 - 1),
              "uint64": (0, 2**63), "int64": (-(2**62), 2**62)}


def rclpy_class(name: str) -> Any:
    return getattr(importlib.import_module("feature4irl_msgs.msg"), name)


def _value(kind: str, rng: random.Random) -> Any:
    if kind.startswith("sequence<"):
        inner = kind[len("sequence<"):-1]
        return [_value(inner, rng) for _ in range(rng.randint(0, 5))]
    if kind in ("double", "float"):
        if kind == "float":
            return float(rng.randint(-9, 9))
        return rng.choice([rng.uniform(-1e3, 1e3), 0.0, -0.0, 1e-300])
    if kind == "boolean":
        return rng.random() < 0.5
    if kind == "string":
        return "".join(rng.choice("abcxyz_-/ 0123456789²·") for _ in range(rng.randint(0, 12)))
    if kind in INT_RANGES:
        lo, hi = INT_RANGES[kind]
        return rng.randint(lo, hi)
    if kind == "std_msgs/Header":
        return {"stamp": {"sec": rng.randint(0, 2**31 - 1), "nanosec": rng.randint(0, 999_999_999)},
                "frame_id": _value("string", rng)}
    raise AssertionError(f"no sample generator for field type {kind}")


def sample_dict(name: str, seed: int) -> dict[str, Any]:
    """Sample field values for message ``name`` (fields from the compiled class)."""
    rng = random.Random(f"{name}:{seed}")
    fields = rclpy_class(name).get_fields_and_field_types()
    return {field: _value(kind, rng) for field, kind in fields.items()}


def to_rclpy(name: str, values: dict[str, Any]) -> Any:
    from builtin_interfaces.msg import Time
    from std_msgs.msg import Header

    msg = rclpy_class(name)()
    for field, value in values.items():
        if field == "header":
            value = Header(stamp=Time(**value["stamp"]), frame_id=value["frame_id"])
        setattr(msg, field, value)
    return msg


def rclpy_to_dict(msg: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for field in msg.get_fields_and_field_types():
        value = getattr(msg, field)
        if field == "header":
            value = {"stamp": {"sec": value.stamp.sec, "nanosec": value.stamp.nanosec}, "frame_id": value.frame_id}
        elif not isinstance(value, (str, bool, int, float)):
            value = list(value)
        out[field] = value
    return out


def to_rosbags(name: str, values: dict[str, Any]) -> Any:
    import numpy as np

    from feature4irl_ros.msgs.typestore import type_name, typestore

    store = typestore()
    cls = store.types[type_name(name)]
    header_cls = store.types["std_msgs/msg/Header"]
    time_cls = store.types["builtin_interfaces/msg/Time"]
    kwargs: dict[str, Any] = {}
    fields = rclpy_class(name).get_fields_and_field_types()
    for field, value in values.items():
        kind = fields[field]
        if field == "header":
            value = header_cls(stamp=time_cls(**value["stamp"]), frame_id=value["frame_id"])
        elif kind == "sequence<double>":
            value = np.array(value, dtype=np.float64)
        elif kind == "sequence<uint32>":
            value = np.array(value, dtype=np.uint32)
        kwargs[field] = value
    return cls(**kwargs)


def rosbags_to_dict(msg: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for field in msg.__dataclass_fields__:
        if field == "__msgtype__":
            continue
        value = getattr(msg, field)
        if field == "header":
            value = {"stamp": {"sec": value.stamp.sec, "nanosec": value.stamp.nanosec}, "frame_id": value.frame_id}
        elif hasattr(value, "tolist"):
            value = value.tolist()
        out[field] = value
    return out


def same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Field-wise equality that treats NaN == NaN and keeps -0.0 == 0.0 semantics of floats."""
    def eq(x: Any, y: Any) -> bool:
        if isinstance(x, float) and isinstance(y, float):
            return (math.isnan(x) and math.isnan(y)) or x == y
        if isinstance(x, dict):
            return isinstance(y, dict) and x.keys() == y.keys() and all(eq(x[k], y[k]) for k in x)
        if isinstance(x, list):
            return isinstance(y, list) and len(x) == len(y) and all(eq(p, q) for p, q in zip(x, y, strict=False))
        return bool(x == y)
    return eq(a, b)


ALL_MESSAGES = MSG_NAMES
