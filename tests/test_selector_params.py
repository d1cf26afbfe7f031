"""The selector node's parameters against the task table's ``selection`` section (no ROS graph needed)."""

from __future__ import annotations

from typing import Any

import pytest

from feature4irl_ros.core import selection
from feature4irl_ros.core.selection import SelectionConfig
from feature4irl_ros.nodes.selector import PARAMS, selection_overrides

DEFAULTS: dict[str, Any] = {spec.name: spec.default for spec in PARAMS}


def test_parameters_left_at_their_defaults_take_the_task_tables_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    """A table entry for k_rule/degree/exact_up_to survives a node started without those parameters."""
    table = {"k_rule": "cv", "degree": 3, "exact_up_to": 500, "aggregate": "sum"}
    monkeypatch.setattr(selection, "selection_settings", lambda env_id: dict(table) if env_id == "T-v0" else {})
    assert selection_overrides({**DEFAULTS, "seed": 4}) == {"seed": 4}
    config = SelectionConfig.for_task("T-v0", **selection_overrides({**DEFAULTS, "seed": 4}))
    assert (config.k_rule, config.degree, config.exact_up_to, config.aggregate, config.seed) == ("cv", 3, 500, "sum", 4)


def test_parameters_set_to_other_values_override_the_table(monkeypatch: pytest.MonkeyPatch) -> None:
    table = {"k_rule": "cv", "degree": 3, "exact_up_to": 500}
    monkeypatch.setattr(selection, "selection_settings", lambda env_id: dict(table))
    params = {**DEFAULTS, "degree": 1, "k": 2, "aggregate": "mean", "exact_up_to": 0, "bandwidth": 0.5}
    config = SelectionConfig.for_task("T-v0", **selection_overrides(params))
    assert (config.degree, config.k, config.aggregate, config.k_rule) == (1, 2, "mean", "cv")
    assert config.exact_up_to is None and config.bandwidth == 0.5  # 0 = always the approximation


def test_without_a_table_entry_the_defaults_are_selection_configs() -> None:
    assert SelectionConfig.for_task("CartPole-v1", **selection_overrides(DEFAULTS)) == SelectionConfig()
