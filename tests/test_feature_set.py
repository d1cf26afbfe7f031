"""FeatureSet: names parsing, exact φ, JSON and message round trips, bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from feature4irl_ros.core.bases import (
    FourierBasis,
    MixedBasis,
    Normalization,
    PolynomialBasis,
    RBFBasis,
    build_basis,
)
from feature4irl_ros.core.feature_set import FeatureSet, FeatureSetError
from feature4irl_ros.core.tasks import known_tasks, task_settings

RNG = np.random.default_rng(7)
STATES4 = RNG.normal(size=(300, 4)) * np.array([1.0, 2.0, 0.1, 3.0]) + np.array([0.5, 0.0, -0.2, 1.0])


def test_from_names_evaluates_each_syntax() -> None:
    s = STATES4
    fs = FeatureSet.from_names(["s3", "s1^2", "s1*s3", "1", "s0*s2-s1*s3", "2*s0", "s0^3"], state_dim=4)
    expected = np.column_stack([s[:, 3], s[:, 1] ** 2, s[:, 1] * s[:, 3], np.ones(len(s)),
                                s[:, 0] * s[:, 2] - s[:, 1] * s[:, 3], 2 * s[:, 0], s[:, 0] ** 3])
    np.testing.assert_allclose(fs(s), expected, rtol=1e-13, atol=1e-13)
    assert fs.names == ("s3", "s1^2", "s1*s3", "1", "s0*s2-s1*s3", "2*s0", "s0^3")
    assert fs.k == 7 and fs.state_dim == 4 and fs.normalization.mode == "none"


def test_from_names_accepts_state_names_and_gives_readable_names() -> None:
    names = ("x", "x_dot", "theta", "theta_dot")
    fs = FeatureSet.from_names(["x_dot^2", "s1*s3"], state_dim=4, state_names=names, env_id="CartPole-v1")
    np.testing.assert_array_equal(fs(STATES4), np.column_stack([STATES4[:, 1] ** 2, STATES4[:, 1] * STATES4[:, 3]]))
    assert fs.readable_names == ("x_dot^2", "x_dot*theta_dot")
    assert fs.env_id == "CartPole-v1" and fs.state_names == names


@pytest.mark.parametrize("env_id", known_tasks())
def test_every_feature_list_of_the_task_table_parses(env_id: str) -> None:
    settings = task_settings(env_id)
    d = len(settings["state_names"])
    for names in settings["features"].values():
        fs = FeatureSet.from_names(names, state_dim=d, env_id=env_id)
        assert fs(np.zeros((2, d))).shape == (2, len(names))


@pytest.mark.parametrize(
    ("names", "fragment"),
    [(["s4"], "unknown state entry"), (["foo^2"], "unknown state entry"), ([""], "empty"),
     (["s1**2"], "cannot read"), (["s1-s1"], "identically zero"), (["s1", "s1"], "duplicate"), ([], "no feature")],
)
def test_from_names_rejects_bad_names(names: list[str], fragment: str) -> None:
    with pytest.raises(FeatureSetError, match=fragment):
        FeatureSet.from_names(names, state_dim=4)


def test_from_names_rejects_a_bare_string() -> None:
    with pytest.raises(FeatureSetError, match="list of feature names"):
        FeatureSet.from_names("s1^2", state_dim=4)


def test_call_checks_shape_and_values() -> None:
    fs = FeatureSet.from_names(["s1^2"], state_dim=4)
    assert fs(np.ones(4)).shape == (1, 1)
    with pytest.raises(FeatureSetError, match=r"shape \(N, 4\)"):
        fs(np.ones((3, 5)))
    bad = np.ones((2, 4))
    bad[1, 2] = np.nan
    with pytest.raises(FeatureSetError, match="NaN"):
        fs(bad)


def test_polynomial_candidates_count_and_names() -> None:
    basis = PolynomialBasis.full(4, 2)
    assert basis.n_outputs == 4 + 4 * 5 // 2
    assert basis.names()[:5] == ("s0", "s1", "s2", "s3", "s0^2")
    assert "s1*s3" in basis.names() and "s3*s1" not in basis.names()
    with_constant = PolynomialBasis.full(6, 2, include_constant=True)
    assert with_constant.n_outputs == 1 + 6 + 21 and with_constant.names()[0] == "1"
    assert PolynomialBasis.full(3, 3).n_outputs == 3 + 6 + 10


def _selected(basis_spec: str, normalization: str) -> FeatureSet:
    norm = Normalization.fit(STATES4, normalization)
    basis = build_basis(basis_spec, norm.apply(STATES4), n_rbf=5, n_fourier=4, seed=3)
    scores = tuple(RNG.uniform(0, 100, size=basis.n_outputs).tolist())
    scores = (float("nan"), float("inf"), *scores[2:])
    picks = tuple(int(i) for i in np.argsort(scores)[-4:][::-1] if np.isfinite(scores[i]))
    return FeatureSet(basis, norm, picks, scores, "CartPole-v1", (), 200, "given:3", {"bandwidth": 0.3})


@pytest.mark.parametrize(("spec", "norm"), [("polynomial", "none"), ("polynomial", "zscore"),
                                            ("polynomial+rbf+fourier", "scale"), ("rbf", "zscore")])
def test_json_round_trip_rebuilds_the_same_phi(spec: str, norm: str) -> None:
    fs = _selected(spec, norm)
    text = fs.to_json()
    back = FeatureSet.from_json(text)
    assert back == fs and back.id == fs.id and back.to_json() == text
    assert np.max(np.abs(back(STATES4) - fs(STATES4))) <= 1e-12
    assert np.isnan(back.candidate_scores[0]) and np.isinf(back.candidate_scores[1])
    assert back.names == fs.names and back.selected_scores == fs.selected_scores
    assert FeatureSet.from_dict(fs.to_dict()) == fs
    json.loads(text)  # strict JSON: no NaN/Infinity tokens


def test_id_tracks_content() -> None:
    fs = _selected("polynomial", "none")
    assert fs.id == _selected_again(fs).id
    other = fs.with_selection(fs.selected_indices[:2], "given:2")
    assert other.id != fs.id and other.k == 2


def _selected_again(fs: FeatureSet) -> FeatureSet:
    return FeatureSet.from_json(fs.to_json())


def test_edited_json_is_rejected() -> None:
    data = json.loads(_selected("polynomial", "none").to_json())
    data["normalization"]["scale"][0] = 2.0
    with pytest.raises(FeatureSetError, match="does not match its content"):
        FeatureSet.from_json(json.dumps(data))
    with pytest.raises(FeatureSetError, match="unreadable"):
        FeatureSet.from_json("{not json")
    del data["basis"]
    with pytest.raises(FeatureSetError, match="lacks the field"):
        FeatureSet.from_json(json.dumps(data))


def test_inconsistent_feature_sets_are_rejected() -> None:
    basis = PolynomialBasis.full(4, 2)
    with pytest.raises(FeatureSetError, match="distinct and in"):
        FeatureSet(basis, Normalization.identity(4), (14,), ())
    with pytest.raises(FeatureSetError, match="normalization is for 3"):
        FeatureSet(basis, Normalization.identity(3), (0,), ())
    with pytest.raises(FeatureSetError, match="candidate scores"):
        FeatureSet(basis, Normalization.identity(4), (0,), (1.0, 2.0))


def test_mixed_basis_column_subsets_match_full_evaluation() -> None:
    z = Normalization.fit(STATES4, "zscore").apply(STATES4)
    basis = MixedBasis((PolynomialBasis.full(4, 2), RBFBasis.fit(z, 4, seed=1), FourierBasis.random(4, 3, seed=2)))
    full = basis.evaluate(z)
    columns = [20, 0, 15, 14, 3]
    np.testing.assert_array_equal(basis.evaluate(z, columns), full[:, columns])
    assert basis.kind == "polynomial+rbf+fourier" and basis.n_outputs == 14 + 4 + 3


def test_message_round_trip_rclpy() -> None:
    from feature4irl_ros.msgs.conversions import feature_set_from_msg, feature_set_to_msg

    fs = _selected("polynomial+rbf", "zscore")
    msg = feature_set_to_msg(fs, stamp=1_700_000_000_123_456_789)
    assert msg.header.stamp.sec == 1_700_000_000 and msg.header.stamp.nanosec == 123_456_789
    assert list(msg.feature_names) == list(fs.names) and msg.id == fs.id and msg.basis_kind == "polynomial+rbf"
    assert msg.degree == 2 and not msg.include_constant
    back = feature_set_from_msg(msg)
    assert back == fs
    np.testing.assert_array_equal(back(STATES4), fs(STATES4))


def test_message_round_trip_through_cdr() -> None:
    from feature4irl_ros.msgs.conversions import feature_set_from_msg, feature_set_to_rosbags
    from feature4irl_ros.msgs.typestore import type_name, typestore

    fs = _selected("polynomial", "none")
    store = typestore()
    cdr = store.serialize_cdr(feature_set_to_rosbags(fs, stamp=5), type_name("FeatureSet"))
    back = feature_set_from_msg(store.deserialize_cdr(cdr, type_name("FeatureSet")))
    assert back == fs and back.id == fs.id


def test_message_with_wrong_names_is_rejected() -> None:
    from feature4irl_ros.msgs.conversions import feature_set_from_msg, feature_set_to_msg

    msg = feature_set_to_msg(_selected("polynomial", "none"))
    msg.feature_names = ["s0"] * len(msg.feature_names)
    with pytest.raises(FeatureSetError, match="feature_names"):
        feature_set_from_msg(msg)
    msg = feature_set_to_msg(_selected("polynomial", "none"))
    msg.basis_json = "nope"
    with pytest.raises(FeatureSetError, match="basis_json"):
        feature_set_from_msg(msg)


# ------------------------------------------------------------------------------------------ older files and messages

BEFORE_2026_12_16 = Path(__file__).parent / "data" / "feature_set_before_2026-12-16.json"


def test_a_feature_set_json_written_before_2026_12_16_still_loads() -> None:
    old = json.loads(BEFORE_2026_12_16.read_text())
    fs = FeatureSet.from_json(old["feature_set_json"])
    assert fs.id == old["id"] and list(fs.names) == old["names"]
    assert fs.normalization.mode == "zscore" and fs.basis.kind == "polynomial+rbf"


def test_a_message_written_before_2026_12_16_still_loads() -> None:
    """The fixture holds the CDR bytes and fields of a message from the code of commit b4af801, whose
    basis_json held only the basis, normalisation mode and metadata."""
    from feature4irl_ros.msgs.conversions import feature_set_from_msg, feature_set_to_msg
    from feature4irl_ros.msgs.typestore import type_name, typestore

    old = json.loads(BEFORE_2026_12_16.read_text())
    assert "selected_indices" not in json.loads(old["message_fields"]["basis_json"])  # really the old layout
    expected = FeatureSet.from_json(old["feature_set_json"])
    from_cdr = feature_set_from_msg(typestore().deserialize_cdr(bytes.fromhex(old["message_cdr_hex"]),
                                                                type_name("FeatureSet")))
    assert from_cdr == expected and from_cdr.id == old["id"]
    msg = feature_set_to_msg(expected)  # an rclpy message filled with the old fields
    for name, value in old["message_fields"].items():
        setattr(msg, name, value)
    assert feature_set_from_msg(msg) == expected
    msg.norm_scale = [2.0 * v for v in msg.norm_scale]  # in the old layout the plain fields are the spec
    with pytest.raises(FeatureSetError, match="does not match its content"):
        feature_set_from_msg(msg)


def test_the_message_spec_is_basis_json_and_the_plain_fields_must_agree() -> None:
    from feature4irl_ros.msgs.conversions import feature_set_from_msg, feature_set_to_msg

    fs = _selected("polynomial+rbf+fourier", "scale")
    msg = feature_set_to_msg(fs)
    assert FeatureSet.from_json(msg.basis_json) == fs  # the same text a FeatureSet file holds
    for name, value in (("num_trajectories", 7), ("norm_scale", [3.0] * 4), ("state_dim", 5),
                        ("candidate_scores", [1.0] * len(msg.candidate_scores)), ("id", "0" * 16)):
        msg = feature_set_to_msg(fs)
        setattr(msg, name, value)
        with pytest.raises(FeatureSetError, match=f"{name} .* does not match the spec"):
            feature_set_from_msg(msg)
