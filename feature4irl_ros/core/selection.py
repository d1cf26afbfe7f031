"""Automated feature selection (Sec. IV-A/B of the paper): candidates, KDE labels H, F-ranking, top k.

Pipeline: candidate basis on (optionally normalised) states -> per-trajectory features φ̄(τ_i) -> KDE labels
H_i -> F-statistic of every candidate against H -> top k (given, or by :func:`ranking.choose_k`).
Trajectory features and labels are per-step means by default so that variable episode lengths do
not dominate the regression (see ``docs/selection.md``).
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.core.bases import Basis, Normalization, basis_parts, build_basis
from feature4irl_ros.core.demos import DemonstrationError, Demonstrations
from feature4irl_ros.core.density import (
    TrajectoryLabels,
    aggregate_per_trajectory,
    check_aggregate,
    resolve_bandwidth,
    trajectory_labels,
)
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.ranking import (
    K_RULES,
    MIN_TRAJECTORIES,
    Ranking,
    RankingError,
    check_k,
    choose_k,
    drop_redundant,
    f_statistics,
)
from feature4irl_ros.core.tasks import selection_settings
from feature4irl_ros.errors import InputError

FloatArray = NDArray[np.float64]
LOG = logging.getLogger(__name__)
DENSITY_SPACES = ("states", "candidates")


class SelectionError(InputError):
    """Feature selection cannot run with these inputs; the message names the fix."""


def _check_count(name: str, value: int | None) -> None:
    if value is not None and (isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1):
        raise SelectionError(f"{name} must be a positive integer or None, got {value!r}")


@dataclass(frozen=True)
class SelectionConfig:
    """Every setting of one selection, validated on construction (defaults: docs/selection.md).

    basis: "polynomial", "rbf", "fourier" or a "+" mix (``degree``, ``include_constant``, ``n_rbf``,
        ``rbf_width``, ``n_fourier``, ``fourier_lengthscale`` configure the parts), or a ready :class:`Basis`
        on normalised states.
    normalization: "none" (raw states, the default the IRL loop learned with), "scale" or "zscore",
        fitted on the demonstration states and stored in the FeatureSet.
    bandwidth: KDE bandwidth in standardised units, or "scott"/"silverman".
    density_space: "states" (standardised states) or "candidates" (standardised candidate features).
    aggregate: "mean" (per-step means of features and log-density) or "sum" (the paper's sums).
    n_reference, max_scored_states: KDE approximation budget; None for the exact KDE.
    exact_up_to: the exact KDE whenever the demonstrations hold at most this many states (None: never).
    k: number of features; None chooses it by ``k_rule`` ("elbow": knee of the sorted F-statistics, or
        "cv": one-standard-error rule on cross-validated R² of H; at most ``max_k``).
    redundancy_tolerance: a candidate that is a linear function of the constant and the better-ranked
        kept candidates up to this relative residual (on ``redundancy_states`` seeded states) is dropped
        from the ranking (:func:`ranking.drop_redundant`); None keeps every candidate.
    seed: seeds the KDE reference subset, random bases and CV folds; same inputs + seed -> same FeatureSet.
    """

    basis: str | Basis = "polynomial"
    degree: int = 2
    include_constant: bool = False
    normalization: str | Normalization = "none"
    n_rbf: int = 10
    rbf_width: float | None = None
    n_fourier: int = 10
    fourier_lengthscale: float = 1.0
    bandwidth: float | str = 1.0
    density_space: str = "states"
    aggregate: str = "mean"
    n_reference: int | None = 2000
    max_scored_states: int | None = 20000
    exact_up_to: int | None = 12000
    k: int | None = None
    k_rule: str = "elbow"
    max_k: int | None = None
    redundancy_tolerance: float | None = 1e-2
    redundancy_states: int = 5000
    seed: int = 0

    def __post_init__(self) -> None:
        if isinstance(self.basis, str):
            basis_parts(self.basis)
        resolve_bandwidth(self.bandwidth, 2, 1)
        check_aggregate(self.aggregate)
        if self.density_space not in DENSITY_SPACES:
            raise SelectionError(
                f"density_space '{self.density_space}' unknown: use one of {', '.join(DENSITY_SPACES)}"
            )
        if self.k_rule not in K_RULES:
            raise SelectionError(f"k rule '{self.k_rule}' unknown: use one of {', '.join(K_RULES)} or give k")
        for name in ("k", "max_k", "n_reference", "max_scored_states", "exact_up_to", "redundancy_states"):
            _check_count(name, getattr(self, name))
        if self.redundancy_tolerance is not None and not 0.0 < self.redundancy_tolerance < 1.0:
            raise SelectionError(f"redundancy_tolerance must be in (0, 1) or None, got {self.redundancy_tolerance}")

    @classmethod
    def for_task(cls, env_id: str | None, **overrides: Any) -> SelectionConfig:
        """The defaults, then the task table's ``selection`` section for ``env_id``, then ``overrides``."""
        settings = {**selection_settings(env_id), **overrides}
        fields = {field.name for field in dataclasses.fields(cls)}
        unknown = sorted(set(settings) - fields)
        if unknown:
            raise SelectionError(f"unknown selection setting(s) {', '.join(unknown)} for {env_id} (task table "
                                 f"'selection' section or overrides): valid are {', '.join(sorted(fields))}")
        return cls(**settings)


@dataclass(frozen=True)
class CandidateRanking:
    """Everything the ranking was computed from (for benchmarks and diagnostics)."""

    basis: Basis
    normalization: Normalization
    trajectory_features: FloatArray  # (n_traj, n_candidates)
    labels: TrajectoryLabels
    ranking: Ranking


def rank_candidates(demos: Demonstrations, config: SelectionConfig | None = None) -> CandidateRanking:
    """Score every candidate feature of ``demos`` by F-statistic against KDE trajectory log-likelihoods."""
    cfg = config or SelectionConfig()
    if not isinstance(demos, Demonstrations):
        raise SelectionError(f"expected Demonstrations, got {type(demos).__name__}: build one with Demonstrations")
    if len(demos) < MIN_TRAJECTORIES:
        raise SelectionError(
            f"{len(demos)} demonstration trajectories: selection needs at least {MIN_TRAJECTORIES} "
            "(the F-test regresses over trajectories); record more episodes"
        )
    states = demos.states
    n_reference, max_scored = cfg.n_reference, cfg.max_scored_states
    if cfg.exact_up_to is not None and len(states) <= cfg.exact_up_to:
        n_reference = max_scored = None
    norm = cfg.normalization
    norm = norm if isinstance(norm, Normalization) else Normalization.fit(states, norm)
    if norm.state_dim != demos.state_dim:
        raise SelectionError(f"normalization is for {norm.state_dim} entries, states have {demos.state_dim}")
    z = norm.apply(states)
    candidate_basis = cfg.basis if isinstance(cfg.basis, Basis) else build_basis(
        cfg.basis, z, degree=cfg.degree, include_constant=cfg.include_constant, n_rbf=cfg.n_rbf,
        rbf_width=cfg.rbf_width, n_fourier=cfg.n_fourier, fourier_lengthscale=cfg.fourier_lengthscale, seed=cfg.seed,
    )
    if candidate_basis.state_dim != demos.state_dim:
        raise SelectionError(f"basis is for states of size {candidate_basis.state_dim}, demos have {demos.state_dim}")
    per_state = candidate_basis.evaluate(z)
    features = aggregate_per_trajectory(per_state, demos.lengths, cfg.aggregate)
    labels = trajectory_labels(
        demos, bandwidth=cfg.bandwidth, n_reference=n_reference, max_scored_states=max_scored,
        aggregate=cfg.aggregate, points=per_state if cfg.density_space == "candidates" else None, seed=cfg.seed,
    )
    ranking = f_statistics(features, labels.labels, candidate_basis.names())
    if cfg.redundancy_tolerance is not None:
        rows = np.random.default_rng(cfg.seed).permutation(len(per_state))[:cfg.redundancy_states]
        ranking = drop_redundant(ranking, per_state[np.sort(rows)], tolerance=cfg.redundancy_tolerance,
                                 names=candidate_basis.names())
    return CandidateRanking(candidate_basis, norm, features, labels, ranking)


def select_features(demos: Demonstrations, config: SelectionConfig | None = None, *,
                    env_id: str | None = None) -> FeatureSet:
    """The top-k candidate features of ``demos`` (:class:`SelectionConfig` holds the settings).

    ``env_id``: label stored in the FeatureSet (default: ``demos.env_id``).
    """
    cfg = config or SelectionConfig()
    try:
        result = rank_candidates(demos, cfg)
        ranking = result.ranking
        n_candidates = result.basis.n_outputs
        if cfg.k is None:
            chosen, evidence = choose_k(ranking, result.trajectory_features, result.labels.labels, rule=cfg.k_rule,
                                        max_k=cfg.max_k, seed=cfg.seed)
            rule = cfg.k_rule
        else:
            chosen = check_k(cfg.k, ranking, n_candidates)
            evidence = {"rule": "given"}
            rule = f"given:{chosen}"
    except (RankingError, DemonstrationError) as error:
        raise SelectionError(str(error)) from error
    names = result.basis.names()
    metadata = {
        "bandwidth": result.labels.bandwidth,
        "bandwidth_rule": cfg.bandwidth if isinstance(cfg.bandwidth, str) else "given",
        "density_space": cfg.density_space,
        "aggregate": cfg.aggregate,
        "n_reference": result.labels.n_reference,
        "n_scored_states": int(result.labels.scored_rows.shape[0]),
        "total_states": demos.total_states,
        "seed": cfg.seed,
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
