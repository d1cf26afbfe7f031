"""Compute to reach the task threshold: the paper's IRL configuration vs this project's default.

Both runs use the same shipped demonstrations, the same automatically selected features, the same
θ update (α 0.2, decay 0.97), policy-learner hyperparameters and seed. They differ in the loop:

- paper (``--paper-loop published``, default): Algorithm 1 as published — a fresh policy every epoch,
  trained for Table I's timesteps per epoch (1e5 CartPole, 5e5 Acrobot, 8e4 Pendulum), learner
  reward θᵀφ with no constant feature and no bound on θ, raw features, feature expectations as plain
  sums, θ ~ U[-1, 1];
- paper (``--paper-loop fixed``): the same retraining schedule but with this project's loop settings
  (constant feature, reward θᵀφ / max(1, ‖θ‖), the task table's feature discount, scaling and θ
  initialisation), which isolates the effect of warm-starting and the shorter epochs;
- ours: this project's default loop — warm-start (continue one policy), ``--ours-timesteps`` per epoch
  (default: the full grid's), constant feature, bounded reward, and the task table's feature discount,
  feature scaling and θ initialisation.

After every epoch the policy is evaluated with the true reward on the 10 held-out test seeds (only
to decide when the threshold is crossed; IRL never sees the true reward). A run stops at the first
epoch whose test mean ≥ threshold, or at its cap. Env steps count training and rollout steps.
If the paper configuration hits its cap first, ``paper_env_steps`` is a lower bound and
``steps_ratio`` an upper bound (``paper_capped=1``). Prints ``name=value`` lines.

    .venv/bin/python benchmarks/bench_compute.py --env CartPole-v1 --seed 0
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
import tempfile
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import torch

from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.core.baselines import baseline_feature_set
from feature4irl_ros.core.learners import LearnerConfig
from feature4irl_ros.core.maxent import EpochStats, IrlConfig, MaxEntIRL
from feature4irl_ros.core.tasks import task_settings
from feature4irl_ros.locate import shipped_bag


def run_until_threshold(env_id: str, features: Any, demos: Any, *, seed: int, retrain: str, timesteps: int,
                        max_epochs: int, threshold: float, max_wall_s: float,
                        published: bool = False) -> dict[str, Any]:
    """Run MaxEnt IRL until the deterministic test return on the held-out seeds reaches ``threshold``.

    ``published``: Algorithm 1 as in the paper (no constant feature, unbounded θᵀφ on raw features,
    plain sums, θ ~ U[-1, 1]).
    Returns env steps, wall seconds, epochs and the per-epoch test returns."""
    torch.set_num_threads(1)
    loop: dict[str, Any] = ({"add_constant": False, "normalize_reward": False, "feature_gamma": None,
                             "feature_scaling": "none", "theta_init": "uniform"}
                            if published else {})
    stop = threading.Event()
    reached: list[EpochStats] = []

    def on_epoch(stats: EpochStats) -> None:
        print(f"[{retrain}] epoch {stats.epoch}: test return {stats.eval_return_mean:.1f}, "
              f"{stats.env_steps} env steps, {stats.wall_s:.0f} s", file=sys.stderr, flush=True)
        if stats.eval_return_mean >= threshold and not reached:
            reached.append(stats)
            stop.set()

    irl = MaxEntIRL(env_id, features, demos, seed=seed,
                    irl=IrlConfig.from_task(env_id, epochs=max_epochs, eval_episodes=10, max_wall_s=max_wall_s,
                                            **loop),
                    learner=LearnerConfig.from_task(env_id, retrain=retrain, timesteps_per_epoch=timesteps),
                    on_epoch=on_epoch, stop=stop, run_dir=Path(tempfile.mkdtemp(prefix=f"bench-compute-{retrain}-")))
    start = time.perf_counter()
    result = irl.run()
    wall = time.perf_counter() - start
    last = reached[0] if reached else result.history[-1]
    return {"env_steps": last.env_steps, "wall_s": last.wall_s if reached else wall, "epochs": last.epoch,
            "reached": bool(reached), "return": last.eval_return_mean,
            "returns": [h.eval_return_mean for h in result.history]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="CartPole-v1")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--ours-timesteps", type=int, default=None,
                        help="our env steps per epoch (default: the task table's experiments.full value)")
    parser.add_argument("--ours-max-epochs", type=int, default=30)
    parser.add_argument("--paper-max-epochs", type=int, default=25, help="cap of the paper configuration")
    parser.add_argument("--paper-loop", choices=("published", "fixed"), default="published",
                        help="published: Algorithm 1 as in the paper; fixed: with this project's loop fixes")
    parser.add_argument("--max-wall-s", type=float, default=1200.0, help="wall cap of our run")
    parser.add_argument("--parallel", action="store_true", help="run both configurations at once (2 processes)")
    parser.add_argument("--paper-max-wall-s", type=float, default=7200.0, help="wall cap of the paper run")
    args = parser.parse_args()
    torch.set_num_threads(1)
    settings = task_settings(args.env)
    threshold = float(settings["threshold"])
    if args.ours_timesteps is None:
        args.ours_timesteps = int(settings["experiments"]["full"]["timesteps_per_epoch"])
    demos = read_demonstrations(shipped_bag(args.env))
    features = baseline_feature_set("proposed", args.env, demos=demos, seed=args.seed)
    common = {"seed": args.seed, "threshold": threshold}
    ours_kwargs = {**common, "retrain": "warm", "timesteps": args.ours_timesteps, "max_epochs": args.ours_max_epochs,
                   "max_wall_s": args.max_wall_s}
    paper_kwargs = {**common, "retrain": "fresh", "timesteps": int(settings["irl"]["paper_timesteps_per_epoch"]),
                    "max_epochs": args.paper_max_epochs, "max_wall_s": args.paper_max_wall_s,
                    "published": args.paper_loop == "published"}
    if args.parallel:  # two processes, one core each: wall times then include the other run's load
        with ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn")) as pool:
            ours_job = pool.submit(run_until_threshold, args.env, features, demos, **ours_kwargs)
            paper_job = pool.submit(run_until_threshold, args.env, features, demos, **paper_kwargs)
            ours, paper = ours_job.result(), paper_job.result()
    else:
        ours = run_until_threshold(args.env, features, demos, **ours_kwargs)
        paper = run_until_threshold(args.env, features, demos, **paper_kwargs)
    print(f"env={args.env}")
    print(f"seed={args.seed}")
    print(f"threshold={threshold}")
    print(f"features={','.join(features.names)}")
    print(f"paper_loop={args.paper_loop}")
    print(f"paper_timesteps_per_epoch={settings['irl']['paper_timesteps_per_epoch']}")
    print(f"ours_timesteps_per_epoch={args.ours_timesteps}")
    for name, run in (("paper", paper), ("ours", ours)):
        print(f"{name}_env_steps={run['env_steps']}")
        print(f"{name}_wall_s={run['wall_s']:.1f}")
        print(f"{name}_epochs={run['epochs']}")
        print(f"{name}_reached={int(run['reached'])}")
        print(f"{name}_return={run['return']:.1f}")
        print(f"{name}_returns={','.join(f'{r:.1f}' for r in run['returns'])}")
    print(f"paper_capped={int(not paper['reached'])}")
    print(f"steps_ratio={ours['env_steps'] / paper['env_steps']:.4f}")
    print(f"ratio_is_upper_bound={int(not paper['reached'])}")
    print(f"ours_reached_threshold={int(ours['reached'])}")


if __name__ == "__main__":
    main()
