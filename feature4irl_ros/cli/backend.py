"""Where study cells run: a local process pool or Ray (optional dependency), results as they finish.

A :class:`Job` may wait for another job (``after``): its result is then passed as the job's last
argument. Locally the dependent job is submitted when its dependency finishes; on Ray the
dependency's ``ObjectRef`` is the argument, so Ray starts the job once that result exists. Every
result gets ``ran_on`` (host, CPU, process id, Ray node id, finish time) from the process that computed it:
the learning loops are deterministic on one CPU, not across CPUs, so a cached cell says which one it is from.
"""

from __future__ import annotations

import multiprocessing
import os
import platform
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

from feature4irl_ros import locate
from feature4irl_ros.errors import InputError

BACKENDS = ("local", "ray")
RAY_MISSING = "the ray backend needs Ray: .venv/bin/pip install -r requirements/requirements-ray.txt"


@dataclass(frozen=True)
class Job:
    """One unit of work: ``function(*args)`` (module-level, so it pickles), optionally after job ``after``."""

    key: str
    function: Callable[..., dict[str, Any]]
    args: tuple[Any, ...]
    after: str | None = None


def cpu_model() -> str:
    """The CPU's model name and its widest vector extension (``"AMD EPYC, avx2"``), from /proc/cpuinfo."""
    try:
        info = open("/proc/cpuinfo", encoding="utf-8").read()
    except OSError:
        return platform.processor() or "unknown"
    fields: dict[str, str] = {}
    for line in info.splitlines()[:40]:  # the first processor's block
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    flags = set(fields.get("flags", "").split())
    widest = next((flag for flag in ("avx512f", "avx2", "avx", "sse4_2") if flag in flags), "")
    return ", ".join(part for part in (fields.get("model name", platform.processor()), widest) if part)


def ran_on() -> dict[str, Any]:
    """Host, CPU, process id, (inside a Ray worker) the Ray node id, and the UTC time the result was stamped."""
    node = None
    if "ray" in sys.modules:
        import ray

        if ray.is_initialized():
            node = ray.get_runtime_context().get_node_id()
    return {"host": platform.node(), "cpu": cpu_model(), "pid": os.getpid(), "ray_node_id": node,
            "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def call(function: Callable[..., dict[str, Any]], *args: Any) -> dict[str, Any]:
    """Runs ``function(*args)`` in the worker and stamps where it ran."""
    return {**function(*args), "ran_on": ran_on()}


def check_backend(backend: str) -> None:
    """Unknown backend or Ray not installed: an InputError before any work starts."""
    if backend not in BACKENDS:
        raise InputError(f"unknown backend '{backend}': choose local or ray")
    if backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError as error:
            raise InputError(RAY_MISSING) from error


def run_jobs(jobs: Sequence[Job], *, backend: str = "local", workers: int | None = None,
             address: str | None = None, done: Mapping[str, dict[str, Any]] | None = None,
             spread: bool = False) -> Iterator[tuple[str, dict[str, Any]]]:
    """Yields ``(key, result)`` in the order jobs finish. ``done``: results already known (a job
    waiting on one of them gets it at once). ``spread``: Ray's SPREAD scheduling (cells across nodes)."""
    check_backend(backend)
    known = dict(done or {})
    missing = {job.after for job in jobs if job.after is not None} - set(known) - {job.key for job in jobs}
    if missing:
        raise ValueError(f"jobs wait on unknown jobs {sorted(missing)}")
    if backend == "ray":
        yield from _on_ray(jobs, known, address=address, spread=spread)
    else:
        yield from _on_pool(jobs, known, workers=workers or max(1, os.cpu_count() or 1))


def _on_pool(jobs: Sequence[Job], known: dict[str, dict[str, Any]], *,
             workers: int) -> Iterator[tuple[str, dict[str, Any]]]:
    waiting = list(jobs)
    running: dict[Future[dict[str, Any]], str] = {}
    # spawn, not fork: a caller with threads (Ray's gRPC client after a --backend ray call, a peer's log
    # reader) forks children that can crash in their first import (seen: a segfault importing torch)
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        while waiting or running:
            for job in [j for j in waiting if j.after is None or j.after in known]:
                waiting.remove(job)
                extra = (known[job.after],) if job.after is not None else ()
                running[pool.submit(call, job.function, *job.args, *extra)] = job.key
            if not running:
                raise RuntimeError(f"jobs wait on jobs that never ran: {[j.key for j in waiting]}")
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                key = running.pop(future)
                known[key] = future.result()
                yield key, known[key]
    finally:
        # Left with jobs still running: Ctrl-C here, or in the caller while it handled a result (the
        # generator is then closed at its yield), an error, or a caller that stopped early. Nobody will
        # take those results, so stop the workers instead of waiting for them.
        if running:
            for process in multiprocessing.active_children():  # the pool's workers are this process's children
                process.terminate()
        pool.shutdown(wait=True, cancel_futures=True)


def _on_ray(jobs: Sequence[Job], known: dict[str, dict[str, Any]], *, address: str | None,
            spread: bool) -> Iterator[tuple[str, dict[str, Any]]]:
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        ray.init(address=address, include_dashboard=False, log_to_driver=False,
                 runtime_env={"env_vars": {"PYTHONPATH": str(locate.import_root())}})
    try:
        options: dict[str, Any] = {"num_cpus": 1}
        if spread:
            options["scheduling_strategy"] = "SPREAD"
        remote = ray.remote(call).options(**options)
        refs: dict[str, Any] = {}
        pending: dict[Any, str] = {}
        for job in _dependencies_first(jobs):
            extra = () if job.after is None else (known[job.after] if job.after in known else refs[job.after],)
            refs[job.key] = remote.remote(job.function, *job.args, *extra)
            pending[refs[job.key]] = job.key
        while pending:
            finished, _ = ray.wait(list(pending), num_returns=1)
            key = pending.pop(finished[0])
            yield key, ray.get(finished[0])
    finally:
        if started_here:
            ray.shutdown()


def _dependencies_first(jobs: Sequence[Job]) -> list[Job]:
    inside = {job.key for job in jobs}
    first = [job for job in jobs if job.after not in inside]
    return first + [job for job in jobs if job.after in inside]
