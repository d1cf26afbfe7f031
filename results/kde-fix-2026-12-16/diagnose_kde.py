"""Where the subset KDE departs from the exact one on a shipped bag (docs/selection.md, "The MuJoCo bags").

Usage: PYTHONPATH=<checkout> python diagnose_kde.py <EnvId> [cache.npz]. Computes (or loads) the exact
per-state log-density, then for selection seeds 0, 1, 2 the label / F-ranking Spearman rho of: the
exact density on the scored states only, the reference subset with every state scored, the subset as
selection uses it without the own-state kernel (the code before 2026-12-16) and with it (after).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.core.density import GaussianKDE, scored_positions, standardize
from feature4irl_ros.core.ranking import f_statistics
from feature4irl_ros.core.selection import SelectionConfig, rank_candidates

env = sys.argv[1]
cache = Path(sys.argv[2]) if len(sys.argv) > 2 else Path(f"/tmp/exact-{env}.npz")
demos = read_demonstrations(Path(__file__).resolve().parents[2] / "bags" / env)
z, _, std = standardize(demos.states)
n, d = z.shape
episode, lengths = demos.episode_index(), demos.lengths
if cache.is_file():
    exact = np.load(cache)["lp"]
else:
    start = time.perf_counter()
    exact = GaussianKDE(z, 1.0).log_density(z)
    print(f"exact_kde_s={time.perf_counter() - start:.1f}")
    np.savez(cache, lp=exact)


def per_traj(values: np.ndarray, rows: np.ndarray) -> np.ndarray:
    return np.bincount(episode[rows], weights=values, minlength=len(demos)) / np.bincount(episode[rows],
                                                                                        minlength=len(demos))


H = per_traj(exact, np.arange(n))
X = rank_candidates(demos, SelectionConfig()).trajectory_features
truth = f_statistics(X, H).scores
valid = np.isfinite(truth)
print(f"env={env} states={n} episodes={len(demos)} state_std={np.round(std, 5).tolist()}")
print(f"max_abs_z={np.round(np.abs(z).max(0), 1).tolist()} frac_states_any_abs_z_gt_4={np.mean(np.abs(z).max(1) > 4):.4f}")
print(f"exact_log_density_min={exact.min():.2f} own_kernel_floor={-math.log(n) - 0.5 * d * math.log(2 * math.pi):.2f}")
own = -math.log(n) - 0.5 * d * math.log(2 * math.pi)
rows = scored_positions(lengths, 20000)
for seed in (0, 1, 2):
    kde = GaussianKDE.fit(z, 1.0, n_reference=2000, seed=seed, avoid_rows=rows)
    subset_all = kde.log_density(z)
    variants = {
        "exact_on_scored_only": per_traj(exact[rows], rows),
        "subset_refs_all_scored": per_traj(subset_all, np.arange(n)),
        "subset_without_own_kernel": per_traj(subset_all[rows], rows),
        "subset_with_own_kernel": per_traj(np.logaddexp(own, subset_all[rows] + math.log1p(-1 / n)), rows),
    }
    for name, labels in variants.items():
        scores = f_statistics(X, labels).scores
        print(f"seed={seed} {name}: label_rho={spearmanr(labels, H)[0]:.4f} "
              f"F_rho={spearmanr(scores[valid], truth[valid])[0]:.4f}")
    err = subset_all[rows] - exact[rows]
    fixed = np.logaddexp(own, subset_all[rows] + math.log1p(-1 / n)) - exact[rows]
    print(f"seed={seed} per_state_error without: min={err.min():.1f} q0.001={np.quantile(err, 0.001):.1f}; "
          f"with: std={fixed.std():.3f} max_abs={np.abs(fixed).max():.2f}")
