"""F-statistic ranking of candidate trajectory features against labels H, and automatic choice of k."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from sklearn.feature_selection import f_regression
from threadpoolctl import threadpool_limits

from feature4irl_ros.errors import InputError

FloatArray = NDArray[np.float64]
K_RULES = ("cv", "elbow")
LOG = logging.getLogger(__name__)
MIN_TRAJECTORIES = 3


class RankingError(InputError):
    """Ranking cannot be computed (too few trajectories, constant labels, bad k); the message names the fix."""


@dataclass(frozen=True)
class Ranking:
    """``scores`` ``(n_candidates,)`` F-statistics (NaN where excluded); ``order`` valid candidates, best first."""

    scores: FloatArray
    order: tuple[int, ...]
    excluded: dict[int, str] = field(default_factory=dict)


def f_statistics(features: FloatArray, labels: FloatArray, names: tuple[str, ...] | None = None) -> Ranking:
    """Univariate regression F-test (``sklearn.feature_selection.f_regression``) of every column of
    ``features`` ``(n, c)`` against ``labels`` ``(n,)``: ``F = r^2 / (1 - r^2) * (n - 2)``.

    Columns with zero variance have no F; they are excluded with a logged reason (NaN score), never ranked.
    A perfect correlation gives ``inf`` (or a huge F where r^2 rounds just below 1). Ties keep the
    candidate order, so the ranking is deterministic.
    """
    X = np.asarray(features, dtype=np.float64)
    y = np.asarray(labels, dtype=np.float64)
    if X.ndim != 2 or y.ndim != 1 or X.shape[0] != y.shape[0]:
        raise RankingError(f"features {X.shape} and labels {y.shape} must be (n, c) and (n,)")
    n, c = X.shape
    if n < MIN_TRAJECTORIES:
        raise RankingError(
            f"{n} trajectories: the F-test needs at least {MIN_TRAJECTORIES}; record more demonstration episodes"
        )
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(y))):
        raise RankingError("trajectory features or labels contain NaN/inf: check the demonstrations")
    if np.std(y) <= 1e-12 * max(1.0, float(np.abs(y).max())):
        raise RankingError(
            "all trajectories have the same density label H, so no feature can explain it: use more varied "
            "demonstrations or a smaller KDE bandwidth"
        )
    constant = np.std(X, axis=0) <= 1e-12 * np.maximum(1.0, np.abs(X).max(axis=0))
    scores = np.full(c, np.nan)
    excluded: dict[int, str] = {}
    for j in np.flatnonzero(constant).tolist():
        excluded[j] = "zero variance across trajectories (F undefined)"
        LOG.info("excluding %s from the ranking: %s", names[j] if names else f"candidate {j}", excluded[j])
    keep = ~constant
    if np.any(keep):
        # Centred here: f_regression takes column norms from raw moments (sum x^2 - n mean^2), which
        # loses digits when a feature's mean is large against its spread (2e-12 relative on CartPole).
        Xc = X[:, keep] - X[:, keep].mean(axis=0)
        f_values, _ = f_regression(Xc, y - y.mean(), force_finite=False)
        # r^2 rounded above 1 (a perfect fit) gives a negative F: it is inf.
        scores[keep] = np.where(f_values < 0.0, np.inf, f_values)
    valid = np.flatnonzero(keep)
    # Stable sort on -score: equal scores keep candidate order.
    order = tuple(int(i) for i in valid[np.argsort(-scores[valid], kind="stable")])
    return Ranking(scores, order, excluded)


def drop_redundant(ranking: Ranking, per_state: FloatArray, *, tolerance: float,
                   names: tuple[str, ...] | None = None) -> Ranking:
    """``ranking`` without the candidates that are (nearly) linear functions of the constant and of
    candidates ranked above them that were kept.

    Walks the order best first with an orthonormal basis (Gram-Schmidt) of the constant and the kept
    candidates' values on the states ``per_state`` ``(N, n_candidates)``; a candidate whose residual
    after projection has a norm below ``tolerance`` times its centred norm (R² >= 1 - tolerance²) is
    dropped, e.g. sin²θ after cos²θ (they sum to 1). Its F score stays in ``scores``; the reason goes
    to ``excluded``.
    """
    values = np.asarray(per_state, dtype=np.float64)

    def label(i: int) -> str:
        return names[i] if names else f"candidate {i}"

    # A basis filled in place (re-stacking a list per candidate copies quadratically) and one BLAS
    # thread: these matrix-vector products are small, and threaded ones ran 15x slower on a loaded
    # 2-core machine (docs/selection.md).
    basis = np.empty((len(ranking.order) + 1, values.shape[0]))
    basis[0] = 1.0 / np.sqrt(values.shape[0])
    m = 1
    kept: list[int] = []
    excluded = dict(ranking.excluded)
    with threadpool_limits(limits=1, user_api="blas"):
        for index in ranking.order:
            column = np.ascontiguousarray(values[:, index])
            centred = float(np.linalg.norm(column - column.mean()))
            q = basis[:m]
            residual = column - (q @ column) @ q
            residual -= (q @ residual) @ q  # second pass: round-off
            norm = float(np.linalg.norm(residual))
            if centred > 0 and norm <= tolerance * centred:
                excluded[index] = f"redundant: a linear function of 1, {', '.join(label(i) for i in kept)} " \
                                  f"(residual {norm / centred:.1e} of its spread)"
                LOG.info("excluding %s from the ranking: %s", label(index), excluded[index])
                continue
            kept.append(index)
            basis[m] = residual / norm
            m += 1
    return Ranking(ranking.scores, tuple(kept), excluded)


def cv_r2_curve(features: FloatArray, labels: FloatArray, order: tuple[int, ...], max_k: int, *,
                folds: int = 5, repeats: int = 4, seed: int = 0) -> tuple[FloatArray, FloatArray]:
    """Repeated k-fold CV R² of least squares ``H ~ 1 + top-k features`` for k = 1..max_k.

    Returns ``(mean, standard_error)``, each ``(max_k,)``, over the ``folds * repeats`` held-out folds
    (the same seeded folds for every k).
    """
    n = features.shape[0]
    folds = max(2, min(folds, n))
    y = np.asarray(labels, dtype=np.float64)
    rng = np.random.default_rng(seed)
    assignments = []
    for _ in range(repeats):
        assignment = np.empty(n, dtype=np.int64)
        assignment[rng.permutation(n)] = np.arange(n) % folds
        assignments.append(assignment)
    scores = np.empty((max_k, folds * repeats))
    for k in range(1, max_k + 1):
        X = features[:, list(order[:k])]
        column = 0
        for assignment in assignments:
            for f in range(folds):
                train, test = assignment != f, assignment == f
                mu, sd = X[train].mean(0), X[train].std(0)
                sd = np.where(sd > 0, sd, 1.0)
                design = np.column_stack([np.ones(int(train.sum())), (X[train] - mu) / sd])
                coef, *_ = np.linalg.lstsq(design, y[train], rcond=None)
                prediction = np.column_stack([np.ones(int(test.sum())), (X[test] - mu) / sd]) @ coef
                total = float(np.sum((y[test] - y[train].mean()) ** 2))
                residual = float(np.sum((y[test] - prediction) ** 2))
                scores[k - 1, column] = 1.0 - residual / total if total > 0 else 0.0
                column += 1
    return scores.mean(axis=1), scores.std(axis=1, ddof=1) / np.sqrt(scores.shape[1])


def choose_k(ranking: Ranking, features: FloatArray, labels: FloatArray, *, rule: str = "elbow",
             max_k: int | None = None, seed: int = 0) -> tuple[int, dict[str, object]]:
    """Automatic k and the evidence for it.

    ``cv`` (one-standard-error rule): with features added in rank order, the smallest k whose repeated
    5-fold CV R² of H is within one standard error of the best k in 1..max_k. ``elbow``: the knee of
    the sorted F-statistics (:func:`_kneedle`). ``max_k`` defaults to
    min(10, valid candidates, n_traj // 10 (at least 1)) so the regression has >= 10 trajectories per feature.
    """
    if rule not in K_RULES:
        raise RankingError(f"k rule '{rule}' unknown: use one of {', '.join(K_RULES)} or give k")
    valid = len(ranking.order)
    if valid == 0:
        raise RankingError("every candidate has zero variance across trajectories: nothing to select")
    limit = min(10, valid, max(1, features.shape[0] // 10)) if max_k is None else min(int(max_k), valid)
    if limit < 1:
        raise RankingError(f"max_k must be >= 1, got {max_k}")
    if rule == "elbow":
        return _kneedle(ranking, limit)
    mean, se = cv_r2_curve(features, labels, ranking.order, limit, seed=seed)
    best = int(np.argmax(mean))
    k = int(np.flatnonzero(mean >= mean[best] - se[best])[0]) + 1
    return k, {"rule": "cv", "max_k": limit, "cv_r2": [float(v) for v in mean], "cv_r2_se": [float(v) for v in se]}


def _kneedle(ranking: Ranking, limit: int) -> tuple[int, dict[str, object]]:
    """Knee of the sorted F curve: the rank farthest below the chord from the best to the worst score.

    Scores are scaled to [0, 1] and ranks to [0, 1] over all valid candidates (Satopää et al. 2011,
    "Kneedle"). The knee is the first score of the flat tail, so k = the number of candidates ranked
    above it (at least 1). Infinite scores count as the largest finite one.
    """
    scores = ranking.scores[list(ranking.order)]
    finite = scores[np.isfinite(scores)]
    scores = np.where(np.isinf(scores), finite.max() if finite.size else 1.0, scores)
    n = scores.shape[0]
    if n <= 2 or scores[0] == scores[-1]:
        return min(limit, n), {"rule": "elbow", "max_k": limit, "distance": []}
    x = np.arange(n) / (n - 1)
    y = (scores - scores[-1]) / (scores[0] - scores[-1])
    distance = (1.0 - x) - y
    k = min(limit, max(1, int(np.argmax(distance[: limit + 1]))))
    return k, {"rule": "elbow", "max_k": limit, "distance": [float(v) for v in distance[: limit + 1]]}


def check_k(k: int, ranking: Ranking, n_candidates: int) -> int:
    """A given k (a positive integer, :class:`~feature4irl_ros.core.selection.SelectionConfig` checks it),
    validated against the candidates that can be ranked."""
    if k > n_candidates:
        raise RankingError(f"k={k} is larger than the {n_candidates} candidates: lower k or raise the degree")
    if k > len(ranking.order):
        raise RankingError(
            f"k={k} but only {len(ranking.order)} of {n_candidates} candidates vary across trajectories "
            f"(excluded: {len(ranking.excluded)}): lower k"
        )
    return int(k)

