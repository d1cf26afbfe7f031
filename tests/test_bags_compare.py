"""Content comparison of two real bags (the cross-machine form of the shipped-bag check)."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from feature4irl_ros.bags.compare import compare_bags
from feature4irl_ros.bags.writer import write_demonstrations
from feature4irl_ros.core.demos import Demonstrations, Episode


def _demos(shift: float = 0.0, n: int = 5) -> Demonstrations:
    rng = np.random.default_rng(3)
    episodes = []
    for i in range(n):
        t = 10 + i
        episodes.append(Episode(states=rng.normal(size=(t + 1, 3)) + shift, actions=rng.normal(size=(t, 1)) - shift,
                                rewards=rng.normal(size=t), terminated=True, truncated=False,
                                metadata={"reset_seed": i}))
    return Demonstrations(tuple(episodes), ("a", "b", "c"), "Toy-v0")


def test_same_content_is_close_and_a_shift_is_measured(tmp_path: Path) -> None:
    reference = write_demonstrations(tmp_path / "ref", _demos(), env_id="Toy-v0")
    again = write_demonstrations(tmp_path / "again", _demos(), env_id="Toy-v0")
    same = compare_bags(reference, again)
    assert same.same_episodes and same.max_state_diff == same.max_action_diff == same.max_reward_diff == 0.0
    assert same.close(0.0)
    shifted = compare_bags(reference, write_demonstrations(tmp_path / "shifted", _demos(shift=1e-4), env_id="Toy-v0"))
    assert shifted.same_episodes
    np.testing.assert_allclose([shifted.max_state_diff, shifted.max_action_diff], 1e-4, rtol=1e-6)
    assert shifted.max_reward_diff == 0.0
    assert shifted.close(1e-3) and not shifted.close(1e-5)


def test_other_episodes_are_never_close(tmp_path: Path) -> None:
    reference = write_demonstrations(tmp_path / "ref", _demos(), env_id="Toy-v0")
    fewer = compare_bags(reference, write_demonstrations(tmp_path / "fewer", _demos(n=4), env_id="Toy-v0"))
    assert not fewer.same_episodes and not fewer.close(1e9)
    flipped = _demos()
    flipped = Demonstrations((dataclasses.replace(flipped.episodes[0], terminated=False, truncated=True),
                              *flipped.episodes[1:]), flipped.state_names, flipped.env_id)
    other_end = compare_bags(reference, write_demonstrations(tmp_path / "flipped", flipped, env_id="Toy-v0"))
    assert not other_end.same_episodes
