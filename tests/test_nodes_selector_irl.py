"""Selector and irl nodes: bad input is logged with the fix and a non-zero exit, nothing half-written."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

from helpers.processes import start_node, stop

from feature4irl_ros.core.baselines import baseline_feature_set
from feature4irl_ros.core.feature_set import FeatureSet
from feature4irl_ros.locate import shipped_dir

BAGS = shipped_dir()

VENV_BIN = Path(sys.executable).parent


def _run(name: str, *params: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    argv = [str(VENV_BIN / name), "--ros-args", *[x for p in params for x in ("-p", p)]]
    return subprocess.run(argv, capture_output=True, text=True, timeout=timeout)


def test_selector_with_a_missing_bag_exits_2_naming_it(tmp_path: Path) -> None:
    out = tmp_path / "fs.json"
    result = _run("selector", f"bags:=['{tmp_path / 'no_such_bag'}']", f"output_json:={out}")
    assert result.returncode == 2
    assert "no_such_bag" in result.stderr + result.stdout
    assert not out.exists()


def test_selector_rejects_an_invalid_parameter_at_start_up(tmp_path: Path) -> None:
    result = _run("selector", f"bags:=['{BAGS / 'CartPole-v1'}']", "degree:=9")
    assert result.returncode == 2
    text = result.stderr + result.stdout
    assert "invalid parameter 'degree'" in text and "Max: 4" in text, text


def test_irl_rejects_a_feature_set_of_another_state_size(tmp_path: Path) -> None:
    """Acrobot features (6 states) for CartPole bags (4 states): clear error, no checkpoint written."""
    feature_json = tmp_path / "acrobot.json"
    feature_json.write_text(baseline_feature_set("hand-picked", "Acrobot-v1").to_json())
    run_dir = tmp_path / "irl"
    result = _run("irl", f"bags:=['{BAGS / 'CartPole-v1'}']", f"feature_set_json:={feature_json}",
                  "env_id:=CartPole-v1", f"run_dir:={run_dir}", "exit_when_done:=true")
    text = result.stderr + result.stdout
    assert result.returncode != 0, text
    assert "state size" in text or "size 6" in text, text
    assert not list(run_dir.glob("epoch_*"))


def test_irl_rejects_an_unknown_theta_init_at_start_up(tmp_path: Path) -> None:
    result = _run("irl", f"bags:=['{BAGS / 'CartPole-v1'}']", "theta_init:=normal", f"run_dir:={tmp_path / 'run'}")
    text = result.stderr + result.stdout
    assert result.returncode == 2 and "invalid parameter 'theta_init'" in text and "'', uniform, zero" in text, text
    assert not (tmp_path / "run").exists()


def test_irl_with_a_missing_feature_file_exits_2(tmp_path: Path) -> None:
    result = _run("irl", f"bags:=['{BAGS / 'CartPole-v1'}']", f"feature_set_json:={tmp_path / 'none.json'}")
    assert result.returncode == 2
    assert "none.json" in result.stderr + result.stdout and "run the selector first" in result.stderr + result.stdout


def test_params_file_is_read_and_validated(tmp_path: Path) -> None:
    """--params-file works like -p: the shipped example parses, and a bad value in a file is rejected."""
    import yaml

    example = yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / "nodes.yaml").read_text())
    assert set(example) == {"simulator", "expert", "selector", "irl"}
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"selector": {"ros__parameters": {
        "bags": [str(BAGS / "CartPole-v1")], "degree": 9}}}))
    result = subprocess.run([str(VENV_BIN / "selector"), "--ros-args", "--params-file", str(params)],
                            capture_output=True, text=True, timeout=60)
    text = result.stderr + result.stdout
    assert result.returncode == 2 and "invalid parameter 'degree'" in text, text


def _select(tmp_path: Path, out: Path, *params: str, timeout: float = 120) -> str:
    """Runs the selector until it writes ``out``; returns its log (asserting a clean exit)."""
    selector = start_node("selector", [*params, f"output_json:={out}"], tmp_path / "selector.log")
    try:
        deadline = time.monotonic() + timeout
        while not out.exists() and selector.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        rc = stop(selector)
    log = (tmp_path / "selector.log").read_text()
    assert rc == 0, log
    return log


def test_selector_k_rule_parameter_reaches_the_selection(tmp_path: Path) -> None:
    """-p k_rule:=cv selects by cross-validation (recorded in the FeatureSet); an unknown rule is refused."""
    out = tmp_path / "fs.json"
    log = _select(tmp_path, out, f"bags:=['{BAGS / 'Acrobot-v1'}']", "k_rule:=cv")
    assert json.loads(out.read_text())["selection_rule"] == "cv", log
    assert "selected (cv)" in log
    bad = _run("selector", f"bags:=['{BAGS / 'Acrobot-v1'}']", "k_rule:=knee")
    assert bad.returncode == 2 and "invalid parameter 'k_rule'" in bad.stderr + bad.stdout


def test_selector_state_entries_keep_joints_the_env_does_not_observe_out(tmp_path: Path) -> None:
    """HalfCheetah's /joint_states holds rootx.position (absolute x), which its observation leaves out:
    with -p state_entries:= the env's observation names, no candidate reads it; a wrong name exits 2."""
    from feature4irl_ros.core.tasks import task_settings

    observed = task_settings("HalfCheetah-v5")["state_names"]
    out = tmp_path / "fs.json"
    entries = "state_entries:=[" + ",".join(f"'{name}'" for name in observed) + "]"
    log = _select(tmp_path, out, f"bags:=['{BAGS / 'HalfCheetah-v5'}']", "state_topic:=/joint_states", entries)
    chosen = json.loads(out.read_text())
    assert chosen["state_names"] == observed, log  # 17 entries: the joint state's 18 less rootx.position
    assert f"candidates from {len(observed)} of the state entries" in log
    bad = _run("selector", f"bags:=['{BAGS / 'HalfCheetah-v5'}']", "state_topic:=/joint_states",
               "state_entries:=['thigh.position']")
    assert bad.returncode == 2 and "['thigh.position'] are not in the demonstrations' states" in bad.stderr + bad.stdout


def test_selector_takes_the_task_tables_aggregate_and_the_parameter_overrides_it(tmp_path: Path) -> None:
    """Hopper-v5's table entry sets the paper's sums: from its /joint_states the selector ranks forward
    velocity, by joint name; -p aggregate:=mean gives the per-step-mean ranking (other picks)."""
    from feature4irl_ros.core.tasks import task_settings

    observed = task_settings("Hopper-v5")["state_names"]
    entries = "state_entries:=[" + ",".join(f"'{name}'" for name in observed) + "]"
    common = (f"bags:=['{BAGS / 'Hopper-v5'}']", "state_topic:=/joint_states", entries, "env_id:=Hopper-v5")
    by_sum, by_mean = tmp_path / "sum.json", tmp_path / "mean.json"
    log = _select(tmp_path, by_sum, *common)
    assert "sum over the states (task table, Hopper-v5)" in log
    summed = FeatureSet.from_json(by_sum.read_text())
    assert summed.metadata["aggregate"] == "sum"
    assert "rootx.velocity" in summed.readable_names, log
    _select(tmp_path, by_mean, *common, "aggregate:=mean")
    meaned = FeatureSet.from_json(by_mean.read_text())
    assert meaned.metadata["aggregate"] == "mean" and "rootx.velocity" not in meaned.readable_names
    bad = _run("selector", *common, "aggregate:=median")
    assert bad.returncode == 2 and "invalid parameter 'aggregate'" in bad.stderr + bad.stdout
