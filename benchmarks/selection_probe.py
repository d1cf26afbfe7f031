"""Why a candidate ranks where it does: its F-statistic, its rank, and how it tracks labels and returns.

For one shipped bag and one candidate feature (``--feature``, in index form), prints the
KDE labels' Spearman correlation with the true returns, the top candidates by F, and the probed
candidate's F, rank and Pearson correlation (per-trajectory mean) with the labels and with the returns.
``--min-return`` repeats it without the episodes below that return; ``--vary`` repeats it under other
selection settings. Default settings are the grid's (``SelectionConfig.for_task``, seed 0).

    .venv/bin/python benchmarks/selection_probe.py --env HalfCheetah-v5 --feature s8 --min-return 1000 --vary
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

import numpy as np
from bench_selection import emit  # the companion benchmark's name=value printer (same folder)
from scipy.stats import pearsonr, spearmanr

from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.selection import SelectionConfig, rank_candidates
from feature4irl_ros.locate import shipped_bag

VARIANTS: tuple[dict[str, Any], ...] = ({"normalization": "zscore"}, {"bandwidth": "scott"},
                                        {"density_space": "candidates"}, {"aggregate": "sum"},
                                        {"aggregate": "mean"})


def probe(demos: Demonstrations, feature: str, config: SelectionConfig, tag: str, top: int) -> None:
    """Prints ``<tag>_*`` figures of ``feature`` in the ranking of ``demos`` under ``config``."""
    ranked = rank_candidates(demos, config)
    names, ranking, labels = ranked.basis.names(), ranked.ranking, ranked.labels.labels
    if feature not in names:
        raise SystemExit(f"candidate '{feature}' unknown: the candidates are {', '.join(names)}")
    returns = demos.true_returns()
    index = names.index(feature)
    column = ranked.trajectory_features[:, index]
    emit(f"{tag}_episodes", len(demos))
    emit(f"{tag}_labels_return_spearman", round(float(spearmanr(labels, returns)[0]), 3))
    emit(f"{tag}_top", ",".join(f"{names[i]}:{ranking.scores[i]:.1f}" for i in ranking.order[:top]))
    emit(f"{tag}_{feature}_f", round(float(ranking.scores[index]), 1))
    emit(f"{tag}_{feature}_rank", ranking.order.index(index) + 1 if index in ranking.order else "excluded")
    emit(f"{tag}_{feature}_pearson_label", round(float(pearsonr(column, labels)[0]), 3))
    emit(f"{tag}_{feature}_pearson_return", round(float(pearsonr(column, returns)[0]), 3))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True, help="a task with a shipped bag, e.g. HalfCheetah-v5")
    parser.add_argument("--feature", required=True, help="candidate name in index form, e.g. s8 or s9^2")
    parser.add_argument("--min-return", type=float, help="also probe without the episodes below this return")
    parser.add_argument("--vary", action="store_true", help="also probe under other selection settings")
    parser.add_argument("--top", type=int, default=5, help="how many top candidates to print")
    args = parser.parse_args()
    demos = read_demonstrations(shipped_bag(args.env))
    emit("bag", shipped_bag(args.env))
    emit("returns_sorted", ",".join(f"{r:.0f}" for r in np.sort(demos.true_returns())))
    config = SelectionConfig.for_task(demos.env_id)
    probe(demos, args.feature, config, "all", args.top)
    if args.min_return is not None:
        kept = tuple(e for e in demos.episodes if e.true_return >= args.min_return)
        probe(Demonstrations(kept, demos.state_names, demos.env_id), args.feature, config,
              f"min_return_{args.min_return:g}", args.top)
    if args.vary:
        for change in VARIANTS:
            if all(getattr(config, key) == value for key, value in change.items()):
                continue  # the task's own setting, already probed as "all"
            tag = "_".join(f"{k}_{v}" for k, v in change.items())
            probe(demos, args.feature, dataclasses.replace(config, **change), tag, args.top)


if __name__ == "__main__":
    main()
