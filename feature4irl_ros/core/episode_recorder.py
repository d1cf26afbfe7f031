"""The episodes a learner completes while it trains, kept for the feature expectations.

GAIL fits its discriminator on the generator's own rollout buffer; this wrapper gives the MaxEnt loop
the same: the learner's training episodes estimate μ_learner, so no extra rollouts are paid for
(``IrlConfig.mu_learner_from = "training"``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from feature4irl_ros.core.demos import Demonstrations, Episode


class EpisodeRecorder(VecEnvWrapper):
    """Between :meth:`start` and :meth:`take`, keeps each episode that starts at a reset and ends.

    An episode holds states s_0..s_T (s_T = SB3's ``terminal_observation``), the T actions the learner
    sent and their true rewards (``info["true_reward"]`` from
    :class:`~feature4irl_ros.core.reward_wrapper.LearnedRewardVecEnv`, else the reward passed on). An
    episode still running at :meth:`take` is dropped, as are steps before the first reset after
    :meth:`start` (SB3 resets when ``model._last_obs`` is None or a learn call resets its counter).
    Other attributes (``set_theta``, ...) reach the wrapped env.
    """

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self._recording = False
        self._open: list[tuple[list[np.ndarray], list[np.ndarray], list[float]]] | None = None
        self._finished: list[Episode] = []
        self._actions: np.ndarray | None = None

    def start(self) -> None:
        """Forget what was kept; record from the next reset on."""
        self._recording, self._open, self._finished = True, None, []

    def take(self, *, env_id: str = "") -> Demonstrations | None:
        """Stop recording; the finished episodes (None: none ended since :meth:`start`)."""
        finished, self._recording, self._open, self._finished = self._finished, False, None, []
        return Demonstrations(tuple(finished), env_id=env_id) if finished else None

    def reset(self) -> Any:
        obs = self.venv.reset()
        if self._recording:
            rows = np.array(obs, dtype=np.float64, copy=True).reshape(self.num_envs, -1)
            self._open = [([row], [], []) for row in rows]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.array(actions, dtype=np.float64, copy=True).reshape(self.num_envs, -1)
        self.venv.step_async(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        if self._recording and self._open is not None and self._actions is not None:
            rows = np.array(obs, dtype=np.float64, copy=True).reshape(self.num_envs, -1)
            for j, (states, actions, true_rewards) in enumerate(self._open):
                info = infos[j]
                terminal = info.get("terminal_observation") if dones[j] else None
                states.append(rows[j] if terminal is None else np.asarray(terminal, dtype=np.float64).reshape(-1))
                actions.append(self._actions[j])
                true_rewards.append(float(info.get("true_reward", rewards[j])))
                if dones[j]:
                    truncated = bool(info.get("TimeLimit.truncated", False))
                    self._finished.append(Episode(np.stack(states), np.stack(actions), np.asarray(true_rewards),
                                                  terminated=not truncated, truncated=truncated))
                    self._open[j] = ([rows[j]], [], [])
        return obs, rewards, dones, infos
