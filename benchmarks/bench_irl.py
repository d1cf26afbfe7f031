"""MaxEnt IRL benchmark: expert demos → feature set → IRL → true-reward test return.

Prints one ``name=value`` line per figure. ``irl_wall_s`` covers the IRL loop only (expert training,
demonstration rollouts and feature selection are timed separately). Example::

    .venv/bin/python benchmarks/bench_irl.py --env CartPole-v1 --seed 0
"""

from __future__ import annotations

import argparse
import json
import threading
import time
from pathlib import Path

import numpy as np
import torch

from feature4irl_ros.core.baselines import BASELINES, baseline_feature_set
from feature4irl_ros.core.evaluation import collect_episodes, evaluate_policy, model_policy, plot_history
from feature4irl_ros.core.experts import cached_expert
from feature4irl_ros.core.learners import RETRAIN_MODES, LearnerConfig
from feature4irl_ros.core.maxent import FEATURE_SCALINGS, STEP_RULES, THETA_INITS, EpochStats, IrlConfig, MaxEntIRL
from feature4irl_ros.core.tasks import task_settings
from feature4irl_ros.locate import shipped_bag


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="CartPole-v1")
    parser.add_argument("--seed", type=int, default=0, help="IRL run seed (θ init, learner, rollouts, selection)")
    parser.add_argument("--features", default="proposed", choices=BASELINES)
    parser.add_argument("--demos", type=int, default=None, help="expert episodes (default: task table)")
    parser.add_argument("--expert-seed", type=int, default=0)
    parser.add_argument("--demos-from", default="shipped", choices=("shipped", "generated"),
                        help="shipped: bags/<env> (recorded through the ROS graph); generated: roll out the "
                             "cached expert in-process")
    parser.add_argument("--bag", type=Path, default=None, help="demonstration bag (default: bags/<env>)")
    parser.add_argument("--epochs", type=int, default=None, help="most IRL epochs (default: task table)")
    parser.add_argument("--timesteps", type=int, default=10_000, help="learner env steps per epoch")
    parser.add_argument("--rollouts", type=int, default=20, help="learner episodes per epoch for μ_a")
    parser.add_argument("--retrain", default="warm", choices=RETRAIN_MODES)
    parser.add_argument("--step-rule", default="raw", choices=STEP_RULES)
    parser.add_argument("--no-constant", action="store_true", help="do not append the constant feature '1'")
    parser.add_argument("--budget-s", type=float, default=300.0, help="no new IRL epoch after this many seconds")
    parser.add_argument("--stop-rel-gap", type=float, default=None, help="stop when ‖gap‖/‖μ_e‖ stays below this")
    parser.add_argument("--final-policy", default="best_gap", choices=("best_gap", "last"))
    parser.add_argument("--learner-kwargs", type=json.loads, default=None,
                        help='JSON merged into the learner\'s SB3 arguments, e.g. \'{"n_steps": 256}\'')
    parser.add_argument("--feature-gamma", type=float, default=None,
                        help="discount of the feature expectations (default: the task table's, else plain sums)")
    parser.add_argument("--feature-scaling", default=None, choices=FEATURE_SCALINGS,
                        help="default: the task table's irl.feature_scaling")
    parser.add_argument("--theta-init", default=None, choices=THETA_INITS,
                        help="default: the task table's irl.theta_init, else uniform")
    parser.add_argument("--plot", type=Path, default=None, help="write return/distance per epoch to this PNG")
    parser.add_argument("--verbose", action="store_true", help="one line per epoch on stderr")
    args = parser.parse_args()
    torch.set_num_threads(1)
    settings = task_settings(args.env)
    n_demos = args.demos or int(settings["irl"].get("num_trajectories", 100))

    start = time.perf_counter()
    shipped = args.bag or shipped_bag(args.env)
    if args.demos_from == "shipped" and shipped.exists():
        from feature4irl_ros.bags.reader import read_demonstrations

        demos = read_demonstrations(shipped)
    else:
        expert = cached_expert(args.env, seed=args.expert_seed)
        demos = collect_episodes(lambda obs: expert.act(obs, deterministic=False), args.env, range(n_demos),
                                 n_parallel=16)
    demo_s = time.perf_counter() - start
    start = time.perf_counter()
    features = baseline_feature_set(args.features, args.env, demos=demos, seed=args.seed)
    select_s = time.perf_counter() - start

    irl_config = IrlConfig.from_task(args.env, num_rollouts=args.rollouts, step_rule=args.step_rule,
                                     add_constant=not args.no_constant, max_wall_s=args.budget_s,
                                     stop_rel_gap=args.stop_rel_gap, final_policy=args.final_policy,
                                     **({"feature_scaling": args.feature_scaling} if args.feature_scaling else {}),
                                     **({"feature_gamma": args.feature_gamma} if args.feature_gamma else {}),
                                     **({"theta_init": args.theta_init} if args.theta_init else {}),
                                     **({"epochs": args.epochs} if args.epochs else {}))
    learner = LearnerConfig.from_task(args.env, timesteps_per_epoch=args.timesteps, retrain=args.retrain,
                                      **({"algo_kwargs": args.learner_kwargs} if args.learner_kwargs else {}))
    threshold = settings.get("threshold")

    def report(stats: EpochStats) -> None:
        if args.verbose:
            print(f"# epoch {stats.epoch}: test {stats.eval_return_mean:.1f} ± {stats.eval_return_std:.1f}, "
                  f"rollouts {stats.true_return_mean:.1f}, gap {stats.gap_norm:.3g}, W {stats.wasserstein:.3f}, "
                  f"wall {stats.wall_s:.0f} s", flush=True)

    irl = MaxEntIRL(args.env, features, demos, seed=args.seed, irl=irl_config, learner=learner, on_epoch=report,
                    stop=threading.Event())
    result = irl.run()
    final, _ = evaluate_policy(model_policy(result.model, deterministic=True), args.env)
    reached = [h.epoch for h in result.history
               if threshold is not None and h.eval_return_mean >= float(threshold)]
    if args.plot:
        plot_history(result.history, str(args.plot), threshold=threshold,
                     expert_return=float(demos.true_returns().mean()),
                     title=f"{args.env} {args.features} seed {args.seed}")
    figures = {
        "env": args.env, "seed": args.seed, "features": args.features,
        "feature_names": ",".join(irl.features.names),
        "k": len(features.names),
        "demos_from": args.demos_from if shipped.exists() else "generated", "demo_episodes": len(demos),
        "expert_return_mean": float(demos.true_returns().mean()),
        "true_return_mean": final.mean, "true_return_std": final.std,
        "irl_wall_s": result.wall_s, "env_steps": result.history[-1].env_steps if result.history else 0,
        "epochs": len(result.history),
        "first_epoch_at_threshold": reached[0] if reached else -1,
        "threshold": threshold,
        "wasserstein_final": result.history[-1].wasserstein if result.history else float("nan"),
        "converged": int(result.converged), "best_epoch": result.best_epoch,
        "theta": ",".join(f"{w:.4g}" for w in result.theta),
        "test_returns": ",".join(f"{r:.1f}" for r in final.returns),
        "demo_wall_s": demo_s, "selection_wall_s": select_s,
        "timesteps_per_epoch": args.timesteps, "retrain": args.retrain,
        "feature_scaling": irl_config.feature_scaling,
        "feature_gamma": irl_config.feature_gamma,
        "theta_init": irl_config.theta_init,
        "learner_algo_kwargs": json.dumps(dict(learner.algo_kwargs), sort_keys=True),
    }
    for name, value in figures.items():
        print(f"{name}={value:.4g}" if isinstance(value, float) and not np.isnan(value) else f"{name}={value}")


if __name__ == "__main__":
    main()
