"""The expert node's numpy actor beside SB3's ``predict``: time per single-observation action, same run.

Usage: ``.venv/bin/python benchmarks/bench_policy.py [--steps 2000]``. For every shipped expert, acts on
the same ``--steps`` observations (a seeded rollout's states) one at a time with
``ExpertPolicy.act`` (SB3 ``predict``) and with ``core.numpy_policy.compile_actor`` (deterministic),
and prints ``<task>_predict_us``, ``<task>_numpy_us``, their ratio and whether every action agreed.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from feature4irl_ros.core.experts import ExpertPolicy, rollout_demonstrations
from feature4irl_ros.core.numpy_policy import compile_actor
from feature4irl_ros.core.tasks import shipped_tasks, task_settings
from feature4irl_ros.locate import expert_dir


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    for env_id in shipped_tasks():
        folder = expert_dir(env_id)
        sha = json.loads((folder / "stats.json").read_text())["sha256"]["policy.zip"]
        policy = ExpertPolicy.load(folder / "policy.zip", algo=task_settings(env_id)["expert"]["algo"],
                                   expected_sha256=sha)
        actor = compile_actor(policy, deterministic=True, seed=0)
        tag = env_id.split("-")[0].lower()
        if actor is None:
            print(f"{tag}_numpy_supported=False")
            continue
        demos = rollout_demonstrations(policy, env_id, n_episodes=5, seed=0)
        observations = demos.states[:args.steps][:, None, :]
        start = time.perf_counter()
        reference = [policy.act(obs, deterministic=True) for obs in observations]
        predict_s = time.perf_counter() - start
        start = time.perf_counter()
        fast = [actor.act(obs) for obs in observations]
        numpy_s = time.perf_counter() - start
        agree = all(np.allclose(a, b, atol=1e-5) for a, b in zip(reference, fast, strict=True))
        n = len(observations)
        print(f"{tag}_observations={n}")
        print(f"{tag}_predict_us={predict_s / n * 1e6:.1f}")
        print(f"{tag}_numpy_us={numpy_s / n * 1e6:.1f}")
        print(f"{tag}_speedup={predict_s / numpy_s:.1f}")
        print(f"{tag}_actions_agree={agree}")


if __name__ == "__main__":
    main()
