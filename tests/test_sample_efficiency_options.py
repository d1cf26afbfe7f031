"""benchmarks/peers/sample_efficiency.py: its KEY=VALUE options reach the learner and the IRL loop, or fail clearly."""
from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

from feature4irl_ros.errors import InputError

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "peers" / "sample_efficiency.py"


def load_script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("sample_efficiency", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_learner_options_split_into_config_fields_and_sb3_arguments() -> None:
    script = load_script()
    assert script.learner_overrides(["gamma=0.95", "net_arch=[64,64]", "n_steps=256"]) == {
        "gamma": 0.95, "net_arch": [64, 64], "algo_kwargs": {"n_steps": 256}}


def test_irl_options_are_parsed_as_json_or_text() -> None:
    script = load_script()
    assert script.irl_overrides(["theta_init=zero", "learning_rate=0.1", "feature_gamma=null"]) == {
        "theta_init": "zero", "learning_rate": 0.1, "feature_gamma": None}


@pytest.mark.parametrize("pair", ["bogus=1", "learning_rate"])
def test_an_unknown_irl_option_names_the_valid_fields(pair: str) -> None:
    with pytest.raises(InputError, match="theta_init"):
        load_script().irl_overrides([pair])


def test_the_script_exits_with_the_error_before_any_training() -> None:
    done = subprocess.run([sys.executable, str(SCRIPT), "--no-gail", "--tasks", "CartPole-v1", "--ours-irl", "x=1"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert "--ours-irl 'x=1'" in done.stderr and "learning_rate" in done.stderr
