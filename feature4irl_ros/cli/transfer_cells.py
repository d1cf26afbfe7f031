"""The cells of ``feature4irl transfer``: what each one runs (in a worker process) and what it stores.

- ``random``, ``expert``: a policy as-is in one condition (the normalisation's floor and the expert);
  seed-independent (random actions come from seed 0, the expert acts deterministically), so one cell
  per condition;
- ``irl``: one MaxEnt IRL run per (task, seed) on the shipped nominal bag with the proposed features
  (the experiments grid's cell, ``experiments.run_one``); stores the features and θ. ``--irl-from DIR``
  takes it from a grid's stored cell of the same spec instead (:func:`irl_from_grid`);
- ``ours``: a fresh learner retrained B steps in one condition on the ``irl`` cell's reward (waits on it);
- ``ceiling``: the same learner, seed and B on the true reward;
- ``bc``, ``gail``, ``airl``: imitation's methods in the peer venv (``transfer_peers``), one
  cell per (task, method, seed) covering every condition.

Every cell returns ``{"cell", "name", "env_id", "method", "seed", "conditions": {name: record},
"config", "wall_s", ...}``, a record being :func:`feature4irl_ros.core.transfer.evaluation_record`'s.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from feature4irl_ros.cli.experiments import (
    CellFeatures,
    RunSpec,
    bag_sha256,
    config_matches,
    config_record,
    returned_reward_of,
    run_configs,
    stale_reason,
)
from feature4irl_ros.cli.transfer_peers import peer_options
from feature4irl_ros.errors import InputError

REFERENCES = ("random", "expert")
RETRAINED = ("ours", "ceiling")
PEERS = ("bc", "gail", "airl")
METHODS = (*REFERENCES, *RETRAINED, *PEERS)


@dataclass(frozen=True)
class Cell:
    """One unit of the study. ``conditions``: ``Condition.to_dict()`` of each condition it evaluates
    (one for reference and retrain cells, all for peer cells, none for ``irl``)."""

    env_id: str
    method: str
    seed: int
    conditions: tuple[dict[str, Any], ...] = ()
    retrain_steps: int = 0
    irl_budget: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        where = f"-{self.conditions[0]['name']}" if len(self.conditions) == 1 else ""
        return f"{self.env_id}-{self.method}{where}-seed{self.seed}"

    @property
    def irl_cell(self) -> Cell:
        """The ``irl`` cell whose reward an ``ours`` cell retrains on."""
        return Cell(self.env_id, "irl", self.seed, irl_budget=self.irl_budget)

    def irl_spec(self) -> RunSpec:
        return RunSpec(self.env_id, "proposed", self.seed, **self.irl_budget)

    def to_dict(self) -> dict[str, Any]:
        return json.loads(json.dumps(dataclasses.asdict(self)))

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Cell:
        return cls(**{**data, "conditions": tuple(data.get("conditions", ()))})


def learner_config(env_id: str) -> Any:
    """The task table's ``irl`` learner (algo, hyperparameters): the retrained learner of ours and the ceiling."""
    from feature4irl_ros.core.learners import LearnerConfig

    return LearnerConfig.from_task(env_id)


def _without_overrides(cell: dict[str, Any]) -> dict[str, Any]:
    """``cell`` less its ``--irl`` overrides as given: the IrlConfig they set is compared instead
    (``config_record``), so ``--irl theta_init=zero`` and a task table that says ``zero`` are one reward."""
    budget = {key: value for key, value in cell.get("irl_budget", {}).items() if key != "irl_overrides"}
    return {**cell, "irl_budget": budget}


def cell_config(cell: Cell) -> dict[str, Any]:
    """What a cached cell must still match to be reused (the cell itself and the settings it ran with)."""
    config: dict[str, Any] = {"cell": _without_overrides(cell.to_dict())}
    if cell.method == "irl":
        config.update(config_record(cell.irl_spec()))
    elif cell.method in (*RETRAINED, "airl"):
        config["learner"] = learner_config(cell.env_id).to_dict()
    if cell.method == "ours":
        config["reward"] = config_record(cell.irl_spec())
    if cell.method in PEERS:
        options = peer_options(cell.env_id)
        if options:  # only where the task table sets any, so the peer cells of before still match
            config["peer_options"] = options
    return json.loads(json.dumps(config))


def cell_inputs(cell: Cell) -> dict[str, Any]:
    """Checksums of the shipped files the cell reads: the bag (IRL, ours and the peers train on its
    demonstrations) or the expert's policy.zip (the expert cells)."""
    from feature4irl_ros.core.experts import shipped_expert_sha256

    inputs: dict[str, Any] = {}
    if cell.method in ("irl", "ours", *PEERS):
        inputs["bag_sha256"] = bag_sha256(cell.env_id)
    if cell.method == "expert":
        inputs["expert_sha256"] = shipped_expert_sha256(cell.env_id)
    return inputs


def cached(cell: Cell, cells_dir: Path) -> dict[str, Any] | None:
    """The stored result of ``cell`` when it exists and its config and inputs still match, else None
    (a cell that predates ``inputs``, sixth session of 2026-12-17, is compared by its config alone)."""
    path = cells_dir / f"{cell.name}.json"
    if not path.is_file():
        return None
    result: dict[str, Any] = json.loads(path.read_text())
    if "inputs" in result and result["inputs"] != cell_inputs(cell):
        return None
    stored = result.get("config")
    if isinstance(stored, dict) and isinstance(stored.get("cell"), dict):  # cells before the effective compare
        stored = {**stored, "cell": _without_overrides(stored["cell"])}
    return result if config_matches(stored, cell_config(cell)) else None


def same_reward_settings(cell: Cell, irl_budget: dict[str, Any]) -> bool:
    """Whether an ``irl`` or ``ours`` cell learned its reward with the IrlConfig that ``irl_budget`` (this
    run's, ``--irl`` included) sets today: the values compared, not the overrides as they were given."""
    today = Cell(cell.env_id, "irl", cell.seed, irl_budget=dict(irl_budget))
    return config_matches(config_record(cell.irl_spec()), config_record(today.irl_spec()))


def _conditions(cell: Cell) -> list[Any]:
    from feature4irl_ros.core.perturbation import Condition

    return [Condition.from_dict(c) for c in cell.conditions]


def _result(cell: Cell, start: float, conditions: dict[str, dict[str, Any]], **extra: Any) -> dict[str, Any]:
    return {"cell": cell.to_dict(), "name": cell.name, "env_id": cell.env_id, "method": cell.method,
            "seed": cell.seed, "conditions": conditions, **extra, "config": cell_config(cell),
            "inputs": cell_inputs(cell), "wall_s": time.perf_counter() - start}


def expert_policy(env_id: str) -> Any:
    """The shipped expert's deterministic policy."""
    from functools import partial

    from feature4irl_ros.core.experts import shipped_expert

    return partial(shipped_expert(env_id).act, deterministic=True)


def run_reference(cell_dict: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """``random`` or ``expert`` as-is in the cell's condition."""
    import torch

    from feature4irl_ros.core.evaluation import random_policy
    from feature4irl_ros.core.transfer import evaluate_in

    torch.set_num_threads(1)
    cell, start = Cell.from_dict(cell_dict), time.perf_counter()
    (condition,) = _conditions(cell)
    policy = random_policy(cell.env_id, cell.seed) if cell.method == "random" else expert_policy(cell.env_id)
    return _result(cell, start, {condition.name: evaluate_in(policy, cell.env_id, condition)})


IRL_KEYS = ("features", "feature_set_id", "reward", "best_epoch", "epoch_returns", "env_steps", "irl_wall_s",
            "demo_episodes", "true_return_mean", "true_return_std", "test_seeds")


def run_irl(cell_dict: dict[str, Any], out_dir: str) -> dict[str, Any]:
    """The reward of ``ours``: the experiments grid's proposed-features cell on the nominal shipped bag."""
    from feature4irl_ros.cli.experiments import run_one

    cell, start = Cell.from_dict(cell_dict), time.perf_counter()
    grid = run_one(dataclasses.asdict(cell.irl_spec()), out_dir)
    return _result(cell, start, {}, irl={key: grid[key] for key in IRL_KEYS})


def irl_from_grid(cell: Cell, grid_dir: Path, features: CellFeatures) -> tuple[dict[str, Any] | None, str]:
    """The ``irl`` cell's result from ``grid_dir/cells/<spec>.json``, an experiments grid's cell of the
    same spec (what :func:`run_irl` would run), when it is still valid for today's task table, selection
    and bag; else None. The string says where it came from or why it was not taken."""
    spec = cell.irl_spec()
    path = grid_dir / "cells" / f"{spec.name}.json"
    if not path.is_file():
        return None, f"no {path}"
    grid: dict[str, Any] = json.loads(path.read_text())
    reason = stale_reason(grid, spec, features)
    if reason is None and "bag_sha256" not in grid:
        reason = "it predates the bag checksum, so which recording it read is unknown"
    if reason is None and "reward" not in grid:
        reason = "it holds no learned reward (it predates the reward record)"
    if reason is None:
        stored, today = returned_reward_of(grid.get("config")), run_configs(spec)[0].returned_reward
        if stored != today:
            reason = f"it handed on the {stored} reward, the settings ask for {today} (irl.returned_reward)"
    if reason is not None:
        return None, f"{path} not taken: {reason}"
    result = _result(cell, time.perf_counter(), {}, irl={key: grid[key] for key in IRL_KEYS}, irl_from=str(path))
    result.update(wall_s=grid["wall_s"], ran_on=grid.get("ran_on", {}))
    return result, f"taken from {path}"


def run_retrain(cell_dict: dict[str, Any], out_dir: str, irl_result: dict[str, Any] | None = None) -> dict[str, Any]:
    """``ours`` (on ``irl_result``'s reward) or ``ceiling`` (true reward) in the cell's condition."""
    from feature4irl_ros.core.transfer import LearnedReward, retrain

    cell, start = Cell.from_dict(cell_dict), time.perf_counter()
    (condition,) = _conditions(cell)
    reward = None
    if cell.method == "ours":
        if irl_result is None:
            raise ValueError("an ours cell needs its irl cell's result")
        reward = LearnedReward.from_dict(irl_result["irl"]["reward"])
    record = retrain(cell.env_id, learner_config(cell.env_id), steps=cell.retrain_steps, seed=cell.seed,
                     condition=condition, reward=reward, progress_label=f"transfer {cell.name}")
    extra = {"reward": reward.to_dict()} if reward is not None else {}
    return _result(cell, start, {condition.name: record}, **extra)


def make_cells(env_id: str, methods: Sequence[str], seeds: Sequence[int], conditions: Sequence[Any], *,
               retrain_steps: int, irl_budget: dict[str, Any]) -> list[Cell]:
    """Every cell of one task: references per condition, irl per seed, retrains per (seed, condition),
    peers per seed."""
    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        raise InputError(f"unknown method(s) {unknown}: choose from {', '.join(METHODS)}")
    every = tuple(c.to_dict() for c in conditions)
    cells = [Cell(env_id, method, 0, (c,)) for method in REFERENCES if method in methods for c in every]
    for seed in seeds:
        if "ours" in methods:
            cells.append(Cell(env_id, "irl", seed, irl_budget=dict(irl_budget)))
        cells += [Cell(env_id, method, seed, (c,), retrain_steps=retrain_steps,
                       irl_budget=dict(irl_budget) if method == "ours" else {})
                  for method in RETRAINED if method in methods for c in every]
        cells += [Cell(env_id, method, seed, every, retrain_steps=retrain_steps)
                  for method in PEERS if method in methods]
    return cells
