"""Automated feature selection: Proposition 1, planted features, lengths, determinism, bad input."""

from __future__ import annotations

import dataclasses
import logging
from typing import Any

import numpy as np
import pytest
from scipy.stats import spearmanr

from feature4irl_ros.core.bases import BasisError, PolynomialBasis
from feature4irl_ros.core.demos import DemonstrationError, Demonstrations, Episode
from feature4irl_ros.core.density import (
    DensityError,
    resolve_bandwidth,
    scored_positions,
    trajectory_labels,
)
from feature4irl_ros.core.ranking import RankingError, choose_k, f_statistics
from feature4irl_ros.core.selection import SelectionConfig, SelectionError, rank_candidates, select_features
from feature4irl_ros.errors import InputError

PLANTED = {"s0^2", "s1^2"}


def planted_demos(n: int = 60, lengths: tuple[int, int] = (100, 100), seed: int = 0) -> Demonstrations:
    """Trajectory i spreads s0, s1 with its own amplitude a_i (s2, s3: the same noise for every trajectory).

    Wide trajectories visit low-density states, so log P(τ_i) falls with a_i² = E[s0²] = E[s1²] of τ_i:
    exactly s0², s1² carry the trajectory likelihood.
    """
    rng = np.random.default_rng(seed)
    episodes = []
    for _ in range(n):
        a = rng.uniform(0.5, 2.0)
        t = int(rng.integers(lengths[0], lengths[1] + 1))
        episodes.append(rng.normal(size=(t, 4)) * np.array([a, a, 1.0, 1.0]))
    return Demonstrations.from_arrays(episodes)


def top(fs_names: tuple[str, ...], scores: tuple[float, ...], n: int) -> set[str]:
    order = np.argsort(-np.nan_to_num(np.array(scores), nan=-np.inf), kind="stable")
    return {fs_names[i] for i in order[:n]}


# ------------------------------------------------------------------------------------------ Proposition 1


def moments_from_feature_expectations(expectation: np.ndarray, d: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean and covariance recovered from E[φ] of the degree-2 polynomial basis only."""
    names = PolynomialBasis.full(d, 2).names()
    mean = expectation[:d]
    second = np.empty((d, d))
    for i in range(d):
        for j in range(i, d):
            name = f"s{i}^2" if i == j else f"s{i}*s{j}"
            second[i, j] = second[j, i] = expectation[names.index(name)]
    return mean, second - np.outer(mean, mean)


def test_proposition_1_equal_degree2_expectations_give_equal_mean_and_covariance() -> None:
    rng = np.random.default_rng(1)
    d = 3
    basis = PolynomialBasis.full(d, 2)
    a = rng.exponential(size=(4000, d)) @ np.array([[1.0, 0.3, 0.0], [0.0, 2.0, -0.5], [0.2, 0.0, 0.7]]) + 3.0
    # A different distribution (uniform) moved onto a's sample mean and covariance exactly.
    u = rng.uniform(-1, 1, size=(3000, d))
    u = (u - u.mean(0)) @ np.linalg.inv(np.linalg.cholesky(np.cov(u.T, bias=True)).T)
    b = u @ np.linalg.cholesky(np.cov(a.T, bias=True)).T + a.mean(0)
    ea, eb = basis.evaluate(a).mean(0), basis.evaluate(b).mean(0)
    np.testing.assert_allclose(ea, eb, rtol=1e-10, atol=1e-10)
    mean_a, cov_a = moments_from_feature_expectations(ea, d)
    mean_b, cov_b = moments_from_feature_expectations(eb, d)
    np.testing.assert_allclose(mean_a, mean_b, atol=1e-10)
    np.testing.assert_allclose(cov_a, cov_b, atol=1e-9)
    np.testing.assert_allclose(cov_a, np.cov(a.T, bias=True), atol=1e-9)
    assert not np.allclose(np.sort(a[:, 0])[:100], np.sort(b[:, 0])[:100])  # really different samples


def test_proposition_1_counterexample_degree1_matching_alone() -> None:
    rng = np.random.default_rng(2)
    d = 2
    a = rng.normal(size=(5000, d)) + np.array([1.0, -2.0])
    c = (a - a.mean(0)) * 2.0 + a.mean(0)  # same mean, four times the covariance
    linear = PolynomialBasis.full(d, 1)
    quadratic = PolynomialBasis.full(d, 2)
    np.testing.assert_allclose(linear.evaluate(a).mean(0), linear.evaluate(c).mean(0), atol=1e-12)
    assert not np.allclose(quadratic.evaluate(a).mean(0), quadratic.evaluate(c).mean(0), atol=1e-3)
    cov_a = moments_from_feature_expectations(quadratic.evaluate(a).mean(0), d)[1]
    cov_c = moments_from_feature_expectations(quadratic.evaluate(c).mean(0), d)[1]
    np.testing.assert_allclose(cov_c, 4.0 * cov_a, rtol=1e-9)


# ------------------------------------------------------------------------------------------ ranking


def closed_form_f(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """F = r^2 / (1 - r^2) (n - 2) with Pearson's r from numpy (independent of the sklearn call)."""
    r = np.array([np.corrcoef(column, y)[0, 1] for column in X.T])
    return r**2 / (1 - r**2) * (len(y) - 2)


def test_f_statistics_match_the_closed_form_and_recover_planted_columns() -> None:
    rng = np.random.default_rng(3)
    X = rng.normal(size=(100, 10)) + 1e4 * np.arange(10)  # large means: centring keeps the digits
    y = 3.0 * X[:, 2] - 2.0 * X[:, 7] + 0.1 * rng.normal(size=100)
    ranking = f_statistics(X, y)
    np.testing.assert_allclose(ranking.scores, closed_form_f(X, y), rtol=1e-9)
    assert set(ranking.order[:2]) == {2, 7} and ranking.order[0] == 2
    assert choose_k(ranking, X, y, rule="cv")[0] == 2
    assert choose_k(ranking, X, y, rule="elbow")[0] == 2


def test_a_perfect_fit_scores_huge_and_ranks_first() -> None:
    rng = np.random.default_rng(4)
    X = rng.normal(size=(30, 3))
    ranking = f_statistics(X, -2.0 * X[:, 1] + 5.0)
    assert ranking.scores[1] > 1e12 and ranking.order[0] == 1  # inf, or r^2 one ulp below 1
    exact = np.column_stack([np.arange(30.0), X[:, 0]])
    assert np.isposinf(f_statistics(exact, np.arange(30.0)).scores[0])


SHIPPED_RANKINGS = {  # ranking by today's code and by the code before f_regression (2026-12-16)
    "CartPole-v1": "s0*s2,s2^2,s1^2,s1*s3,s0,s3^2,s1,s2*s3,s3,s0*s1,s1*s2,s2,s0^2,s0*s3",
    "Acrobot-v1": "s5^2,s4^2,s4*s5,s2,s1*s4,s0*s2,s1*s5,s0*s5,s0,s5,s3*s4,s0*s1,s2*s4,s1*s3,s2*s3,s2^2,s3^2,s0^2,"
                  "s1^2,s1,s3*s5,s4,s3,s1*s2,s0*s4,s2*s5,s0*s3",
    "Pendulum-v1": "s0,s1^2,s0^2,s2^2,s1*s2,s0*s1,s1,s2,s0*s2",
}
# with the redundancy rule (Pendulum's s0^2 = 1 - s1^2 goes; Acrobot drops s1^2, s3^2 below its cut)
SHIPPED_SELECTED = {"CartPole-v1": "s0*s2,s2^2,s1^2,s1*s3", "Acrobot-v1": "s5^2,s4^2,s4*s5",
                    "Pendulum-v1": "s0,s1^2"}


@pytest.mark.parametrize("env_id", sorted(SHIPPED_RANKINGS))
def test_shipped_bags_keep_their_ranking_and_selected_set(env_id: str) -> None:
    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.locate import shipped_bag

    demos = read_demonstrations(shipped_bag(env_id))
    result = rank_candidates(demos, SelectionConfig(redundancy_tolerance=None))  # the F-test's full ranking
    names = result.basis.names()
    assert ",".join(names[i] for i in result.ranking.order) == SHIPPED_RANKINGS[env_id]
    valid = list(result.ranking.order)
    np.testing.assert_allclose(result.ranking.scores[valid],
                               closed_form_f(result.trajectory_features[:, valid], result.labels.labels), rtol=1e-9)
    assert ",".join(select_features(demos).names) == SHIPPED_SELECTED[env_id]


def test_the_hopper_bag_takes_the_reference_subset_and_ranks_as_the_exact_kde_does() -> None:
    """52 episodes, 44,410 states: above ``exact_up_to``, so the labels come from a seeded reference subset;
    its F-ranking under the task's settings (sums) must agree with the exact KDE's (the issue's 0.95;
    bench_selection measures 0.9999), and every seed picks forward progress (docs/selection.md)."""
    from scipy.stats import spearmanr

    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.core.ranking import f_statistics
    from feature4irl_ros.locate import shipped_bag

    demos = read_demonstrations(shipped_bag("Hopper-v5"))
    assert demos.total_states > (SelectionConfig.exact_up_to or 0)
    config = SelectionConfig.for_task("Hopper-v5", seed=0)
    approx = rank_candidates(demos, config)
    assert approx.labels.n_reference < demos.total_states and approx.labels.aggregate == "sum"
    exact = rank_candidates(demos, dataclasses.replace(config, n_reference=None, max_scored_states=None))
    truth = f_statistics(approx.trajectory_features, exact.labels.labels).scores
    valid = np.isfinite(truth)
    assert spearmanr(approx.ranking.scores[valid], truth[valid])[0] >= 0.95
    for seed in (0, 1, 2):
        chosen = select_features(demos, dataclasses.replace(config, seed=seed))
        assert chosen.readable_names == ("rootz.position*rootx.velocity", "rootx.velocity", "rootz.position",
                                         "rootz.velocity^2"), seed


def test_task_table_selection_settings_apply_per_task_and_unknown_ones_are_refused() -> None:
    assert SelectionConfig.for_task("Hopper-v5").aggregate == "sum"
    assert SelectionConfig.for_task("CartPole-v1") == SelectionConfig()
    assert SelectionConfig.for_task("NoSuchTask-v0") == SelectionConfig()  # generic tasks: the defaults
    assert SelectionConfig.for_task("Hopper-v5", aggregate="mean", k=3) == SelectionConfig(k=3)
    with pytest.raises(SelectionError, match=r"unknown selection setting.*aggregation.*valid are .*aggregate"):
        SelectionConfig.for_task("Hopper-v5", aggregation="sum")


def test_zero_variance_candidates_are_excluded_with_a_logged_reason(caplog: pytest.LogCaptureFixture) -> None:
    demos = planted_demos()
    with caplog.at_level(logging.INFO, logger="feature4irl_ros.core.ranking"):
        fs = select_features(demos, SelectionConfig(include_constant=True, k=2))
    assert "excluding 1 from the ranking: zero variance" in caplog.text
    assert np.isnan(fs.candidate_scores[fs.candidate_names.index("1")])
    assert "1" not in fs.names and fs.metadata["excluded"] == {"1": "zero variance across trajectories (F undefined)"}
    assert all(np.isfinite(s) for i, s in enumerate(fs.candidate_scores) if fs.candidate_names[i] != "1")


# ------------------------------------------------------------------------------------------ selection


def test_planted_features_come_out_on_top() -> None:
    fs = select_features(planted_demos(), SelectionConfig(k=2))
    assert set(fs.names) == PLANTED
    auto = select_features(planted_demos())
    assert set(auto.names) == PLANTED and auto.selection_rule == "elbow", auto.metadata["k_evidence"]
    cv = select_features(planted_demos(), SelectionConfig(k_rule="cv"))
    assert set(cv.names[:2]) == PLANTED and cv.selection_rule == "cv"
    assert 2 <= cv.k <= 4, cv.metadata["k_evidence"]  # H also tracks sample noise in s2², s3²


def test_variable_lengths_need_per_step_means() -> None:
    demos = planted_demos(n=80, lengths=(20, 400), seed=4)
    by_mean = rank_candidates(demos, SelectionConfig(aggregate="mean", n_reference=500))
    by_sum = rank_candidates(demos, SelectionConfig(aggregate="sum", n_reference=500))
    names = by_mean.basis.names()
    assert {names[i] for i in by_mean.ranking.order[:2]} == PLANTED
    # Summed over time both sides scale with T: the ranking follows length, not the planted features.
    assert {names[i] for i in by_sum.ranking.order[:2]} != PLANTED
    lengths = demos.lengths.astype(float)
    assert abs(np.corrcoef(by_sum.labels.labels, lengths)[0, 1]) > 0.9


def test_selection_is_deterministic() -> None:
    demos = planted_demos()
    kwargs: dict[str, Any]
    for kwargs in ({}, {"basis": "polynomial+rbf+fourier", "normalization": "zscore", "k": 3}):
        # exact_up_to=None: the seeded 500-state reference subset, not the exact KDE
        first = select_features(demos, SelectionConfig(seed=5, n_reference=500, exact_up_to=None, **kwargs))
        second = select_features(demos, SelectionConfig(seed=5, n_reference=500, exact_up_to=None, **kwargs))
        assert first.to_json() == second.to_json() and first.id == second.id
        other = select_features(demos, SelectionConfig(seed=6, n_reference=500, exact_up_to=None, **kwargs))
        assert other.metadata["seed"] == 6


def test_selected_feature_set_evaluates_the_ranked_candidates() -> None:
    demos = planted_demos()
    fs = select_features(demos, SelectionConfig(k=3, normalization="scale", degree=3))
    states = demos.states
    np.testing.assert_array_equal(fs(states), fs.candidates(states)[:, list(fs.selected_indices)])
    assert fs.num_trajectories == len(demos) and fs.selection_rule == "given:3"
    assert len(fs.candidate_names) == 4 + 10 + 20


def test_approximate_kde_keeps_the_exact_ranking() -> None:
    demos = planted_demos(n=60, lengths=(80, 120), seed=7)
    exact = rank_candidates(demos, SelectionConfig(n_reference=None, max_scored_states=None))
    approx = rank_candidates(demos, SelectionConfig(n_reference=1500, max_scored_states=2000, exact_up_to=None))
    assert approx.labels.n_reference == 1500 and approx.labels.scored_rows.shape[0] <= 2000 + len(demos)
    assert spearmanr(approx.labels.labels, exact.labels.labels)[0] >= 0.95
    assert set(approx.ranking.order[:2]) == set(exact.ranking.order[:2])  # s0², s1² are symmetric


def test_small_demonstration_sets_use_the_exact_kde_whatever_the_seed() -> None:
    demos = planted_demos(n=30, lengths=(50, 50), seed=3)  # 1,500 states
    exact = rank_candidates(demos, SelectionConfig(n_reference=None, max_scored_states=None))
    for seed in (0, 1):
        small = rank_candidates(demos, SelectionConfig(n_reference=200, max_scored_states=300, seed=seed))
        assert small.labels.n_reference == demos.total_states
        np.testing.assert_array_equal(small.labels.labels, exact.labels.labels)
    subset = rank_candidates(demos, SelectionConfig(n_reference=200, max_scored_states=300, exact_up_to=1000))
    assert subset.labels.n_reference == 200  # above the limit the seeded subset is used


def test_scored_positions_cover_every_episode() -> None:
    lengths = np.array([3, 500, 40, 1])
    rows = scored_positions(lengths, 60)
    episode = np.repeat(np.arange(4), lengths)[rows]
    assert set(episode.tolist()) == {0, 1, 2, 3} and len(rows) <= 60 + 4
    assert rows[0] != 0 or lengths[0] == 1  # a short episode is not represented by its reset state only
    np.testing.assert_array_equal(scored_positions(lengths, None), np.arange(lengths.sum()))


def test_bandwidth_rules() -> None:
    assert resolve_bandwidth("scott", 100000, 4) == pytest.approx(100000 ** (-1 / 8))
    assert resolve_bandwidth("silverman", 100000, 4) == pytest.approx((100000 * 6 / 4) ** (-1 / 8))
    assert resolve_bandwidth(0.3, 10, 2) == 0.3
    for bad in (0.0, -1.0, float("nan"), "wide"):
        with pytest.raises(DensityError, match="bandwidth"):
            resolve_bandwidth(bad, 10, 2)


# ------------------------------------------------------------------------------------------ demonstrations


def test_demonstrations_store_every_state_once_and_episodes_are_views() -> None:
    rng = np.random.default_rng(5)
    episodes = tuple(Episode(states=rng.normal(size=(t, 3)), actions=rng.normal(size=(t - 1, 1)),
                             rewards=rng.normal(size=t - 1), truncated=True, metadata={"reset_seed": t})
                     for t in (4, 2, 5))
    demos = Demonstrations(episodes, ("a", "b", "c"), "Toy-v0")
    np.testing.assert_array_equal(demos.states, np.concatenate([e.states for e in episodes]))
    assert not demos.states.flags.writeable and demos.offsets.tolist() == [0, 4, 6, 11]
    assert all(e.states.base is demos.states for e in demos) and len(demos) == 3
    assert demos.lengths.tolist() == [4, 2, 5] and demos.total_states == 11 and demos.state_dim == 3
    assert demos.step_index().tolist() == [0, 1, 2, 3, 0, 1, 0, 1, 2, 3, 4]
    assert demos.episode_index().tolist() == [0] * 4 + [1] * 2 + [2] * 5
    assert [e.metadata for e in demos] == [e.metadata for e in episodes] and demos.episodes[2].truncated
    assert Demonstrations(demos.episodes, demos.state_names).states is demos.states  # no second copy
    assert Demonstrations(demos.episodes[1:]).states.tolist() == demos.states[4:].tolist()
    columns = Demonstrations.from_columns(demos.states, demos.offsets, actions=[e.actions for e in demos],
                                          rewards=[e.rewards for e in demos], truncated=[True] * 3,
                                          episode_metadata=[e.metadata for e in demos], state_names=("a", "b", "c"))
    assert all(e.states.base is columns.states for e in columns)
    np.testing.assert_array_equal(columns.true_returns(), demos.true_returns())
    assert [e.truncated for e in columns] == [True] * 3 and columns.episodes[0].metadata == {"reset_seed": 4}


@pytest.mark.parametrize(("offsets", "extra", "fragment"), [
    ([0, 4, 4, 11], {}, "rise strictly"),
    ([0, 4, 12], {}, "rise strictly"),
    ([1, 11], {}, "rise strictly"),
    ([0, 5, 11], {"actions": [np.zeros((4, 1))]}, "1 actions entries for 2 episodes"),
    ([0, 5, 11], {"actions": [np.zeros((4, 1)), np.zeros((3, 1))]}, "actions have 3 rows for 6 states"),
    ([0, 5, 11], {"rewards": [np.zeros(4), np.full(5, np.nan)]}, "non-finite"),
])
def test_from_columns_refuses_bad_layouts(offsets: list[int], extra: dict[str, Any], fragment: str) -> None:
    with pytest.raises(DemonstrationError, match=fragment):
        Demonstrations.from_columns(np.zeros((11, 2)), offsets, **extra)


# ------------------------------------------------------------------------------------------ bad input


def test_bad_inputs_give_clear_errors() -> None:
    demos = planted_demos(n=10, lengths=(30, 30))
    with pytest.raises(SelectionError, match="larger than the 14 candidates"):
        select_features(demos, SelectionConfig(k=15))
    with pytest.raises(SelectionError, match="only 14 of 15 candidates vary"):
        select_features(demos, SelectionConfig(k=15, include_constant=True))
    with pytest.raises(SelectionError, match="at least 3"):
        select_features(Demonstrations(demos.episodes[:2]))


@pytest.mark.parametrize(("settings", "error", "fragment"), [
    ({"k": 0}, SelectionError, "k must be a positive integer"),
    ({"k": True}, SelectionError, "k must be a positive integer"),
    ({"n_reference": -5}, SelectionError, "n_reference must be a positive integer"),
    ({"k_rule": "magic"}, SelectionError, "k rule"),
    ({"aggregate": "median"}, DensityError, "aggregate"),
    ({"density_space": "actions"}, SelectionError, "density_space"),
    ({"basis": "wavelet"}, BasisError, "basis spec"),
    ({"bandwidth": -1.0}, DensityError, "bandwidth"),
    ({"bandwidth": "wide"}, DensityError, "bandwidth"),
])
def test_bad_settings_are_refused_when_the_config_is_built(settings: dict[str, Any], error: type[Exception],
                                                           fragment: str) -> None:
    with pytest.raises(error, match=fragment):
        SelectionConfig(**settings)
    assert issubclass(error, InputError)


def test_config_is_frozen_and_its_defaults_are_the_selection_defaults() -> None:
    config = SelectionConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        config.k = 3  # type: ignore[misc]
    demos = planted_demos(n=10, lengths=(30, 30))
    assert select_features(demos) == select_features(demos, config)


def test_nan_states_are_refused_before_selection() -> None:
    states = np.ones((20, 4))
    states[3, 1] = np.nan
    with pytest.raises(DemonstrationError, match="non-finite"):
        Demonstrations.from_arrays([states, np.ones((20, 4)), np.ones((20, 4))])


def test_identical_trajectories_have_no_ranking() -> None:
    episode = np.random.default_rng(0).normal(size=(50, 4))
    with pytest.raises(SelectionError, match="same density label"):
        select_features(Demonstrations.from_arrays([episode] * 5))


def test_too_few_trajectories_for_the_f_test() -> None:
    with pytest.raises(RankingError, match="at least 3"):
        f_statistics(np.ones((2, 3)), np.array([1.0, 2.0]))


def test_labels_are_per_step_means_of_log_density() -> None:
    demos = planted_demos(n=5, lengths=(10, 20))
    labels = trajectory_labels(demos, n_reference=None, max_scored_states=None, bandwidth=0.5)
    per_episode = np.split(labels.state_log_density, np.cumsum(demos.lengths)[:-1])
    np.testing.assert_allclose(labels.labels, [p.mean() for p in per_episode], rtol=1e-12)
    summed = trajectory_labels(demos, n_reference=None, max_scored_states=None, bandwidth=0.5, aggregate="sum")
    np.testing.assert_allclose(summed.labels, [p.sum() for p in per_episode], rtol=1e-10)


def test_kde_threads_do_not_change_results(monkeypatch: pytest.MonkeyPatch) -> None:
    import feature4irl_ros.core.density as density

    demos = planted_demos(n=20, lengths=(200, 300))
    monkeypatch.setattr(density, "_CHUNK_ELEMENTS", 50_000)  # many chunks
    monkeypatch.setattr(density, "_WORKERS", 1)
    single = trajectory_labels(demos, n_reference=500).labels
    monkeypatch.setattr(density, "_WORKERS", 2)
    np.testing.assert_array_equal(trajectory_labels(demos, n_reference=500).labels, single)


# ----------------------------------------------------------------------------------- redundant candidates
def test_a_candidate_linear_in_the_constant_and_better_ones_is_dropped() -> None:
    from feature4irl_ros.core.ranking import Ranking, drop_redundant

    rng = np.random.default_rng(0)
    x, y = rng.normal(size=500), rng.normal(size=500)
    values = np.column_stack([x, 2.0 - 3.0 * x + 1e-9 * y, x ** 2, y, 0.5 * x + 2 * y])
    ranking = Ranking(np.array([5.0, 4.0, 3.0, 2.0, 1.0]), (0, 1, 2, 3, 4), {})
    pruned = drop_redundant(ranking, values, tolerance=1e-2, names=("a", "b", "c", "d", "e"))
    assert pruned.order == (0, 2, 3)
    assert pruned.excluded[1].startswith("redundant: a linear function of 1, a ")
    assert pruned.excluded[4].startswith("redundant: a linear function of 1, a, c, d ")
    np.testing.assert_array_equal(pruned.scores, ranking.scores)  # the F scores stay visible
    assert drop_redundant(ranking, values, tolerance=1e-12).order == (0, 1, 2, 3)  # b is 1e-9 off the line


def test_pendulum_set_no_longer_holds_cos_squared_beside_sin_squared() -> None:
    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.core.selection import SelectionConfig, select_features
    from feature4irl_ros.locate import shipped_bag

    demos = read_demonstrations(shipped_bag("Pendulum-v1"))
    old = select_features(demos, SelectionConfig(redundancy_tolerance=None))
    new = select_features(demos, SelectionConfig())
    assert {"s0^2", "s1^2"} <= set(old.names)  # cos²θ + sin²θ = 1: both were chosen before the rule
    assert not {"s0^2", "s1^2"} <= set(new.names)
    assert new.metadata["excluded"]["s0^2"].startswith("redundant: a linear function of 1, s0, s1^2")


def test_redundancy_settings_are_checked() -> None:
    from feature4irl_ros.core.selection import SelectionConfig, SelectionError

    with pytest.raises(SelectionError, match="redundancy_tolerance must be in"):
        SelectionConfig(redundancy_tolerance=1.5)
