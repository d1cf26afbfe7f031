"""The KDE labels' subset estimate: own-state kernel, unbiasedness, disjoint references, transients."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import spearmanr

from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.density import DensityError, GaussianKDE, trajectory_labels
from feature4irl_ros.core.selection import SelectionConfig, rank_candidates


def exact_log_density(points: np.ndarray, rows: np.ndarray, h: float) -> np.ndarray:
    """log of the KDE over all ``points`` at ``points[rows]`` (each point its own reference)."""
    return GaussianKDE(points, h).log_density(points[rows])


def test_an_isolated_state_keeps_its_own_kernel() -> None:
    rng = np.random.default_rng(0)
    points = np.vstack([rng.normal(size=(300, 3)), [[40.0, -40.0, 40.0]]])  # the last: a reset kick
    rows = np.array([3, 100, 300])
    kde = GaussianKDE.fit(points, 1.0, n_reference=50, seed=0, avoid_rows=rows)
    exact = exact_log_density(points, rows, 1.0)
    approx = kde.log_full_density(points[rows])
    assert approx[2] == pytest.approx(exact[2], abs=1e-6)  # all of its density is its own kernel
    assert kde.log_density(points[rows])[2] < exact[2] - 1000  # the subset alone: ~2,400 nats lower
    np.testing.assert_allclose(approx[:2], exact[:2], atol=0.5)


def test_the_subset_estimate_is_unbiased_for_the_full_kde() -> None:
    rng = np.random.default_rng(1)
    points = rng.normal(size=(200, 2))
    for row in (0, 7, 50, 123):  # one scored state: every other point may be a reference
        rows = np.array([row])
        exact = np.exp(exact_log_density(points, rows, 0.5)[0])
        draws = np.exp([GaussianKDE.fit(points, 0.5, n_reference=40, seed=s, avoid_rows=rows)
                        .log_full_density(points[rows])[0] for s in range(500)])
        assert abs(draws.mean() - exact) <= 4 * draws.std() / np.sqrt(len(draws)), (row, draws.mean(), exact)


def test_references_are_drawn_from_the_unscored_states_only() -> None:
    points = np.random.default_rng(2).normal(size=(100, 2))
    rows = np.arange(0, 100, 2)
    kde = GaussianKDE.fit(points, 1.0, n_reference=30, seed=0, avoid_rows=rows)
    assert kde.n_points == 100
    assert not {tuple(r) for r in kde.references} & {tuple(p) for p in points[rows]}
    with pytest.raises(DensityError, match="unscored states"):
        GaussianKDE.fit(points, 1.0, n_reference=60, seed=0, avoid_rows=rows)
    assert GaussianKDE.fit(points, 1.0, n_reference=None, seed=0).n_points is None  # all points: exact


def test_fewer_states_are_scored_so_the_references_can_be_left_out() -> None:
    demos = Demonstrations.from_arrays([np.random.default_rng(i).normal(size=(50, 2)) for i in range(30)])
    labels = trajectory_labels(demos, n_reference=1000, max_scored_states=None)
    assert labels.n_reference == 1000 and demos.total_states - labels.scored_rows.shape[0] >= 1000
    assert set(demos.episode_index()[labels.scored_rows].tolist()) == set(range(30))
    everything = trajectory_labels(demos, n_reference=1490, max_scored_states=None)  # no room left
    assert everything.n_reference == demos.total_states
    exact = trajectory_labels(demos, n_reference=None, max_scored_states=None)
    np.testing.assert_array_equal(everything.labels, exact.labels)


def test_near_identical_trajectories_with_reset_transients_keep_the_exact_ranking() -> None:
    """The InvertedPendulum-v5 failure, cheaply: the first 100 steps of its 50 balanced expert episodes.

    A reset's first steps are far from every other state; without its own kernel the subset KDE put
    them hundreds of nats low and they decided the labels (F-ranking rho 0.48 against the exact KDE).
    """
    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.locate import shipped_bag

    full = read_demonstrations(shipped_bag("InvertedPendulum-v5"))
    demos = Demonstrations.from_arrays([episode.states[:100] for episode in full])
    exact = rank_candidates(demos, SelectionConfig(n_reference=None, max_scored_states=None))
    for seed in (0, 1):
        approx = rank_candidates(demos, SelectionConfig(n_reference=500, max_scored_states=2000, exact_up_to=None,
                                                        seed=seed))
        assert spearmanr(approx.labels.labels, exact.labels.labels)[0] >= 0.95
        assert spearmanr(approx.ranking.scores, exact.ranking.scores)[0] >= 0.95
