"""Selection on real CartPole-v1 expert demonstrations, rolled out from the shipped expert.

The shipped policy (bags/experts/CartPole-v1) is used rather than one trained in the test: training the
same seed on another CPU gives other weights (measured 2026-12-15, docs/selection.md), and that expert's
top 4 held only 2 of the paper's set.
"""

from __future__ import annotations

import json

import pytest

from feature4irl_ros.locate import expert_dir

PAPER_SET = {"s1^2", "s1*s3", "s3^2", "s2^2"}
SHIPPED_EXPERT = expert_dir("CartPole-v1")


@pytest.mark.slow
@pytest.mark.parametrize("rollout_seed", [1000])  # seeds 2000, 3000: docs/selection.md
def test_cartpole_expert_ranking_matches_the_paper(rollout_seed: int) -> None:
    import torch

    from feature4irl_ros.core.experts import ExpertPolicy, rollout_demonstrations
    from feature4irl_ros.core.selection import SelectionConfig, select_features

    torch.set_num_threads(1)
    sha256 = json.loads((SHIPPED_EXPERT / "stats.json").read_text())["sha256"]["policy.zip"]
    expert = ExpertPolicy.load(SHIPPED_EXPERT / "policy.zip", expected_sha256=sha256)
    demos = rollout_demonstrations(expert, "CartPole-v1", n_episodes=200, seed=rollout_seed)
    assert demos.total_states > 90_000  # the expert balances (nearly) every episode to 500 steps
    fs = select_features(demos, SelectionConfig(k=4, seed=0))
    assert len(PAPER_SET & set(fs.names)) >= 3, (fs.names, fs.candidate_scores)
    assert fs.normalization.mode == "none" and fs.env_id == "CartPole-v1"
    assert fs.state_names == ("x", "x_dot", "theta", "theta_dot")
    assert fs(demos.episodes[0].states).shape == (demos.episodes[0].length, 4)
