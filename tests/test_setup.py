"""tools/setup.sh and tools/build_msgs.sh: guards, idempotence and readable build failures."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SETUP = REPO / "tools" / "setup.sh"


def _stub(directory: Path, name: str, body: str) -> None:
    path = directory / name
    path.write_text(f"#!/bin/sh\n{body}\n")
    path.chmod(0o755)


def test_unsupported_python_is_refused_with_what_is_supported(tmp_path: Path) -> None:
    _stub(tmp_path, "python3.9", 'echo 3.9')
    result = subprocess.run(["bash", str(SETUP)], env={**os.environ, "PYTHON": str(tmp_path / "python3.9")},
                            capture_output=True, text=True, timeout=60)
    assert result.returncode != 0
    assert "unsupported Python 3.9" in result.stderr and "CPython 3.11" in result.stderr


def test_unsupported_architecture_is_refused(tmp_path: Path) -> None:
    _stub(tmp_path, "uname", 'case "$1" in -m) echo aarch64;; *) echo Linux;; esac')
    env = {**os.environ, "PATH": f"{tmp_path}:{os.environ['PATH']}"}
    result = subprocess.run(["bash", str(SETUP)], env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode != 0
    assert "unsupported architecture 'aarch64'" in result.stderr and "x86_64" in result.stderr


def test_rerun_is_a_no_op() -> None:
    result = subprocess.run(["bash", str(SETUP)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    # run on its own (not through tools/test.sh, which sets up first) on a venv older than the
    # requirements, this call updates the venv for real, and the failure says so
    assert "installing" not in result.stderr and "building" not in result.stderr, (
        "tools/setup.sh had work to do, so the venv was not up to date before this test (run the tests with "
        "`bash tools/test.sh`, which sets up first; a rerun now should pass):\n" + result.stderr)
    assert "ready:" in result.stderr


def test_failed_interface_build_prints_the_cmake_error(tmp_path: Path) -> None:
    src = tmp_path / "broken_msgs"
    shutil.copytree(REPO / "msg_defs" / "feature4irl_msgs", src)
    (src / "msg" / "Broken.msg").write_text("# a field of a type that does not exist\nnot_a_pkg/NoSuchType value\n")
    cmake = (src / "CMakeLists.txt").read_text().replace('"msg/Action.msg"', '"msg/Action.msg"\n  "msg/Broken.msg"')
    (src / "CMakeLists.txt").write_text(cmake)
    result = subprocess.run(["bash", str(REPO / "tools" / "build_msgs.sh"), str(src), str(tmp_path / "build"),
                             str(REPO / ".venv"), str(tmp_path / "prefix")],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode != 0
    assert "failed; the error:" in result.stderr
    assert "CMake Error" in result.stderr or "error" in result.stderr.lower()
    assert "not_a_pkg" in result.stderr, result.stderr
