"""The shipped experts and demonstration bags: regeneration, manifest (bags/manifest.json), bags/README.md.

A maintainer tool, not part of the installed package. ``python tools/shipping.py`` rewrites the manifest and
README from what is on disk;
``... shipping.py regenerate [TASK ...]`` retrains the experts and re-records the bags through the ROS graph
(what ``tools/regenerate_shipped.sh`` runs); ``... regenerate --check`` does the same in a scratch
folder and compares every file's SHA-256 with the shipped one.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from feature4irl_ros.bags.compare import compare_bags
from feature4irl_ros.core.experts import folder_checksums, sha256_of
from feature4irl_ros.core.tasks import shipped_tasks, task_settings
from feature4irl_ros.locate import shipped_dir

REPO = Path(__file__).resolve().parents[1]  # this maintainer tool runs from a checkout only
BAGS = shipped_dir(REPO / "bags")
CHECK_ROOT = REPO / "build" / "regenerate-check"
SHIPPED = shipped_tasks()
# Measured by `python tools/shipping.py regenerate` (its name=value lines); see bags/README.md.
REGENERATION_TIMES = (
    "Regeneration time (`--jobs 3`, the three tasks side by side on the 2-core machine, 2026-12-13):",
    "10 min 53 s with the machine otherwise idle (Pendulum-v1 624 s + 28 s, CartPole-v1 101 s + 96 s,",
    "Acrobot-v1 487 s + 13 s, train + record), 17-22 min while IRL benchmarks ran beside it. `--record-only`",
    "(keep the experts): about 1 min. The last `--check` found all ten files identical.",
    "On another CPU (2026-12-15, an Intel Xeon with AVX-512 FP16, same pinned packages) the bytes did not",
    "all hold: training CartPole-v1 gave other weights (largest difference 0.8, still 500 ± 0 on its",
    "evaluation), and `--check --record-only` with the shipped experts found the CartPole-v1 and Acrobot-v1",
    "bags identical but the Pendulum-v1 .mcap not (SAC's continuous actions round differently: 27,107 of",
    "40,000 actions differ, by at most 7.5e-4; states by at most 6.1e-5; mean return equal to 1e-7).",
    "`--check --accept-close` then compares a differing bag by its decoded content (episodes, states,",
    "actions, rewards, mean return within `--atol`, default 1e-3; experts must still be identical); on that",
    "CPU `bash tools/regenerate_shipped.sh --check --record-only --accept-close` passes (`all_close=True`).",
    "Hopper-v5 (52 episodes, 2026-12-21): two recordings on one machine decoded to the same episodes bit for",
    "bit, but the .mcap came out 1 byte longer (a zstd chunk compressed differently), so `--check` needs",
    "`--accept-close` for it. Its first 25 episodes are not those of the 25-episode bag recorded on",
    "2026-12-17 on another machine: equal lengths, states apart by up to 12.8 (a rounding difference in the",
    "actions grows in the contact dynamics).",
)


def record_seed(env_id: str) -> int:
    return int(task_settings(env_id)["shipped"]["record_seed"])


def record_command(env_id: str, episodes: int) -> str:
    return f"feature4irl record --env {env_id} --episodes {episodes} --seed {record_seed(env_id)} --out bags/{env_id}"


def build_manifest() -> dict[str, Any]:
    """Facts of every shipped bag and expert, read from disk."""
    from feature4irl_ros.bags.info import bag_info

    manifest: dict[str, Any] = {}
    for env_id, episodes in SHIPPED.items():
        bag = BAGS / env_id
        stats_path = BAGS / "experts" / env_id / "stats.json"
        if not bag.is_dir() or not stats_path.is_file():
            continue
        info = bag_info(bag)
        eps = info["episodes"]
        expert = json.loads(stats_path.read_text())
        manifest[env_id] = {
            "bag": f"bags/{env_id}",
            "episodes": eps["count"],
            "steps": int(sum(eps["lengths"])),
            "states": int(sum(eps["lengths"]) + eps["count"]),
            "return_min": eps["return_stats"]["min"],
            "return_mean": eps["return_stats"]["mean"],
            "return_max": eps["return_stats"]["max"],
            "bytes": sum(f["bytes"] for f in info["files"]),
            "custom_data": info["custom_data"],
            "expert": f"bags/experts/{env_id}/policy.zip",
            "expert_sha256": expert["sha256"]["policy.zip"],
            "expert_files_sha256": expert["sha256"],
            "expert_eval": {k: expert[k] for k in ("mean_return", "std_return", "eval_episodes", "eval_seeds")},
            "expert_train_command": f"feature4irl train-expert --env {env_id} --seed {expert['seed']}",
            "record_command": record_command(env_id, episodes),
            "sha256": folder_checksums(bag),
        }
    return manifest


def write_readme(manifest: dict[str, Any]) -> str:
    lines = [
        "# Shipped experts and demonstration bags",
        "",
        "Recorded through the ROS graph (simulator + expert nodes as separate processes on a private domain),",
        "stochastic expert actions, random initial states from the simulator's seeded resets. Regenerate",
        "everything with `bash tools/regenerate_shipped.sh`; this file and `manifest.json` are rewritten by",
        "`python tools/shipping.py`. `feature4irl bag info bags/<task>` prints the same counts.",
        "",
        "Reproducibility: the expert is trained from the task table with seed 0 (one torch thread, the zip",
        "written without wall-clock fields), resets use seeds `0..N-1` (the simulator's `seed + episode`), the",
        "expert samples its actions from a generator seeded with `seed`, and `feature4irl record` stamps messages",
        "with simulated time (one env time step per step and per reset, from 0) and writes one chunk per episode.",
        "So the same seeds give the same bytes: `bash tools/regenerate_shipped.sh --check` regenerates everything",
        "in `build/regenerate-check/` and compares each file's SHA-256 with the shipped one (same machine kind",
        "and pinned versions; another CPU or torch build may round differently). `stats.json` also holds the",
        "training wall time, which differs from run to run.",
        *REGENERATION_TIMES,
        "",
        "| task | episodes | steps | true return min / mean / max | size | expert (held-out eval) |",
        "|---|---|---|---|---|---|",
    ]
    for env_id, m in manifest.items():
        ev = m["expert_eval"]
        lines.append(f"| {env_id} | {m['episodes']} | {m['steps']} | {m['return_min']:.1f} / {m['return_mean']:.1f} / "
                     f"{m['return_max']:.1f} | {m['bytes'] / 1e6:.2f} MB | {ev['mean_return']:.1f} ± "
                     f"{ev['std_return']:.1f} over {ev['eval_episodes']} episodes |")
    for env_id, m in manifest.items():
        lines += ["", f"## {env_id}", "",
                  f"- bag: `{m['bag']}`; made by `{m['record_command']}`",
                  f"- expert: `{m['expert']}` sha256 `{m['expert_sha256']}`; trained by `{m['expert_train_command']}`",
                  f"- seeds: {', '.join(f'{k}={v}' for k, v in m['custom_data'].items() if 'seed' in k) or '—'}",
                  "- checksums (sha256):"]
        lines += [f"  - `{name}` `{digest}`" for name, digest in m["sha256"].items()]
    return "\n".join(lines) + "\n"


def regenerate_task(env_id: str, root: Path, *, record_only: bool = False) -> dict[str, float]:
    """Trains the expert and records the bag of ``env_id`` under ``root/bags``; wall seconds of each part.

    Runs with ``root`` as working directory so the paths recorded in the bag are the shipped ones.
    ``record_only`` keeps the expert in ``root/bags/experts`` (copied from the shipped one when missing).
    """
    cli = str(Path(sys.executable).parent / "feature4irl")
    expert_dir, bag = Path("bags") / "experts" / env_id, Path("bags") / env_id
    shutil.rmtree(root / bag, ignore_errors=True)
    if record_only and not (root / expert_dir).exists():
        shutil.copytree(BAGS / "experts" / env_id, root / expert_dir)
    elif not record_only:  # no stale file of an earlier format survives beside the new ones
        shutil.rmtree(root / expert_dir, ignore_errors=True)
    parts = [] if record_only else [
        ("train", [cli, "train-expert", "--env", env_id, "--seed", str(record_seed(env_id)), "--no-progress",
                   "--out", str(expert_dir)])]
    parts.append(("record", [cli, "record", "--env", env_id, "--episodes", str(SHIPPED[env_id]),
                             "--seed", str(record_seed(env_id)), "--policy", str(expert_dir / "policy.zip"),
                             "--out", str(bag)]))
    times = {}
    for part, argv in parts:
        start = time.perf_counter()
        done = subprocess.run(argv, cwd=root, capture_output=True, text=True)
        times[part] = time.perf_counter() - start
        if done.returncode != 0:
            raise RuntimeError(f"{env_id}: {' '.join(argv[1:])} exited {done.returncode}:\n{done.stdout[-2000:]}"
                               f"{done.stderr[-2000:]}")
    return times


def compare_with_shipped(env_id: str, root: Path, *, bags_only: bool = False) -> dict[str, bool]:
    """``{file: identical?}`` for the expert files and bag files regenerated under ``root/bags``."""
    result = {}
    for folder in ([] if bags_only else [Path("experts") / env_id]) + [Path(env_id)]:
        shipped = BAGS / folder
        for path in sorted(shipped.iterdir()):
            if path.name == "stats.json":
                continue  # holds the training wall time; its hashes of the other files are compared instead
            other = root / "bags" / folder / path.name
            result[str(folder / path.name)] = other.is_file() and sha256_of(other) == sha256_of(path)
    return result


def _regenerate(args: argparse.Namespace) -> int:
    tasks = args.tasks or list(SHIPPED)
    unknown = [t for t in tasks if t not in SHIPPED]
    if unknown:
        print(f"unknown task(s) {', '.join(unknown)}: choose from {', '.join(SHIPPED)}", file=sys.stderr)
        return 2
    root = CHECK_ROOT if args.check else REPO
    if args.check:
        shutil.rmtree(root, ignore_errors=True)
        (root / "bags" / "experts").mkdir(parents=True)
    start = time.perf_counter()
    with ThreadPoolExecutor(max_workers=max(1, min(args.jobs, len(tasks)))) as pool:
        times = dict(zip(tasks, pool.map(lambda env_id: regenerate_task(env_id, root, record_only=args.record_only),
                                         tasks), strict=True))
    print(f"jobs={args.jobs}")
    for env_id, parts in times.items():
        for part, seconds in parts.items():
            print(f"{env_id}_{part}_s={seconds:.1f}")
    print(f"total_s={time.perf_counter() - start:.1f}")
    if not args.check:
        return _write_manifest()
    identical, acceptable = True, True
    for env_id in tasks:
        files = compare_with_shipped(env_id, root, bags_only=args.record_only)
        for name, same in files.items():
            print(f"identical[{name}]={same}")
            identical &= same
        bag_differs = any(not same for name, same in files.items() if name.startswith(f"{env_id}/"))
        if not bag_differs:
            acceptable &= all(files.values())
            continue
        # bytes differ: say how far apart the contents are (another CPU rounds differently)
        diff = compare_bags(BAGS / env_id, root / "bags" / env_id)
        close = diff.close(args.atol)
        print(f"close[{env_id}]={close} same_episodes={diff.same_episodes} max_state_diff={diff.max_state_diff:.3g} "
              f"max_action_diff={diff.max_action_diff:.3g} max_reward_diff={diff.max_reward_diff:.3g} "
              f"return_mean_diff={diff.return_mean_diff:.3g} atol={args.atol:g}")
        experts_same = all(same for name, same in files.items() if not name.startswith(f"{env_id}/"))
        acceptable &= close and experts_same
    print(f"all_identical={identical}")
    if args.accept_close:
        print(f"all_close={acceptable}")
        return 0 if acceptable else 1
    return 0 if identical else 1


def _write_manifest() -> int:
    manifest = build_manifest()
    (BAGS / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    (BAGS / "README.md").write_text(write_readme(manifest))
    print(f"wrote {BAGS / 'manifest.json'} and {BAGS / 'README.md'} ({len(manifest)} bags)")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python tools/shipping.py", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command")
    regen = sub.add_parser("regenerate", help="retrain the experts and re-record the bags from seeds")
    regen.add_argument("tasks", nargs="*", help=f"task ids (default: all of {', '.join(SHIPPED)})")
    regen.add_argument("--check", action="store_true",
                       help=f"regenerate in {CHECK_ROOT.relative_to(REPO)}/, compare checksums with the shipped files")
    regen.add_argument("--record-only", action="store_true",
                       help="keep the shipped experts, re-record the bags only")
    regen.add_argument("--atol", type=float, default=1e-3,
                       help="with --check: largest absolute difference of decoded states, actions, rewards and "
                            "mean return for a bag to count as close (default 1e-3)")
    regen.add_argument("--accept-close", action="store_true",
                       help="with --check: exit 0 when every file is identical or its bag is close (experts "
                            "must still be identical); for machines whose CPU rounds differently")
    regen.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="tasks regenerated side by side")
    args = parser.parse_args(argv)
    if args.command == "regenerate":
        return _regenerate(args)
    return _write_manifest()


if __name__ == "__main__":
    sys.exit(main())
