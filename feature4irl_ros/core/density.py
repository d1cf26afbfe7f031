"""Gaussian kernel density of demonstration states and per-trajectory labels ``H_i``.

Approximation (documented in ``docs/selection.md``): at most ``max_scored_states`` evenly spaced states
per the episodes' lengths are scored; their density is the full KDE's own-state kernel (weight 1/N, exact)
plus ``(N-1)/N`` times the Gaussian KDE of a seeded random *reference subset* of ``n_reference`` of the
other, unscored states (chunked float32 GEMM and a stable log-sum-exp): an unbiased estimate of the full
KDE at every scored state. A trajectory's label is the mean over its scored states.
``benchmarks/bench_selection.py`` prints the rank correlation of the labels and of the F-ranking
against the exact KDE (all states as references, all states scored).

The kernel is isotropic, ``N(0, bandwidth^2 I)``, on states standardised per entry (zero mean, unit
std over all demonstration states), so one bandwidth fits every task.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.errors import InputError

FloatArray = NDArray[np.float64]
BANDWIDTH_RULES = ("scott", "silverman")
AGGREGATES = ("mean", "sum")
_CHUNK_ELEMENTS = 1_000_000  # kernel-matrix entries per chunk: 4 MB float32 per thread, bounded memory
_WORKERS = min(2, os.cpu_count() or 1)


class DensityError(InputError):
    """Unusable density settings or data; the message names the fix."""


def resolve_bandwidth(bandwidth: float | str, n_samples: int, dim: int) -> float:
    """A bandwidth in standardised units: a positive number, or Scott's / Silverman's rule for ``n_samples``."""
    if isinstance(bandwidth, str):
        if bandwidth == "scott":
            return float(n_samples ** (-1.0 / (dim + 4)))
        if bandwidth == "silverman":
            return float((n_samples * (dim + 2) / 4.0) ** (-1.0 / (dim + 4)))
        raise DensityError(f"bandwidth '{bandwidth}' unknown: give a number > 0 or one of {BANDWIDTH_RULES}")
    value = float(bandwidth)
    if not (math.isfinite(value) and value > 0):
        raise DensityError(f"bandwidth must be finite and > 0, got {bandwidth}")
    return value


def standardize(points: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(z, mean, std)`` with ``z = (points - mean) / std``; constant columns keep std 1."""
    mean = points.mean(axis=0)
    std = points.std(axis=0)
    std = np.where(std > 0, std, 1.0)
    return (points - mean) / std, mean, std


@dataclass(frozen=True)
class GaussianKDE:
    """Isotropic Gaussian KDE ``p(x) = 1/M sum_m N(x; r_m, h^2 I)`` over reference points ``r`` (M, d).

    ``n_points``: None when the references are all the points; else the references are a subset of
    ``n_points`` points drawn from those that are not scored (see :meth:`log_full_density`).
    """

    references: FloatArray
    bandwidth: float
    n_points: int | None = None

    @classmethod
    def fit(cls, points: FloatArray, bandwidth: float, *, n_reference: int | None, seed: int,
            avoid_rows: NDArray[np.int64] | None = None) -> GaussianKDE:
        """References: all ``points``, or ``n_reference`` of them drawn without replacement (seeded).

        ``avoid_rows`` (the states to be scored) are never drawn, so :meth:`log_full_density` can add
        each scored state's own kernel exactly; DensityError when fewer than ``n_reference`` rows remain.
        """
        if n_reference is not None and n_reference < 1:
            raise DensityError(f"n_reference must be >= 1 or None (all states), got {n_reference}")
        if n_reference is None or n_reference >= points.shape[0]:
            return cls(np.ascontiguousarray(points), bandwidth)
        pool = np.arange(points.shape[0])
        if avoid_rows is not None:
            mask = np.ones(points.shape[0], dtype=bool)
            mask[avoid_rows] = False
            pool = np.flatnonzero(mask)
            if pool.shape[0] < n_reference:
                raise DensityError(f"{pool.shape[0]} unscored states for n_reference={n_reference}: score fewer "
                                   "states (max_scored_states) or draw fewer references")
        rng = np.random.default_rng(seed)
        chosen = np.sort(rng.choice(pool, n_reference, replace=False))
        return cls(np.ascontiguousarray(points[chosen]), bandwidth,
                   None if avoid_rows is None else int(points.shape[0]))

    def log_full_density(self, x: FloatArray) -> FloatArray:
        """``(N, d)`` -> ``(N,)`` log of the KDE over all ``n_points`` points at ``x``, rows of those points
        that are not references: ``1/n N(0; 0, h^2 I) + (n-1)/n p_ref(x)``, :meth:`log_density` if the
        references are all the points.

        The full KDE at a demonstration state includes that state's own kernel. For an isolated state
        (a reset transient far from every other state) it is the whole density; a subset without it
        puts log p̂ hundreds of nats lower and one such state then decides its trajectory's label
        (InvertedPendulum-v5, docs/selection.md). The own term is known, so it is added exactly.
        """
        log_p = self.log_density(x)
        if self.n_points is None:
            return log_p
        n, d, h = self.n_points, self.references.shape[1], self.bandwidth
        own = -math.log(n) - 0.5 * d * math.log(2.0 * math.pi * h**2)
        return np.logaddexp(own, log_p + math.log1p(-1.0 / n))

    def log_density(self, x: FloatArray) -> FloatArray:
        """``(N, d)`` -> ``(N,)`` log p(x), in chunks so memory stays ~``_CHUNK_ELEMENTS`` floats.

        log N(x; r, h^2 I) = x'.r' - |r'|^2/2 - |x'|^2/2 + const with x' = x/h, r' = r/h: one float32 GEMM
        with an augmented column gives the first two terms; the row term is added after the log-sum-exp.
        """
        h = self.bandwidth
        refs = self.references / h
        m, d = refs.shape
        left = np.empty((x.shape[0], d + 1), dtype=np.float32)
        left[:, :d] = x / h
        left[:, d] = 1.0
        right = np.empty((d + 1, m), dtype=np.float32)
        right[:d] = refs.T
        right[d] = -0.5 * np.einsum("ij,ij->i", refs, refs)
        row_term = -0.5 * np.einsum("ij,ij->i", x / h, x / h)
        log_norm = -math.log(m) - 0.5 * d * math.log(2.0 * math.pi * h**2)
        out = np.empty(x.shape[0], dtype=np.float64)
        step = max(1, _CHUNK_ELEMENTS // m)

        def chunk(start: int) -> None:
            block = left[start : start + step] @ right
            peak = block.max(axis=1, keepdims=True)
            block -= peak
            np.exp(block, out=block)
            total = block.sum(axis=1, dtype=np.float64)
            out[start : start + step] = np.log(total) + peak[:, 0]

        # numpy releases the GIL in GEMM/exp/sum, so threads scale; chunks are fixed, so results do not
        # depend on the thread count.
        starts = range(0, x.shape[0], step)
        workers = min(_WORKERS, len(starts))
        if workers <= 1:
            for start in starts:
                chunk(start)
        else:
            with ThreadPoolExecutor(max_workers=workers) as pool:
                list(pool.map(chunk, starts))
        return out + row_term + log_norm


def scored_positions(lengths: NDArray[np.int64], max_scored: int | None) -> NDArray[np.int64]:
    """Row indices (into the stacked states) of the states whose density is evaluated.

    All states when ``max_scored`` is None or not exceeded; else ``ceil(T_i / stride)`` evenly spaced
    states per episode (centred in their stride, so a short episode is never represented by its reset
    state alone), ``stride = ceil(total / max_scored)``.
    """
    total = int(lengths.sum())
    if max_scored is None or total <= max_scored:
        return np.arange(total, dtype=np.int64)
    if max_scored < len(lengths):
        raise DensityError(f"max_scored_states={max_scored} is below the {len(lengths)} episodes: raise it")
    stride = math.ceil(total / max_scored)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    rows = []
    for start, length in zip(starts.tolist(), lengths.tolist(), strict=True):
        count = math.ceil(length / stride)
        rows.append(start + ((np.arange(count) + 0.5) * length / count).astype(np.int64))
    return np.concatenate(rows)


def check_aggregate(how: str) -> None:
    """DensityError unless ``how`` is "mean" or "sum"."""
    if how not in AGGREGATES:
        raise DensityError(f"aggregate '{how}' unknown: use 'mean' (length-independent) or 'sum' (the paper)")


def aggregate_per_trajectory(values: FloatArray, lengths: NDArray[np.int64], how: str) -> FloatArray:
    """Per-state ``(sum T_i, ...)`` values -> ``(n_traj, ...)`` per-trajectory sums or per-step means."""
    check_aggregate(how)
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    sums = np.add.reduceat(values, starts, axis=0)
    if how == "sum":
        return sums
    denominator = lengths.astype(np.float64).reshape((-1,) + (1,) * (values.ndim - 1))
    return sums / denominator


@dataclass(frozen=True)
class TrajectoryLabels:
    """``labels`` ``(n_traj,)`` H_i; ``state_log_density`` log p̂ of the ``scored_rows`` states; settings."""

    labels: FloatArray
    state_log_density: FloatArray
    scored_rows: NDArray[np.int64]
    bandwidth: float
    n_reference: int
    aggregate: str


def trajectory_labels(
    demos: Demonstrations,
    *,
    bandwidth: float | str = 1.0,
    n_reference: int | None = 2000,
    max_scored_states: int | None = 20000,
    aggregate: str = "mean",
    points: FloatArray | None = None,
    seed: int = 0,
) -> TrajectoryLabels:
    """H_i = per-step mean (or sum) over t of log p̂(s_t) for every episode.

    ``points``: ``(sum T_i, q)`` space to fit the density in (default: the states); it is standardised
    here. ``bandwidth``: in standardised units, or "scott"/"silverman" from the total state count.
    ``n_reference``/``max_scored_states``: the approximation budget (None = exact, all states); the
    scored states are fewer where needed so that ``n_reference`` unscored states remain to draw from.
    With ``aggregate="sum"`` the label is ``T_i`` times the mean over the scored states.
    """
    raw = demos.states if points is None else np.asarray(points, dtype=np.float64)
    if raw.ndim != 2 or raw.shape[0] != demos.total_states:
        raise DensityError(f"points have shape {raw.shape} for {demos.total_states} demonstration states")
    if not np.all(np.isfinite(raw)):
        raise DensityError("density points contain NaN or inf: repair the demonstrations or candidate features")
    check_aggregate(aggregate)
    z, _, _ = standardize(raw)
    h = resolve_bandwidth(bandwidth, z.shape[0], z.shape[1])
    lengths = demos.lengths
    rows = scored_positions(lengths, max_scored_states)
    total = z.shape[0]
    if n_reference is not None and n_reference < total and total - rows.shape[0] < n_reference:
        # References are drawn from the unscored states; scored_positions may add one state per episode.
        budget = total - n_reference - len(lengths)
        if budget >= len(lengths):
            rows = scored_positions(lengths, budget)
        else:
            n_reference = None  # too few states to leave the references out: use them all
    kde = GaussianKDE.fit(z, h, n_reference=n_reference, seed=seed, avoid_rows=rows)
    log_p = kde.log_full_density(z[rows])
    episode = demos.episode_index()[rows]
    counts = np.bincount(episode, minlength=len(lengths)).astype(np.float64)
    means = np.bincount(episode, weights=log_p, minlength=len(lengths)) / counts
    labels = means if aggregate == "mean" else means * lengths
    return TrajectoryLabels(labels, log_p, rows, h, int(kde.references.shape[0]), aggregate)
