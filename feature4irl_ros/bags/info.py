"""``feature4irl bag info``: what a bag holds (topics, counts, duration, episodes, custom_data, damage)."""

from __future__ import annotations

import datetime as dt
from pathlib import Path
from typing import Any

import numpy as np

from .errors import BagError
from .reader import bag_episodes
from .source import open_bag
from .states import SUPPORTED_STATE_TYPES


def _stats(values: list[float]) -> dict[str, float] | None:
    finite = [v for v in values if np.isfinite(v)]
    if not finite:
        return None
    return {"min": float(min(finite)), "mean": float(np.mean(finite)), "max": float(max(finite))}


def bag_info(path: Path | str, *, state_topic: str | None = None) -> dict[str, Any]:
    """A JSON-ready description of one bag.

    ``episodes`` is filled when the bag has an EnvState topic (or ``state_topic`` is given):
    count, per-episode ``lengths`` (actions taken) and ``returns`` (true returns), their min/mean/max.
    """
    bag = open_bag(path)
    start, end = bag.time_range_ns()
    topics = bag.topics()
    info: dict[str, Any] = {
        "path": str(bag.path),
        "files": [{"name": c.path.name, "bytes": c.path.stat().st_size, "complete": c.complete} for c in bag.files],
        "damaged": bag.damaged,
        "problems": list(bag.problems),
        "message_count": int(sum(t.count for t in topics.values())),
        "start_ns": start,
        "end_ns": end,
        "duration_s": (end - start) / 1e9,
        "topics": [{"topic": t.topic, "type": t.msgtype, "count": t.count} for t in topics.values()],
        "custom_data": dict(bag.custom_data),
        "episodes": None,
    }
    wants_episodes = state_topic is not None or any(
        t.msgtype == SUPPORTED_STATE_TYPES[0] for t in topics.values())
    if wants_episodes and info["message_count"]:
        try:
            result = bag_episodes(bag, state_topic=state_topic)
        except BagError as error:
            info["episodes"] = {"error": str(error)}
        else:
            lengths = [e.length - 1 for e in result.episodes]
            returns = [e.true_return for e in result.episodes]
            info["episodes"] = {
                "state_topic": result.state_topic, "env_id": result.env_id, "count": len(result.episodes),
                "state_names": list(result.state_names), "lengths": lengths, "returns": returns,
                "length_stats": _stats([float(x) for x in lengths]), "return_stats": _stats(returns),
                "dropped": list(result.dropped),
            }
    return info


def _fmt_stats(stats: dict[str, float] | None) -> str:
    if stats is None:
        return "n/a"
    return f"{stats['min']:.6g} / {stats['mean']:.6g} / {stats['max']:.6g}"


def format_info(info: dict[str, Any]) -> str:
    """The human-readable form of :func:`bag_info`."""
    start = dt.datetime.fromtimestamp(info["start_ns"] / 1e9, tz=dt.UTC).isoformat(timespec="milliseconds")
    size = sum(f["bytes"] for f in info["files"])
    lines = [
        f"bag:          {info['path']}",
        f"files:        {', '.join(f['name'] for f in info['files'])} ({size / 1e6:.3f} MB)",
        "status:       " + ("DAMAGED: " + "; ".join(info["problems"]) if info["damaged"] else "complete"),
        f"duration:     {info['duration_s']:.3f} s (start {start})",
        f"messages:     {info['message_count']}",
        "custom_data:" + ("" if info["custom_data"] else "  (none)"),
    ]
    lines += [f"  {key}: {value}" for key, value in sorted(info["custom_data"].items())]
    lines.append("topics:")
    width = max((len(t["topic"]) for t in info["topics"]), default=0)
    type_width = max((len(t["type"]) for t in info["topics"]), default=0)
    lines += [f"  {t['topic']:<{width}}  {t['type']:<{type_width}}  {t['count']:>9}" for t in info["topics"]]
    episodes = info["episodes"]
    if episodes is not None:
        if "error" in episodes:
            lines.append(f"episodes:     not readable: {episodes['error']}")
        else:
            lines.append(f"episodes:     {episodes['count']} on {episodes['state_topic']}"
                         + (f" ({episodes['env_id']})" if episodes["env_id"] else ""))
            lines.append(f"  length min/mean/max:       {_fmt_stats(episodes['length_stats'])}")
            lines.append(f"  true return min/mean/max:  {_fmt_stats(episodes['return_stats'])}")
            for dropped in episodes["dropped"]:
                lines.append(f"  dropped: {dropped}")
    return "\n".join(lines)
