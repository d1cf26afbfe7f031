"""Evaluation summary and plots of a finished run (pipeline or experiment); no rclpy."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from feature4irl_ros.core.feature_set import FeatureSet


def evaluate_run(*, env_id: str, run_dir: Path, bag: Path, feature_set: FeatureSet, irl_dir: Path) -> dict[str, Any]:
    """Evaluates the newest IRL checkpoint on the true reward; writes PNGs; returns summary fields."""
    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.core.checkpoint import RunDirectory
    from feature4irl_ros.core.evaluation import evaluate_policy, wasserstein_2d
    from feature4irl_ros.core.experts import ExpertPolicy

    demos = read_demonstrations(bag)
    run = RunDirectory(irl_dir)
    history = run.load().state.get("history", [])
    # The policy MaxEntIRL returns by default (final_policy="best_gap"): the epoch whose rollouts
    # matched the expert's feature expectations best. No true reward is used to pick it.
    best_epoch = int(min(history, key=lambda h: h["gap_norm"])["epoch"]) if history else None
    checkpoint = run.load(best_epoch)
    policy = ExpertPolicy.load(checkpoint.policy_path)  # + the obs_rms.json beside it, if the learner wrote one
    result, episodes = evaluate_policy(lambda obs: policy.act(obs, deterministic=True), env_id)
    distance = wasserstein_2d(demos.states, episodes.states)
    summary: dict[str, Any] = {
        "features": [{"name": n, "readable": r, "score": s} for n, r, s in zip(
            feature_set.names, feature_set.readable_names, feature_set.selected_scores, strict=True)],
        "feature_set_id": feature_set.id,
        "expert_return_mean": float(np.mean(demos.true_returns())),
        "expert_return_std": float(np.std(demos.true_returns())),
        "expert_episodes": len(demos),
        "learned_return_mean": result.mean,
        "learned_return_std": result.std,
        "test_seeds": list(result.seeds),
        "wasserstein_2d": distance,
        "epochs_done": len(history),
        "policy_epoch": checkpoint.epoch,
        "epoch_returns": [_epoch_return(h) for h in history],
        "learned_reward": _learned_reward(env_id, history, best_epoch),
    }
    plot_feature_scores(feature_set, run_dir / "feature_scores.png")
    plot_epoch_returns(summary["epoch_returns"], summary["expert_return_mean"], run_dir / "return_per_epoch.png",
                       title=env_id)
    return summary


def _learned_reward(env_id: str, history: list[dict[str, Any]], best_epoch: int | None) -> dict[str, Any] | None:
    """The reward the run hands on (the task table's ``irl.returned_reward``, as the irl node publishes it on
    ``irl/learned_reward``): rule, feature names (with "1"), weights θ and scale c of r = c·θᵀφ."""
    from feature4irl_ros.core.maxent import EpochStats, IrlConfig, returned_reward

    if best_epoch is None:
        return None
    rule = IrlConfig.from_task(env_id).returned_reward
    stats = [EpochStats.from_dict(h) for h in history]
    theta, scale = returned_reward(stats, best_epoch, rule)
    return {"rule": rule, "feature_names": list(stats[-1].feature_names), "weights": list(theta),
            "reward_scale": scale}


def _epoch_return(stats: dict[str, Any]) -> float:
    """Held-out evaluation return of an epoch when it was measured, else its rollouts' true return."""
    for key in ("eval_return_mean", "true_return_mean"):
        value = stats.get(key)
        if value is not None and np.isfinite(value):
            return float(value)
    return float("nan")


def plot_feature_scores(feature_set: FeatureSet, path: Path) -> None:
    """Bar chart of every candidate's F-statistic, selected ones highlighted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scores = np.nan_to_num(np.asarray(feature_set.candidate_scores, dtype=float), nan=0.0)
    selected = set(feature_set.selected_indices)
    fig, ax = plt.subplots(figsize=(max(6, 0.35 * len(scores)), 3.5))
    ax.bar(range(len(scores)), scores, color=["tab:red" if i in selected else "tab:gray" for i in range(len(scores))])
    ax.set_xticks(range(len(scores)), feature_set.candidate_names, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("F-statistic")
    ax.set_title(f"candidate features ({feature_set.env_id}); selected in red")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_epoch_returns(returns: list[float], expert_return: float, path: Path, *, title: str) -> None:
    """True return of the learned policy per IRL epoch, with the expert's return as a line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(range(1, len(returns) + 1), returns, marker="o", label="learned policy (true reward)")
    ax.axhline(expert_return, color="tab:green", linestyle="--", label="expert demonstrations")
    ax.set_xlabel("IRL epoch")
    ax.set_ylabel("mean true return")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def print_summary(summary: dict[str, Any]) -> None:
    """Human-readable end-of-run summary."""
    print(f"\n== {summary['env_id']} (seed {summary['seed']}) ==")
    print("features chosen: " + ", ".join(f"{f.get('readable', f['name'])} (F={f['score']:.1f})"
                                          for f in summary["features"]))
    print("held-out return per epoch (deterministic, true reward; rollout return where not evaluated): "
          + ", ".join(f"{r:.1f}" for r in summary["epoch_returns"]))
    print(f"expert return:  {summary['expert_return_mean']:.1f} ± {summary['expert_return_std']:.1f} "
          f"({summary['expert_episodes']} recorded episodes)")
    print(f"learned return: {summary['learned_return_mean']:.1f} ± {summary['learned_return_std']:.1f} "
          f"(true reward, {len(summary['test_seeds'])} held-out test seeds)")
    print(f"2-D Wasserstein distance expert vs learner: {summary['wasserstein_2d']:.3f}")
    reward = summary.get("learned_reward")
    if reward:
        readable = {f["name"]: f.get("readable", f["name"]) for f in summary["features"]}
        terms = " ".join(f"{w:+.4g}" if n == "1" else f"{w:+.4g}·{readable.get(n, n)}"
                         for n, w in zip(reward["feature_names"], reward["weights"], strict=True))
        print(f"learned reward ({reward['rule']}): r = {reward['reward_scale']:.4g} × ({terms})")
    timings = summary.get("timings", {})
    print("wall time: " + ", ".join(f"{k[:-2]} {v:.0f} s" for k, v in timings.items()))
