"""The shipped experts and demonstration bags: manifest (bags/manifest.json) and bags/README.md.

``python -m feature4irl_ros.shipping`` rewrites both from what is on disk; ``tools/regenerate_shipped.sh``
retrains the experts, re-records the bags through the ROS graph and then calls this.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from feature4irl_ros.core.experts import sha256_of

BAGS = Path(__file__).resolve().parents[1] / "bags"
# Table I of the paper: expert trajectories per task.
SHIPPED = {"Pendulum-v1": 200, "CartPole-v1": 200, "Acrobot-v1": 100}
RECORD_SEED = 0


def record_command(env_id: str, episodes: int) -> str:
    return f"feature4irl record --env {env_id} --episodes {episodes} --seed {RECORD_SEED} --out bags/{env_id}"


def bag_checksums(bag: Path) -> dict[str, str]:
    """SHA-256 of every file of a bag folder, by file name."""
    return {p.name: sha256_of(p) for p in sorted(bag.iterdir()) if p.is_file()}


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
            "expert_eval": {k: expert[k] for k in ("mean_return", "std_return", "eval_episodes", "eval_seeds")},
            "expert_train_command": f"feature4irl train-expert --env {env_id} --seed {expert['seed']}",
            "record_command": record_command(env_id, episodes),
            "sha256": bag_checksums(bag),
        }
    return manifest


def write_readme(manifest: dict[str, Any]) -> str:
    lines = [
        "# Shipped experts and demonstration bags",
        "",
        "Recorded through the ROS graph (simulator + expert nodes as separate processes on a private domain),",
        "stochastic expert actions, random initial states from the simulator's seeded resets. Regenerate",
        "everything with `bash tools/regenerate_shipped.sh`; this file and `manifest.json` are rewritten by",
        "`python -m feature4irl_ros.shipping`. `feature4irl bag info bags/<task>` prints the same counts.",
        "",
        "Reproducibility: resets use seeds `0..N-1` (the simulator's `seed + episode`), the expert samples its",
        "actions from a generator seeded with `seed`, and the expert is trained from the task table with seed 0,",
        "so observations, actions and rewards follow from the seeds. Message timestamps are wall-clock times of",
        "the recording, so a regenerated `.mcap` differs byte-wise: the checksums identify the shipped files.",
        "Measured regeneration time on the 2-core machine while other jobs ran (train-expert + record):",
        "CartPole-v1 238 s + 115 s, Pendulum-v1 758 s + 30 s, Acrobot-v1 1197 s + 13 s.",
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


def main(argv: list[str] | None = None) -> int:
    manifest = build_manifest()
    (BAGS / "manifest.json").write_text(json.dumps(manifest, indent=2) + "\n")
    (BAGS / "README.md").write_text(write_readme(manifest))
    print(f"wrote {BAGS / 'manifest.json'} and {BAGS / 'README.md'} ({len(manifest)} bags)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
