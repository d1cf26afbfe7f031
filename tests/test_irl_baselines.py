"""Named baseline feature sets from the task table."""

from __future__ import annotations

import pytest

from feature4irl_ros.core.baselines import BaselineError, baseline_feature_set, candidate_names
from feature4irl_ros.core.feature_set import FeatureSet


def test_table_lists_and_linear_and_all() -> None:
    assert baseline_feature_set("paper-proposed", "CartPole-v1").names == ("s1^2", "s1*s3", "s3^2", "s2^2")
    assert baseline_feature_set("hand-picked", "Acrobot-v1").k == 4
    assert baseline_feature_set("linear", "Pendulum-v1").names == ("s0", "s1", "s2")
    everything = baseline_feature_set("all", "CartPole-v1")
    assert everything.k == 14 and everything.names == candidate_names(4)


def test_random_is_seeded_and_has_proposed_k() -> None:
    proposed = FeatureSet.from_names(["s1^2", "s2^2", "s3^2"], state_dim=4, env_id="CartPole-v1")
    a = baseline_feature_set("random", "CartPole-v1", proposed=proposed, seed=4)
    b = baseline_feature_set("random", "CartPole-v1", proposed=proposed, seed=4)
    assert a.names == b.names and a.k == 3 and len(set(a.names)) == 3
    assert set(a.names) <= set(candidate_names(4))
    draws = {baseline_feature_set("random", "CartPole-v1", proposed=proposed, seed=s).names for s in range(6)}
    assert len(draws) > 1  # the seed changes the draw
    assert baseline_feature_set("proposed", "CartPole-v1", proposed=proposed) is proposed


def test_bad_names_are_clear_errors() -> None:
    with pytest.raises(BaselineError, match="unknown baseline"):
        baseline_feature_set("hand_picked", "CartPole-v1")
    with pytest.raises(BaselineError, match="needs the proposed"):
        baseline_feature_set("random", "CartPole-v1")
