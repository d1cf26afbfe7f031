"""Node processes for tests: start a console script with ``-p`` parameters, stop it like Ctrl-C would."""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Iterable
from pathlib import Path

VENV_BIN = Path(sys.executable).parent


def start_node(name: str, params: Iterable[str], log: Path, remaps: Iterable[str] = ()) -> subprocess.Popen[bytes]:
    """``.venv/bin/<name> --ros-args -p <param> ... -r <from:=to> ...`` with stdout+stderr in ``log``."""
    argv = [str(VENV_BIN / name), "--ros-args", *[x for p in params for x in ("-p", p)],
            *[x for r in remaps for x in ("-r", r)]]
    return subprocess.Popen(argv, stdout=open(log, "wb"), stderr=subprocess.STDOUT)


def default_sigint() -> None:
    """``preexec_fn`` for a child that must meet Ctrl-C as a terminal user's command does: a command started
    in the background (``cmd &``) by a shell without job control inherits SIGINT ignored, and Python then
    keeps ignoring it (seen: the whole test suite run that way)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def stop(process: subprocess.Popen[bytes], signum: int = signal.SIGINT, timeout: float = 30) -> int:
    """Sends ``signum`` if still running; exit code, or -9 when it had to be killed after ``timeout`` s."""
    if process.poll() is None:
        process.send_signal(signum)
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
            return -9
    return int(process.returncode)


def _stat_fields(pid: int | str) -> list[str]:
    """/proc/<pid>/stat after the command name: [state, ppid, ...]; OSError once the process is gone."""
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()


def children_of(pid: int) -> list[int]:
    """Process ids whose parent is ``pid`` (from /proc)."""
    found = []
    for proc in Path("/proc").iterdir():
        try:
            if proc.name.isdigit() and int(_stat_fields(proc.name)[1]) == pid:
                found.append(int(proc.name))
        except OSError:  # it exited while we looked
            continue
    return found


def command_line(pid: int) -> str:
    """The process's command line, words joined by spaces ('' once it has exited)."""
    try:
        return (Path("/proc") / str(pid) / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def is_alive(pid: int | str) -> bool:
    """True while ``pid`` runs (a zombie, exited but not yet reaped, counts as gone)."""
    try:
        return _stat_fields(pid)[0] != "Z"
    except OSError:
        return False


def train_tiny_cartpole_policy(path: Path) -> Path:
    """A real, barely trained PPO CartPole policy (64 steps, episodes of a few dozen steps) saved at ``path``."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    PPO("MlpPolicy", "CartPole-v1", n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu",
        policy_kwargs={"net_arch": [8]}).learn(64).save(path)
    return path


def read_until(child: subprocess.Popen[str], marker: str, timeout: float) -> str:
    """What ``child`` wrote to stdout until ``marker`` appeared (or the timeout, or its exit)."""
    assert child.stdout is not None
    fd, text = child.stdout.fileno(), ""
    deadline = time.monotonic() + timeout
    while marker not in text and time.monotonic() < deadline:
        if select.select([fd], [], [], 0.1)[0]:
            chunk = os.read(fd, 65536)  # unbuffered: nothing is left behind in a Python buffer
            if not chunk:
                break
            text += chunk.decode(errors="replace")
    return text
