"""The experiment grid: a 2-run grid on the local process pool and on a local Ray instance."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from feature4irl_ros.cli.experiments import (
    RunSpec,
    config_matches,
    config_record,
    markdown_table,
    run_grid,
    summarise,
    table_label,
    write_results,
)
from feature4irl_ros.errors import InputError

TINY = {"epochs": 1, "timesteps_per_epoch": 256, "num_rollouts": 2}


def _two_runs() -> list[RunSpec]:
    return [RunSpec("CartPole-v1", "linear", 0, **TINY), RunSpec("CartPole-v1", "hand-picked", 0, **TINY)]


def _check(results: list[dict], out: Path) -> None:
    assert [r["method"] for r in results] == ["linear", "hand-picked"]  # the specs' order, whichever ended first
    for result in results:
        assert len(result["test_seeds"]) == 10 and min(result["test_seeds"]) >= 1_000_000
        assert result["env_steps"] >= 256 and result["demo_episodes"] == 200
        assert (out / "cells" / f"{result['env_id']}-{result['method']}-seed0.json").is_file()
    assert [r["features"] for r in results if r["method"] == "linear"] == [["s0", "s1", "s2", "s3"]]


@pytest.mark.slow
def test_local_backend_runs_the_grid_and_writes_results(tmp_path: Path, capfd: pytest.CaptureFixture) -> None:
    results = run_grid(_two_runs(), tmp_path, backend="local", workers=2)
    _check(results, tmp_path)
    # the workers report every epoch while they run
    assert "CartPole-v1-linear-seed0: epoch 1/1, true return" in capfd.readouterr().out
    write_results(results, tmp_path, label="test grid", command="pytest")
    saved = json.loads((tmp_path / "results.json").read_text())
    assert saved["summary"]["CartPole-v1"]["linear"]["n"] == 1 and "torch" in saved["versions"]
    table = (tmp_path / "table.md").read_text()
    assert "| CartPole-v1 |" in table and "paper 8.4" in table
    assert (tmp_path / "fig3_returns.png").stat().st_size > 0 and (tmp_path / "fig4_wasserstein.png").is_file()
    # a second call finds every cell done and recomputes nothing
    again = run_grid(_two_runs(), tmp_path, backend="local", workers=2)
    def canonical(rows: list[dict]) -> list[str]:
        return sorted(json.dumps(r, sort_keys=True) for r in rows)

    assert canonical(again) == canonical(results)
    # a cell whose stored settings no longer match the task table is run again, not reused
    cell = tmp_path / "cells" / "CartPole-v1-linear-seed0.json"
    stale = json.loads(cell.read_text())
    assert stale["config"]["learner"]["algo_kwargs"]["n_steps"] == 64  # the task table's learner_kwargs
    stale["config"]["learner"]["algo_kwargs"]["n_steps"] = 2048
    stale["true_return_mean"] = -1.0
    cell.write_text(json.dumps(stale))
    rerun = run_grid(_two_runs()[:1], tmp_path, backend="local", workers=1)
    assert rerun[0]["true_return_mean"] != -1.0 and rerun[0]["config"]["learner"]["algo_kwargs"]["n_steps"] == 64


@pytest.mark.slow
@pytest.mark.xdist_group("ray")  # one Ray instance at a time under pytest-xdist
def test_ray_backend_runs_the_grid_on_a_local_instance(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="install the extra: bash tools/setup.sh --extras ray")
    results = run_grid(_two_runs(), tmp_path, backend="ray")
    _check(results, tmp_path)
    assert "CartPole-v1" in markdown_table(summarise(results), label="ray")


def test_unknown_backend_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="unknown backend 'dask'"):
        run_grid(_two_runs(), tmp_path, backend="dask")


def test_a_cached_cell_matches_only_while_its_settings_do() -> None:
    current = config_record(RunSpec("Acrobot-v1", "proposed", 0, **TINY))
    assert config_matches(current, current)
    # a cell written before theta_init existed ran the default (uniform) init: still a match
    current["irl"]["theta_init"] = "uniform"
    older = json.loads(json.dumps(current))
    del older["irl"]["theta_init"]
    assert config_matches(older, current)
    as_zero = json.loads(json.dumps(current))
    as_zero["irl"]["theta_init"] = "zero"
    assert not config_matches(older, as_zero)
    changed = json.loads(json.dumps(current))
    changed["learner"]["algo_kwargs"]["n_steps"] += 1
    assert not config_matches(changed, current)
    removed_now = json.loads(json.dumps(current))
    removed_now["irl"]["obsolete_setting"] = 1
    assert not config_matches(removed_now, current) and not config_matches(None, current)


def test_a_transfer_cell_that_predates_a_setting_still_matches() -> None:
    from feature4irl_ros.cli.transfer_cells import Cell, cell_config

    cell = Cell("Pendulum-v1", "ours", 0, ({"name": "nominal", "perturb": {}, "reset_noise": 1.0},),
                retrain_steps=40_000, irl_budget={"epochs": 6, "timesteps_per_epoch": 5000})
    current = cell_config(cell)
    older = json.loads(json.dumps(current))
    del older["reward"]["irl"]["action_features"]  # written before the setting existed: its default ran
    assert config_matches(older, current)
    other = json.loads(json.dumps(current))
    other["reward"]["irl"]["action_features"] = "squares"
    assert not config_matches(older, other)


def test_a_transfer_cell_of_another_bag_or_expert_is_not_reused(tmp_path: Path) -> None:
    from feature4irl_ros.cli.transfer_cells import Cell, cached, cell_config, cell_inputs

    nominal = ({"name": "nominal", "perturb": {}, "reset_noise": 1.0},)
    for cell, key in ((Cell("Pendulum-v1", "expert", 0, nominal), "expert_sha256"),
                      (Cell("Pendulum-v1", "bc", 0, nominal), "bag_sha256")):
        inputs = cell_inputs(cell)
        assert list(inputs) == [key] and inputs[key]
        stored = {"config": cell_config(cell), "inputs": inputs}
        path = tmp_path / f"{cell.name}.json"
        path.write_text(json.dumps(stored))
        assert cached(cell, tmp_path) == stored
        path.write_text(json.dumps({**stored, "inputs": {key: "0" * 64}}))
        assert cached(cell, tmp_path) is None
        path.write_text(json.dumps({"config": cell_config(cell)}))  # made before inputs were stored
        assert cached(cell, tmp_path) is not None


def test_the_normalised_score_puts_random_at_0_and_the_expert_at_1() -> None:
    from feature4irl_ros.cli.experiments import reference_returns

    references = {"CartPole-v1": reference_returns("CartPole-v1")}
    assert references["CartPole-v1"]["expert"] == 500.0 and references["CartPole-v1"]["random"] < 50
    row = {"env_id": "CartPole-v1", "true_return_mean": 0.0, "wasserstein_2d": 0.1, "env_steps": 1000, "wall_s": 5}
    runs = [{**row, "method": "linear", "true_return_mean": references["CartPole-v1"]["random"]},
            {**row, "method": "proposed", "true_return_mean": 500.0}]
    table = summarise(runs, references)
    assert table["CartPole-v1"]["linear"]["normalised"] == pytest.approx(0.0)
    assert table["CartPole-v1"]["proposed"]["normalised"] == pytest.approx(1.0)
    assert "| CartPole-v1 | 0.00 (1e+03 steps, 5 s) | — | — | — | 1.00 (1e+03 steps, 5 s) |" in \
        markdown_table(table, label="test")


def test_references_of_another_expert_are_measured_again(tmp_path: Path, capsys) -> None:
    """references.json keeps the expert's SHA-256: a retrained shipped expert gets its own 1 of the score."""
    from feature4irl_ros.cli.experiments import _references

    (tmp_path / "references.json").write_text(json.dumps({"CartPole-v1": {"random": 20.0, "expert": 123.0}}))
    fresh = _references(["CartPole-v1"], tmp_path)["CartPole-v1"]
    assert fresh["expert"] == 500.0 and len(fresh["expert_sha256"]) == 64
    assert "measuring the random and expert returns again" in capsys.readouterr().out
    assert json.loads((tmp_path / "references.json").read_text())["CartPole-v1"] == fresh
    assert _references(["CartPole-v1"], tmp_path)["CartPole-v1"] == fresh  # kept while the expert is the same
    assert "again" not in capsys.readouterr().out


def test_earlier_cells_of_the_same_tasks_join_the_table_while_their_config_matches(tmp_path: Path) -> None:
    import dataclasses

    from feature4irl_ros.cli.experiments import CellFeatures, earlier_cells

    (tmp_path / "cells").mkdir()
    specs = [RunSpec("CartPole-v1", "linear", 1, **TINY), RunSpec("CartPole-v1", "all", 0, **TINY),
             RunSpec("Acrobot-v1", "linear", 0, **TINY), RunSpec("CartPole-v1", "random", 0, **TINY),
             RunSpec("CartPole-v1", "proposed", 0, **TINY), RunSpec("CartPole-v1", "proposed", 1, **TINY)]
    features = CellFeatures()
    for spec in specs:
        cell = {**dataclasses.asdict(spec), "config": config_record(spec), "features": features(spec)}
        if spec.method == "random":  # the task table changed since this cell ran
            cell["config"]["irl"]["epochs"] = 99
        if spec.seed == 1 and spec.method == "proposed":  # the selection gives another set today
            cell["features"] = ["s0"]
        (tmp_path / "cells" / f"{spec.name}.json").write_text(json.dumps(cell))
    rows = earlier_cells(tmp_path, ["CartPole-v1"], skip={"CartPole-v1-all-seed0"})
    assert [(r["method"], r["seed"]) for r in rows] == [("linear", 1), ("proposed", 0)]
    # a cell that read another recording of the bag is stale; one made before the checksum counts as is
    linear = tmp_path / "cells" / f"{specs[0].name}.json"
    stored = json.loads(linear.read_text())
    linear.write_text(json.dumps({**stored, "bag_sha256": {"CartPole-v1.mcap": "0" * 64}}))
    assert [(r["method"], r["seed"]) for r in earlier_cells(tmp_path, ["CartPole-v1"], skip=set())] == \
        [("all", 0), ("proposed", 0)]
    linear.write_text(json.dumps({**stored, "bag_sha256": features.bag_sha256("CartPole-v1")}))
    assert ("linear", 1) in [(r["method"], r["seed"]) for r in earlier_cells(tmp_path, ["CartPole-v1"], skip=set())]
    assert features(specs[4]) == ["s0*s2", "s2^2", "s1^2", "s1*s3"]  # the shipped bag's proposed set


def test_the_table_covers_the_tasks_of_earlier_calls_too() -> None:
    """A call for one task into a folder keeps the other tasks' rows: the table's tasks are this call's,
    then those of the rows (earlier calls' cells, which ``earlier_cells`` takes of grid tasks only)."""
    from feature4irl_ros.cli.experiments import table_tasks

    rows = [{"env_id": env_id} for env_id in ("Acrobot-v1", "CartPole-v1", "Pendulum-v1", "Acrobot-v1")]
    assert table_tasks(["CartPole-v1"], rows) == ["CartPole-v1", "Acrobot-v1", "Pendulum-v1"]
    assert table_tasks(["Pendulum-v1", "Acrobot-v1"], rows) == ["Pendulum-v1", "Acrobot-v1", "CartPole-v1"]


def test_the_table_heading_names_every_seed_its_rows_hold() -> None:
    rows = [{"seed": 0}, {"seed": 2}, {"seed": 1}, {"seed": 0}]  # this call's seed 0 and earlier cells
    label = table_label(rows, ["CartPole-v1"], quick=False, retrain="warm")
    assert label.startswith("full grid, seeds 0, 1, 2, retrain warm; budgets per run: CartPole-v1 ")
    assert "None" not in label


def test_irl_overrides_enter_the_config_and_keep_cells_apart(tmp_path: Path) -> None:
    import dataclasses

    from feature4irl_ros.cli.experiments import CellFeatures, earlier_cells, run_configs

    zero = RunSpec("CartPole-v1", "linear", 0, **TINY, irl_overrides={"theta_init": "zero", "learning_rate": 0.1})
    irl, _ = run_configs(zero)
    assert (irl.theta_init, irl.learning_rate, irl.epochs) == ("zero", 0.1, 1)  # the budget still the spec's
    plain = RunSpec("CartPole-v1", "linear", 1, **TINY)
    # an override that equals the table's value runs the table's config
    same = RunSpec("CartPole-v1", "linear", 2, **TINY, irl_overrides={"theta_init": "uniform"})
    assert not config_matches(config_record(zero), config_record(dataclasses.replace(zero, irl_overrides={})))
    (tmp_path / "cells").mkdir()
    features = CellFeatures()
    for spec in (zero, plain, same):
        cell = {**dataclasses.asdict(spec), "config": config_record(spec), "features": features(spec)}
        (tmp_path / "cells" / f"{spec.name}.json").write_text(json.dumps(cell))
    # a cell written before the field existed ran without overrides
    old = json.loads((tmp_path / "cells" / f"{plain.name}.json").read_text())
    del old["irl_overrides"]
    (tmp_path / "cells" / f"{plain.name}.json").write_text(json.dumps(old))
    assert [r["seed"] for r in earlier_cells(tmp_path, ["CartPole-v1"], skip=set())] == [1, 2]
    with_zero = earlier_cells(tmp_path, ["CartPole-v1"], skip=set(), irl_overrides=dict(zero.irl_overrides))
    assert [r["seed"] for r in with_zero] == [0]
    label = table_label(with_zero, ["CartPole-v1"], quick=False, retrain="warm", irl_overrides=zero.irl_overrides)
    assert "; IRL learning_rate = 0.1; IRL theta_init = zero; budgets" in label


@pytest.mark.parametrize("flag, pair, expected", [
    ("--irl", "epochs=3", "--irl 'epochs=3': write KEY=VALUE, KEY one of "),  # the budget is the grid's
    ("--irl", "theta=zero", "--irl 'theta=zero': write KEY=VALUE, KEY one of "),
    ("--irl", "theta_init=sideways", "unknown theta_init 'sideways'"),
    ("--learner", "retrain=fresh", "--learner retrain: the grid sets these"),
    ("--learner", "timesteps_per_epoch=5", "--learner timesteps_per_epoch: the grid sets these"),
    ("--learner", "algo=sac", "SAC needs continuous (Box) actions"),
    ("--learner", "n_steps", "--learner 'n_steps': write KEY=VALUE"),
])
def test_bad_overrides_fail_before_any_cell_runs(flag: str, pair: str, expected: str) -> None:
    import subprocess
    import sys

    from feature4irl_ros import locate

    name = f"test-bad{flag.replace('-', '_')}-{pair.partition('=')[0]}"
    done = subprocess.run([sys.executable, "-m", "feature4irl_ros.cli", "experiments", "--name", name, "--quick",
                           "--tasks", "CartPole-v1", flag, pair], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "feature4irl experiments: error: " + expected in done.stderr, done.stderr
    assert "Traceback" not in done.stderr and not (locate.work_dir() / "results" / name).exists()
    if pair.startswith("epochs"):
        assert "theta_init" in done.stderr and "epochs," not in done.stderr


def test_learner_overrides_enter_the_config_and_keep_cells_apart(tmp_path: Path) -> None:
    import dataclasses

    from feature4irl_ros.cli.experiments import CellFeatures, earlier_cells, grid_learner_overrides, run_configs

    overrides = grid_learner_overrides(["n_envs=1", "normalize_observations=true", "n_steps=128",
                                        'policy_kwargs={"activation_fn":"relu"}'])
    zoo = RunSpec("CartPole-v1", "linear", 0, **TINY, learner_overrides=overrides)
    _, learner = run_configs(zoo)
    assert (learner.n_envs, learner.normalize_observations, learner.timesteps_per_epoch) == (1, True, 256)
    assert learner.algo_kwargs["n_steps"] == 128 and learner.algo_kwargs["policy_kwargs"] == {"activation_fn": "relu"}
    assert learner.algo_kwargs["gae_lambda"] == run_configs(dataclasses.replace(zoo, learner_overrides={}))[1] \
        .algo_kwargs["gae_lambda"]  # the task table's other SB3 arguments stay
    plain = RunSpec("CartPole-v1", "linear", 1, **TINY)
    (tmp_path / "cells").mkdir()
    features = CellFeatures()
    for spec in (zoo, plain):
        cell = {**dataclasses.asdict(spec), "config": config_record(spec), "features": features(spec)}
        (tmp_path / "cells" / f"{spec.name}.json").write_text(json.dumps(cell))
    assert [r["seed"] for r in earlier_cells(tmp_path, ["CartPole-v1"], skip=set())] == [1]
    with_zoo = earlier_cells(tmp_path, ["CartPole-v1"], skip=set(), learner_overrides=overrides)
    assert [r["seed"] for r in with_zoo] == [0]
    label = table_label(with_zoo, ["CartPole-v1"], quick=False, retrain="warm", learner_overrides=overrides)
    assert "; learner n_envs = 1; learner n_steps = 128; learner normalize_observations = True; learner " \
           "policy_kwargs = {'activation_fn': 'relu'}; budgets" in label
