"""Where the shipped bags are looked up: ``$FEATURE4IRL_SHIPPED_DIR`` over the checkout's ``bags/``."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from feature4irl_ros import locate
from feature4irl_ros.errors import MissingFileError


def test_shipped_dir_follows_the_environment_variable(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    checkout_bags = locate.shipped_dir()
    other = tmp_path / "recordings"
    other.mkdir()
    shutil.copy(checkout_bags / "manifest.json", other / "manifest.json")
    monkeypatch.setenv(locate.SHIPPED_DIR_VARIABLE, str(other))
    assert locate.shipped_dir() == other
    assert locate.shipped_bag("Hopper-v5") == other / "Hopper-v5"
    # an explicit path (a command-line option) still wins over the variable
    assert locate.shipped_dir(checkout_bags) == checkout_bags


def test_a_variable_without_manifest_is_an_error_not_a_fallback(tmp_path: Path,
                                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(locate.SHIPPED_DIR_VARIABLE, str(tmp_path))
    with pytest.raises(MissingFileError, match=r"FEATURE4IRL_SHIPPED_DIR=.*no manifest\.json.*unset it"):
        locate.shipped_dir()


def test_experiment_cells_notice_the_other_recording(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A grid cell stores the checksums of the bag it read, so a cell from the checkout's bag is rerun
    (not reused) when the variable points at another recording of the task."""
    from feature4irl_ros.cli.experiments import CellFeatures, RunSpec, bag_sha256, config_record, stale_reason

    checkout = bag_sha256("InvertedPendulum-v5")
    other = tmp_path / "recordings"
    (other / "InvertedPendulum-v5").mkdir(parents=True)
    (other / "manifest.json").write_text(json.dumps({}))
    bag = locate.shipped_bag("InvertedPendulum-v5")
    for path in bag.iterdir():
        shutil.copy(path, other / "InvertedPendulum-v5" / path.name)
    with (other / "InvertedPendulum-v5" / "metadata.yaml").open("a") as metadata:
        metadata.write("\n")  # the same demonstrations, another file: another recording to the checksum
    monkeypatch.setenv(locate.SHIPPED_DIR_VARIABLE, str(other))
    assert bag_sha256("InvertedPendulum-v5") != checkout
    spec = RunSpec("InvertedPendulum-v5", "linear", 0, epochs=1, timesteps_per_epoch=100)
    features = CellFeatures()
    cell = {"config": config_record(spec), "features": features(spec), "bag_sha256": checkout}
    reason = stale_reason(cell, spec, features)
    assert reason is not None and "another recording" in reason
