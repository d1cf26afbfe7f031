"""Which behaviour a learned reward pays most for, in the discount a fresh learner uses.

A retrained learner maximises the learned reward's discounted return. If a random policy or one that
always takes the same action earns more of it than the expert does, the learner has no pull towards
the expert's behaviour, however long it trains. For each irl cell of a transfer study (the reward
learned on the nominal demonstrations) this prints, per policy, the mean discounted learned return
(γ of the task table's learner) and the mean true return, over the same reset seeds, nominal env.

    .venv/bin/python benchmarks/reward_probe.py --env Acrobot-v1 --seeds 0 1 2 3 4 --epochs

Policies: ``expert`` (the shipped expert, deterministic), ``random`` (uniform actions, seed 0),
``mixed<ε>`` for each ``--mix`` ε (each step a random action with probability ε, else the expert's:
behaviours between the two, e.g. an arm that swings but reaches the goal later or never) and, for a
discrete action space, ``constant<a>`` for every action a (for a Box one, ``centre``: the middle of
the box every step). ``margin_over_best_baseline``: a mixed policy's learned return minus the best of
random and constant; ``--epochs`` also prints it for the reward each IRL epoch trained on.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from bench_selection import emit  # the companion benchmark's name=value printer (same folder)
from numpy.typing import NDArray

from feature4irl_ros.cli.transfer_cells import Cell
from feature4irl_ros.core.demos import Demonstrations
from feature4irl_ros.core.evaluation import collect_episodes, eval_seeds, random_policy
from feature4irl_ros.core.experts import shipped_expert
from feature4irl_ros.core.learners import LearnerConfig
from feature4irl_ros.core.reward_wrapper import learned_reward
from feature4irl_ros.core.tasks import make_condition_env
from feature4irl_ros.core.transfer import LearnedReward

Policy = Callable[[NDArray[np.float64]], NDArray[np.generic]]


def _always(action: NDArray[np.generic] | np.generic) -> Policy:
    """A policy that takes ``action`` in every state of the batch."""
    return lambda obs: np.repeat(np.asarray(action)[None], len(obs), axis=0)


def constant_policies(env_id: str) -> dict[str, Policy]:
    """One policy per discrete action (``constant<a>``), or the Box's centre (``centre``)."""
    env = make_condition_env(env_id)
    space = env.action_space
    env.close()
    if isinstance(space, gym.spaces.Discrete):
        return {f"constant{a}": _always(np.int64(a)) for a in range(int(space.start), int(space.start) + int(space.n))}
    if isinstance(space, gym.spaces.Box):
        return {"centre": _always(((space.low + space.high) / 2).astype(space.dtype))}
    raise SystemExit(f"{env_id} has action space {space}: only Discrete and Box are probed")


def mixed_policy(expert: Policy, random: Policy, epsilon: float, seed: int) -> Policy:
    """Per state of the batch: ``random``'s action with probability ``epsilon``, else ``expert``'s."""
    if not 0.0 <= epsilon <= 1.0:
        raise SystemExit(f"--mix {epsilon}: each ε is a probability, between 0 and 1")
    rng = np.random.default_rng(seed)

    def act(obs: NDArray[np.float64]) -> NDArray[np.generic]:
        chosen, noise = np.asarray(expert(obs)), np.asarray(random(obs))
        pick = rng.random(len(obs)) < epsilon
        return np.where(pick.reshape(-1, *([1] * (chosen.ndim - 1))), noise, chosen)

    return act


def discounted_learned_returns(reward: LearnedReward, demos: Demonstrations, gamma: float) -> NDArray[np.float64]:
    """``(episodes,)`` Σ_t γ^t r(s_{t+1}, a_t), the reward as the learner's env pays it (no normalisation)."""
    features = reward.feature_function()
    returns = []
    for episode in demos:
        actions = episode.actions if reward.action_dim else None
        rewards = learned_reward(features, reward.weights(), episode.states[1:], actions=actions, normalize=False)
        returns.append(float(np.sum(rewards * gamma ** np.arange(len(rewards)))))
    return np.array(returns)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True, help="gymnasium id of a transfer study's task")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], help="irl cells' seeds")
    parser.add_argument("--cells", type=Path, default=Path("results/transfer/cells"),
                        help="the study's cells folder (default: results/transfer/cells)")
    parser.add_argument("--episodes", type=int, default=50,
                        help="episodes per policy, on the held-out test seeds 1000000+i (default 50: with 10 "
                             "the mixed policies' margins moved by up to 4 between draws)")
    parser.add_argument("--epochs", action="store_true",
                        help="also the margins of every IRL epoch's reward, from the run folders beside --cells")
    parser.add_argument("--mix", type=float, nargs="*", default=[0.25, 0.5, 0.75],
                        help="ε of the mixed expert/random policies (default 0.25 0.5 0.75; none: omit them)")
    args = parser.parse_args()

    env_id, tag = args.env, args.env.split("-")[0].lower()
    gamma = LearnerConfig.from_task(env_id).gamma
    expert = shipped_expert(env_id)

    def expert_policy(obs: NDArray[np.float64]) -> NDArray[np.generic]:
        return expert.act(obs, deterministic=True)

    policies: dict[str, Policy] = {"expert": expert_policy, "random": random_policy(env_id, 0)}
    mixed = [f"mixed{epsilon:g}" for epsilon in args.mix]
    for name, epsilon in zip(mixed, args.mix, strict=True):
        # fixed generators: the random policy's seed 0; mixed ε's random actions and coin 1 + round(1000 ε),
        # so an ε draws the same episodes whichever others are asked for
        mix_seed = 1 + round(1000 * epsilon)
        policies[name] = mixed_policy(expert_policy, random_policy(env_id, mix_seed), epsilon, seed=mix_seed)
    policies.update(constant_policies(env_id))
    seeds = eval_seeds(args.episodes)
    rollouts = {name: collect_episodes(policy, env_id, seeds) for name, policy in policies.items()}
    emit(f"{tag}_gamma", gamma)
    for name, demos in rollouts.items():
        emit(f"{tag}_{name}_true_return", round(float(np.mean(demos.true_returns())), 2))
        emit(f"{tag}_{name}_mean_length", round(float(np.mean(demos.lengths)), 1))
    for seed in args.seeds:
        path = args.cells / f"{env_id}-irl-seed{seed}.json"
        if not path.exists():
            raise SystemExit(f"no irl cell {path}: run the transfer study for seed {seed} first, or pass --cells")
        cell = json.loads(path.read_text())
        reward = LearnedReward.from_dict(cell["irl"]["reward"])
        emit(f"{tag}_seed{seed}_weights", " ".join(f"{name}={w:+.4g}" for name, w in
                                                  zip(reward.feature_function().names, reward.weights(), strict=True)))
        learned = learned_returns(reward, rollouts, gamma)
        for name, value in learned.items():
            emit(f"{tag}_seed{seed}_{name}_discounted_learned_return", round(value, 3))
        emit(f"{tag}_seed{seed}_best_policy_under_learned_reward", max(learned, key=lambda n: learned[n]))
        for name, value in margins(learned, mixed).items():
            emit(f"{tag}_seed{seed}_{name}_margin_over_best_baseline", round(value, 3))
        if args.epochs:
            run_dir = irl_run_folder(path, cell)
            per_epoch = epoch_rewards(reward, run_dir)
            if not per_epoch:
                emit(f"{tag}_seed{seed}_epochs", f"none, no IRL run folder {run_dir}: rerun its irl cell")
            for epoch, epoch_reward in per_epoch:
                epoch_learned = learned_returns(epoch_reward, rollouts, gamma)
                for name, value in margins(epoch_learned, mixed).items():
                    emit(f"{tag}_seed{seed}_epoch{epoch}_{name}_margin_over_best_baseline", round(value, 3))


def learned_returns(reward: LearnedReward, rollouts: dict[str, Demonstrations], gamma: float) -> dict[str, float]:
    """Per policy, the mean discounted learned return of its episodes."""
    return {name: float(np.mean(discounted_learned_returns(reward, demos, gamma))) for name, demos in rollouts.items()}


def margins(learned: dict[str, float], mixed: list[str]) -> dict[str, float]:
    """Per mixed policy, its learned return minus the best of the policies without the expert in them.

    Near zero or below, a learner that starts from random actions gets little or no pull towards the expert.
    """
    best_baseline = max(value for name, value in learned.items() if name not in mixed and name != "expert")
    return {name: learned[name] - best_baseline for name in mixed}


def irl_run_folder(cell_path: Path, cell: dict[str, Any]) -> Path:
    """The IRL run folder of a transfer study's irl cell: ``runs/<name>`` beside its ``cells/``, named as the
    study names it (``Cell.irl_spec``)."""
    return cell_path.parent.parent / "runs" / Cell.from_dict(cell["cell"]).irl_spec().name


def epoch_rewards(final: LearnedReward, run_dir: Path) -> list[tuple[int, LearnedReward]]:
    """``(epoch, reward)`` for every epoch of an IRL run folder: the reward that epoch's learner trained on
    (θ before the epoch's update, with its scale), from the history in the latest epoch's ``state.json``;
    ``[]`` where the folder is missing (the study keeps it beside its cells, git does not)."""
    latest = run_dir / "latest"
    if not latest.is_file():
        return []
    history = json.loads((run_dir / latest.read_text().strip() / "state.json").read_text())["history"]
    return [(int(h["epoch"]), replace(final, theta=tuple(h["theta_before"]), scale=float(h["reward_scale"])))
            for h in history]


if __name__ == "__main__":
    main()
