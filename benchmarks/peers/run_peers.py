"""BC, GAIL and AIRL from imitation 1.0.1 on demonstrations exported from this project's bags.

Runs in the peer venv (``bash tools/setup_peers.sh``), never in the main one:

    .venv/bin/feature4irl bag export bags/CartPole-v1 --out build/peers/CartPole-v1.npz
    .venv-peers/bin/python benchmarks/peers/run_peers.py --demos build/peers/CartPole-v1.npz --method gail --seed 0

Prints ``name=value`` lines. Evaluation: the mean true return of deterministic actions on the 10
held-out reset seeds ``1_000_000 + i`` that the project's own evaluation uses. BC trains on the
demonstrations only (0 env steps). GAIL and AIRL train a PPO generator and are evaluated every
``--eval-every`` env steps until the return reaches ``--threshold`` (default: the task table's) or
``--steps`` run out; ``env_steps_to_threshold`` counts the generator's env steps.

Settings (stated, zoo-like, the same on every task): PPO with batch 64, lr 4e-4, gamma 0.95, 5 epochs,
256 steps × 8 envs per round; imitation's ``BasicRewardNet`` (GAIL) / ``BasicShapedRewardNet`` (AIRL) with
``RunningNorm``; demo batch 1024; 8 discriminator updates per round; BC: imitation's defaults, 10 epochs.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from imitation.algorithms import bc
from imitation.algorithms.adversarial.airl import AIRL
from imitation.algorithms.adversarial.gail import GAIL
from imitation.data.types import Trajectory
from imitation.data.wrappers import RolloutInfoWrapper
from imitation.rewards.reward_nets import BasicRewardNet, BasicShapedRewardNet
from imitation.util.networks import RunningNorm
from imitation.util.util import make_vec_env
from stable_baselines3 import PPO

EVAL_SEED_BASE = 1_000_000  # feature4irl_ros.core.experts.EVAL_SEED_BASE
FORMAT = "feature4irl-imitation-v1"  # feature4irl_ros.bags.export.FORMAT
TASKS = Path(__file__).resolve().parents[2] / "feature4irl_ros" / "data" / "tasks.json"


def load_trajectories(path: Path) -> tuple[str, list[Trajectory]]:
    """The env id and the episodes of a file written by ``feature4irl bag export --format imitation``."""
    data = np.load(path)
    if str(data["format"]) != FORMAT:
        raise SystemExit(f"{path}: format {data['format']}, expected {FORMAT}: "
                         "re-export it with feature4irl bag export")
    obs_offsets, act_offsets = data["obs_offsets"], data["act_offsets"]
    trajectories = [Trajectory(obs=data["obs"][obs_offsets[i]:obs_offsets[i + 1]].astype(np.float32),
                               acts=data["acts"][act_offsets[i]:act_offsets[i + 1]], infos=None,
                               terminal=bool(data["terminal"][i])) for i in range(len(data["terminal"]))]
    return str(data["env_id"]), trajectories


def evaluate(policy: Any, env_id: str, episodes: int = 10) -> tuple[float, float]:
    returns = []
    env = gym.make(env_id)
    for i in range(episodes):
        obs, _ = env.reset(seed=EVAL_SEED_BASE + i)
        total, done = 0.0, False
        while not done:
            action, _ = policy.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    return float(np.mean(returns)), float(np.std(returns))


def run_bc(env_id: str, trajectories: list[Trajectory], seed: int, rng: np.random.Generator) -> dict[str, Any]:
    env = gym.make(env_id)
    trainer = bc.BC(observation_space=env.observation_space, action_space=env.action_space,
                    demonstrations=trajectories, rng=rng, device="cpu")
    trainer.train(n_epochs=10, progress_bar=False)
    mean, std = evaluate(trainer.policy, env_id)
    return {"return_mean": mean, "return_std": std, "env_steps": 0}


def run_adversarial(method: str, env_id: str, trajectories: list[Trajectory], seed: int, rng: np.random.Generator,
                    *, steps: int, eval_every: int, threshold: float | None) -> dict[str, Any]:
    venv = make_vec_env(env_id, rng=rng, n_envs=8, post_wrappers=[lambda env, _: RolloutInfoWrapper(env)])
    learner = PPO("MlpPolicy", venv, batch_size=64, learning_rate=4e-4, gamma=0.95, n_epochs=5, n_steps=256,
                  seed=seed, device="cpu", verbose=0)
    net_class = BasicRewardNet if method == "gail" else BasicShapedRewardNet
    reward_net = net_class(venv.observation_space, venv.action_space, normalize_input_layer=RunningNorm)
    trainer_class = GAIL if method == "gail" else AIRL
    trainer = trainer_class(demonstrations=trajectories, demo_batch_size=1024, gen_replay_buffer_capacity=512,
                            n_disc_updates_per_round=8, venv=venv, gen_algo=learner, reward_net=reward_net,
                            allow_variable_horizon=True, init_tensorboard=False)
    curve, reached = [], None
    while learner.num_timesteps < steps:
        trainer.train(eval_every)
        mean, std = evaluate(learner, env_id)
        curve.append((int(learner.num_timesteps), mean))
        print(f"progress env_steps={learner.num_timesteps} return={mean:.1f}", flush=True)
        if threshold is not None and mean >= threshold:
            reached = int(learner.num_timesteps)
            break
    return {"return_mean": curve[-1][1], "return_std": std, "env_steps": int(learner.num_timesteps),
            "env_steps_to_threshold": reached, "curve": curve}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--demos", type=Path, required=True,
                        help="file from `feature4irl bag export --format imitation`")
    parser.add_argument("--method", choices=["bc", "gail", "airl"], required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=200_000, help="GAIL/AIRL: env-step budget of the generator")
    parser.add_argument("--eval-every", type=int, default=8192, help="GAIL/AIRL: env steps between evaluations")
    parser.add_argument("--threshold", type=float, default=None, help="default: the task table's threshold")
    args = parser.parse_args()

    env_id, trajectories = load_trajectories(args.demos)
    threshold = args.threshold if args.threshold is not None else json.loads(TASKS.read_text())[env_id]["threshold"]
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)
    start = time.perf_counter()
    if args.method == "bc":
        result = run_bc(env_id, trajectories, args.seed, rng)
    else:
        result = run_adversarial(args.method, env_id, trajectories, args.seed, rng, steps=args.steps,
                                 eval_every=args.eval_every, threshold=threshold)
    result.pop("curve", None)
    for key, value in {"env_id": env_id, "method": args.method, "seed": args.seed, "demos": len(trajectories),
                       "threshold": threshold, **result, "wall_s": round(time.perf_counter() - start, 1)}.items():
        print(f"{key}={value}")


if __name__ == "__main__":
    main()
