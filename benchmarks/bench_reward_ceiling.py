"""What a fixed reward trains: the true reward beside learned and hand-written ones, the same learner and budget.

Each reward gets a fresh learner (``core.transfer.retrain``: the task table's ``irl`` learner, ``--steps``
env steps, nominal env), evaluated deterministically with the true reward on the 10 held-out test seeds,
and scored ``(return - random) / (expert - random)`` with the grid's references
(``experiments.reference_returns``). Rewards:

- ``true``: the env's own reward (the ceiling of ``feature4irl transfer``);
- ``--cell PATH``: the reward a grid cell learned (its ``reward`` record), retrained with the cell's seed;
- ``--reward LABEL:TERM=W,...``: θ over named features, e.g. ``'quad:s8^2=-1,s9^2=-1,a0^2=-0.1,a1^2=-0.1'``
  (state terms as ``FeatureSet.from_names`` reads them; ``aJ^2`` the squared action entries).

``--skip-true`` leaves the true reward out (its learner ran elsewhere).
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
from pathlib import Path

from bench_selection import emit  # the benchmarks' name=value printer (same folder)

from feature4irl_ros.cli.experiments import reference_returns
from feature4irl_ros.cli.key_values import learner_config_overrides
from feature4irl_ros.core.baselines import state_dim_of
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.core.learners import LearnerConfig
from feature4irl_ros.core.perturbation import Condition
from feature4irl_ros.core.tasks import task_settings
from feature4irl_ros.core.transfer import LearnedReward, retrain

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", required=True)
    parser.add_argument("--steps", type=int, default=300_000, help="env steps per learner")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="seeds of the true and hand rewards")
    parser.add_argument("--cell", type=Path, action="append", default=[], help="a grid cell's JSON")
    parser.add_argument("--reward", action="append", default=[], help="LABEL:TERM=W,... (see above)")
    parser.add_argument("--skip-true", action="store_true",
                        help="train no learner on the true reward (its figure comes from another run)")
    parser.add_argument("--learner", nargs="+", default=[], metavar="KEY=VALUE",
                        help="learner overrides for every reward, e.g. n_envs=8 n_steps=256 gae_lambda=0.95")
    args = parser.parse_args()
    tag = args.env.split("-")[0].lower()
    emit("machine", f"{platform.node()} {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f} at start")
    overrides = learner_config_overrides(args.learner, "--learner")
    config = LearnerConfig.from_task(args.env, **overrides, timesteps_per_epoch=args.steps)
    emit("budget", f"{args.steps} env steps per learner, nominal env, the task table's irl learner"
         + (f" with {' '.join(args.learner)}" if args.learner else ""))
    emit("learner", json.dumps(config.to_dict(), sort_keys=True))
    references = reference_returns(args.env)
    emit(f"{tag}_random_return", round(references["random"], 2))
    emit(f"{tag}_expert_return", round(references["expert"], 2))
    runs: list[tuple[str, int, LearnedReward | None]] = [] if args.skip_true else [
        ("true", seed, None) for seed in args.seeds]
    for text in args.reward:
        label, hand = hand_reward(args.env, text)
        runs += [(label, seed, hand) for seed in args.seeds]
    for path in args.cell:
        cell = json.loads(path.read_text())
        runs.append((f"cell_{cell['method']}", int(cell["seed"]), LearnedReward.from_dict(cell["reward"])))
    scores: dict[str, list[float]] = {}
    for label, seed, reward in runs:
        record = retrain(args.env, config, steps=args.steps, seed=seed, condition=Condition(), reward=reward,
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
