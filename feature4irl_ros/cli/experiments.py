"""``feature4irl experiments``: the paper's Table II grid from the shipped bags.

{linear, all, random, hand-picked, proposed} × tasks × seeds; every run is independent, so the grid
runs on a local process pool (default) or on Ray (``--backend ray``, optional dependency).
Writes ``results/<name>/results.json``, ``table.md`` (laid out like Table II, the paper's numbers
beside ours) and ``fig3_returns.png`` / ``fig4_wasserstein.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from feature4irl_ros import locate
from feature4irl_ros.cli.backend import Job, check_backend, run_jobs
from feature4irl_ros.cli.key_values import irl_config_overrides, learner_config_overrides, overrides_label
from feature4irl_ros.core.spec_compare import matches_with_defaults
from feature4irl_ros.core.tasks import task_settings, tasks_with
from feature4irl_ros.errors import InputError, MissingFileError

METHODS = ("linear", "all", "random", "hand-picked", "proposed")
# IrlConfig fields each cell's budget sets, so `--irl` cannot
GRID_IRL_FIELDS = ("epochs", "num_rollouts", "eval_episodes", "stop_rel_gap", "max_wall_s")


@dataclass(frozen=True)
class RunSpec:
    """One cell run: task, feature method, seed and budget; ``irl_overrides`` / ``learner_overrides``:
    IrlConfig / LearnerConfig fields set over the task table's (``experiments --irl`` / ``--learner``),
    stored in the cell's config like every other setting."""

    env_id: str
    method: str
    seed: int
    epochs: int
    timesteps_per_epoch: int
    retrain: str = "warm"
    num_rollouts: int = 20
    stop_rel_gap: float | None = None
    max_wall_s: float | None = None
    irl_overrides: dict[str, Any] = dataclasses.field(default_factory=dict)
    learner_overrides: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def name(self) -> str:
        return f"{self.env_id}-{self.method}-seed{self.seed}"


def grid_budget(env_id: str, *, quick: bool) -> dict[str, Any]:
    """Budget of the task's ``experiments`` entry (quick or full): epochs, timesteps per epoch, stop rules."""
    settings = task_settings(env_id).get("experiments", {})
    entry = settings.get("quick" if quick else "full", {})
    return {"epochs": int(entry.get("epochs", 3 if quick else 15)),
            "timesteps_per_epoch": int(entry.get("timesteps_per_epoch", 10000)),
            "stop_rel_gap": entry.get("stop_rel_gap"), "max_wall_s": entry.get("max_wall_s")}


def paper_tasks() -> list[str]:
    """The default grid: tasks with an ``experiments`` budget and the paper's Table II numbers."""
    return [env_id for env_id in tasks_with("experiments") if task_settings(env_id).get("paper_results")]


def make_grid(tasks: Sequence[str], methods: Sequence[str], seeds: Sequence[int], *, quick: bool,
              retrain: str = "warm", irl_overrides: dict[str, Any] | None = None,
              learner_overrides: dict[str, Any] | None = None) -> list[RunSpec]:
    specs: list[RunSpec] = []
    for env_id in tasks:
        budget = grid_budget(env_id, quick=quick)
        specs.extend(RunSpec(env_id, method, seed, retrain=retrain, irl_overrides=dict(irl_overrides or {}),
                             learner_overrides=dict(learner_overrides or {}), **budget)
                     for method in methods for seed in seeds)
    return specs


def shipped_bag(env_id: str) -> Path:
    path = locate.shipped_bag(env_id)
    if not path.exists():
        raise MissingFileError(f"no shipped bag for {env_id} at {path}: record one with "
                                f"`feature4irl record --env {env_id} --episodes N --out {path}`")
    return path


def bag_sha256(env_id: str) -> dict[str, str]:
    """SHA-256 of each file of the shipped bag of ``env_id``: which demonstrations a cell read. Stored
    with each cell, so a re-recorded bag with unchanged settings and features reruns the cell."""
    from feature4irl_ros.core.experts import folder_checksums

    return folder_checksums(shipped_bag(env_id))


def run_configs(spec: RunSpec) -> tuple[Any, Any]:
    """The IrlConfig and LearnerConfig a cell runs with: the task table's values plus the spec's budget."""
    from feature4irl_ros.core.learners import LearnerConfig
    from feature4irl_ros.core.maxent import IrlConfig

    irl = IrlConfig.from_task(spec.env_id, **{**spec.irl_overrides, "epochs": spec.epochs,
                                              "num_rollouts": spec.num_rollouts, "eval_episodes": 10,
                                              "stop_rel_gap": spec.stop_rel_gap, "max_wall_s": spec.max_wall_s})
    learner = LearnerConfig.from_task(spec.env_id, **spec.learner_overrides,
                                      timesteps_per_epoch=spec.timesteps_per_epoch, retrain=spec.retrain)
    return irl, learner


def config_record(spec: RunSpec) -> dict[str, Any]:
    """JSON of both configs: stored with each cell; a cached cell is reused only while it still matches."""
    irl, learner = run_configs(spec)
    return json.loads(json.dumps({"irl": dataclasses.asdict(irl), "learner": learner.to_dict()}))


def config_matches(stored: dict[str, Any] | None, current: dict[str, Any]) -> bool:
    """Whether a cached cell's config equals ``current``; a setting the cell predates counts as equal
    while it holds its default value (the cell then ran the same loop)."""
    from feature4irl_ros.core.maxent import MaxEntIRL

    if stored is None or set(stored) != set(current):
        return False
    # the same defaults a resumed checkpoint is compared with (sections "irl" and "learner"), also where
    # a transfer cell nests a grid cell's config (its "reward" section)
    defaults = json.loads(json.dumps(MaxEntIRL.run_spec_defaults()))
    return matches_with_defaults(stored, current, {**defaults, "reward": defaults})


class CellFeatures:
    """The feature names each cell would run with today (each bag read and each selection run once).

    A stored cell is reused only while its ``features`` equal these: a change of the selection's
    defaults (e.g. ``exact_up_to``) changes a proposed set without touching the IRL and learner configs.
    """

    def __init__(self) -> None:
        self._demos: dict[str, Any] = {}
        self._names: dict[tuple[str, str, int], list[str]] = {}
        self._bags: dict[str, dict[str, str]] = {}

    def bag_sha256(self, env_id: str) -> dict[str, str]:
        """:func:`bag_sha256`, computed once per task."""
        if env_id not in self._bags:
            self._bags[env_id] = bag_sha256(env_id)
        return self._bags[env_id]

    def __call__(self, spec: RunSpec) -> list[str]:
        from feature4irl_ros.bags.reader import read_demonstrations
        from feature4irl_ros.core.baselines import baseline_feature_set

        key = (spec.env_id, spec.method, spec.seed)
        if key not in self._names:
            if spec.env_id not in self._demos:
                self._demos[spec.env_id] = read_demonstrations(shipped_bag(spec.env_id))
            features = baseline_feature_set(spec.method, spec.env_id, demos=self._demos[spec.env_id], seed=spec.seed)
            self._names[key] = list(features.names)
        return self._names[key]


def _without_returned_reward(config: Any) -> Any:
    if not isinstance(config, dict) or not isinstance(config.get("irl"), dict):
        return config
    return {**config, "irl": {k: v for k, v in config["irl"].items() if k != "returned_reward"}}


def returned_reward_of(config: dict[str, Any] | None) -> str:
    """The ``IrlConfig.returned_reward`` a stored cell's ``reward`` was chosen by (cells that predate the
    setting: its default)."""
    from feature4irl_ros.core.maxent import IrlConfig

    irl = (config or {}).get("irl", {})
    return str(irl.get("returned_reward", IrlConfig().returned_reward))


def stale_reason(cached: dict[str, Any], spec: RunSpec, features: CellFeatures) -> str | None:
    """Why a stored cell no longer answers ``spec`` (other IRL/learner config or feature names), or None.

    ``irl.returned_reward`` is not compared: it changes no epoch, only the cell's ``reward`` record, which
    :func:`returned_reward_of` names for the transfer study to check."""
    if not config_matches(_without_returned_reward(cached.get("config")),
                          _without_returned_reward(config_record(spec))):
        given = "".join(f" with {flag} {' '.join(f'{k}={v}' for k, v in overrides.items())}"
                        for flag, overrides in (("--irl", spec.irl_overrides), ("--learner", spec.learner_overrides))
                        if overrides)
        return f"its IRL or learner settings differ from the task table's{given}"
    if cached.get("features") != features(spec):
        return f"it ran features {cached.get('features')}, the selection gives {features(spec)} today"
    # cells that predate the checksum (sixth session, 2026-12-17) hold none: they are reused as they are
    if "bag_sha256" in cached and cached["bag_sha256"] != features.bag_sha256(spec.env_id):
        return f"it read another recording of {spec.env_id} (sha256 {cached['bag_sha256']}), not today's " \
               f"{shipped_bag(spec.env_id)}"
    return None


def run_one(spec_dict: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """Runs one grid cell (in a worker process): IRL, then true-reward evaluation on the test seeds."""
    import torch

    from feature4irl_ros.bags.reader import read_demonstrations
    from feature4irl_ros.core.baselines import baseline_feature_set
    from feature4irl_ros.core.evaluation import evaluate_policy, model_policy, wasserstein_2d
    from feature4irl_ros.core.maxent import MaxEntIRL
    from feature4irl_ros.core.reward_wrapper import action_dim_of, action_names_of
    from feature4irl_ros.core.transfer import LearnedReward

    torch.set_num_threads(1)
    spec = RunSpec(**spec_dict)
    start = time.perf_counter()
    demos = read_demonstrations(shipped_bag(spec.env_id))
    features = baseline_feature_set(spec.method, spec.env_id, demos=demos, seed=spec.seed)
    irl_config, learner_config = run_configs(spec)

    def progress(stats: Any) -> None:  # one line per epoch: a cell can run for an hour
        held_out = "" if np.isnan(stats.eval_return_mean) else f", held-out {stats.eval_return_mean:.1f}"
        print(f"[experiments] {spec.name}: epoch {stats.epoch}/{irl_config.epochs}, true return "
              f"{stats.true_return_mean:.1f}{held_out}, |gap| {stats.gap_norm:.3g}, {stats.env_steps} env "
              f"steps, {time.perf_counter() - start:.0f} s", flush=True)

    irl = MaxEntIRL(spec.env_id, features, demos, seed=spec.seed, irl=irl_config, learner=learner_config,
                    run_dir=Path(out_dir) / "runs" / spec.name, on_epoch=progress)
    result = irl.run(resume=True)
    evaluation, episodes = evaluate_policy(model_policy(result.model, deterministic=True), spec.env_id)
    # the reward the run hands on (IrlConfig.returned_reward), reusable without the run folder (feature4irl transfer)
    reward = LearnedReward(features, result.reward_theta, result.reward_scale, action_dim_of(irl.features),
                           action_names_of(irl.features))
    return {
        **dataclasses.asdict(spec),
        "features": list(features.names),
        "feature_set_id": features.id,
        "true_return_mean": evaluation.mean,
        "true_return_std": evaluation.std,
        "test_seeds": list(evaluation.seeds),
        "wasserstein_2d": wasserstein_2d(demos.states, episodes.states, seed=spec.seed),
        "epoch_returns": [h.eval_return_mean for h in result.history],
        "epoch_wasserstein": [h.wasserstein for h in result.history],
        "env_steps": result.history[-1].env_steps if result.history else 0,
        "irl_wall_s": result.wall_s,
        "wall_s": time.perf_counter() - start,
        "demo_episodes": len(demos),
        "bag_sha256": bag_sha256(spec.env_id),
        "best_epoch": result.best_epoch,
        "reward": reward.to_dict(),
        "config": config_record(spec),
    }


def run_grid(specs: Sequence[RunSpec], out: Path, *, backend: str = "local", workers: int | None = None,
             address: str | None = None, on_result: Callable[[dict[str, Any]], None] | None = None,
             features: CellFeatures | None = None) -> list[dict]:
    """Runs every spec (skipping ones already in ``out/cells/``) and returns all results.

    ``features``: today's feature names per cell (pass the one :func:`earlier_cells` gets, so each
    selection runs once per command)."""
    check_backend(backend)
    cells = out / "cells"
    cells.mkdir(parents=True, exist_ok=True)
    results: list[dict[str, Any]] = []
    todo = []
    features = features or CellFeatures()
    for spec in specs:
        done = cells / f"{spec.name}.json"
        cached = json.loads(done.read_text()) if done.exists() else None
        reason = None if cached is None else stale_reason(cached, spec, features)
        if cached is not None and reason is None:
            results.append(cached)
        else:
            if cached is not None:  # the task table or the selection changed since: its checkpoints are stale
                print(f"[experiments] {spec.name}: running it again, {reason}", flush=True)
                shutil.rmtree(out / "runs" / spec.name, ignore_errors=True)
            todo.append(spec)

    def keep(result: dict[str, Any]) -> None:
        (cells / f"{_spec_of(result).name}.json").write_text(json.dumps(result, indent=2) + "\n")
        results.append(result)
        if on_result is not None:
            on_result(result)

    jobs = [Job(spec.name, run_one, (dataclasses.asdict(spec), str(out))) for spec in todo]
    for _, result in run_jobs(jobs, backend=backend, workers=workers, address=address):
        keep(result)  # kept as each finishes: an interrupted grid loses none
    order = {spec.name: i for i, spec in enumerate(specs)}
    return sorted(results, key=lambda result: order[_spec_of(result).name])


def _spec_of(result: dict[str, Any]) -> RunSpec:
    # a cell that predates a RunSpec field ran with that field's default
    return RunSpec(**{f.name: result[f.name] for f in dataclasses.fields(RunSpec) if f.name in result})


def reference_returns(env_id: str) -> dict[str, float]:
    """Mean true returns of a random policy (seed 0) and of the shipped expert on the test seeds: the 0
    and 1 of the normalised score."""
    from feature4irl_ros.core.evaluation import evaluate_policy, random_policy
    from feature4irl_ros.core.experts import shipped_expert

    expert = shipped_expert(env_id)
    random_result, _ = evaluate_policy(random_policy(env_id, 0), env_id)
    expert_result, _ = evaluate_policy(lambda obs: expert.act(obs, deterministic=True), env_id)
    return {"random": random_result.mean, "expert": expert_result.mean}


def summarise(results: Sequence[dict[str, Any]],
              references: dict[str, dict[str, float]] | None = None) -> dict[str, dict[str, dict[str, float]]]:
    """``{env: {method: {mean, std, n, wasserstein, env_steps, wall_s[, normalised]}}}`` over seeds;
    ``normalised`` (of the mean) when ``references`` holds the task's random and expert returns."""
    from feature4irl_ros.core.evaluation import normalised_score

    table: dict[str, dict[str, dict[str, float]]] = {}
    for env_id in sorted({r["env_id"] for r in results}):
        for method in METHODS:
            cell = [r for r in results if r["env_id"] == env_id and r["method"] == method]
            if not cell:
                continue
            means = np.array([r["true_return_mean"] for r in cell])
            table.setdefault(env_id, {})[method] = {
                "mean": float(means.mean()), "std": float(means.std()), "n": len(cell),
                "wasserstein": float(np.mean([r["wasserstein_2d"] for r in cell])),
                "env_steps": float(np.mean([r["env_steps"] for r in cell])),
                "wall_s": float(np.mean([r["wall_s"] for r in cell])),
            }
            if references and env_id in references:
                score = normalised_score(float(means.mean()), references[env_id]["random"],
                                         references[env_id]["expert"])
                table[env_id][method]["normalised"] = float("nan") if score is None else score
    return table


def markdown_table(table: dict[str, dict[str, dict[str, float]]], *, label: str) -> str:
    """Table II layout: rows = tasks, columns = methods, ours (mean ± std over seeds) | paper."""
    lines = [f"**{label}** — mean true return over 10 held-out test episodes; mean ± std over seeds (n = seeds).",
             "", "| task | " + " | ".join(METHODS) + " | SB3 benchmark |",
             "|---|" + "---|" * (len(METHODS) + 1)]
    for env_id, cells in table.items():
        paper = task_settings(env_id).get("paper_results", {})
        row = []
        for method in METHODS:
            cell = cells.get(method)
            ours = f"{cell['mean']:.1f} ± {cell['std']:.1f} (n={int(cell['n'])})" if cell else "—"
            row.append(f"{ours}<br>paper {paper.get(method, '—')}")
        lines.append(f"| {env_id} | " + " | ".join(row) + f" | {paper.get('sb3_benchmark', '—')} |")
    if any("normalised" in cell for cells in table.values() for cell in cells.values()):
        lines += ["", "Normalised score (mean return − random policy) / (expert − random policy), on the same test "
                  "seeds; env steps and wall time per run (mean over seeds):", "",
                  "| task | " + " | ".join(METHODS) + " |", "|---|" + "---|" * len(METHODS)]
        for env_id, cells in table.items():
            lines.append(f"| {env_id} | " + " | ".join(
                f"{cells[m]['normalised']:.2f} ({cells[m]['env_steps']:.3g} steps, {cells[m]['wall_s']:.0f} s)"
                if m in cells and np.isfinite(cells[m].get("normalised", np.nan)) else "—" for m in METHODS) + " |")
    lines += ["", "2-D Wasserstein distance to the expert states (mean over seeds):", "",
              "| task | " + " | ".join(METHODS) + " |", "|---|" + "---|" * len(METHODS)]
    for env_id, cells in table.items():
        lines.append(f"| {env_id} | " + " | ".join(
            f"{cells[m]['wasserstein']:.3f}" if m in cells else "—" for m in METHODS) + " |")
    return "\n".join(lines) + "\n"


def plot_figures(results: Sequence[dict[str, Any]], out: Path) -> None:
    """Fig. 3 (true return per epoch per method, mean over seeds) and Fig. 4 (Wasserstein per method)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = sorted({r["env_id"] for r in results})
    fig, axes = plt.subplots(1, len(tasks), figsize=(5 * len(tasks), 3.8), squeeze=False)
    for ax, env_id in zip(axes[0], tasks, strict=True):
        for method in METHODS:
            runs = [r["epoch_returns"] for r in results if r["env_id"] == env_id and r["method"] == method]
            if runs:
                length = min(len(r) for r in runs)
                curve = np.nanmean(np.array([r[:length] for r in runs], dtype=float), axis=0)
                ax.plot(range(1, length + 1), curve, marker=".", label=method)
        ax.set_title(env_id)
        ax.set_xlabel("IRL epoch")
        ax.set_ylabel("mean true return (10 test episodes)")
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "fig3_returns.png", dpi=110)
    plt.close(fig)
    table = summarise(results)
    fig, axes = plt.subplots(1, len(tasks), figsize=(5 * len(tasks), 3.5), squeeze=False)
    for ax, env_id in zip(axes[0], tasks, strict=True):
        methods = [m for m in METHODS if m in table[env_id]]
        ax.bar(methods, [table[env_id][m]["wasserstein"] for m in methods], color="tab:blue")
        ax.set_title(env_id)
        ax.set_ylabel("2-D Wasserstein distance")
        ax.tick_params(axis="x", rotation=30)
    fig.tight_layout()
    fig.savefig(out / "fig4_wasserstein.png", dpi=110)
    plt.close(fig)


def versions() -> dict[str, str]:
    import gymnasium
    import sklearn
    import stable_baselines3
    import torch

    from feature4irl_ros import __version__

    return {"feature4irl_ros": __version__, "python": platform.python_version(), "torch": torch.__version__,
            "gymnasium": gymnasium.__version__, "stable_baselines3": stable_baselines3.__version__,
            "scikit_learn": sklearn.__version__, "numpy": np.__version__}


def write_results(results: Sequence[dict[str, Any]], out: Path, *, label: str, command: str,
                  references: dict[str, dict[str, float]] | None = None) -> None:
    table = summarise(results, references)
    (out / "results.json").write_text(json.dumps({"label": label, "command": command, "versions": versions(),
                                                  "references": references or {}, "summary": table,
                                                  "runs": list(results)}, indent=2) + "\n")
    (out / "table.md").write_text(markdown_table(table, label=label))
    plot_figures(results, out)


def earlier_cells(out: Path, tasks: Sequence[str], *, skip: set[str], features: CellFeatures | None = None,
                  irl_overrides: dict[str, Any] | None = None,
                  learner_overrides: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Finished cells of these tasks from earlier calls into the same folder (other methods or seeds)
    whose config and features are still current: those of the task table with this call's
    ``irl_overrides`` and ``learner_overrides`` (``--irl``, ``--learner``). The table covers everything
    run so far with these settings."""
    rows = []
    features = features or CellFeatures()
    for path in sorted((out / "cells").glob("*.json")):
        result = json.loads(path.read_text())
        if result.get("env_id") not in tasks or path.stem in skip:
            continue
        # today's settings for the cell's task, method, seed and budget, not the ones it ran with
        spec = dataclasses.replace(_spec_of(result), irl_overrides=dict(irl_overrides or {}),
                                   learner_overrides=dict(learner_overrides or {}))
        reason = stale_reason(result, spec, features)
        if reason is None:
            rows.append(result)
        else:
            print(f"[experiments] {path.name} left out of the table ({reason}): run it again to include it",
                  flush=True)
    return rows


def table_tasks(tasks: Sequence[str], rows: Sequence[dict[str, Any]]) -> list[str]:
    """The tasks the folder's table covers: this call's, then those of the other rows (earlier calls'
    cells), so a call for one task keeps the others' rows."""
    return [*tasks, *sorted({str(row["env_id"]) for row in rows} - set(tasks))]


def _references(tasks: Sequence[str], out: Path) -> dict[str, dict[str, Any]]:
    """Random-policy and expert returns per task, kept in ``out/references.json`` with the SHA-256 of the
    expert they were measured with, and measured again when the shipped expert is another one."""
    from feature4irl_ros.core.experts import shipped_expert_sha256

    path = out / "references.json"
    references: dict[str, dict[str, Any]] = json.loads(path.read_text()) if path.exists() else {}
    for env_id in tasks:
        digest = shipped_expert_sha256(env_id)
        if references.get(env_id, {}).get("expert_sha256") != digest:
            if env_id in references:
                print(f"[experiments] {env_id}: measuring the random and expert returns again (the shipped expert "
                      f"is not the one {path} was measured with)", flush=True)
            references[env_id] = {**reference_returns(env_id), "expert_sha256": digest}
            path.write_text(json.dumps(references, indent=2) + "\n")
    return references


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("experiments", help="reproduce Table II: feature methods × tasks × seeds",
                                   epilog=f"Bags and experts: {locate.SHIPPED_DIR_HELP}")
    parser.add_argument("--name", default=None, help="results/<name>/ (default full or quick)")
    parser.add_argument("--quick", action="store_true", help="reduced grid (≤ 15 min on 2 cores)")
    parser.add_argument("--tasks", nargs="+", default=None, choices=tasks_with("experiments"),
                        help="default: the paper's Table II tasks (" + ", ".join(paper_tasks()) + ")")
    parser.add_argument("--methods", nargs="+", default=None, choices=METHODS)
    parser.add_argument("--seeds", nargs="+", type=int, default=None)
    parser.add_argument("--retrain", default="warm", choices=("warm", "fresh"))
    parser.add_argument("--backend", default="local", choices=("local", "ray"))
    parser.add_argument("--address", default=None, help="Ray cluster address (default: start a local one)")
    parser.add_argument("--workers", type=int, default=None, help="local processes (default: CPU count)")
    parser.add_argument("--irl", nargs="+", default=[], metavar="KEY=VALUE",
                        help="IrlConfig fields over the task table's, e.g. theta_init=zero learning_rate=0.1 "
                             "(VALUE as JSON, else text; not the budget, which the grid sets); stored in each "
                             "cell's config, so use its own --name")
    parser.add_argument("--learner", nargs="+", default=[], metavar="KEY=VALUE",
                        help="LearnerConfig fields (n_envs, gamma, net_arch, normalize_observations, ...) or SB3 "
                             "arguments (n_steps, gae_lambda, policy_kwargs, ...) over the task table's learner; "
                             "not timesteps_per_epoch (the grid's budget) nor retrain (--retrain); stored in each "
                             "cell's config, so use its own --name")
    parser.set_defaults(func=_run)


def grid_learner_overrides(pairs: Sequence[str]) -> dict[str, Any]:
    """``--learner KEY=VALUE`` pairs as LearnerConfig overrides; the grid's own fields are an InputError."""
    overrides = learner_config_overrides(pairs, "--learner")
    fixed = sorted({"retrain", "timesteps_per_epoch"} & {*overrides, *overrides.get("algo_kwargs", {})})
    if fixed:
        raise InputError(f"--learner {', '.join(fixed)}: the grid sets these (its budget and --retrain); "
                         "give the others, e.g. n_envs=1 normalize_observations=true")
    return overrides


def check_learner_fits(learner: Any, env_id: str) -> None:
    """A learner that cannot act in ``env_id`` (SAC on discrete actions) is an error before any cell runs."""
    import gymnasium as gym

    from feature4irl_ros.core.learners import check_algo_fits

    env = gym.make(env_id)
    try:
        check_algo_fits(learner, env.action_space)
    finally:
        env.close()


def table_label(results: list[dict[str, Any]], tasks: list[str], *, quick: bool, retrain: str,
                irl_overrides: dict[str, Any] | None = None, learner_overrides: dict[str, Any] | None = None) -> str:
    """The table's heading: grid kind, the seeds its rows hold (earlier calls' cells included), budgets
    and any ``--irl`` and ``--learner`` overrides."""
    budgets = "; ".join(f"{t} {b['epochs']} epochs × {b['timesteps_per_epoch']} steps, stop at rel. gap "
                        f"{b['stop_rel_gap']}" + (f", ≤ {b['max_wall_s']} s" if b["max_wall_s"] else "")
                        for t in tasks for b in [grid_budget(t, quick=quick)])
    seeds = ", ".join(map(str, sorted({int(r["seed"]) for r in results})))
    kind = "QUICK grid (reduced budget, not comparable to the paper's)" if quick else "full grid"
    changed = overrides_label(irl_overrides) + overrides_label(learner_overrides, section="learner")
    return f"{kind}, seeds {seeds or 'none'}, retrain {retrain}{changed}; budgets per run: {budgets}"


def _run(args: argparse.Namespace) -> int:
    import sys

    quick = bool(args.quick)
    tasks = args.tasks or paper_tasks()
    methods = args.methods or (["linear", "proposed"] if quick else list(METHODS))
    runnable = [(t, m) for t in tasks for m in methods if m != "hand-picked" or task_settings(t)["features"].get(m)]
    for env_id, method in sorted({(t, m) for t in tasks for m in methods} - set(runnable)):
        print(f"[experiments] {env_id}: no '{method}' list in the task table, that cell is left out", flush=True)
    seeds = args.seeds or ([0] if quick else [0, 1, 2])
    irl_overrides = irl_config_overrides(args.irl, "--irl", fixed=GRID_IRL_FIELDS)
    learner_overrides = grid_learner_overrides(args.learner)
    name = args.name or ("quick" if quick else "full")
    specs = [spec for spec in make_grid(tasks, methods, seeds, quick=quick, retrain=args.retrain,
                                        irl_overrides=irl_overrides, learner_overrides=learner_overrides)
             if (spec.env_id, spec.method) in runnable]
    for spec in {spec.env_id: spec for spec in specs}.values():
        # a value the configs reject (theta_init=sideways, SAC on CartPole) fails here, before any cell runs
        check_learner_fits(run_configs(spec)[1], spec.env_id)
    out = locate.work_dir() / "results" / name
    out.mkdir(parents=True, exist_ok=True)
    print(f"[experiments] {len(specs)} runs -> {out} (backend {args.backend})", flush=True)

    def report(result: dict[str, Any]) -> None:
        print(f"[experiments] {result['env_id']:12s} {result['method']:12s} seed {result['seed']}: "
              f"{result['true_return_mean']:8.1f} ± {result['true_return_std']:6.1f}  "
              f"W2d {result['wasserstein_2d']:.3f}  {result['wall_s']:.0f} s", flush=True)

    features = CellFeatures()
    results = run_grid(specs, out, backend=args.backend, workers=args.workers, address=args.address, on_result=report,
                       features=features)
    results += earlier_cells(out, tasks_with("experiments"), skip={spec.name for spec in specs}, features=features,
                             irl_overrides=irl_overrides, learner_overrides=learner_overrides)
    covered = table_tasks(tasks, results)
    label = table_label(results, covered, quick=quick, retrain=args.retrain, irl_overrides=irl_overrides,
                        learner_overrides=learner_overrides)
    references = _references(covered, out)
    write_results(results, out, label=label, command="feature4irl " + " ".join(sys.argv[1:]), references=references)
    print((out / "table.md").read_text())
    return 0
