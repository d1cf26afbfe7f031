"""Bags -> :class:`Demonstrations`: this project's EnvState recordings and other robots' state topics."""

from __future__ import annotations

import json
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.core.demos import DemonstrationError, Demonstrations, Episode
from feature4irl_ros.msgs.codec import CodecUnsupportedError, decode_columns
from feature4irl_ros.msgs.typestore import type_name, typestore

from .errors import BagDamageWarning, BagError
from .source import Bag, open_bag
from .states import ENV_STATE, EXTRACTORS, SUPPORTED_STATE_TYPES, foreign_states

EPISODE_SUMMARY = "feature4irl_msgs/msg/EpisodeSummary"
OnDamage = Literal["warn", "raise", "ignore"]


@dataclass(frozen=True)
class EnvStateColumns:
    """Fields of N EnvState messages as columns (rows in log-time order).

    observation: ``(N, d)``; action: ``(N, m)`` with NaN rows where a message has no action
    (``has_action`` False); the rest ``(N,)``; ``env_ids`` the distinct task ids.
    """

    env_ids: tuple[str, ...]
    episode: NDArray[np.int64]
    step: NDArray[np.int64]
    observation: NDArray[np.float64]
    action: NDArray[np.float64]
    has_action: NDArray[np.bool_]
    reward: NDArray[np.float64]
    reset_seed: NDArray[np.int64]
    terminated: NDArray[np.bool_]
    truncated: NDArray[np.bool_]


@dataclass
class BagEpisodes:
    episodes: list[Episode]
    env_id: str
    state_names: tuple[str, ...]
    dropped: list[str]  # why episodes were left out
    state_topic: str = ""


def _as_paths(paths: Path | str | Sequence[Path | str]) -> list[Path]:
    if isinstance(paths, (str, Path)):
        return [Path(paths)]
    out = [Path(p) for p in paths]
    if not out:
        raise BagError("no bag given: pass a bag directory, a .mcap file, or a list of them")
    return out


def _pick_state_topic(bag: Bag, state_topic: str | None) -> str:
    topics = bag.topics()
    if state_topic is not None:
        if state_topic not in topics:
            raise BagError(f"state topic {state_topic} is not in {bag.path}; its topics are: "
                           f"{bag.describe_topics()}. Pass state_topic= one of them")
        return state_topic
    env_topics = [t for t, info in topics.items() if info.msgtype == ENV_STATE]
    if len(env_topics) == 1:
        return env_topics[0]
    if "/sim/state" in env_topics:
        return "/sim/state"
    candidates = env_topics or [t for t, info in topics.items() if info.msgtype in EXTRACTORS]
    if len(candidates) == 1:
        return candidates[0]
    why = "several" if candidates else "no"
    raise BagError(f"{bag.path} has {why} state topic candidates; choose one with state_topic= "
                   f"(topics: {bag.describe_topics()}; supported state types: {', '.join(SUPPORTED_STATE_TYPES)})")


def _decode_env_states(bag: Bag, topic: str) -> EnvStateColumns:
    """All EnvStates of ``topic`` (every file) as columns in log-time order."""
    messages = bag.read({topic})
    if not len(messages):
        raise BagError(f"{bag.path}: no readable message on {topic}; topics: {bag.describe_topics()}")
    try:
        cols = decode_columns(ENV_STATE, *messages.joined())
    except CodecUnsupportedError:
        return _decode_env_states_slow(bag, topic, messages.payloads)
    observation, action = cols["observation"], cols["action"]
    if np.any(observation.lengths != observation.values.shape[1]) or observation.values.shape[1] == 0:
        return _decode_env_states_slow(bag, topic, messages.payloads)  # names the message that differs
    has_action = action.lengths > 0
    actions = action.values.astype(np.float64)
    actions[~has_action] = np.nan
    return EnvStateColumns(
        env_ids=cols["env_id"], episode=cols["episode"].astype(np.int64), step=cols["step"].astype(np.int64),
        observation=observation.values, action=actions, has_action=has_action, reward=cols["reward"],
        reset_seed=cols["reset_seed"], terminated=cols["terminated"], truncated=cols["truncated"])


def _decode_env_states_slow(bag: Bag, topic: str, datas: list[bytes]) -> EnvStateColumns:
    """Generic rosbags decoding (big-endian data, varying sizes): slower, and reports the bad message."""
    store = typestore()
    msgs: list[Any] = [store.deserialize_cdr(d, ENV_STATE) for d in datas]
    dims = sorted({len(m.observation) for m in msgs})
    if len(dims) != 1 or dims[0] == 0:
        first_bad = next((i for i, m in enumerate(msgs) if len(m.observation) != len(msgs[0].observation)), 0)
        raise BagError(
            f"{bag.path}: state vectors on {topic} vary in size {dims} (message {first_bad}, episode "
            f"{msgs[first_bad].episode} step {msgs[first_bad].step}): all states must have one size of at least "
            "1; split the bag by task or re-record"
        )
    act_dims = sorted({len(m.action) for m in msgs if len(m.action)})
    if len(act_dims) > 1:
        raise BagError(f"{bag.path}: actions on {topic} vary in size {act_dims}: one bag must hold one task")
    m_dim = act_dims[0] if act_dims else 0
    action = np.full((len(msgs), m_dim), np.nan)
    for i, m in enumerate(msgs):
        if len(m.action):
            action[i] = m.action
    return EnvStateColumns(
        env_ids=tuple(sorted({m.env_id for m in msgs})),
        episode=np.array([m.episode for m in msgs], dtype=np.int64),
        step=np.array([m.step for m in msgs], dtype=np.int64),
        observation=np.stack([np.asarray(m.observation, dtype=np.float64) for m in msgs]),
        action=action,
        has_action=np.array([len(m.action) > 0 for m in msgs]),
        reward=np.array([m.reward for m in msgs], dtype=np.float64),
        reset_seed=np.array([m.reset_seed for m in msgs], dtype=np.int64),
        terminated=np.array([m.terminated for m in msgs]),
        truncated=np.array([m.truncated for m in msgs]),
    )


def _summaries(bag: Bag, topic: str | None) -> dict[int, tuple[int, bool, bool]]:
    """episode -> (length, terminated, truncated) from EpisodeSummary messages."""
    topics = bag.topics()
    names = [topic] if topic else [t for t, info in topics.items() if info.msgtype == EPISODE_SUMMARY]
    names = [t for t in names if t in topics and topics[t].msgtype == EPISODE_SUMMARY]
    store = typestore()
    out = {}
    for data in bag.read(set(names)).payloads:
        msg: Any = store.deserialize_cdr(data, EPISODE_SUMMARY)
        out[int(msg.episode)] = (int(msg.length), bool(msg.terminated), bool(msg.truncated))
    return out


def _state_names(bag: Bag, env_id: str, d: int) -> tuple[str, ...]:
    try:
        names = json.loads(bag.custom_data.get("state_names", "[]"))
    except json.JSONDecodeError:
        names = []
    if isinstance(names, list) and len(names) == d:
        return tuple(str(n) for n in names)
    if env_id:
        from feature4irl_ros.core.tasks import known_tasks, task_settings  # lazy: imports gymnasium

        if env_id in known_tasks():
            table_names = task_settings(env_id).get("state_names", [])
            if len(table_names) == d:
                return tuple(table_names)
    return tuple(f"s{i}" for i in range(d))


def _env_state_episodes(bag: Bag, topic: str, episode_topic: str | None) -> BagEpisodes:
    cols = _decode_env_states(bag, topic)
    if len(cols.env_ids) > 1:
        raise BagError(f"{bag.path}: {topic} mixes tasks {', '.join(cols.env_ids)}; record one task per bag")
    env_id = cols.env_ids[0] if cols.env_ids else ""
    n = len(cols.step)
    new = np.ones(n, dtype=bool)
    new[1:] = (cols.step[1:] == 0) | (cols.episode[1:] != cols.episode[:-1])
    starts = np.flatnonzero(new)
    ends = np.append(starts[1:], n)
    # Per-episode checks, vectorised: steps 0..T contiguous, final flag, actions/rewards on steps 1..T.
    position = np.arange(n) - np.repeat(starts, ends - starts)
    contiguous = np.logical_and.reduceat(cols.step == position, starts)
    flagged = cols.terminated[ends - 1] | cols.truncated[ends - 1]
    with_actions = cols.action.shape[1] > 0
    actions_ok = np.logical_and.reduceat(cols.has_action | (position == 0), starts) & with_actions
    rewards_ok = np.logical_and.reduceat(np.isfinite(cols.reward) | (position == 0), starts)
    summaries = _summaries(bag, episode_topic) if np.any(contiguous & ~flagged) else {}
    # Checked once for the whole bag; episodes then take read-only views (Episode.from_checked).
    # An episode with a non-finite value goes through the validating constructor, which names it.
    finite = np.logical_and.reduceat(np.isfinite(cols.observation).all(axis=1), starts)
    if with_actions:
        finite &= np.logical_and.reduceat(np.isfinite(cols.action).all(axis=1) | (position == 0), starts)
    observation = np.ascontiguousarray(cols.observation, dtype=np.float64)
    action = np.ascontiguousarray(cols.action, dtype=np.float64)
    reward = np.ascontiguousarray(cols.reward, dtype=np.float64)
    for array in (observation, action, reward):
        array.setflags(write=False)
    fast = observation.shape[1] > 0
    episodes: list[Episode] = []
    dropped: list[str] = []
    for k, (a, b) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        index = int(cols.episode[a])
        if not contiguous[k]:
            dropped.append(f"episode {index}: steps {int(cols.step[a])}..{int(cols.step[b - 1])} not contiguous "
                           f"from 0 ({b - a} states)")
            continue
        terminated, truncated = bool(cols.terminated[b - 1]), bool(cols.truncated[b - 1])
        summary = summaries.get(index)
        confirmed = summary is not None and summary[0] == b - a - 1
        if not (flagged[k] or confirmed):
            dropped.append(f"episode {index}: no final state ({b - a} states, recording ended mid-episode)")
            continue
        if summary is not None and confirmed:
            terminated, truncated = terminated or summary[1], truncated or summary[2]
        build = Episode.from_checked if fast and finite[k] else Episode
        episodes.append(build(
            states=observation[a:b],
            actions=action[a + 1:b] if actions_ok[k] else None,
            rewards=reward[a + 1:b] if rewards_ok[k] else None,
            terminated=terminated, truncated=truncated,
            metadata={"episode": index, "reset_seed": int(cols.reset_seed[a])},
        ))
    return BagEpisodes(episodes, env_id, _state_names(bag, env_id, cols.observation.shape[1]), dropped, topic)


def _foreign_episodes(bag: Bag, topic: str, episode_topic: str | None, gap_s: float | None) -> BagEpisodes:
    times, states, names = foreign_states(bag, topic)
    n = len(times)
    segment = np.zeros(n, dtype=np.int64)
    dropped: list[str] = []
    keep = np.ones(n, dtype=bool)
    if episode_topic is not None:
        topics = bag.topics()
        if episode_topic not in topics:
            raise BagError(f"episode topic {episode_topic} is not in {bag.path}; its topics are: "
                           f"{bag.describe_topics()}")
        marks = bag.read({episode_topic}).log_time
        # A marker message ends the episode of the states received up to (and at) its time.
        segment = np.searchsorted(marks, times, side="left")
        keep = segment < len(marks)
        if not np.all(keep):
            dropped.append(f"{int(np.sum(~keep))} states after the last {episode_topic} message (episode not ended)")
    if gap_s is not None:
        if gap_s <= 0:
            raise BagError(f"gap_s must be > 0 seconds, got {gap_s}")
        breaks = np.zeros(n, dtype=np.int64)
        breaks[1:] = np.cumsum(np.diff(times) > gap_s * 1e9)
        segment = segment * (int(breaks[-1]) + 1 if n else 1) + breaks
    episodes = []
    kept = np.flatnonzero(keep)
    if len(kept):
        seg = segment[kept]
        cuts = np.flatnonzero(np.diff(seg)) + 1
        for k, rows in enumerate(np.split(kept, cuts)):
            episodes.append(Episode(states=states[rows], metadata={
                "episode": k, "start_ns": int(times[rows[0]]), "end_ns": int(times[rows[-1]])}))
    # the task a recorder wrote into custom_data (a robot's own bag names none)
    return BagEpisodes(episodes, bag.custom_data.get("env_id", ""), names, dropped, topic)


def _damage_report(bag: Bag, result: BagEpisodes) -> dict[str, Any]:
    unreadable = sum(c.unreadable_bytes for c in bag.files)
    messages = bag.message_count
    return {
        "bag": str(bag.path), "problems": list(bag.problems), "messages_read": messages,
        "unreadable_bytes": unreadable, "episodes_read": len(result.episodes),
        "episodes_dropped": list(result.dropped),
        "summary": (f"{bag.path} is damaged ({'; '.join(bag.problems)}): read {messages} messages, "
                    f"{len(result.episodes)} complete episodes; {unreadable} bytes after the last complete record "
                    f"are unreadable; dropped {len(result.dropped)} incomplete episode(s)"
                    + (f" ({'; '.join(result.dropped[:3])})" if result.dropped else "")
                    + "; messages the recorder had not flushed are lost"),
    }


RECORDER_EPISODE_TOPIC = "/demo/episode"


def read_bag_episodes(
    path: Path | str,
    *,
    state_topic: str | None = None,
    episode_topic: str | None = None,
    gap_s: float | None = None,
) -> tuple[Bag, BagEpisodes]:
    """One bag's episodes (possibly none), with the Bag they came from."""
    bag = open_bag(path)
    return bag, bag_episodes(bag, state_topic=state_topic, episode_topic=episode_topic, gap_s=gap_s)


def bag_episodes(
    bag: Bag, *, state_topic: str | None = None, episode_topic: str | None = None, gap_s: float | None = None
) -> BagEpisodes:
    """Episodes of an opened bag (see :func:`read_demonstrations` for the rules)."""
    if bag.message_count == 0:
        detail = f" ({'; '.join(bag.problems)})" if bag.problems else ""
        raise BagError(f"{bag.path} holds no readable message{detail}: the .mcap is empty or truncated before "
                       "its first complete chunk; nothing can be recovered, re-record it")
    topic = _pick_state_topic(bag, state_topic)
    if bag.topics()[topic].msgtype == ENV_STATE and gap_s is None:
        return _env_state_episodes(bag, topic, episode_topic)
    if bag.topics()[topic].msgtype == ENV_STATE:
        raise BagError(f"{topic} is an EnvState topic: episodes come from its episode/step fields; drop gap_s")
    if episode_topic is None and gap_s is None and bag.topics().get(RECORDER_EPISODE_TOPIC) is not None \
            and bag.topics()[RECORDER_EPISODE_TOPIC].msgtype == type_name("EpisodeSummary"):
        episode_topic = RECORDER_EPISODE_TOPIC  # a bag of this project's recorder: its summaries end episodes
    return _foreign_episodes(bag, topic, episode_topic, gap_s)


def read_demonstrations(
    paths: Path | str | Sequence[Path | str],
    *,
    state_topic: str | None = None,
    episode_topic: str | None = None,
    gap_s: float | None = None,
    on_damage: OnDamage = "warn",
) -> Demonstrations:
    """Read one or more bags (directories or bare ``.mcap``) into one set of demonstrations.

    EnvState topics (this project): episodes from the episode/step fields; an episode counts when its
    last state is terminated/truncated or an EpisodeSummary confirms its length. Other state types
    (JointState positions+velocities, Float64MultiArray, Odometry): episodes end at each message on
    ``episode_topic`` and/or at time gaps longer than ``gap_s`` seconds (with neither, a bag of this
    project's recorder ends them at its ``/demo/episode`` summaries, e.g. its ``/joint_states``; else the
    bag is one episode).
    Damaged bags are read up to their last complete chunk: ``on_damage`` "warn" (BagDamageWarning),
    "raise" (BagError) or "ignore"; the report is in ``metadata["damage"]`` either way.
    """
    if on_damage not in ("warn", "raise", "ignore"):
        raise BagError(f"on_damage must be 'warn', 'raise' or 'ignore', got {on_damage!r}")
    episodes: list[Episode] = []
    env_ids: list[str] = []
    names: tuple[str, ...] = ()
    meta: dict[str, Any] = {"bags": [], "custom_data": [], "dropped_episodes": [], "damage": []}
    for path in _as_paths(paths):
        bag, result = read_bag_episodes(path, state_topic=state_topic, episode_topic=episode_topic, gap_s=gap_s)
        if bag.damaged:
            report = _damage_report(bag, result)
            if on_damage == "raise":
                raise BagError(report["summary"] + "; pass on_damage='warn' to use what is complete")
            if on_damage == "warn":
                warnings.warn(report["summary"], BagDamageWarning, stacklevel=2)
            meta["damage"].append(report)
        if not result.episodes:
            why = "; ".join(bag.problems + result.dropped) or "no states"
            raise BagError(f"{bag.path} has no complete episode ({why}): "
                           "record until at least one episode ends (terminated/truncated), or for other bags "
                           "pass episode_topic= or gap_s= to split the states into episodes")
        if episodes and result.episodes[0].state_dim != episodes[0].state_dim:
            raise BagError(f"{bag.path} has states of size {result.episodes[0].state_dim}, the bags before it "
                           f"{episodes[0].state_dim}: combine only bags of one task/state layout")
        episodes.extend(result.episodes)
        env_ids.append(result.env_id)
        names = names or result.state_names
        meta["bags"].append(str(bag.path))
        meta["custom_data"].append(bag.custom_data)
        meta["dropped_episodes"].extend(f"{bag.path}: {d}" for d in result.dropped)
    distinct = sorted(set(env_ids))
    if len(distinct) > 1:
        raise BagError(f"the bags record different tasks ({', '.join(e or '<none>' for e in distinct)}): "
                       "read each task's bags separately")
    try:
        return Demonstrations(tuple(episodes), names, distinct[0] if distinct else "", meta)
    except DemonstrationError as error:
        raise BagError(f"{', '.join(meta['bags'])}: {error}") from error
