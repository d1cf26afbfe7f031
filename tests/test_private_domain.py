"""The private ROS domain a pipeline or recording draws: its range and the caller's own domain."""

from __future__ import annotations

import pytest

from feature4irl_ros.cli.record import DOMAIN_IDS_VAR, private_domain_ids, private_ros_env
from feature4irl_ros.errors import InputError


def test_the_draw_keeps_to_the_range_and_never_takes_the_callers_domain(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(DOMAIN_IDS_VAR, "7-9")
    monkeypatch.setenv("ROS_DOMAIN_ID", "8")
    assert private_domain_ids() == [7, 9]
    assert {private_ros_env()["ROS_DOMAIN_ID"] for _ in range(50)} == {"7", "9"}
    assert private_ros_env(8)["ROS_DOMAIN_ID"] == "8"  # an explicit id is the caller's choice


def test_without_the_variable_every_valid_id_but_the_callers(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(DOMAIN_IDS_VAR, raising=False)
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    ids = private_domain_ids()
    assert len(ids) == 99 and 42 not in ids and ids[0] == 1 and ids[-1] == 100


@pytest.mark.parametrize(("text", "message"), [("abc", "is not a range LO-HI"), ("0-5", "within 1-100"),
                                               ("9-3", "within 1-100"), ("5-5", "widen the range")])
def test_a_bad_range_names_the_variable_and_the_fix(monkeypatch: pytest.MonkeyPatch, text: str, message: str) -> None:
    monkeypatch.setenv(DOMAIN_IDS_VAR, text)
    monkeypatch.setenv("ROS_DOMAIN_ID", "5")
    with pytest.raises(InputError, match=f"{DOMAIN_IDS_VAR}='{text}'.*{message}"):
        private_domain_ids()
