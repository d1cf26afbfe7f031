"""Demonstrations written for other learners: imitation's trajectory layout in one ``.npz`` file.

Keys (``FORMAT`` names the layout; episode ``i`` is rows ``offsets[i]:offsets[i+1]``):

- ``obs`` ``(sum(T_i + 1), d)`` float64: every state of every episode, the final one included;
- ``acts`` ``(sum(T_i),)`` int64 for discrete actions, ``(sum(T_i), m)`` float64 otherwise;
- ``obs_offsets``, ``act_offsets`` ``(n + 1,)`` int64; ``terminal`` ``(n,)`` bool (terminated, not cut
  off by a time limit); ``true_returns`` ``(n,)`` float64;
- ``format``, ``env_id``, ``state_names`` (JSON list) as 0-d strings.

Loading it needs numpy only, so the peer venv (imitation 1.0.1, numpy < 2) builds ``Trajectory``
objects from exactly the demonstrations this project learns from.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from feature4irl_ros.core.demos import Demonstrations

from .errors import BagError

FORMAT = "feature4irl-imitation-v1"


def export_imitation(demos: Demonstrations, path: Path | str, *, discrete_actions: bool) -> dict[str, int]:
    """Writes ``path`` (``.npz``); returns counts. Every episode needs its actions and final state."""
    obs, acts, terminal, returns = [], [], [], []
    for number, episode in enumerate(demos):
        actions = episode.actions
        if actions is None or actions.shape[0] != episode.length - 1:
            have = "no actions" if actions is None else f"{actions.shape[0]} actions for {episode.length} states"
            raise BagError(f"episode {number} has {have}: imitation needs one action per transition and the final "
                           "state; export a bag recorded with its action topic (the expert node records both)")
        obs.append(episode.states)
        acts.append(np.rint(actions[:, 0]).astype(np.int64) if discrete_actions else actions)
        terminal.append(bool(episode.terminated))
        returns.append(episode.true_return)
    obs_offsets = np.cumsum([0] + [len(o) for o in obs])
    act_offsets = np.cumsum([0] + [len(a) for a in acts])
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    with open(target, "wb") as handle:  # an open file keeps numpy from appending .npz to the name
        np.savez_compressed(handle, obs=np.concatenate(obs), acts=np.concatenate(acts),
                            obs_offsets=obs_offsets.astype(np.int64), act_offsets=act_offsets.astype(np.int64),
                            terminal=np.array(terminal), true_returns=np.array(returns, dtype=np.float64),
                            format=np.array(FORMAT), env_id=np.array(demos.env_id),
                            state_names=np.array(json.dumps(list(demos.state_names))))
    return {"episodes": len(obs), "states": int(obs_offsets[-1]), "actions": int(act_offsets[-1])}
