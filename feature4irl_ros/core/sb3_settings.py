"""SB3 settings from the task table's JSON, and a progress line for long trainings.

JSON cannot hold torch classes, so ``policy_kwargs.activation_fn`` is a name (``"relu"``, ``"tanh"``,
...), as rl-baselines3-zoo writes ``nn.ReLU``.
"""

from __future__ import annotations

import sys
import time
from collections import deque
from collections.abc import Mapping
from typing import Any, TextIO

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from feature4irl_ros.errors import InputError

ACTIVATIONS = ("relu", "tanh", "elu", "leaky_relu", "gelu", "silu")


def policy_kwargs_from_json(values: Mapping[str, Any]) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` with ``activation_fn`` given by name turned into the torch module class."""
    from torch import nn

    kwargs = dict(values)
    name = kwargs.get("activation_fn")
    if isinstance(name, str):
        classes = {"relu": nn.ReLU, "tanh": nn.Tanh, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU, "gelu": nn.GELU,
                   "silu": nn.SiLU}
        if name not in classes:
            raise InputError(f"unknown activation_fn '{name}' in the task table's policy_kwargs: "
                             f"use one of {', '.join(ACTIVATIONS)}")
        kwargs["activation_fn"] = classes[name]
    return kwargs


class ProgressLine(BaseCallback):
    """Prints ``[label] steps/total, steps/s, mean true return of the last episodes`` every ``every_s`` seconds.

    The return of an ended episode is Monitor's ``info["episode"]["r"]`` where the env has a Monitor (the
    experts'), else the sum of ``info["true_reward"]`` (a learned-reward env's) or of the env's rewards
    (a true-reward env without a Monitor: the ceiling's). Mean over the last ``window`` episodes.
    """

    def __init__(self, label: str, total_timesteps: int, *, every_s: float = 30.0, stream: TextIO | None = None,
                 window: int = 100):
        super().__init__()
        self.label, self.total, self.every_s = label, int(total_timesteps), float(every_s)
        self.stream = stream or sys.stderr
        self._start = self._last = 0.0
        self._returns: deque[float] = deque(maxlen=window)
        self._running: np.ndarray | None = None

    def _on_training_start(self) -> None:
        self._start = self._last = time.perf_counter()
        self._running = None
        self._say("started")

    def _on_step(self) -> bool:
        self._track_returns()
        now = time.perf_counter()
        if now - self._last >= self.every_s:
            self._last = now
            self._say("training")
        return True

    def _on_training_end(self) -> None:
        self._say("finished")

    def _track_returns(self) -> None:
        rewards, dones, infos = (self.locals.get(key) for key in ("rewards", "dones", "infos"))
        if rewards is None or dones is None or infos is None:
            return
        rewards = np.asarray(rewards, dtype=np.float64).reshape(-1)
        if self._running is None or self._running.shape != rewards.shape:
            self._running = np.zeros_like(rewards)
        self._running += [float(info.get("true_reward", reward)) for info, reward in zip(infos, rewards, strict=True)]
        for j in np.flatnonzero(np.asarray(dones).reshape(-1)):
            episode = infos[j].get("episode")
            self._returns.append(float(episode["r"]) if episode else float(self._running[j]))
            self._running[j] = 0.0

    def _say(self, phase: str) -> None:
        elapsed = max(time.perf_counter() - self._start, 1e-9)
        recent = f", mean true return of the last {len(self._returns)} episodes " \
                 f"{sum(self._returns) / len(self._returns):.1f}" if self._returns else ""
        print(f"[{self.label}] {phase}: {self.num_timesteps:,}/{self.total:,} steps, {elapsed:.0f} s, "
              f"{self.num_timesteps / elapsed:,.0f} steps/s{recent}", file=self.stream, flush=True)
