"""Lockstep speed: simulator + expert processes over DDS, per rclpy executor, against the loop in-process.

Prints ``name=value`` lines:
``lockstep_dds_steps_per_s_<executor>``: CartPole steps per second between the expert's first and
last recorded state (timestamps in the bag), simulator and expert as separate processes on a private
ROS domain, both spun by ``executor`` (``events`` = rclpy.experimental.EventsExecutor, the nodes'
default, also printed as ``lockstep_dds_steps_per_s``; ``single`` = SingleThreadedExecutor);
``inprocess_steps_per_s``: the same policy forward and ``env.step`` in one Python loop, no ROS;
``dds_over_inprocess``: the default executor's rate over it. Both use the expert node's numpy policy.
The policy is the cached CartPole expert (``.cache/experts/``) when present, else a 64-step PPO.
Usage: ``.venv/bin/python benchmarks/bench_graph.py [--steps 5000] [--seed 0] [--executors events,single]``.
Code before the nodes used public executors (``git show 34fb534``) had an executor-free wait-set loop
and its own CDR field readers; docs/graph.md compares the two runs.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ENV_ID = "CartPole-v1"
VENV_BIN = Path(sys.executable).parent


def policy_path(workdir: Path, seed: int) -> tuple[Path, str]:
    from feature4irl_ros.core.experts import expert_cache_dir

    cached = expert_cache_dir() / f"{ENV_ID}-seed{seed}" / "policy.zip"
    if cached.is_file():
        return cached, "cached_expert"
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    path = workdir / "policy.zip"
    PPO("MlpPolicy", ENV_ID, n_steps=64, batch_size=64, n_epochs=1, seed=seed, device="cpu").learn(64).save(path)
    return path, "ppo_64_steps"


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a running process (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def dds_run(policy: Path, steps: int, seed: int, workdir: Path, executor: str | None
            ) -> tuple[int, float, int, dict[str, float]]:
    """(steps, seconds, episodes, CPU µs per step of each process) of one recording of >= ``steps`` steps."""
    from rosbags.rosbag2 import Reader

    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(101, 200))  # private: no other graph on it
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    bag = workdir / f"bag-{executor}"
    chosen = ["-p", f"executor:={executor}"] if executor else []
    # max_episodes bounds the run; the expert needs n_episodes complete ones, the simulator stops after them
    n_episodes = max(1, steps // 9)  # upper bound (CartPole episodes have >= 9 steps); trimmed below
    logs = [open(workdir / "simulator.log", "wb"), open(workdir / "expert.log", "wb")]
    sim = subprocess.Popen([str(VENV_BIN / "simulator"), "--ros-args", "-p", f"env_id:={ENV_ID}", "-p",
                            f"seed:={seed}", *chosen], env=env, stdout=logs[0], stderr=subprocess.STDOUT)
    expert = subprocess.Popen([str(VENV_BIN / "expert"), "--ros-args", "-p", f"policy:={policy}", "-p",
                               f"n_episodes:={n_episodes}", "-p", f"bag_path:={bag}", *chosen], env=env,
                              stdout=logs[1], stderr=subprocess.STDOUT)
    try:
        # Stop once enough steps are on disk: the expert's SIGINT finalises the bag.
        deadline = time.monotonic() + 600
        first: tuple[int, float, float] | None = None
        cpu: dict[str, float] = {}
        while expert.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
            done = _logged_steps(workdir / "expert.log")
            if first is None and done > 0:  # lockstep under way: start of the CPU-time window
                first = (done, _cpu_s(sim.pid), _cpu_s(expert.pid))
            if done >= steps:
                if first is not None and done > first[0]:
                    n = done - first[0]
                    cpu = {"simulator": (_cpu_s(sim.pid) - first[1]) / n * 1e6,
                           "expert": (_cpu_s(expert.pid) - first[2]) / n * 1e6}
                break
        if expert.poll() is None:
            expert.send_signal(signal.SIGINT)
        if expert.wait(timeout=60) != 0:
            raise RuntimeError(f"expert failed:\n{(workdir / 'expert.log').read_text()[-3000:]}")
    finally:
        for process in (expert, sim):
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
                process.wait(timeout=60)
        for log in logs:
            log.close()
    with Reader(bag) as reader:
        times = [t for c, t, _ in reader.messages() if c.topic == "/sim/state"]
        actions = sum(c.msgcount for c in reader.connections if c.topic == "/sim/action")
        episodes = sum(c.msgcount for c in reader.connections if c.topic == "/demo/episode")
    return actions, (max(times) - min(times)) / 1e9, episodes, cpu


def _logged_steps(log: Path) -> int:
    total = 0
    for line in log.read_text(errors="replace").splitlines():
        if "] [expert]: episode " in line and " steps (" in line:
            total += int(line.split(": ")[-1].split(" steps")[0])
    return total


def inprocess_run(policy_file: Path, steps: int, seed: int) -> tuple[int, float]:
    """(steps, seconds): the expert node's act + env.step loop without ROS, same seeds."""
    import torch

    from feature4irl_ros.core.experts import ExpertPolicy
    from feature4irl_ros.core.numpy_policy import compile_actor
    from feature4irl_ros.core.tasks import make_env

    torch.set_num_threads(1)
    policy = ExpertPolicy.load(policy_file)
    actor = compile_actor(policy, deterministic=True, seed=seed)
    env = make_env(ENV_ID)
    episode = 0
    obs, _ = env.reset(seed=seed)
    start = time.perf_counter()
    for _ in range(steps):
        x = np.asarray(obs, dtype=np.float64)[None, :]
        action = actor.act(x) if actor is not None else policy.act(x, deterministic=True)
        obs, _reward, terminated, truncated, _ = env.step(int(action[0]))
        if terminated or truncated:
            episode += 1
            obs, _ = env.reset(seed=seed + episode)
    return steps, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000, help="lockstep steps to time (at least)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--executors", default="events,single",
                        help="comma-separated values of the nodes' 'executor' parameter to time, in this order; "
                             "'' = the nodes' default only (code without the parameter)")
    args = parser.parse_args()
    executors: list[str | None] = [e for e in args.executors.split(",") if e] or [None]
    rates: dict[str | None, float] = {}
    with tempfile.TemporaryDirectory(prefix="bench_graph_") as tmp:
        workdir = Path(tmp)
        policy, label = policy_path(workdir, args.seed)
        print(f"policy={label}")
        for executor in executors:
            dds_steps, dds_s, episodes, cpu = dds_run(policy, args.steps, args.seed, workdir, executor)
            suffix = f"_{executor}" if executor else ""
            rates[executor] = dds_steps / dds_s
            print(f"lockstep_steps{suffix}={dds_steps}")
            print(f"lockstep_episodes{suffix}={episodes}")
            print(f"lockstep_dds_steps_per_s{suffix}={rates[executor]:.0f}")
            for name, value in cpu.items():
                print(f"{name}_cpu_us_per_step{suffix}={value:.0f}")
        local_steps, local_s = inprocess_run(policy, args.steps, args.seed)
    default_rate = rates.get("events", rates[executors[0]])
    local_rate = local_steps / local_s
    if executors != [None]:
        print(f"lockstep_dds_steps_per_s={default_rate:.0f}")
    print(f"inprocess_steps_per_s={local_rate:.0f}")
    print(f"dds_over_inprocess={default_rate / local_rate:.3f}")
    print(f"load_average_1min={os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
