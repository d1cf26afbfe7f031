"""Recording demonstrations through the ROS graph: simulator + expert processes on a private domain.

Used by ``feature4irl pipeline`` and ``feature4irl record`` (the shipped bags are made this way).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from feature4irl_ros.errors import InputError
from feature4irl_ros.locate import expert_dir, work_dir


class PipelineError(RuntimeError):
    """A stage of the pipeline failed; the message names the stage and its log file."""


def venv_bin(name: str) -> str:
    """Console script of this venv (``.venv/bin/<name>``), falling back to PATH."""
    candidate = Path(sys.executable).parent / name
    return str(candidate) if candidate.exists() else name


DOMAIN_IDS_VAR = "FEATURE4IRL_DOMAIN_IDS"


def private_domain_ids() -> list[int]:
    """The ROS domain ids a private domain is drawn from: ``$FEATURE4IRL_DOMAIN_IDS`` (``LO-HI``, within
    1-100; default 1-100), less the caller's own ``ROS_DOMAIN_ID`` so its nodes never join the private graph."""
    text = os.environ.get(DOMAIN_IDS_VAR, "1-100")
    try:
        low, high = (int(part) for part in text.split("-"))
    except ValueError:
        raise InputError(f"{DOMAIN_IDS_VAR}='{text}' is not a range LO-HI of ROS domain ids, e.g. 1-50") from None
    if not 1 <= low <= high <= 100:
        raise InputError(f"{DOMAIN_IDS_VAR}='{text}' must lie within 1-100 (valid ROS domain ids on localhost)")
    own = os.environ.get("ROS_DOMAIN_ID", "0")
    ids = [i for i in range(low, high + 1) if str(i) != own]
    if not ids:
        raise InputError(f"{DOMAIN_IDS_VAR}='{text}' holds only this shell's ROS_DOMAIN_ID={own}: widen the range")
    return ids


def private_ros_env(domain_id: int | None = None) -> dict[str, str]:
    """Environment for child processes: a private ROS domain (``domain_id``, or one drawn from
    :func:`private_domain_ids`), discovery on localhost only."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain_id if domain_id is not None
                               else random.SystemRandom().choice(private_domain_ids()))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_STATIC_PEERS", None)
    env["PYTHONUNBUFFERED"] = "1"
    return env


class Stage:
    """A child process whose output goes to ``<run>/logs/<name>.log``."""

    def __init__(self, name: str, argv: Sequence[str], *, env: dict[str, str], log_dir: Path) -> None:
        self.name = name
        self.log_path = log_dir / f"{name}.log"
        self._log = open(self.log_path, "w")
        self.process = subprocess.Popen(list(argv), env=env, stdout=self._log, stderr=subprocess.STDOUT)

    def wait(self, timeout: float | None = None) -> int:
        try:
            return self.process.wait(timeout=timeout)
        finally:
            if self.process.poll() is not None:
                self._log.close()

    def interrupt(self, timeout: float = 30.0) -> int:
        """SIGINT (as Ctrl-C would), then SIGKILL if it does not exit in ``timeout`` seconds."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
            try:
                self.process.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self._log.close()
        return int(self.process.returncode)

    def tail(self, lines: int = 25) -> str:
        if not self._log.closed:
            self._log.flush()
        return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])

    def check(self, returncode: int) -> None:
        if returncode != 0:
            raise PipelineError(f"stage '{self.name}' exited with {returncode}; its log ({self.log_path}) ends:\n"
                                f"{self.tail()}")


def record_demonstrations(*, env_id: str, policy: Path, policy_sha256: str, episodes: int, seed: int, bag: Path,
                          env: dict[str, str] | None = None, log_dir: Path | None = None,
                          timeout_s: float = 3600.0, reproducible: bool = True) -> None:
    """Starts simulator and expert as separate processes; returns once the expert finalised ``bag``.

    ``reproducible``: simulated-time stamps and per-episode chunks, so the same policy and seed give
    the same bag bytes (otherwise stamps are wall-clock times of the recording).
    """
    env = env or private_ros_env()
    # Logs stay out of the bag's folder (bags/ is shipped): build/ is gitignored.
    log_dir = log_dir or work_dir() / "build" / "logs" / f"record-{bag.name}"
    log_dir.mkdir(parents=True, exist_ok=True)
    simulator = Stage("simulator", [venv_bin("simulator"), "--ros-args", "-p", f"env_id:={env_id}",
                                    "-p", f"seed:={seed}",
                                    "-p", f"stamp_clock:={'simulated' if reproducible else 'ros'}"],
                      env=env, log_dir=log_dir)
    expert = Stage("expert", [venv_bin("expert"), "--ros-args", "-p", f"policy:={policy}",
                              "-p", f"policy_sha256:={policy_sha256}", "-p", f"n_episodes:={episodes}",
                              "-p", f"bag_path:={bag}", "-p", "deterministic:=false", "-p", f"seed:={seed}",
                              "-p", f"reproducible:={str(reproducible).lower()}"],
                   env=env, log_dir=log_dir)
    try:
        expert.check(expert.wait(timeout=timeout_s))
    finally:
        simulator.interrupt()
        expert.interrupt()


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("record", help="record expert demonstrations to a bag through the ROS graph")
    parser.add_argument("--env", required=True, help="gymnasium id")
    parser.add_argument("--policy", type=Path, default=None,
                        help="SB3 policy zip (default: the shipped expert bags/experts/<env>/policy.zip)")
    parser.add_argument("--shipped-dir", type=Path, default=None,
                        help="folder of the shipped experts and bags (default: found through the installation)")
    parser.add_argument("--episodes", type=int, required=True)
    parser.add_argument("--seed", type=int, default=0, help="seed of the episodes' initial states")
    parser.add_argument("--out", type=Path, required=True, help="bag folder to create (must not exist)")
    parser.add_argument("--wall-clock", action="store_true", help="stamp messages with the recording's wall-clock "
                        "time (default: simulated time, so the same policy and seed give the same bag bytes)")
    parser.set_defaults(func=_run)


def _run(args: argparse.Namespace) -> int:
    from feature4irl_ros.core.experts import sha256_of

    policy = args.policy or expert_dir(args.env, args.shipped_dir) / "policy.zip"
    if policy.is_absolute() and policy.is_relative_to(Path.cwd()):
        policy = policy.relative_to(Path.cwd())  # the bag records the path: keep it free of the checkout's location
    stats = policy.with_name("stats.json")
    sha = json.loads(stats.read_text())["sha256"]["policy.zip"] if stats.is_file() else sha256_of(policy)
    try:
        record_demonstrations(env_id=args.env, policy=policy, policy_sha256=sha, episodes=args.episodes,
                              seed=args.seed, bag=args.out,
                              reproducible=not args.wall_clock)
    except PipelineError as error:
        print(f"[record] FAILED: {error}", file=sys.stderr)
        return 1
    print(f"bag={args.out}")
    return 0
