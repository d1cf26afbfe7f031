"""Comparison of stored run descriptions with current ones (cached grid cells, resumed checkpoints)."""
from __future__ import annotations

from feature4irl_ros.core.spec_compare import differing_keys, matches_with_defaults

DEFAULTS = {"irl": {"alpha": 0.2, "theta_init": "uniform"}, "seed_policy": "fixed"}


def test_equal_descriptions_match() -> None:
    current = {"env_id": "CartPole-v1", "irl": {"alpha": 0.2, "theta_init": "zero"}}
    assert matches_with_defaults(current, current, DEFAULTS)
    assert differing_keys(current, current, DEFAULTS) == []


def test_a_setting_the_stored_run_predates_matches_only_at_its_default() -> None:
    stored = {"env_id": "CartPole-v1", "irl": {"alpha": 0.2}}
    assert matches_with_defaults(stored, {"env_id": "CartPole-v1", "irl": {"alpha": 0.2, "theta_init": "uniform"}},
                                 DEFAULTS)
    zero = {"env_id": "CartPole-v1", "irl": {"alpha": 0.2, "theta_init": "zero"}}
    assert not matches_with_defaults(stored, zero, DEFAULTS)
    assert differing_keys(stored, zero, DEFAULTS) == ["irl"]
    assert matches_with_defaults(stored, {**stored, "seed_policy": "fixed"}, DEFAULTS)
    assert not matches_with_defaults(stored, {**stored, "seed_policy": "random"}, DEFAULTS)


def test_a_key_without_a_default_or_only_in_the_stored_run_never_matches() -> None:
    stored = {"irl": {"alpha": 0.2}}
    assert not matches_with_defaults(stored, {"irl": {"alpha": 0.2, "new_knob": 1}}, DEFAULTS)
    assert not matches_with_defaults({"irl": {"alpha": 0.2, "obsolete": 1}}, stored, DEFAULTS)
    assert not matches_with_defaults({"irl": {"alpha": 0.3}}, stored, DEFAULTS)
    assert differing_keys({"old": 1, "irl": {"alpha": 0.2}}, stored, DEFAULTS) == ["old"]
