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
    assert selection_overrides({**DEFAULTS, "seed": 4}, given=()) == {"seed": 4}
    config = SelectionConfig.for_task("T-v0", **selection_overrides({**DEFAULTS, "seed": 4}, given=()))
    assert (config.k_rule, config.degree, config.exact_up_to, config.aggregate, config.seed) == ("cv", 3, 500, "sum", 4)


def test_parameters_that_are_set_override_the_table(monkeypatch: pytest.MonkeyPatch) -> None:
    table = {"k_rule": "cv", "degree": 3, "exact_up_to": 500, "aggregate": "sum"}
    monkeypatch.setattr(selection, "selection_settings", lambda env_id: dict(table))
    params = {**DEFAULTS, "degree": 1, "k": 2, "aggregate": "mean", "exact_up_to": 0, "bandwidth": 0.5}
    config = SelectionConfig.for_task("T-v0", **selection_overrides(params, given=set(params)))
    assert (config.degree, config.k, config.aggregate, config.k_rule) == (1, 2, "mean", "elbow")
    assert config.exact_up_to is None and config.bandwidth == 0.5  # 0 = always the approximation
    # set to its default, a parameter still overrides the table; aggregate '' names the table's
    config = SelectionConfig.for_task("T-v0", **selection_overrides(DEFAULTS, given={"degree", "aggregate"}))
    assert (config.degree, config.aggregate, config.k_rule) == (2, "sum", "cv")


def test_without_a_table_entry_the_defaults_are_selection_configs() -> None:
    assert SelectionConfig.for_task("CartPole-v1", **selection_overrides(DEFAULTS, given=set(DEFAULTS))) == \
        SelectionConfig()


def test_the_node_knows_which_parameters_were_given_even_at_their_defaults() -> None:
    """rclpy parses ``--ros-args -p``; a tracked parameter given at its default counts as given."""
    import rclpy
    from rclpy.node import Node

    from feature4irl_ros.nodes.params import ParameterError, declare_validated

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = Node("selector_params", context=context,
                    cli_args=["--ros-args", "-p", "degree:=2", "-p", "k_rule:=cv", "-p", "seed:=3"])
        values = declare_validated(node, PARAMS)
        assert values.given == {"degree", "k_rule"}  # seed is not tracked; k, bandwidth, ... were not given
        assert node.get_parameter("k").value == 0 and node.get_parameter("degree").value == 2
        assert (values["degree"], values["k_rule"], values["seed"], values["bags"]) == (2, "cv", 3, [])
        assert node.set_parameters([rclpy.parameter.Parameter("k", value=4)])[0].successful
        assert values.given == {"degree", "k_rule", "k"} and values["k"] == 4
        rejected = node.set_parameters([rclpy.parameter.Parameter("degree", value=9)])[0]
        assert not rejected.successful and "degree out of range" in rejected.reason and values["degree"] == 2
        node.destroy_node()
        wrong = Node("selector_params_wrong", context=context, cli_args=["--ros-args", "-p", "degree:=two"])
        with pytest.raises(ParameterError, match=r"invalid parameter 'degree'.*pass it like -p degree:=2"):
            declare_validated(wrong, PARAMS)
        wrong.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
