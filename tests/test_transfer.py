"""``feature4irl transfer``: a tiny CartPole study end to end and its resume, the up-front errors, the
cells, the job runner's dependencies, and a two-node Ray cluster on 127.0.0.1."""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
from helpers.processes import children_of, command_line, default_sigint, is_alive

from feature4irl_ros import locate
from feature4irl_ros.cli import main
from feature4irl_ros.cli.backend import Job, run_jobs
from feature4irl_ros.cli.transfer_cells import make_cells
from feature4irl_ros.cli.transfer_peers import PeerVenvMissingError, peers_python, run_streaming
from feature4irl_ros.cli.transfer_report import markdown_table, summarise
from feature4irl_ros.core.evaluation import normalised_score
from feature4irl_ros.core.perturbation import Condition, PerturbationError
from feature4irl_ros.core.transfer import conditions_of, expert_drop
from feature4irl_ros.errors import InputError

TINY = ["--env", "CartPole-v1", "--perturb", "length=0.75", "--seeds", "0", "--budget", "1024",
        "--irl-epochs", "1", "--irl-steps", "512", "--workers", "2"]


def _ran(out: Path) -> dict[str, float]:
    return {p.name: p.stat().st_mtime_ns for p in (out / "cells").iterdir()}


@pytest.mark.slow
def test_a_tiny_study_writes_every_number_and_a_rerun_reuses_its_cells(tmp_path: Path, capsys) -> None:
    out = tmp_path / "study"
    assert main(["transfer", *TINY, "--methods", "ours", "ceiling", "--out", str(out)]) == 0
    first = _ran(out)
    assert len(first) == 9  # random, expert × 2 conditions; irl; ours, ceiling × 2 conditions
    saved = json.loads((out / "results.json").read_text())
    assert saved["complete"] and {"torch", "gymnasium", "stable_baselines3"} <= set(saved["versions"])
    assert saved["settings"]["CartPole-v1"]["retrain_steps"] == 1024
    for cell in saved["cells"]:
        assert cell["seed"] == 0 and cell["wall_s"] > 0 and cell["ran_on"]["host"] and cell["ran_on"]["cpu"]
        assert cell["ran_on"]["finished_utc"].endswith("Z")
        for record in cell["conditions"].values():
            assert record["test_seeds"] == list(range(1_000_000, 1_000_010)) and len(record["returns"]) == 10
    by_name = {cell["name"]: cell for cell in saved["cells"]}
    irl = by_name["CartPole-v1-irl-seed0"]["irl"]
    assert irl["reward"]["features"]["selected_indices"] and len(irl["reward"]["theta"]) == len(irl["features"]) + 1
    ours = by_name["CartPole-v1-ours-length=0.75-seed0"]
    assert ours["reward"] == irl["reward"] and ours["conditions"]["length=0.75"]["env_steps"] >= 1024
    summary = saved["summary"]["CartPole-v1"]
    assert list(summary) == ["nominal", "length=0.75"]
    assert summary["nominal"]["methods"]["expert"]["normalised"] == pytest.approx(1.0)
    assert summary["length=0.75"]["expert_hurt"]  # the shipped expert: 500 → 29 (docs/transfer.md)
    assert "| ours |" in (out / "table.md").read_text() and (out / "transfer.png").stat().st_size > 0
    capsys.readouterr()
    assert main(["transfer", *TINY, "--methods", "ours", "ceiling", "--out", str(out)]) == 0
    assert "9 cells reused, 0 to run" in capsys.readouterr().out
    assert _ran(out) == first  # nothing retrained, no cell rewritten
    # a run of other methods into the same folder reports the earlier cells too
    assert main(["transfer", *TINY, "--methods", "random", "expert", "--out", str(out)]) == 0
    again = json.loads((out / "results.json").read_text())
    assert sorted(c["name"] for c in again["cells"]) == sorted(c["name"] for c in saved["cells"])


def test_an_unknown_key_fails_before_any_work_and_lists_the_valid_keys(tmp_path: Path, capsys) -> None:
    out = tmp_path / "never"
    assert main(["transfer", "--env", "Pendulum-v1", "--perturb", "mass=2", "--out", str(out)]) == 2
    error = capsys.readouterr().err
    assert "unknown perturbation key 'mass'" in error and "m, max_speed, max_torque" in error
    assert not out.exists()


def test_a_value_that_breaks_the_env_is_refused_up_front() -> None:
    from feature4irl_ros.cli.transfer import check_conditions

    with pytest.raises(PerturbationError, match="breaks the env"):
        check_conditions("Pendulum-v1", [Condition({"m": 1.5}), Condition({"l": 0.0})])


def test_peer_methods_without_the_peer_venv_name_the_setup_command(tmp_path: Path, monkeypatch, capsys) -> None:
    monkeypatch.setenv("FEATURE4IRL_PEERS_PYTHON", str(tmp_path / "no-venv" / "python"))
    with pytest.raises(PeerVenvMissingError, match=r"bash tools/setup_peers\.sh"):
        peers_python()
    out = tmp_path / "never"
    assert main(["transfer", "--env", "CartPole-v1", "--methods", "gail", "--out", str(out)]) == 2
    assert "bash tools/setup_peers.sh" in capsys.readouterr().err and not out.exists()


def test_the_default_methods_leave_the_peers_out_without_their_venv(tmp_path: Path, monkeypatch) -> None:
    from feature4irl_ros.cli.transfer import choose_methods

    monkeypatch.setenv("FEATURE4IRL_PEERS_PYTHON", str(tmp_path / "python"))
    methods, python, note = choose_methods(None, None)
    assert methods == ["random", "expert", "ours", "ceiling"] and python is None and "setup_peers" in note
    (tmp_path / "python").write_text("")
    assert choose_methods(None, None)[0][-3:] == ["bc", "gail", "airl"]


def test_cells_cover_each_method_condition_and_seed_once() -> None:
    conditions = conditions_of([{"perturb": {"m": 1.5}}, {"reset_noise": 2.0}, {"perturb": {"m": 1.5}}])
    assert [c.name for c in conditions] == ["nominal", "m=1.5", "reset_noise=2"]
    cells = make_cells("Pendulum-v1", ["random", "expert", "ours", "ceiling", "gail"], [0, 1], conditions,
                       retrain_steps=100, irl_budget={"epochs": 1, "timesteps_per_epoch": 10})
    names = [cell.name for cell in cells]
    assert len(names) == len(set(names)) == 3 * 2 + 2 * (1 + 3 * 2 + 1)
    ours = next(cell for cell in cells if cell.method == "ours")
    assert ours.irl_cell.name == "Pendulum-v1-irl-seed0" and ours.irl_cell.name in names
    gail = [cell for cell in cells if cell.method == "gail"]
    assert [len(cell.conditions) for cell in gail] == [3, 3]


def test_scores_and_drops() -> None:
    assert normalised_score(-143.0, -1200.0, -143.0) == pytest.approx(1.0)
    assert normalised_score(-1200.0, -1200.0, -143.0) == pytest.approx(0.0)
    assert expert_drop(500.0, 400.0) == pytest.approx(0.2) and expert_drop(-143.0, -241.0) == pytest.approx(98 / 143)
    rows = [{"env_id": "E", "method": m, "seed": s, "cell": {"conditions": [{"name": c}]},
             "conditions": {c: {"return_mean": v, "env_steps": 0}}}
            for m, s, c, v in [("random", 0, "nominal", 0.0), ("random", 0, "x=1", 10.0),
                               ("expert", 0, "nominal", 100.0), ("expert", 0, "x=1", 70.0),
                               ("ours", 0, "x=1", 50.0), ("ours", 1, "x=1", 70.0), ("ours", 0, "nominal", 90.0),
                               ("bc", 0, "x=1", 59.0), ("gail", 0, "x=1", 61.0), ("ceiling", 0, "x=1", 65.0),
                               ("gail", 0, "nominal", 100.0)]]
    summary = summarise(rows)
    table = summary["E"]
    assert table["x=1"]["methods"]["ours"]["mean"] == 60.0 and table["x=1"]["methods"]["ours"]["n"] == 2
    assert table["x=1"]["methods"]["ours"]["normalised"] == pytest.approx(50 / 90)
    assert table["x=1"]["expert_hurt"] and not table["nominal"]["expert_hurt"]
    # ours 50/90 against BC 49/90, GAIL 51/90 and 0.9 × the ceiling's 55/90 = 49.5/90; none where the expert holds
    assert table["x=1"]["targets"] == {"≥ BC": True, "≥ GAIL": False, "≥ 0.9 × ceiling": True}
    assert table["nominal"]["targets"] == {}
    row = "| ours' targets | — | ≥ BC met · ≥ GAIL missed · ≥ 0.9 × ceiling met |"
    assert row in markdown_table(summary, label="t")


def _square(x: int) -> dict[str, int]:
    return {"value": x * x}


def _plus(x: int, before: dict[str, int]) -> dict[str, int]:
    return {"value": before["value"] + x}


def _sleep(seconds: float) -> dict[str, float]:
    time.sleep(seconds)
    return {"slept": seconds}


def test_a_caller_interrupted_between_results_does_not_wait_for_the_running_jobs() -> None:
    """Ctrl-C while the caller stores a result closes the generator at its yield: the pool's running
    workers are stopped then, not waited for (the old code waited the slow job's full 60 s)."""
    jobs = [Job("quick", _sleep, (0.0,)), Job("slow", _sleep, (60.0,))]
    results = run_jobs(jobs, workers=2)
    key, _ = next(results)
    assert key == "quick"
    slow_workers = [p.pid for p in multiprocessing.active_children()]
    assert slow_workers
    start = time.monotonic()
    results.close()  # what the interpreter does to the generator when the caller's loop raises
    assert time.monotonic() - start < 15
    assert not [pid for pid in slow_workers if is_alive(pid)]


_CALLER_STATE = {"set_by": "import"}


def _caller_state() -> dict[str, str]:
    return dict(_CALLER_STATE)


def test_the_pool_spawns_its_workers_instead_of_forking_the_caller() -> None:
    """A forked worker inherits the caller's memory and threads: after a Ray call it segfaulted in its
    first import (docs/experiments.md). A spawned one starts from a fresh interpreter."""
    _CALLER_STATE["set_by"] = "the caller, after import"
    try:
        (_, result), = run_jobs([Job("state", _caller_state, ())], workers=1)
    finally:
        _CALLER_STATE["set_by"] = "import"
    assert result["set_by"] == "import"


def test_a_job_starts_after_the_job_it_waits_on_and_gets_its_result() -> None:
    jobs = [Job("b", _plus, (1,), after="a"), Job("a", _square, (3,)), Job("c", _plus, (5,), after="known")]
    results = dict(run_jobs(jobs, workers=2, done={"known": {"value": 100}}))
    assert {k: v["value"] for k, v in results.items()} == {"a": 9, "b": 10, "c": 105}
    assert all(v["ran_on"]["pid"] != os.getpid() for v in results.values())


@pytest.mark.slow
@pytest.mark.xdist_group("ray")  # one Ray instance at a time under pytest-xdist
def test_the_study_runs_on_both_nodes_of_a_two_node_ray_cluster(tmp_path: Path) -> None:
    pytest.importorskip("ray", reason="install the extra: bash tools/setup.sh --extras ray")
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, enable_token_auth=False,
                      head_node_args={"num_cpus": 1, "node_ip_address": "127.0.0.1", "include_dashboard": False})
    try:
        cluster.add_node(num_cpus=1, node_ip_address="127.0.0.1")
        cluster.wait_for_nodes()
        out = tmp_path / "ray"
        # The driver is a separate process, as a user's would be. Ray resolves a 127.0.0.1 address to the
        # machine's IP before connecting, where nodes bound to 127.0.0.1 do not listen; with its multi-node
        # flag off (a Linux driver needs no more of it) it keeps the loopback address.
        env = {**os.environ, "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0", "RAY_AUTH_MODE": "disabled"}
        # expert + random over the task table's CartPole conditions (nominal + 3): 8 one-CPU cells
        done = subprocess.run([sys.executable, "-m", "feature4irl_ros.cli", "transfer", "--env", "CartPole-v1",
                               "--methods", "expert", "--seeds", "0", "--backend", "ray", "--address", cluster.address,
                               "--out", str(out)], env=env, cwd=locate.import_root(), capture_output=True, text=True,
                              timeout=600, check=False)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
        cells = json.loads((out / "results.json").read_text())["cells"]
        assert len(cells) == 8
        nodes = {cell["ran_on"]["ray_node_id"] for cell in cells}
        assert nodes == {node.node_id for node in cluster.list_all_nodes()}
    finally:
        cluster.shutdown()


@pytest.mark.slow
@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["ctrl-c", "sigterm"])
def test_ctrl_c_or_sigterm_keeps_finished_cells_stops_the_workers_and_a_rerun_resumes(tmp_path: Path, signum: int,
                                                                                     code: int) -> None:
    # SIGTERM (kill, a service manager) takes Ctrl-C's path: without it the command dies at once and its
    # pool workers train on as orphans
    out = tmp_path / "study"
    argv = [str(Path(sys.executable).parent / "feature4irl"), "transfer", "--env", "CartPole-v1", "--perturb",
            "length=0.75", "--seeds", "0", "1", "--budget", "50000", "--workers", "2", "--out", str(out)]
    # the signal to the command only (not its process group): it must stop its own workers
    process = subprocess.Popen([*argv, "--methods", "random", "expert", "ceiling"], stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, start_new_session=True, preexec_fn=default_sigint)
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and len(list((out / "cells").glob("*.json"))) < 2:
            time.sleep(0.5)
        children = children_of(process.pid)
        # multiprocessing's resource tracker (a spawn pool starts one) is no worker: it exits once it
        # reads end-of-file from the command, which may be a moment after the command itself
        trackers = [pid for pid in children if "multiprocessing.resource_tracker" in command_line(pid)]
        workers = [pid for pid in children if pid not in trackers]
        assert workers and process.poll() is None, "the study finished before it could be interrupted"
        interrupted = time.monotonic()
        process.send_signal(signum)
        try:
            output = process.communicate(timeout=60)[0].decode()
        except subprocess.TimeoutExpired:
            process.send_signal(signal.SIGUSR1)  # the command prints every thread's stack (cli.main)
            time.sleep(3)
            os.killpg(process.pid, signal.SIGKILL)
            pytest.fail(f"the study did not exit within 60 s of signal {signum}; its output and stacks:\n"
                        + process.communicate()[0].decode()[-8000:])
        # promptly, not after the running ceiling cells (the kept cells below show none finished); 30 s
        # leaves room for the report and the teardown on a loaded machine (15.04 s seen at load ~3)
        assert time.monotonic() - interrupted < 30, output
        assert process.returncode == code and "interrupted:" in output and "rerun to resume" in output
        assert not [pid for pid in workers if is_alive(pid)], "workers outlived the interrupted study"
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(is_alive(pid) for pid in trackers):
            time.sleep(0.2)
        assert not [pid for pid in trackers if is_alive(pid)], "the resource tracker outlived the study by 10 s"
    finally:
        if process.poll() is None:  # a failed assertion above: leave nothing running for later tests
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    kept = sorted(p.stem for p in (out / "cells").glob("*.json"))
    saved = json.loads((out / "results.json").read_text())
    assert not saved["complete"] and sorted(c["name"] for c in saved["cells"]) == kept
    assert not any("-ceiling-" in name for name in kept)  # 50,000 steps take longer than the cheap cells
    rerun = subprocess.run([*argv, "--methods", "random", "expert"], capture_output=True, text=True, timeout=240)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f"{len(kept)} cells reused" in rerun.stdout


def test_a_peer_process_output_goes_to_its_log_as_it_comes_and_its_progress_lines_to_the_user(
        tmp_path: Path, capsys) -> None:
    log = tmp_path / "log.txt"
    script = ("import sys, time, pathlib; print('progress env_steps=2048 return=-900.0', flush=True); "
              "print('some library chatter', flush=True); log = pathlib.Path(sys.argv[1]); end = time.time() + 20\n"
              "while log.read_text().count(chr(10)) < 2 and time.time() < end: time.sleep(0.05)\n"
              "sys.exit(0 if log.read_text().count(chr(10)) == 2 else 5)")
    code, tail = run_streaming([sys.executable, "-c", script, str(log)], log, "Pendulum-v1-airl-seed0")
    assert code == 0  # the child saw both lines in the log while it still ran
    assert tail == ["progress env_steps=2048 return=-900.0", "some library chatter"]
    err = capsys.readouterr().err
    assert "[transfer] Pendulum-v1-airl-seed0: env_steps=2048 return=-900.0" in err
    assert "chatter" not in err
    code, tail = run_streaming([sys.executable, "-c", "import sys; print('boom'); sys.exit(3)"], log, "x")
    assert (code, tail) == (3, ["boom"])


def _study_options(**given: Any) -> argparse.Namespace:
    """The options ``study_settings`` reads, all unset but ``given``."""
    unset = dict.fromkeys(("perturb", "reset_noise", "irl_budget", "irl_epochs", "irl_steps", "budget", "irl"))
    return argparse.Namespace(**{**unset, **given})


def test_the_cartpole_study_runs_its_irl_without_the_grids_wall_time_cap() -> None:
    """The IRL cells' θ must not depend on the machine's load: CartPole's transfer entry drops the
    grid's 150 s cap (epochs and the gap rule stop it); other tasks keep the grid's full budget."""
    from feature4irl_ros.cli.experiments import grid_budget
    from feature4irl_ros.cli.transfer import study_settings

    options = _study_options()
    cartpole = study_settings("CartPole-v1", options)["irl_budget"]
    assert grid_budget("CartPole-v1", quick=False)["max_wall_s"] == 150
    assert cartpole == {**grid_budget("CartPole-v1", quick=False), "max_wall_s": None}
    assert study_settings("Pendulum-v1", options)["irl_budget"] == grid_budget("Pendulum-v1", quick=False)


def test_irl_overrides_reach_the_irl_cell_and_its_ours_cells_and_bad_keys_are_refused() -> None:
    """``--irl theta_init=zero``: the irl cell's RunSpec carries it (so the grid cell it runs, or takes
    with --irl-from, has θ₀ = 0), ours cells differ from those without it; budget keys are refused."""
    from feature4irl_ros.cli.experiments import run_configs
    from feature4irl_ros.cli.transfer import study_settings
    from feature4irl_ros.cli.transfer_cells import Cell, cell_config

    plain = study_settings("CartPole-v1", _study_options())["irl_budget"]
    zero = study_settings("CartPole-v1", _study_options(irl=["theta_init=zero"]))["irl_budget"]
    assert "irl_overrides" not in plain and zero == {**plain, "irl_overrides": {"theta_init": "zero"}}
    spec = Cell("CartPole-v1", "irl", 0, irl_budget=zero).irl_spec()
    assert spec.irl_overrides == {"theta_init": "zero"} and run_configs(spec)[0].theta_init == "zero"
    assert run_configs(Cell("CartPole-v1", "irl", 0, irl_budget=plain).irl_spec())[0].theta_init == "uniform"
    condition = conditions_of([])[0].to_dict()
    ours = [cell_config(Cell("CartPole-v1", "ours", 0, (condition,), 1024, budget)) for budget in (plain, zero)]
    assert ours[0] != ours[1]
    for bad, named in ((["epochs=3"], "'epochs=3'.*theta_init"), (["no_such_field=1"], "no_such_field")):
        with pytest.raises(InputError, match=named):
            study_settings("CartPole-v1", _study_options(irl=bad))


def test_an_earlier_ours_cell_joins_the_table_only_under_the_same_irl_overrides(tmp_path: Path) -> None:
    """Cells share names whatever ``--irl`` was, so a reward learned with θ₀ = 0 left in the folder
    must not join the table of a study without it, and the other way round."""
    from feature4irl_ros.cli.transfer import earlier_cells, study_settings
    from feature4irl_ros.cli.transfer_cells import Cell, cell_config, cell_inputs

    conditions = conditions_of([])
    plain = study_settings("CartPole-v1", _study_options())["irl_budget"]
    zero = {**plain, "irl_overrides": {"theta_init": "zero"}}
    cell = Cell("CartPole-v1", "ours", 1, (conditions[0].to_dict(),), 1024, zero)
    (tmp_path / f"{cell.name}.json").write_text(json.dumps(
        {"name": cell.name, "env_id": cell.env_id, "method": "ours", "seed": 1, "cell": cell.to_dict(),
         "config": cell_config(cell), "inputs": cell_inputs(cell)}))
    for budget, joined in ((zero, [cell.name]), (plain, [])):
        settings = {"CartPole-v1": {"conditions": conditions, "irl_budget": budget}}
        assert [row["name"] for row in earlier_cells(tmp_path, settings, skip=set())] == joined


@pytest.mark.slow
def test_irl_from_takes_a_grids_proposed_cell_instead_of_running_it(tmp_path: Path, capsys) -> None:
    """``--irl-from DIR``: the study's irl cell is the grid's stored proposed cell of the same settings
    (no IRL runs) and ours retrains on its reward; a cell of another bag or a missing one is not taken."""
    from feature4irl_ros.cli.experiments import CellFeatures, run_grid, stale_reason
    from feature4irl_ros.cli.transfer import study_settings
    from feature4irl_ros.cli.transfer_cells import Cell, irl_from_grid

    budget = study_settings("CartPole-v1", _study_options(irl_epochs=1, irl_steps=512, budget=1024))["irl_budget"]
    cell = Cell("CartPole-v1", "irl", 0, irl_budget=budget)
    grid_dir = tmp_path / "grid"
    (grid,) = run_grid([cell.irl_spec()], grid_dir, workers=1)
    out = tmp_path / "study"
    assert main(["transfer", *TINY, "--methods", "ours", "--irl-from", str(grid_dir), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"CartPole-v1-irl-seed0: taken from {grid_dir}" in printed and "[experiments]" not in printed
    assert not (out / "runs").exists()  # no IRL checkpoints: nothing trained
    irl = json.loads((out / "cells" / "CartPole-v1-irl-seed0.json").read_text())
    assert irl["irl_from"].endswith("CartPole-v1-proposed-seed0.json") and irl["irl"]["reward"] == grid["reward"]
    ours = json.loads((out / "cells" / "CartPole-v1-ours-length=0.75-seed0.json").read_text())
    assert ours["reward"] == grid["reward"]

    stored = grid_dir / "cells" / f"{cell.irl_spec().name}.json"
    stored.write_text(json.dumps({**grid, "bag_sha256": {"bag": "0" * 64}}))
    taken, why = irl_from_grid(cell, grid_dir, CellFeatures())
    assert taken is None and "another recording" in why
    taken, why = irl_from_grid(Cell("CartPole-v1", "irl", 1, irl_budget=budget), grid_dir, CellFeatures())
    assert taken is None and why.startswith("no ") and "seed1" in why
    zero = {**budget, "irl_overrides": {"theta_init": "zero"}}
    stored.write_text(json.dumps(grid))
    taken, why = irl_from_grid(Cell("CartPole-v1", "irl", 0, irl_budget=zero), grid_dir, CellFeatures())
    assert taken is None and "with --irl theta_init=zero" in why
    # the grid reuses a cell under another returned_reward (the loop is the same), the study does not take
    # its reward: the cell handed on the best-gap epoch's
    mean = {**budget, "irl_overrides": {"returned_reward": "epoch_mean"}}
    mean_cell = Cell("CartPole-v1", "irl", 0, irl_budget=mean)
    assert stale_reason(grid, mean_cell.irl_spec(), CellFeatures()) is None
    taken, why = irl_from_grid(mean_cell, grid_dir, CellFeatures())
    assert taken is None and "handed on the best_gap reward, the settings ask for epoch_mean" in why


def test_a_task_the_peer_venv_builds_under_another_id_passes_it_to_the_peers() -> None:
    """Hopper-v5's transfer entry names Hopper-v4 (imitation's gymnasium 0.29 has no v5 envs) and the
    generator's budget; both are part of a Hopper peer cell's config, and no other task's."""
    from feature4irl_ros.cli.transfer_cells import Cell, cell_config
    from feature4irl_ros.cli.transfer_peers import peer_options

    hopper = peer_options("Hopper-v5")
    assert hopper[:2] == ["--peer-env", "Hopper-v4"] and "--steps" in hopper
    assert peer_options("Pendulum-v1") == []
    assert cell_config(Cell("Hopper-v5", "gail", 0))["peer_options"] == hopper
    assert "peer_options" not in cell_config(Cell("Pendulum-v1", "gail", 0))


def test_a_peer_cell_records_its_command_without_the_machines_folders(tmp_path: Path) -> None:
    """Paths under the working folder become relative; others and plain options stay as they were."""
    from feature4irl_ros.cli.transfer_peers import portable_command

    command = [str(tmp_path / ".venv-peers/bin/python"), str(tmp_path / "benchmarks/peers/run_peers.py"),
               "--seed", "0", "/usr/bin/env", "--out", str(tmp_path / "results/x/result.json")]
    assert portable_command(command, tmp_path) == [".venv-peers/bin/python", "benchmarks/peers/run_peers.py",
                                                   "--seed", "0", "/usr/bin/env", "--out", "results/x/result.json"]


def test_the_table_label_names_only_the_seeds_it_has_rows_for() -> None:
    """An irl cell of seed 2 left in the folder (or copied by --irl-from) is no seed of the table."""
    from feature4irl_ros.cli.transfer import table_seeds

    rows = [{"method": "random", "seed": 0}, {"method": "expert", "seed": 0}, {"method": "irl", "seed": 2},
            {"method": "ours", "seed": 1}, {"method": "ceiling", "seed": 0}, {"method": "gail", "seed": 3}]
    assert table_seeds(rows) == [0, 1, 3]


def test_an_override_that_sets_the_tables_own_value_changes_no_cell(tmp_path: Path) -> None:
    """Cells are compared by the IrlConfig they ran with, not by the ``--irl`` text: ``theta_init=uniform``
    on CartPole-v1 (the table's value) reuses and tables the cells run without it, and the other way round;
    ``theta_init=zero`` does neither."""
    from feature4irl_ros.cli.transfer import earlier_cells, study_settings
    from feature4irl_ros.cli.transfer_cells import Cell, cached, cell_config, cell_inputs

    conditions = conditions_of([])
    plain = study_settings("CartPole-v1", _study_options())["irl_budget"]
    same = study_settings("CartPole-v1", _study_options(irl=["theta_init=uniform"]))["irl_budget"]
    zero = study_settings("CartPole-v1", _study_options(irl=["theta_init=zero"]))["irl_budget"]
    assert same != plain  # the text differs ...
    for stored, today in ((plain, same), (same, plain)):
        cell = Cell("CartPole-v1", "ours", 1, (conditions[0].to_dict(),), 1024, stored)
        (tmp_path / f"{cell.name}.json").write_text(json.dumps(
            {"name": cell.name, "env_id": cell.env_id, "method": "ours", "seed": 1, "cell": cell.to_dict(),
             "config": cell_config(cell), "inputs": cell_inputs(cell)}))
        rerun = Cell("CartPole-v1", "ours", 1, (conditions[0].to_dict(),), 1024, today)
        assert cached(rerun, tmp_path) is not None  # ... the reward's settings do not
        other = Cell("CartPole-v1", "ours", 1, (conditions[0].to_dict(),), 1024, zero)
        assert cached(other, tmp_path) is None
        for budget, joined in ((today, [cell.name]), (zero, [])):
            settings = {"CartPole-v1": {"conditions": conditions, "irl_budget": budget}}
            assert [row["name"] for row in earlier_cells(tmp_path, settings, skip=set())] == joined
