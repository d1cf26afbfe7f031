"""Comparing two demonstration bags by content (decoded), for checks across machines that round differently."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from feature4irl_ros.bags.reader import read_demonstrations


@dataclass(frozen=True)
class BagDifference:
    """How far two bags' demonstrations are apart; differences are absolute, in the env's units."""

    same_episodes: bool  # same number of episodes, same lengths and termination flags, in order
    max_state_diff: float
    max_action_diff: float
    max_reward_diff: float
    return_mean_diff: float  # |difference of the mean episode return|

    def close(self, atol: float) -> bool:
        """Same episodes and every difference at most ``atol``."""
        return self.same_episodes and max(self.max_state_diff, self.max_action_diff, self.max_reward_diff,
                                          self.return_mean_diff) <= atol


def _max_abs_diff(a: np.ndarray | None, b: np.ndarray | None) -> float:
    if a is None or b is None:
        return 0.0 if a is None and b is None else float("inf")
    return float(np.max(np.abs(a - b))) if a.size else 0.0


def compare_bags(reference: Path | str, candidate: Path | str) -> BagDifference:
    """Decodes both bags and compares them episode by episode (inf where they cannot be aligned)."""
    ref, cand = read_demonstrations(reference), read_demonstrations(candidate)
    inf = float("inf")
    same = len(ref) == len(cand) and all(
        x.length == y.length and (x.terminated, x.truncated) == (y.terminated, y.truncated)
        and x.states.shape == y.states.shape for x, y in zip(ref.episodes, cand.episodes, strict=False))
    if not same:
        return BagDifference(False, inf, inf, inf, inf)
    pairs = list(zip(ref.episodes, cand.episodes, strict=True))
    returns = [(float(np.sum(x.rewards)) if x.rewards is not None else 0.0,
                float(np.sum(y.rewards)) if y.rewards is not None else 0.0) for x, y in pairs]
    return BagDifference(
        True,
        max((_max_abs_diff(x.states, y.states) for x, y in pairs), default=0.0),
        max((_max_abs_diff(x.actions, y.actions) for x, y in pairs), default=0.0),
        max((_max_abs_diff(x.rewards, y.rewards) for x, y in pairs), default=0.0),
        abs(float(np.mean([r for r, _ in returns])) - float(np.mean([c for _, c in returns]))) if returns else 0.0,
    )
