"""What a fixed reward trains: the true reward beside learned and hand-written ones, the same learner and budget.

Each reward gets a fresh learner (``core.transfer.retrain``: the task table's ``irl`` learner, ``--steps``
env steps, nominal env unless ``--perturb``), evaluated deterministically with the true reward on the 10
held-out test seeds, and scored ``(return - random) / (expert - random)`` with the grid's references
(``experiments.reference_returns``). Rewards:

- ``true``: the env's own reward (the ceiling of ``feature4irl transfer``);
- ``--cell PATH``: the reward a grid cell learned (its ``reward`` record; a transfer study's irl cell: its
  ``irl.reward``), retrained with the cell's seed;
- ``--cell-epoch PATH:K``: the reward epoch K of that cell's IRL run trained on, from the run folder the
  transfer study keeps beside its cells (``benchmarks/reward_probe.py --epochs`` reads the same);
  ``PATH:mean``: the mean of the rewards its epochs trained on (each θ times its scale);
- ``--reward LABEL:TERM=W,...``: θ over named features, e.g. ``'quad:s8^2=-1,s9^2=-1,a0^2=-0.1,a1^2=-0.1'``
  (state terms as ``FeatureSet.from_names`` reads them; ``aJ^2`` the squared action entries).

``--skip-true`` leaves the true reward out (its learner ran elsewhere).
``--perturb KEY=VALUE ...`` trains and scores in changed dynamics (as ``feature4irl transfer --perturb``);
the score's random reference is then the random policy's return in that condition (the transfer study's
normalisation), the expert's stays the nominal one.
``--learner KEY=VALUE ...`` overrides the learner for every reward (a LearnerConfig field such as
``n_envs`` or ``policy_learning_rate``, else an SB3 argument such as ``n_steps``).

Prints ``<tag>_<label>_seed<S>_return``, ``_score`` and each reward's score over the true reward's.

    python benchmarks/bench_reward_ceiling.py --env Reacher-v5 --steps 300000 \\
        --cell results/mujoco-2026-12-16/cells/Reacher-v5-proposed-seed0.json \\
        --reward 'quad1:s8^2=-1,s9^2=-1,a0^2=-1,a1^2=-1'
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from bench_selection import emit  # the benchmarks' name=value printer (same folder)
from reward_probe import epoch_rewards, irl_run_folder  # an IRL run folder and its per-epoch rewards

from feature4irl_ros.cli.experiments import reference_returns
from feature4irl_ros.cli.key_values import learner_config_overrides
from feature4irl_ros.core.baselines import state_dim_of
from feature4irl_ros.core.evaluation import collect_episodes, eval_seeds, random_policy
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.learners import LearnerConfig
from feature4irl_ros.core.perturbation import Condition, parse_perturbations
from feature4irl_ros.core.tasks import make_perturbed_env, task_settings
from feature4irl_ros.core.transfer import LearnedReward, retrain
from feature4irl_ros.errors import InputError

ACTION_SQUARE = re.compile(r"a(\d+)\^2")


def hand_reward(env_id: str, text: str) -> tuple[str, LearnedReward]:
    """``LABEL:TERM=W,...`` as a LearnedReward: state terms first, then the action squares in order."""
    label, _, terms = text.partition(":")
    if not label or not terms:
        raise SystemExit(f"--reward {text!r}: write LABEL:TERM=W,... e.g. quad:s8^2=-1,a0^2=-0.1")
    state: dict[str, float] = {}
    actions: dict[int, float] = {}
    for term in terms.split(","):
        name, _, weight = term.partition("=")
        match = ACTION_SQUARE.fullmatch(name.strip())
        if match:
            actions[int(match.group(1))] = float(weight)
        else:
            state[name.strip()] = float(weight)
    if sorted(actions) != list(range(len(actions))):
        raise SystemExit(f"--reward {text!r}: give a0^2 .. aN^2 all or none (got {sorted(actions)})")
    names = task_settings(env_id).get("state_names", [])  # readable names where the task table has them
    features = FeatureSet.from_names(list(state), state_dim=state_dim_of(env_id), env_id=env_id, state_names=names)
    theta = (*state.values(), *(actions[j] for j in sorted(actions)))
    return label, LearnedReward(features, tuple(theta), 1.0, len(actions))


def cell_reward(cell: dict[str, Any]) -> LearnedReward:
    """The reward a grid cell (``reward``) or a transfer study's irl cell (``irl.reward``) learned."""
    return LearnedReward.from_dict(cell["reward"] if "reward" in cell else cell["irl"]["reward"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--steps", type=int, default=300_000, help="env steps per learner")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds of the true and hand rewards")
    parser.add_argument("--cell", type=Path, action="append", default=[], help="a grid cell's JSON")
    parser.add_argument("--reward", action="append", default=[], help="LABEL:TERM=W,... (see above)")
    parser.add_argument("--cell-epoch", action="append", default=[], metavar="PATH:K",
                        help="the reward epoch K of a transfer irl cell's run trained on")
    parser.add_argument("--perturb", nargs="+", default=[], metavar="KEY=VALUE",
                        help="changed dynamics to train and score in (default: the nominal env)")
    parser.add_argument("--skip-true", action="store_true",
                        help="train no learner on the true reward (its figure comes from another run)")
    parser.add_argument("--learner", nargs="+", default=[], metavar="KEY=VALUE",
                        help="learner overrides for every reward, e.g. n_envs=8 n_steps=256 gae_lambda=0.95")
    args = parser.parse_args()
    tag = args.env.split("-")[0].lower()
    emit("machine", f"{platform.node()} {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f} at start")
    overrides = learner_config_overrides(args.learner, "--learner")
    config = LearnerConfig.from_task(args.env, **overrides, timesteps_per_epoch=args.steps)
    try:  # a bad key or value fails here, before any training
        condition = Condition(parse_perturbations(args.perturb))
        make_perturbed_env(args.env, condition.settings, condition.reset_noise).close()
    except InputError as error:
        raise SystemExit(f"--perturb: {error}") from None
    emit("budget", f"{args.steps} env steps per learner, {condition.name} env, the task table's irl learner"
         + (f" with {' '.join(args.learner)}" if args.learner else ""))
    emit("learner", json.dumps(config.to_dict(), sort_keys=True))
    references = reference_returns(args.env)
    if condition.settings:
        randoms = collect_episodes(random_policy(args.env, 0), args.env, eval_seeds(10), condition=condition)
        references = {**references, "random": float(randoms.true_returns().mean())}
    emit(f"{tag}_random_return", round(references["random"], 2))
    emit(f"{tag}_expert_return", round(references["expert"], 2))
    runs: list[tuple[str, int, LearnedReward | None]] = [] if args.skip_true else [
        ("true", seed, None) for seed in args.seeds]
    for text in args.reward:
        label, hand = hand_reward(args.env, text)
        runs += [(label, seed, hand) for seed in args.seeds]
    for path in args.cell:
        cell = json.loads(path.read_text())
        runs.append((f"cell_{cell['method']}", int(cell["seed"]), cell_reward(cell)))
    for text in args.cell_epoch:
        path_text, _, epoch_text = text.rpartition(":")
        if not path_text or not (epoch_text.isdigit() or epoch_text == "mean"):
            raise SystemExit(f"--cell-epoch {text!r}: write PATH:K or PATH:mean, e.g. cells/x-irl-seed2.json:3")
        cell = json.loads(Path(path_text).read_text())
        returned = cell_reward(cell)
        run_dir = irl_run_folder(Path(path_text), cell)
        per_epoch = dict(epoch_rewards(returned, run_dir))
        if not per_epoch or (epoch_text != "mean" and int(epoch_text) not in per_epoch):
            raise SystemExit(f"--cell-epoch {text!r}: {run_dir} holds epochs {sorted(per_epoch) or 'none'}")
        if epoch_text == "mean":
            weights = np.mean([reward.weights() for reward in per_epoch.values()], axis=0)
            chosen = replace(returned, theta=tuple(weights.tolist()), scale=1.0)
        else:
            chosen = per_epoch[int(epoch_text)]
        runs.append((f"cell_{cell['method']}_epoch{epoch_text}", int(cell["seed"]), chosen))
    scores: dict[str, list[float]] = {}
    for label, seed, reward in runs:
        record = retrain(args.env, config, steps=args.steps, seed=seed, condition=condition, reward=reward,
                         progress_label=" ".join([tag, label, f"seed{seed}", *args.learner]), progress_every_s=120.0)
        score = (record["return_mean"] - references["random"]) / (references["expert"] - references["random"])
        emit(f"{tag}_{label}_seed{seed}_return", round(record["return_mean"], 2))
        emit(f"{tag}_{label}_seed{seed}_score", round(score, 3))
        emit(f"{tag}_{label}_seed{seed}_train_s", round(record["train_s"], 1))
        scores.setdefault(label, []).append(score)
    true = sum(scores["true"]) / len(scores["true"]) if "true" in scores else 0.0
    for label, values in scores.items():
        mean = sum(values) / len(values)
        emit(f"{tag}_{label}_score_mean", round(mean, 3))
        if label != "true" and true != 0:
            emit(f"{tag}_{label}_over_true", round(mean / true, 3))
    emit("load_at_end", f"{os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
