"""The nodes' runner: a signal ends the spin between callbacks, never inside one, and a callback cut
short by the signal's shutdown ends the node like the signal."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers.processes import read_until

BUSY_NODE = Path(__file__).parent / "helpers" / "busy_node.py"
SAMPLE_PUBLISHER = Path(__file__).parent / "helpers" / "publish_samples.py"
LINGERING_WORKER_NODE = Path(__file__).parent / "helpers" / "lingering_worker_node.py"


def _signal_inside_a_callback(log: Path, signum: int, seconds: float, *options: str) -> int:
    """Starts the busy node (callbacks of ``seconds``), signals it 0.1 s into its second callback,
    returns its exit code."""
    with log.open("w") as out:
        child = subprocess.Popen(
            [sys.executable, str(BUSY_NODE), str(seconds), *options], stdout=out, stderr=subprocess.STDOUT
        )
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
    return rc


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_lets_the_running_callback_finish_then_closes_and_exits_0(tmp_path: Path, signum: int) -> None:
    log = tmp_path / "busy.log"
    rc = _signal_inside_a_callback(log, signum, 0.4)
    text = log.read_text()
    assert rc == 0, text
    closed = [line for line in text.splitlines() if line.startswith("closed")]
    assert len(closed) == 1, text
    started, finished = (int(part.split("=")[1]) for part in closed[0].split()[1:])
    assert started >= 2 and started == finished, text
    assert "Traceback" not in text, text


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_publish_into_the_shut_down_context_ends_the_node_like_the_signal(tmp_path: Path, signum: int) -> None:
    log = tmp_path / "busy.log"
    rc = _signal_inside_a_callback(log, signum, 1.0, "--publish")  # 0.9 s of slack for a loaded machine
    text = log.read_text()
    assert rc == 0, text
    assert "cut short by the shutdown" in text, text  # the publish did meet the shut context
    closed = [line for line in text.splitlines() if line.startswith("closed")]
    assert len(closed) == 1, text
    assert "Traceback" not in text, text


@pytest.mark.slow
def test_a_sigint_as_the_spin_begins_never_aborts_the_node() -> None:
    """rclpy's signal thread can shut the context down while the EventsExecutor builds its wait set.

    That spin raises ``RCLError``, and the executor then aborts the process when it is destroyed
    (SIGABRT) unless the runner exits past it. The window is a few milliseconds after the node is
    built, so the signal goes in 0-2 ms after the node says so, 50 times (before the fix, 5 of 120
    signals sent 0-4 ms after it aborted, all of them within 2 ms; 9 of 150 in another run).
    """
    jitter = random.Random(0)
    for attempt in range(50):
        child = subprocess.Popen([sys.executable, str(SAMPLE_PUBLISHER), "11"], stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True)
        said = read_until(child, "published", timeout=60)
        time.sleep(jitter.uniform(0.0, 0.002))
        child.send_signal(signal.SIGINT)
        try:
            rest = child.communicate(timeout=30)[0]
        finally:
            child.kill()
        output = said + rest
        assert "published" in said, output
        assert child.returncode == 0, f"attempt {attempt}: exit {child.returncode}\n{output}"


@pytest.mark.parametrize(("ending", "exit_code"), [("finish", 0), ("error", 2)])
def test_the_runner_waits_for_the_worker_that_ended_the_job_before_it_destroys_the_node(
        ending: str, exit_code: int) -> None:
    done = subprocess.run([sys.executable, str(LINGERING_WORKER_NODE), ending], capture_output=True, text=True,
                          timeout=60)
    output = done.stdout + done.stderr
    assert done.returncode == exit_code, output
    lines = [line for line in done.stdout.splitlines() if line in ("worker ended", "destroyed")]
    assert lines == ["worker ended", "destroyed"], output
