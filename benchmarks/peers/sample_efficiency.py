"""Env steps to the task threshold: ours (MaxEnt IRL, proposed features) against GAIL, in one run.

Runs in the main venv; GAIL runs in the peer venv through ``run_peers.py --method gail`` (a
subprocess), on the same shipped bag's demonstrations (exported with ``export_imitation``). Example::

    .venv/bin/python benchmarks/peers/sample_efficiency.py --tasks CartPole-v1 --seeds 0 \\
        --max-env-steps 200000 --out results/peers-2026-12-16/sample_efficiency.json

Both sides count every env step they take while learning and stop at the first held-out evaluation
(10 deterministic episodes on the test seeds ``1_000_000 + i``, true reward) whose mean reaches the
task table's ``threshold``, or at the cap. Ours: the task table's IRL settings and the ``full``
grid's timesteps per epoch (``--ours-timesteps-per-epoch``); its env steps are the learner's plus the
20 rollouts per epoch (``--ours-rollouts``) that estimate the feature expectations; evaluated once
per epoch (``stop_rel_gap``/``max_wall_s`` off, so only the threshold or the cap ends it). GAIL:
``run_peers.py``'s stated settings, evaluated every ``--eval-every`` generator env steps. A side that
does not reach the threshold reports ``not reached`` and its cap. ``--ours-mu-from training`` takes
ours' feature expectations from its training episodes instead of the counted rollouts;
``--ours-learner`` and ``--ours-irl`` override the task table's learner and IRL settings
(``KEY=VALUE``); ``--no-gail`` runs ours alone. Prints ``name=value`` lines
(``<tag>_ours_env_steps_to_threshold``, ``<tag>_gail_env_steps_to_threshold``,
``<tag>_steps_ratio_ours_over_gail``, wall times, seeds, budgets).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
if str(REPO) not in sys.path:  # this checkout's package, also where the venv's editable install is another's
    sys.path.insert(0, str(REPO))
PEERS_SCRIPT = Path(__file__).resolve().parent / "run_peers.py"
DEFAULT_TASKS = ("CartPole-v1", "Acrobot-v1", "Pendulum-v1")
NOT_REACHED = "not reached"


def tag(env_id: str) -> str:
    """``CartPole-v1`` -> ``cartpole``: the prefix of a task's printed figures."""
    return re.sub(r"[^a-z0-9]+", "", env_id.split("-v")[0].lower())


def export_demos(env_id: str, out: Path) -> tuple[Any, Path]:
    """The shipped bag's demonstrations, and their imitation export at ``out``."""
    import gymnasium as gym

    from feature4irl_ros.bags.export import export_imitation
    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.cli.experiments import shipped_bag
    from feature4irl_ros.core.tasks import make_env

    demos = read_demonstrations(shipped_bag(env_id))
    env = make_env(env_id)
    discrete = isinstance(env.action_space, gym.spaces.Discrete)
    env.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    export_imitation(demos, out, discrete_actions=discrete)
    return demos, out


def learner_overrides(pairs: Sequence[str]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs as LearnerConfig overrides (``cli.key_values.learner_config_overrides``)."""
    from feature4irl_ros.cli.key_values import learner_config_overrides

    return learner_config_overrides(pairs, "--ours-learner")


def irl_overrides(pairs: Sequence[str]) -> dict[str, Any]:
    """``KEY=VALUE`` pairs as IrlConfig overrides (``learning_rate=0.1``, ``step_rule=relative``, ...);
    a key that is no IrlConfig field is an InputError naming the fields."""
    from feature4irl_ros.cli.key_values import irl_config_overrides

    return irl_config_overrides(pairs, "--ours-irl")


def run_ours(env_id: str, demos: Any, seed: int, *, cap: int, threshold: float, timesteps_per_epoch: int | None = None,
             num_rollouts: int = 20, learner_settings: dict[str, Any] | None = None,
             mu_learner_from: str = "rollouts", irl_settings: dict[str, Any] | None = None) -> dict[str, Any]:
    """MaxEnt IRL with the proposed features until the per-epoch held-out return reaches ``threshold``.

    ``timesteps_per_epoch``: learner steps per IRL epoch (None = the ``full`` grid's); ``num_rollouts``:
    episodes per epoch that estimate the learner's feature expectations (counted as env steps);
    ``learner_settings``: overrides of the task table's learner (:func:`learner_overrides`);
    ``mu_learner_from``: ``"training"`` estimates μ_learner from the learner's training episodes instead;
    ``irl_settings``: overrides of the task table's IRL loop (:func:`irl_overrides`).
    """
    import torch

    from feature4irl_ros.cli.experiments import grid_budget
    from feature4irl_ros.core.baselines import baseline_feature_set
    from feature4irl_ros.core.learners import LearnerConfig
    from feature4irl_ros.core.maxent import EpochStats, IrlConfig, MaxEntIRL

    torch.set_num_threads(1)
    start = time.perf_counter()
    features = baseline_feature_set("proposed", env_id, demos=demos, seed=seed)
    selection_s = time.perf_counter() - start
    per_epoch = timesteps_per_epoch or int(grid_budget(env_id, quick=False)["timesteps_per_epoch"])
    irl = IrlConfig.from_task(env_id, **{"epochs": max(1, math.ceil(cap / per_epoch)), "num_rollouts": num_rollouts,
                                         "eval_episodes": 10, "mu_learner_from": mu_learner_from,
                                         "stop_rel_gap": None, "max_wall_s": None, **dict(irl_settings or {})})
    learner = LearnerConfig.from_task(env_id, timesteps_per_epoch=per_epoch, **dict(learner_settings or {}))
    stop = threading.Event()
    curve: list[tuple[int, float]] = []
    reached: list[int] = []

    def on_epoch(stats: EpochStats) -> None:
        curve.append((stats.env_steps, stats.eval_return_mean))
        print(f"progress ours {env_id} seed={seed} epoch={stats.epoch} env_steps={stats.env_steps} "
              f"return={stats.eval_return_mean:.1f} wall_s={stats.wall_s:.0f}", flush=True)
        if stats.eval_return_mean >= threshold:
            reached.append(stats.env_steps)
        if reached or stats.env_steps >= cap:
            stop.set()

    irl_start = time.perf_counter()
    MaxEntIRL(env_id, features, demos, seed=seed, irl=irl, learner=learner, on_epoch=on_epoch, stop=stop).run()
    return {"env_steps_to_threshold": reached[0] if reached else None, "env_steps": curve[-1][0] if curve else 0,
            "cap": cap, "curve": curve, "features": list(features.names), "timesteps_per_epoch": per_epoch,
            "num_rollouts": num_rollouts, "mu_learner_from": mu_learner_from, "learner": learner.to_dict(),
            "irl": dict(irl_settings or {}),
            "selection_wall_s": round(selection_s, 1), "irl_wall_s": round(time.perf_counter() - irl_start, 1),
            "wall_s": round(time.perf_counter() - start, 1)}


def run_gail(peers_python: Path, demos_file: Path, seed: int, *, cap: int, eval_every: int,
             out: Path) -> dict[str, Any]:
    """``run_peers.py --method gail`` in the peer venv; its progress lines are passed through."""
    command = [str(peers_python), str(PEERS_SCRIPT), "--demos", str(demos_file), "--method", "gail",
               "--seed", str(seed), "--steps", str(cap), "--eval-every", str(eval_every), "--out", str(out)]
    start = time.perf_counter()
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    tail: list[str] = []
    assert process.stdout is not None
    for line in process.stdout:
        tail = [*tail, line.rstrip()][-20:]
        if line.startswith("progress"):
            print(f"progress gail seed={seed} {line[len('progress '):].rstrip()}", flush=True)
    if process.wait() != 0:
        raise SystemExit(f"run_peers.py failed (exit {process.returncode}): {' '.join(command)}\n" + "\n".join(tail))
    result = json.loads(out.read_text())
    return {"env_steps_to_threshold": result["train"]["env_steps_to_threshold"],
            "env_steps": result["train"]["env_steps"], "cap": cap, "eval_every": eval_every,
            "curve": result["train"]["curve"], "train_wall_s": result["train"]["wall_s"],
            "wall_s": round(time.perf_counter() - start, 1), "versions": result["versions"], "command": command}


def versions() -> dict[str, str]:
    """Versions of the main venv's learning stack (GAIL's own are in each of its runs)."""
    from importlib import metadata

    packages = ("feature4irl_ros", "gymnasium", "stable_baselines3", "torch", "numpy")
    return {name: metadata.version(name.replace("_", "-")) for name in packages} | {
        "python": platform.python_version()}


def summary(values: Sequence[int | None], cap: int) -> str | float:
    """Mean over seeds when every seed reached the threshold, else ``not reached (cap N, k/n seeds)``."""
    missing = sum(v is None for v in values)
    if missing:
        return f"{NOT_REACHED} (cap {cap}, {missing}/{len(values)} seeds)"
    return round(float(sum(v for v in values if v is not None) / len(values)), 1)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--tasks", nargs="+", default=list(DEFAULT_TASKS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--max-env-steps", type=int, default=200_000, help="cap of env steps for both sides")
    parser.add_argument("--ours-max-env-steps", type=int, default=None, help="ours' cap (default --max-env-steps)")
    parser.add_argument("--gail-max-env-steps", type=int, default=None, help="GAIL's cap (default --max-env-steps)")
    parser.add_argument("--ours-timesteps-per-epoch", type=int, default=None,
                        help="ours: learner env steps per IRL epoch (default: the full grid's)")
    parser.add_argument("--ours-rollouts", type=int, default=20,
                        help="ours: episodes per epoch that estimate the feature expectations")
    parser.add_argument("--ours-learner", nargs="+", default=[], metavar="KEY=VALUE",
                        help="ours: learner settings over the task table's (LearnerConfig fields such as gamma, "
                             "n_envs, batch_size, policy_learning_rate, net_arch=[64,64]; others go to the SB3 "
                             "constructor: n_steps, n_epochs, gae_lambda, ...)")
    parser.add_argument("--ours-mu-from", choices=("rollouts", "training"), default="rollouts",
                        help="ours: estimate the learner's feature expectations from --ours-rollouts extra "
                             "episodes (counted) or from the episodes it finished while training")
    parser.add_argument("--ours-irl", nargs="+", default=[], metavar="KEY=VALUE",
                        help="ours: IRL loop settings over the task table's (IrlConfig fields such as "
                             "learning_rate, learning_decay, step_rule=relative, feature_scaling=expert_std)")
    parser.add_argument("--no-gail", action="store_true", help="run ours only (no ratio is printed)")
    parser.add_argument("--eval-every", type=int, default=8192, help="GAIL: generator env steps between evaluations")
    parser.add_argument("--peers-python", type=Path, default=REPO / ".venv-peers" / "bin" / "python")
    parser.add_argument("--work", type=Path, default=REPO / "build" / "peers", help="exports and GAIL's R.json")
    parser.add_argument("--out", type=Path, default=None, help="write every figure as JSON here")
    args = parser.parse_args(argv)
    if not args.no_gail and not args.peers_python.exists():
        print(f"error: no peer venv at {args.peers_python}: build it with `bash tools/setup_peers.sh` "
              "or pass --peers-python", file=sys.stderr)
        return 2
    from feature4irl_ros.core.tasks import task_settings
    from feature4irl_ros.errors import InputError

    ours_cap = args.ours_max_env_steps or args.max_env_steps
    gail_cap = args.gail_max_env_steps or args.max_env_steps
    record: dict[str, Any] = {"command": [sys.executable, *sys.argv], "seeds": args.seeds,
                              "budgets": {"ours_max_env_steps": ours_cap, "gail_max_env_steps": gail_cap,
                                          "gail_eval_every": args.eval_every,
                                          "ours_timesteps_per_epoch": args.ours_timesteps_per_epoch or "grid",
                                          "ours_rollouts": args.ours_rollouts,
                                          "ours_learner": args.ours_learner, "ours_mu_from": args.ours_mu_from,
                                          "ours_irl": args.ours_irl},
                              "machine": {"cpus": os.cpu_count(), "load_1m_start": os.getloadavg()[0],
                                          "platform": platform.platform()}, "versions": versions(), "tasks": {}}
    start = time.perf_counter()
    lines: dict[str, Any] = {"seeds": ",".join(map(str, args.seeds)), "ours_max_env_steps": ours_cap,
                             "gail_max_env_steps": gail_cap, "gail_eval_every": args.eval_every,
                             "ours_timesteps_per_epoch": args.ours_timesteps_per_epoch or "grid",
                             "ours_rollouts": args.ours_rollouts,
                             "ours_learner": " ".join(args.ours_learner) or "task table",
                             "ours_mu_from": args.ours_mu_from, "ours_irl": " ".join(args.ours_irl) or "task table"}
    sides = ("ours",) if args.no_gail else ("ours", "gail")
    try:
        learner_settings = learner_overrides(args.ours_learner)
        irl_settings = irl_overrides(args.ours_irl)
        for env_id in args.tasks:
            threshold = task_settings(env_id).get("threshold")
            if threshold is None:
                raise InputError(f"{env_id} has no threshold in the task table (data/tasks.json)")
            demos, demos_file = export_demos(env_id, args.work / f"{env_id}.npz")
            runs = {}
            for seed in args.seeds:
                runs[seed] = {"ours": run_ours(env_id, demos, seed, cap=ours_cap, threshold=float(threshold),
                                               timesteps_per_epoch=args.ours_timesteps_per_epoch,
                                               num_rollouts=args.ours_rollouts, learner_settings=learner_settings,
                                               mu_learner_from=args.ours_mu_from, irl_settings=irl_settings)}
                if "gail" in sides:
                    runs[seed]["gail"] = run_gail(args.peers_python, demos_file, seed, cap=gail_cap,
                                                  eval_every=args.eval_every,
                                                  out=args.work / f"gail-{env_id}-seed{seed}.json")
                t = f"{tag(env_id)}_seed{seed}"
                for side, cap in (("ours", ours_cap), ("gail", gail_cap))[:len(sides)]:
                    run = runs[seed][side]
                    steps = run["env_steps_to_threshold"]
                    lines[f"{t}_{side}_env_steps_to_threshold"] = steps if steps is not None \
                        else f"{NOT_REACHED} (cap {cap})"
                    lines[f"{t}_{side}_wall_s"] = run["wall_s"]
            t = tag(env_id)
            ours_mean = summary([r["ours"]["env_steps_to_threshold"] for r in runs.values()], ours_cap)
            lines.update({f"{t}_threshold": threshold, f"{t}_demo_episodes": len(demos),
                          f"{t}_ours_env_steps_to_threshold": ours_mean})
            record["tasks"][env_id] = {"threshold": threshold, "demo_episodes": len(demos), "runs": runs,
                                       "ours_env_steps_to_threshold": ours_mean}
            if "gail" in sides:
                gail_mean = summary([r["gail"]["env_steps_to_threshold"] for r in runs.values()], gail_cap)
                missing = [side for side, mean in (("ours", ours_mean), ("gail", gail_mean))
                           if not isinstance(mean, float)]
                ratio = ours_mean / gail_mean if isinstance(ours_mean, float) and isinstance(gail_mean, float) \
                    else f"n/a ({' and '.join(missing)} {NOT_REACHED})"
                lines.update({f"{t}_gail_env_steps_to_threshold": gail_mean, f"{t}_steps_ratio_ours_over_gail":
                              round(ratio, 3) if isinstance(ratio, float) else ratio})
                record["tasks"][env_id].update({"gail_env_steps_to_threshold": gail_mean,
                                                "steps_ratio_ours_over_gail": ratio})
    except InputError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    record["machine"]["load_1m_end"] = os.getloadavg()[0]
    lines.update({"wall_s": round(time.perf_counter() - start, 1),
                  "load_1m_start": record["machine"]["load_1m_start"], "load_1m_end": record["machine"]["load_1m_end"],
                  "cpus": os.cpu_count()})
    record["wall_s"] = lines["wall_s"]
    for key, value in lines.items():
        print(f"{key}={value}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=2) + "\n")
        print(f"out={args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
