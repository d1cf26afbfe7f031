"""Selection on real CartPole-v1 expert demonstrations (PPO expert trained once, cached under .cache/)."""

from __future__ import annotations

import pytest

PAPER_SET = {"s1^2", "s1*s3", "s3^2", "s2^2"}


@pytest.mark.slow
@pytest.mark.parametrize("rollout_seed", [1000])  # seeds 2000, 3000: docs/selection.md
def test_cartpole_expert_ranking_matches_the_paper(rollout_seed: int) -> None:
    import torch

    from feature4irl_ros.core.experts import cached_expert, rollout_demonstrations
    from feature4irl_ros.core.selection import select_features

    torch.set_num_threads(1)
    demos = rollout_demonstrations(cached_expert("CartPole-v1", seed=0), "CartPole-v1", n_episodes=200,
                                   seed=rollout_seed)
    assert demos.total_states > 90_000  # the expert balances (nearly) every episode to 500 steps
    fs = select_features(demos, k=4, seed=0)
    assert len(PAPER_SET & set(fs.names)) >= 3, (fs.names, fs.candidate_scores)
    assert fs.normalization.mode == "none" and fs.env_id == "CartPole-v1"
    assert fs.state_names == ("x", "x_dot", "theta", "theta_dot")
    assert fs(demos.episodes[0].states).shape == (demos.episodes[0].length, 4)
