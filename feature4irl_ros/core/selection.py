"""Automated feature selection (Sec. IV-A/B of the paper): candidates, KDE labels H, F-ranking, top k.

Pipeline: candidate basis on (optionally normalised) states -> per-trajectory features φ̄(τ_i) -> KDE labels
H_i -> F-statistic of every candidate against H -> top k (given, or by :func:`ranking.choose_k`).
Trajectory features and labels are per-step means by default so that variable episode lengths do
not dominate the regression (see ``docs/selection.md``).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.core.bases import Basis, Normalization, build_basis
from feature4irl_ros.core.demos import DemonstrationError, Demonstrations
from feature4irl_ros.core.density import TrajectoryLabels, aggregate_per_trajectory, trajectory_labels
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.ranking import MIN_TRAJECTORIES, Ranking, RankingError, check_k, choose_k, f_statistics
from feature4irl_ros.errors import InputError

FloatArray = NDArray[np.float64]
LOG = logging.getLogger(__name__)
DENSITY_SPACES = ("states", "candidates")

# Defaults chosen on CartPole-v1 expert data against the exact KDE (docs/selection.md): KDE on
# standardised states with bandwidth 1.0, per-step means, raw (unnormalised) features as the IRL loop
# learned with, a 2,000-state reference subset scored on 20,000 states, k at the knee of the F curve.
DEFAULT_BANDWIDTH = 1.0
DEFAULT_N_REFERENCE = 2000
DEFAULT_MAX_SCORED = 20000
# Up to this many demonstration states the exact KDE costs under a second, so it is used instead of
# the seeded subset (whose draw changed the Acrobot-v1 set for one seed of five, docs/selection.md).
DEFAULT_EXACT_UP_TO = 10000


class SelectionError(InputError):
    """Feature selection cannot run with these inputs; the message names the fix."""


@dataclass(frozen=True)
class CandidateRanking:
    """Everything the ranking was computed from (for benchmarks and diagnostics)."""

    basis: Basis
    normalization: Normalization
    trajectory_features: FloatArray  # (n_traj, n_candidates)
    labels: TrajectoryLabels
    ranking: Ranking


def rank_candidates(
    demos: Demonstrations,
    *,
    basis: str | Basis = "polynomial",
    degree: int = 2,
    include_constant: bool = False,
    normalization: str | Normalization = "none",
    bandwidth: float | str = DEFAULT_BANDWIDTH,
    density_space: str = "states",
    aggregate: str = "mean",
    n_reference: int | None = DEFAULT_N_REFERENCE,
    max_scored_states: int | None = DEFAULT_MAX_SCORED,
    exact_up_to: int | None = DEFAULT_EXACT_UP_TO,
    n_rbf: int = 10,
    rbf_width: float | None = None,
    n_fourier: int = 10,
    fourier_lengthscale: float = 1.0,
    seed: int = 0,
) -> CandidateRanking:
    """Score every candidate feature; see :func:`select_features` for the parameters."""
    if not isinstance(demos, Demonstrations):
        raise SelectionError(f"expected Demonstrations, got {type(demos).__name__}: build one with Demonstrations")
    if len(demos) < MIN_TRAJECTORIES:
        raise SelectionError(
            f"{len(demos)} demonstration trajectories: selection needs at least {MIN_TRAJECTORIES} "
            "(the F-test regresses over trajectories); record more episodes"
        )
    if density_space not in DENSITY_SPACES:
        raise SelectionError(f"density_space '{density_space}' unknown: use one of {', '.join(DENSITY_SPACES)}")
    states = demos.all_states()
    if exact_up_to is not None and len(states) <= exact_up_to:
        n_reference = max_scored_states = None
    norm = normalization if isinstance(normalization, Normalization) else Normalization.fit(states, normalization)
    if norm.state_dim != demos.state_dim:
        raise SelectionError(f"normalization is for {norm.state_dim} entries, states have {demos.state_dim}")
    z = norm.apply(states)
    if isinstance(basis, str):
        candidate_basis = build_basis(
            basis, z, degree=degree, include_constant=include_constant, n_rbf=n_rbf, rbf_width=rbf_width,
            n_fourier=n_fourier, fourier_lengthscale=fourier_lengthscale, seed=seed,
        )
    else:
        candidate_basis = basis
    if candidate_basis.state_dim != demos.state_dim:
        raise SelectionError(f"basis is for states of size {candidate_basis.state_dim}, demos have {demos.state_dim}")
    per_state = candidate_basis.evaluate(z)
    features = aggregate_per_trajectory(per_state, demos.lengths, aggregate)
    points = per_state if density_space == "candidates" else None
    labels = trajectory_labels(
        demos, bandwidth=bandwidth, n_reference=n_reference, max_scored_states=max_scored_states,
        aggregate=aggregate, points=points, seed=seed,
    )
    ranking = f_statistics(features, labels.labels, candidate_basis.names())
    return CandidateRanking(candidate_basis, norm, features, labels, ranking)


def select_features(
    demos: Demonstrations,
    *,
    basis: str | Basis = "polynomial",
    k: int | None = None,
    k_rule: str = "elbow",
    max_k: int | None = None,
    degree: int = 2,
    include_constant: bool = False,
    normalization: str | Normalization = "none",
    bandwidth: float | str | None = DEFAULT_BANDWIDTH,
    density_space: str = "states",
    aggregate: str = "mean",
    n_reference: int | None = DEFAULT_N_REFERENCE,
    max_scored_states: int | None = DEFAULT_MAX_SCORED,
    exact_up_to: int | None = DEFAULT_EXACT_UP_TO,
    n_rbf: int = 10,
    rbf_width: float | None = None,
    n_fourier: int = 10,
    fourier_lengthscale: float = 1.0,
    seed: int = 0,
    env_id: str | None = None,
) -> FeatureSet:
    """The top-k candidate features of ``demos`` by F-statistic against KDE trajectory log-likelihoods.

    basis: "polynomial", "rbf", "fourier" or a "+" mix (``degree``, ``include_constant``, ``n_rbf``,
        ``rbf_width``, ``n_fourier``, ``fourier_lengthscale`` configure the parts), or a ready :class:`Basis`
        on normalised states.
    k: number of features; None chooses it by ``k_rule`` ("elbow": knee of the sorted F-statistics, or
        "cv": one-standard-error rule on cross-validated R² of H; at most ``max_k``).
    normalization: "none" (raw states, the default the IRL loop learned with), "scale" or "zscore",
        fitted on the demonstration states and stored in the FeatureSet.
    bandwidth: KDE bandwidth in standardised units, or "scott"/"silverman" (None: the default 1.0).
    density_space: "states" (standardised states) or "candidates" (standardised candidate features).
    aggregate: "mean" (per-step means of features and log-density) or "sum" (the paper's sums).
    n_reference, max_scored_states: KDE approximation budget; None for the exact KDE.
    exact_up_to: the exact KDE whenever the demonstrations hold at most this many states (None: never).
    seed: seeds the KDE reference subset, random bases and CV folds; same inputs + seed -> same FeatureSet.
    env_id: label stored in the FeatureSet (default: ``demos.env_id``).
    """
    if bandwidth is None:
        bandwidth = DEFAULT_BANDWIDTH
    try:
        result = rank_candidates(
            demos, basis=basis, degree=degree, include_constant=include_constant, normalization=normalization,
            bandwidth=bandwidth, density_space=density_space, aggregate=aggregate, n_reference=n_reference,
            max_scored_states=max_scored_states, exact_up_to=exact_up_to, n_rbf=n_rbf, rbf_width=rbf_width,
            n_fourier=n_fourier, fourier_lengthscale=fourier_lengthscale, seed=seed,
        )
        ranking = result.ranking
        n_candidates = result.basis.n_outputs
        if k is None:
            chosen, evidence = choose_k(ranking, result.trajectory_features, result.labels.labels, rule=k_rule,
                                        max_k=max_k, seed=seed)
            rule = k_rule
        else:
            chosen = check_k(k, ranking, n_candidates)
            evidence = {"rule": "given"}
            rule = f"given:{chosen}"
    except (RankingError, DemonstrationError) as error:
        raise SelectionError(str(error)) from error
    names = result.basis.names()
    metadata = {
        "bandwidth": result.labels.bandwidth,
        "bandwidth_rule": bandwidth if isinstance(bandwidth, str) else "given",
        "density_space": density_space,
        "aggregate": aggregate,
        "n_reference": result.labels.n_reference,
        "n_scored_states": int(result.labels.scored_rows.shape[0]),
        "total_states": demos.total_states,
        "seed": seed,
        "k_evidence": evidence,
        "excluded": {names[i]: reason for i, reason in sorted(ranking.excluded.items())},
    }
    selected = ranking.order[:chosen]
    LOG.info("selected %s (rule %s) from %d candidates", [names[i] for i in selected], rule, n_candidates)
    return FeatureSet(
        result.basis, result.normalization, selected, tuple(ranking.scores.tolist()),
        demos.env_id if env_id is None else env_id,
        demos.state_names, len(demos), rule, metadata,
    )
