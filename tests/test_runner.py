"""The nodes' runner: a signal ends the spin between callbacks, never inside one."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

BUSY_NODE = Path(__file__).parent / "helpers" / "busy_node.py"


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_lets_the_running_callback_finish_then_closes_and_exits_0(tmp_path: Path, signum: int) -> None:
    log = tmp_path / "busy.log"
    with log.open("w") as out:
        child = subprocess.Popen([sys.executable, str(BUSY_NODE), "0.4"], stdout=out, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 60
        while "started 2" not in log.read_text():  # the signal lands inside a callback
            assert time.monotonic() < deadline and child.poll() is None, log.read_text()
            time.sleep(0.05)
        time.sleep(0.1)
        child.send_signal(signum)
        rc = child.wait(timeout=30)
    finally:
        child.kill()
        child.wait()
    text = log.read_text()
    assert rc == 0, text
    closed = [line for line in text.splitlines() if line.startswith("closed")]
    assert len(closed) == 1, text
    started, finished = (int(part.split("=")[1]) for part in closed[0].split()[1:])
    assert started >= 2 and started == finished, text
    assert "Traceback" not in text, text
