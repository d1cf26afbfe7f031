"""Regenerate ``tests/data/fixture_bag``: three short CartPole-v1 episodes (random policy, seed 0).

Run from the repository root: ``.venv/bin/python tests/data/make_fixture_bag.py``. The bag is made
by this project's writer, so it also pins the on-disk format the reader must keep accepting.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np

from feature4irl_ros.bags.writer import write_demonstrations
from feature4irl_ros.core.demos import Demonstrations, Episode

OUT = Path(__file__).resolve().parent / "fixture_bag"
SEED = 0
N_EPISODES = 3
STEP_NS = 50_000_000  # 20 Hz: the three episodes span about 3 s of recorded time


def rollouts() -> Demonstrations:
    env = gym.make("CartPole-v1")
    env.action_space.seed(SEED)
    episodes = []
    for i in range(N_EPISODES):
        obs, _ = env.reset(seed=SEED + i)
        states, actions, rewards = [obs], [], []
        while True:
            action = int(env.action_space.sample())
            obs, reward, terminated, truncated, _ = env.step(action)
            states.append(obs)
            actions.append([float(action)])
            rewards.append(float(reward))
            if terminated or truncated:
                break
        episodes.append(Episode(states=np.array(states, dtype=np.float64), actions=np.array(actions),
                                rewards=np.array(rewards), terminated=bool(terminated), truncated=bool(truncated),
                                metadata={"reset_seed": SEED + i}))
    env.close()
    return Demonstrations(tuple(episodes), ("x", "x_dot", "theta", "theta_dot"), "CartPole-v1")


def main() -> None:
    shutil.rmtree(OUT, ignore_errors=True)
    write_demonstrations(OUT, rollouts(), env_id="CartPole-v1", step_ns=STEP_NS,
                         custom_data={"policy": "random", "seed": str(SEED)})
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
