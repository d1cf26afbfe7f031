"""BC, GAIL and AIRL from imitation 1.0.1 on demonstrations exported from this project's bags.

Runs in the peer venv (``bash tools/setup_peers.sh``), never in the main one:

    .venv/bin/feature4irl bag export bags/CartPole-v1 --out build/peers/CartPole-v1.npz
    .venv-peers/bin/python benchmarks/peers/run_peers.py --demos build/peers/CartPole-v1.npz --method gail --seed 0

Transfer (the contract ``feature4irl transfer`` calls; see docs/peers.md)::

    .venv-peers/bin/python benchmarks/peers/run_peers.py --demos F.npz --method bc|gail|airl --seed S \\
        --conditions C.json --retrain-steps B --out R.json [--steps N --eval-every N --threshold T]

``C.json``: ``{"env_id": ID, "conditions": [{"name": "m=1.3", "perturb": {"m": 1.3}, "reset_noise": 1.0}, ...]}``
(the project's :class:`feature4irl_ros.core.perturbation.Condition`; the envs are the project's
``make_perturbed_env``, imported from this checkout). Every method trains once on the nominal env and
demonstrations. BC and GAIL: the trained policy is evaluated as-is in each condition. AIRL: in each
condition a fresh learner (the project's IRL learner for the task, ``LearnerConfig.from_task``) is
trained ``--retrain-steps`` env steps in the perturbed env on AIRL's learned reward — the state-only
base ``g(s)`` of its shaped reward net (``AIRL.reward_test``, i.e. ``reward_net.base``: the part AIRL
claims transfers; the shaping potential is dropped) — and evaluated on the true reward there.

Prints ``name=value`` lines; ``--out`` also writes them as JSON (``train``, ``conditions``, ``versions``).
Evaluation: true returns of deterministic actions on the 10 held-out reset seeds ``1_000_000 + i`` that
the project's own evaluation uses. BC trains on the demonstrations only (0 env steps). GAIL and AIRL
train a PPO generator and are evaluated every ``--eval-every`` env steps until the return reaches
``--threshold`` (default: the task table's; ``inf`` trains the whole budget) or ``--steps`` run out;
``env_steps_to_threshold`` counts the generator's env steps (null: not reached).

``--peer-env ID`` builds that gymnasium id instead of the demonstrations' (whose task-table entry still
gives the threshold and AIRL's retrain learner): Hopper-v5's demonstrations run on this venv's Hopper-v4,
the same model file and observations, step for step; v4 also pays the healthy reward on the terminal
step (Gymnasium PR #572), so an episode's return there is at most 1 above v5's.

Settings (stated, zoo-like, the same on every task): PPO with batch 64, lr 4e-4, gamma 0.95, 5 epochs,
256 steps × 8 envs per round; imitation's ``BasicRewardNet`` (GAIL) / ``BasicShapedRewardNet`` with a
state-only base and the generator's discount (AIRL), both with ``RunningNorm``; demo batch 1024; 8
discriminator updates per round; BC: imitation's defaults, 10 epochs. One ``--seed`` seeds torch, numpy,
the generator, the envs and the retraining learners. Bad inputs exit with code 2 and one line.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import imitation
import numpy as np
import stable_baselines3
import torch
from imitation.algorithms import bc
from imitation.algorithms.adversarial.airl import AIRL
from imitation.algorithms.adversarial.common import AdversarialTrainer
from imitation.algorithms.adversarial.gail import GAIL
from imitation.data.types import Trajectory
from imitation.data.wrappers import RolloutInfoWrapper
from imitation.rewards.reward_nets import BasicRewardNet, BasicShapedRewardNet
from imitation.rewards.reward_wrapper import RewardVecEnvWrapper
from imitation.util import logger as imitation_logger
from imitation.util.networks import RunningNorm
from imitation.util.util import make_vec_env
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:  # the project's perturbed envs and learner, from this checkout
    sys.path.insert(0, str(REPO))

from feature4irl_ros.core.learners import LearnerConfig, build_learner  # noqa: E402
from feature4irl_ros.core.perturbation import Condition  # noqa: E402
from feature4irl_ros.core.tasks import make_perturbed_env, task_settings  # noqa: E402
from feature4irl_ros.errors import InputError  # noqa: E402

EVAL_SEED_BASE = 1_000_000  # feature4irl_ros.core.evaluation.EVAL_SEED_BASE
TEST_EPISODES = 10
FORMAT = "feature4irl-imitation-v1"  # feature4irl_ros.bags.export.FORMAT
PROGRESS_S = 30.0
GEN_GAMMA = 0.95
GEN_N_STEPS, GEN_N_ENVS = 256, 8  # one round of imitation's trainers: 2048 env steps


def load_trajectories(path: Path) -> tuple[str, list[Trajectory]]:
    """The env id and the episodes of a file written by ``feature4irl bag export --format imitation``."""
    fix = f"export it with `feature4irl bag export --format imitation --out {path} BAG`"
    if not Path(path).is_file():
        raise InputError(f"demonstrations file {path} does not exist: {fix}")
    try:
        data = np.load(path)
        fmt, env_id = str(data["format"]), str(data["env_id"])
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, TypeError) as error:
        raise InputError(f"{path} is not a feature4irl imitation export ({type(error).__name__}): {fix}") from None
    if fmt != FORMAT:
        raise InputError(f"{path}: format {fmt}, expected {FORMAT}: re-{fix}")
    obs_offsets, act_offsets = data["obs_offsets"], data["act_offsets"]
    trajectories = [Trajectory(obs=data["obs"][obs_offsets[i]:obs_offsets[i + 1]].astype(np.float32),
                               acts=data["acts"][act_offsets[i]:act_offsets[i + 1]], infos=None,
                               terminal=bool(data["terminal"][i])) for i in range(len(data["terminal"]))]
    return env_id, trajectories


def check_env_id(env_id: str) -> None:
    """Refuses ids this gymnasium (0.29) does not have, e.g. the MuJoCo v5 tasks, in one line."""
    try:
        gym.spec(env_id)
    except gym.error.Error as error:
        raise InputError(f"{env_id} is not in gymnasium {gym.__version__} of the peer venv ({error}): MuJoCo v5 "
                         "envs need gymnasium >= 1.0, which imitation 1.0.1 does not support; pass --peer-env with "
                         "the v4 id where its dynamics are the same (Hopper-v5: Hopper-v4)") from None


def load_conditions(path: Path, env_id: str, sim_id: str | None = None) -> dict[str, Condition]:
    """``{name: Condition}`` of a conditions file for task ``env_id``, each checked by building its
    perturbed env (of ``sim_id``, default ``env_id``) once."""
    example = json.dumps({"env_id": env_id, "conditions": [Condition().to_dict()]})
    if not Path(path).is_file():
        raise InputError(f"conditions file {path} does not exist: write one like {example}")
    try:
        data = json.loads(Path(path).read_text())
        entries = data["conditions"]
        if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
            raise TypeError("conditions is not a list of objects")
        conditions = {str(e.get("name") or Condition.from_dict(e).name): Condition.from_dict(e) for e in entries}
    except (ValueError, KeyError, TypeError, AttributeError) as error:
        raise InputError(f"{path} is not a conditions file ({type(error).__name__}: {error}): write it like "
                         f"{example}") from None
    if data.get("env_id", env_id) != env_id:
        raise InputError(f"{path} is for {data['env_id']} but the demonstrations are {env_id}: "
                         "use the conditions file of the demonstrations' task")
    if len(conditions) != len(entries) or not conditions:
        raise InputError(f"{path}: condition names must be unique and there must be at least one")
    for name, condition in conditions.items():
        try:
            make_perturbed_env(sim_id or env_id, condition.settings, condition.reset_noise).close()
        except InputError as error:
            raise InputError(f"{path}, condition '{name}': {error}") from None
    return conditions


def evaluate(policy: Any, env_id: str, condition: Condition | None = None) -> list[float]:
    """True returns of deterministic actions on the held-out seeds, in ``condition``'s env (None: nominal)."""
    condition = condition or Condition()
    env = make_perturbed_env(env_id, condition.settings, condition.reset_noise)
    returns = []
    for i in range(TEST_EPISODES):
        obs, _ = env.reset(seed=EVAL_SEED_BASE + i)
        total, done = 0.0, False
        while not done:
            action, _ = policy.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            done = terminated or truncated
        returns.append(total)
    env.close()
    return returns


class _Progress:
    """Prints a progress line when ``PROGRESS_S`` passed since the last one."""

    def __init__(self, what: str) -> None:
        self.what, self.last = what, time.perf_counter()

    def tick(self, detail: Callable[[], str]) -> None:
        if time.perf_counter() - self.last >= PROGRESS_S:
            self.last = time.perf_counter()
            print(f"progress {self.what} {detail()}", flush=True)


class _ProgressCallback(BaseCallback):
    def __init__(self, progress: _Progress) -> None:
        super().__init__()
        self.progress = progress

    def _on_step(self) -> bool:
        self.progress.tick(lambda: f"env_steps={self.num_timesteps}")
        return True


def _quiet_logger() -> imitation_logger.HierarchicalLogger:
    """imitation's logger without its stdout tables: they would drown the ``name=value`` lines."""
    return imitation_logger.configure(format_strs=[])


def run_bc(env_id: str, trajectories: list[Trajectory], rng: np.random.Generator) -> tuple[Any, dict[str, Any]]:
    env = gym.make(env_id)
    trainer = bc.BC(observation_space=env.observation_space, action_space=env.action_space,
                    demonstrations=trajectories, rng=rng, device="cpu", custom_logger=_quiet_logger())
    epochs = iter(range(1, 11))
    progress = _Progress("bc")
    trainer.train(n_epochs=10, progress_bar=False, on_epoch_end=lambda: progress.tick(lambda: f"epoch={next(epochs)}"))
    returns = evaluate(trainer.policy, env_id)
    return trainer.policy, {"env_steps": 0, "returns": returns, "curve": [(0, float(np.mean(returns)))]}


def run_adversarial(method: str, env_id: str, trajectories: list[Trajectory], seed: int, rng: np.random.Generator,
                    *, steps: int, eval_every: int, threshold: float) -> tuple[AdversarialTrainer, dict[str, Any]]:
    venv = make_vec_env(env_id, rng=rng, n_envs=GEN_N_ENVS, post_wrappers=[lambda env, _: RolloutInfoWrapper(env)])
    learner = PPO("MlpPolicy", venv, batch_size=64, learning_rate=4e-4, gamma=GEN_GAMMA, n_epochs=5,
                  n_steps=GEN_N_STEPS, seed=seed, device="cpu", verbose=0)
    reward_net: BasicRewardNet | BasicShapedRewardNet
    if method == "gail":
        reward_net = BasicRewardNet(venv.observation_space, venv.action_space, normalize_input_layer=RunningNorm)
    else:  # state-only g(s): the reward AIRL's disentanglement (and transfer) argument is about
        reward_net = BasicShapedRewardNet(venv.observation_space, venv.action_space, use_action=False,
                                          discount_factor=GEN_GAMMA, normalize_input_layer=RunningNorm)
    trainer_class = GAIL if method == "gail" else AIRL
    trainer = trainer_class(demonstrations=trajectories, demo_batch_size=1024, gen_replay_buffer_capacity=512,
                            n_disc_updates_per_round=8, venv=venv, gen_algo=learner, reward_net=reward_net,
                            allow_variable_horizon=True, init_tensorboard=False, custom_logger=_quiet_logger())
    curve: list[tuple[int, float]] = []
    reached, returns = None, []
    progress = _Progress(method)
    round_steps = learner.n_steps * venv.num_envs  # imitation trains whole rounds only
    while steps - learner.num_timesteps >= round_steps:
        trainer.train(max(round_steps, min(eval_every, steps - learner.num_timesteps)),
                      callback=lambda _: progress.tick(lambda: f"env_steps={learner.num_timesteps}"))
        returns = evaluate(learner, env_id)
        curve.append((int(learner.num_timesteps), float(np.mean(returns))))
        print(f"progress env_steps={learner.num_timesteps} return={curve[-1][1]:.1f}", flush=True)
        progress.last = time.perf_counter()
        if curve[-1][1] >= threshold:
            reached = int(learner.num_timesteps)
            break
    return trainer, {"env_steps": int(learner.num_timesteps), "env_steps_to_threshold": reached,
                     "returns": returns, "curve": curve}


def retrain_on_airl_reward(trainer: AdversarialTrainer, env_id: str, sim_id: str, condition: Condition, *,
                           steps: int, seed: int, name: str) -> tuple[Any, LearnerConfig]:
    """A fresh project learner (task ``env_id``'s) trained ``steps`` env steps in ``condition``'s env
    (of gymnasium id ``sim_id``) on AIRL's ``reward_test``."""
    config = LearnerConfig.from_task(env_id)
    venv = DummyVecEnv([lambda: make_perturbed_env(sim_id, condition.settings, condition.reset_noise)
                        for _ in range(config.n_envs)])
    venv.seed(seed)
    # unnormalised, as AIRL's own generator sees reward_train during training
    reward_venv = RewardVecEnvWrapper(venv, reward_fn=trainer.reward_test.predict_processed)
    model = build_learner(config, reward_venv, seed=seed)
    model.learn(total_timesteps=steps, callback=_ProgressCallback(_Progress(f"retrain[{name}]")), progress_bar=False)
    return model, config


def versions() -> dict[str, str]:
    return {"imitation": imitation.__version__, "gymnasium": gym.__version__,
            "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__,
            "numpy": np.__version__, "python": platform.python_version()}


def run(args: argparse.Namespace) -> dict[str, Any]:
    """Train once on the nominal demonstrations, then evaluate (or retrain, AIRL) in every condition."""
    env_id, trajectories = load_trajectories(args.demos)
    sim_id = args.peer_env or env_id
    check_env_id(sim_id)
    conditions = load_conditions(args.conditions, env_id, sim_id) if args.conditions is not None else {}
    if conditions and args.method == "airl" and (args.retrain_steps is None or args.retrain_steps < 1):
        raise InputError("--method airl with --conditions retrains a learner in each condition: "
                         "give its budget with --retrain-steps B (env steps, the same B as ours)")
    if args.method != "bc" and args.steps < GEN_N_STEPS * GEN_N_ENVS:
        raise InputError(f"--steps {args.steps}: GAIL/AIRL train whole rounds of {GEN_N_STEPS * GEN_N_ENVS} env steps; "
                         "give at least one")
    table_threshold = task_settings(env_id).get("threshold")
    threshold = args.threshold if args.threshold is not None else table_threshold
    if threshold is None:
        raise InputError(f"{env_id} has no threshold in the task table: pass --threshold T")
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)
    start = time.perf_counter()
    if args.method == "bc":
        policy, train = run_bc(sim_id, trajectories, rng)
        train["env_steps_to_threshold"] = 0 if np.mean(train["returns"]) >= threshold else None
    else:
        trainer, train = run_adversarial(args.method, sim_id, trajectories, args.seed, rng, steps=args.steps,
                                         eval_every=args.eval_every, threshold=threshold)
        policy = trainer.gen_algo
    train["wall_s"] = round(time.perf_counter() - start, 1)
    results: dict[str, dict[str, Any]] = {}
    learner_config = None
    for name, condition in conditions.items():
        t0 = time.perf_counter()
        retrain_steps = 0
        if args.method == "airl":
            policy, learner_config = retrain_on_airl_reward(trainer, env_id, sim_id, condition,
                                                            steps=args.retrain_steps, seed=args.seed, name=name)
            retrain_steps = int(policy.num_timesteps)
        returns = evaluate(policy, sim_id, condition)
        results[name] = {"return_mean": float(np.mean(returns)), "return_std": float(np.std(returns)),
                         "returns": returns, "test_seeds": [EVAL_SEED_BASE + i for i in range(TEST_EPISODES)],
                         "retrain_steps": retrain_steps, "wall_s": round(time.perf_counter() - t0, 1),
                         "perturb": dict(condition.settings), "reset_noise": condition.reset_noise}
        print(f"progress condition={name} return={results[name]['return_mean']:.1f}", flush=True)
    settings = {"threshold": threshold if math.isfinite(threshold) else None, "steps": args.steps,
                "eval_every": args.eval_every, "retrain_steps": args.retrain_steps,
                "generator": {"algo": "ppo", "gamma": GEN_GAMMA, "n_envs": GEN_N_ENVS, "n_steps": GEN_N_STEPS},
                "retrain_learner": learner_config.to_dict() if learner_config is not None else None}
    return {"env_id": env_id, "sim_env_id": sim_id, "method": args.method, "seed": args.seed,
            "demos": len(trajectories),
            "train": {key: train[key] for key in ("env_steps", "env_steps_to_threshold", "wall_s", "curve")}
            | {"return_mean": float(np.mean(train["returns"])), "return_std": float(np.std(train["returns"]))},
            "conditions": results, "settings": settings, "versions": versions(),
            "wall_s": round(time.perf_counter() - start, 1)}


def print_figures(result: Mapping[str, Any]) -> None:
    train = result["train"]
    lines = {"env_id": result["env_id"], "method": result["method"], "seed": result["seed"],
             "demos": result["demos"], "threshold": result["settings"]["threshold"],
             "return_mean": train["return_mean"], "return_std": train["return_std"], "env_steps": train["env_steps"],
             "env_steps_to_threshold": train["env_steps_to_threshold"], "train_wall_s": train["wall_s"]}
    for name, cell in result["conditions"].items():
        lines.update({f"condition[{name}]_return_mean": round(cell["return_mean"], 2),
                      f"condition[{name}]_return_std": round(cell["return_std"], 2)})
    lines["wall_s"] = result["wall_s"]
    for key, value in lines.items():
        print(f"{key}={value}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--demos", type=Path, required=True,
                        help="file from `feature4irl bag export --format imitation`")
    parser.add_argument("--method", choices=["bc", "gail", "airl"], required=True)
    parser.add_argument("--seed", type=int, default=0, help="seeds torch, numpy, generator, envs and retraining")
    parser.add_argument("--steps", type=int, default=200_000, help="GAIL/AIRL: env-step budget of the generator")
    parser.add_argument("--eval-every", type=int, default=8192, help="GAIL/AIRL: env steps between evaluations")
    parser.add_argument("--threshold", type=float, default=None,
                        help="stop GAIL/AIRL training at this held-out return (default: the task table's; inf: never)")
    parser.add_argument("--conditions", type=Path, default=None, help="JSON of test conditions (see above)")
    parser.add_argument("--retrain-steps", type=int, default=None,
                        help="AIRL: env steps of the fresh learner retrained in each condition")
    parser.add_argument("--peer-env", default=None, metavar="ID",
                        help="the gymnasium id to build for the demonstrations' task (default: theirs; see above)")
    parser.add_argument("--out", type=Path, default=None, help="write the results as JSON here")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.eval_every < 1 or (args.threshold is not None and math.isnan(args.threshold)):
        print("error: --steps and --eval-every must be >= 1 and --threshold a number", file=sys.stderr)
        return 2
    try:
        result = run(args)
    except InputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print_figures(result)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2) + "\n")
        print(f"out={args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
