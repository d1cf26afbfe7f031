"""`feature4irl bag export --format imitation` on a shipped bag: the file holds exactly the demonstrations."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from feature4irl_ros.bags.errors import BagError
from feature4irl_ros.bags.export import FORMAT, export_imitation
from feature4irl_ros.bags.reader import read_demonstrations
from feature4irl_ros.core.demos import Demonstrations, Episode
from feature4irl_ros.locate import shipped_dir, source_checkout

BAG = shipped_dir() / "Acrobot-v1"


def test_export_holds_every_state_action_and_episode_end(tmp_path: Path) -> None:
    out = tmp_path / "acrobot.npz"
    cli = Path(sys.executable).parent / "feature4irl"
    done = subprocess.run([str(cli), "bag", "export", str(BAG), "--out", str(out)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    demos = read_demonstrations(BAG)
    data = np.load(out)
    assert str(data["format"]) == FORMAT and str(data["env_id"]) == "Acrobot-v1"
    assert json.loads(str(data["state_names"])) == list(demos.state_names)
    assert f"episodes={len(demos)}" in done.stdout
    for i, episode in enumerate(demos):
        states = data["obs"][data["obs_offsets"][i]:data["obs_offsets"][i + 1]]
        actions = data["acts"][data["act_offsets"][i]:data["act_offsets"][i + 1]]
        np.testing.assert_array_equal(states, episode.states)
        assert actions.dtype == np.int64 and len(actions) == len(states) - 1
        np.testing.assert_array_equal(actions, episode.actions[:, 0])
        assert bool(data["terminal"][i]) == episode.terminated
    np.testing.assert_allclose(data["true_returns"], demos.true_returns())


def test_episodes_without_actions_are_refused_with_the_fix(tmp_path: Path) -> None:
    demos = Demonstrations((Episode(np.zeros((3, 2))),), ("a", "b"), "CartPole-v1")
    with pytest.raises(BagError, match="episode 0 has no actions"):
        export_imitation(demos, tmp_path / "x.npz", discrete_actions=True)


PEERS_PYTHON = (source_checkout() or Path.cwd()) / ".venv-peers" / "bin" / "python"


@pytest.mark.slow
@pytest.mark.skipif(not PEERS_PYTHON.exists(), reason="the peer venv is optional: bash tools/setup_peers.sh")
def test_the_peer_venv_loads_the_export_as_imitation_trajectories(tmp_path: Path) -> None:
    out = tmp_path / "acrobot.npz"
    export_imitation(read_demonstrations(BAG), out, discrete_actions=True)
    script = ("import sys; sys.path.insert(0, sys.argv[2]); from run_peers import load_trajectories; "
              "env, trajs = load_trajectories(sys.argv[1]); "
              "print(env, len(trajs), sum(len(t.acts) for t in trajs), type(trajs[0]).__name__)")
    peers_dir = Path(__file__).resolve().parents[1] / "benchmarks" / "peers"
    done = subprocess.run([str(PEERS_PYTHON), "-c", script, str(out), str(peers_dir)], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    demos = read_demonstrations(BAG)
    assert done.stdout.split() == ["Acrobot-v1", str(len(demos)),
                                   str(sum(e.length - 1 for e in demos)), "Trajectory"]


@pytest.mark.slow
@pytest.mark.skipif(not PEERS_PYTHON.exists(), reason="the peer venv is optional: bash tools/setup_peers.sh")
def test_the_peer_script_keeps_the_transfer_contract(tmp_path: Path) -> None:
    demos, conditions, out = tmp_path / "acrobot.npz", tmp_path / "conditions.json", tmp_path / "airl.json"
    export_imitation(read_demonstrations(BAG), demos, discrete_actions=True)
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "peers" / "run_peers.py"
    entries = [{"name": "nominal", "perturb": {}, "reset_noise": 1.0},
               {"name": "LINK_MASS_2=1.5", "perturb": {"LINK_MASS_2": 1.5}, "reset_noise": 2.0}]
    conditions.write_text(json.dumps({"env_id": "Acrobot-v1", "conditions": entries}))
    command = [str(PEERS_PYTHON), str(script), "--demos", str(demos), "--method", "airl", "--seed", "0",
               "--conditions", str(conditions), "--steps", "2048", "--eval-every", "2048", "--retrain-steps", "512"]
    done = subprocess.run([*command, "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(out.read_text())
    assert set(result) >= {"env_id", "method", "seed", "demos", "train", "conditions", "versions"}
    assert result["versions"]["imitation"] == "1.0.1" and result["train"]["env_steps"] == 2048
    assert list(result["conditions"]) == ["nominal", "LINK_MASS_2=1.5"]
    for cell in result["conditions"].values():
        assert len(cell["returns"]) == 10 and cell["test_seeds"][0] == 1_000_000
        assert cell["retrain_steps"] >= 512 and cell["return_mean"] == pytest.approx(np.mean(cell["returns"]))

    entries[1]["perturb"] = {"LINK_MASS_9": 1.5}
    conditions.write_text(json.dumps({"env_id": "Acrobot-v1", "conditions": entries}))
    refused = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "unknown perturbation key 'LINK_MASS_9'" in refused.stderr
    assert "Traceback" not in refused.stderr and "LINK_MASS_2" in refused.stderr


@pytest.mark.slow
@pytest.mark.skipif(not PEERS_PYTHON.exists(), reason="the peer venv is optional: bash tools/setup_peers.sh")
def test_the_peer_script_runs_hopper_v5_demonstrations_on_the_peer_venvs_hopper_v4(tmp_path: Path) -> None:
    """imitation's gymnasium 0.29 has no v5 envs: ``--peer-env Hopper-v4`` (the task table's
    ``transfer.peer_env_id``) builds v4, the same model; without it the error names the option."""
    demos, conditions, out = tmp_path / "hopper.npz", tmp_path / "conditions.json", tmp_path / "bc.json"
    export_imitation(read_demonstrations(shipped_dir() / "Hopper-v5"), demos, discrete_actions=False)
    conditions.write_text(json.dumps({"env_id": "Hopper-v5", "conditions": [
        {"name": "model.body_mass[torso]=4.9", "perturb": {"model.body_mass[torso]": 4.9}, "reset_noise": 1.0}]}))
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "peers" / "run_peers.py"
    command = [str(PEERS_PYTHON), str(script), "--demos", str(demos), "--method", "bc", "--seed", "0",
               "--conditions", str(conditions), "--out", str(out)]
    refused = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert refused.returncode == 2 and "--peer-env" in refused.stderr and "Traceback" not in refused.stderr
    done = subprocess.run([*command, "--peer-env", "Hopper-v4"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    result = json.loads(out.read_text())
    assert (result["env_id"], result["sim_env_id"], result["demos"]) == ("Hopper-v5", "Hopper-v4", 52)
    assert len(result["conditions"]["model.body_mass[torso]=4.9"]["returns"]) == 10
