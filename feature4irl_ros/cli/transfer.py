"""``feature4irl transfer``: the reward's worth under changed dynamics and start states (issue 14).

Per task: the shipped expert, a random policy, ours (a fresh learner retrained B env steps in each
condition on the reward MaxEnt IRL learned from the nominal bag with the proposed features), the
ceiling (the same learner and B on the true reward) and imitation's BC, GAIL, AIRL. Cells are cached
in ``results/<name>/cells/`` as they finish; a rerun reuses those whose settings still match.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from feature4irl_ros import locate
from feature4irl_ros.cli.backend import Job, check_backend, run_jobs
from feature4irl_ros.cli.experiments import CellFeatures
from feature4irl_ros.cli.key_values import overrides_label
from feature4irl_ros.cli.stopping import exit_code
from feature4irl_ros.cli.transfer_cells import (
    METHODS,
    PEERS,
    Cell,
    cached,
    irl_from_grid,
    make_cells,
    run_irl,
    run_reference,
    run_retrain,
    same_reward_settings,
)
from feature4irl_ros.cli.transfer_peers import run_peer
from feature4irl_ros.core.tasks import task_settings, tasks_with
from feature4irl_ros.errors import InputError

DEFAULT_SEEDS = (0, 1, 2)
DESCRIPTION = ("The transfer study: per task and condition, the shipped expert and a random policy as-is, ours "
               "(a fresh learner retrained B env steps on the reward learned from the nominal bag), the true-reward "
               "ceiling, and imitation's BC, GAIL and AIRL. Writes results/<name>/cells/<cell>.json as cells finish "
               "(a rerun reuses those whose settings match), results.json, table.md and transfer.png.")

EPILOG = """\
conditions:
  --perturb KEY=VALUE ... and/or --reset-noise X define one condition; the nominal env always runs too.
  Without them each task's `transfer.conditions` of the task table (data/tasks.json) are used.
  KEY is any numeric attribute of the unwrapped gymnasium env (not a fixed list: Pendulum m, l, g,
  max_torque; CartPole length, masspole, force_mag; Acrobot LINK_MASS_2, LINK_LENGTH_1; ...), or for
  MuJoCo envs a model field model.<field>[<name or index>] with an optional [column], e.g.
  model.body_mass[torso]=4 or model.geom_friction[foot_geom][0]=0.5. Several keys form one condition.
  An unknown key is refused before any training, and the error lists the env's valid keys; to see
  them, pass any unknown key, e.g. `feature4irl transfer --env Pendulum-v1 --perturb list=0`.
  --reset-noise X widens the reset distribution X-fold (a factor of the nominal width; 1 = nominal):
  the env's reset_noise_scale (MuJoCo) or the task table's perturbation.reset_options bounds.

cells:
  random, expert (as-is, one per condition); ours (one IRL run per task and seed on the nominal bag,
  then a fresh learner per condition retrained --budget env steps on r = θ·φ(s)); ceiling (same learner,
  same budget, true reward); bc, gail (the policy as-is), airl (retrained on AIRL's reward) from
  imitation in the peer venv (bash tools/setup_peers.sh). random and expert always run (they
  normalise the scores). Every return: true reward, 10 held-out test seeds 1000000+i, deterministic.

bags:
""" + textwrap.fill(locate.SHIPPED_DIR_HELP, width=104, initial_indent="  ", subsequent_indent="  ") + "\n"


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("transfer", help="retrain on the learned reward under changed dynamics, "
                                   "against the expert, BC, GAIL, AIRL and the true-reward ceiling",
                                   description=DESCRIPTION, epilog=EPILOG,
                                   formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", nargs="+", default=None, metavar="ID",
                        help=f"gymnasium id(s) (default: the task table's, {', '.join(tasks_with('transfer'))})")
    parser.add_argument("--perturb", nargs="+", default=None, metavar="KEY=VALUE",
                        help="one condition's dynamics changes (see below; needs a single --env)")
    parser.add_argument("--reset-noise", type=float, default=None, metavar="X",
                        help="the condition's reset-width factor (1 = nominal)")
    parser.add_argument("--methods", nargs="+", default=None, choices=METHODS,
                        help="default: all, the peers only when their venv exists")
    parser.add_argument("--seeds", nargs="+", type=int, default=None, help=f"default {list(DEFAULT_SEEDS)}")
    parser.add_argument("--budget", type=int, default=None, metavar="B",
                        help="retrain env steps for ours, the ceiling and AIRL (default: the task table's)")
    parser.add_argument("--irl-budget", default=None, choices=("quick", "full"),
                        help="the IRL run's budget: the experiments grid's entry (default: the task table's)")
    parser.add_argument("--irl-epochs", type=int, default=None, help="override the IRL epochs (tiny runs)")
    parser.add_argument("--irl-steps", type=int, default=None, help="override the IRL timesteps per epoch")
    parser.add_argument("--irl-from", type=Path, default=None, metavar="DIR",
                        help="take each irl cell from an experiments grid's folder (e.g. results/mujoco-2026-12-16) "
                        "where its proposed cell of the same settings, features and bag is stored, instead of "
                        "running it again")
    parser.add_argument("--irl", nargs="+", default=None, metavar="KEY=VALUE",
                        help="IrlConfig fields over the task table's for the irl cells, as `experiments --irl` "
                        "(e.g. theta_init=zero); with --irl-from, the grid must have run with the same ones")
    parser.add_argument("--name", default="transfer", help="results/<name>/ (default transfer)")
    parser.add_argument("--out", type=Path, default=None, help="output folder (default results/<name>)")
    parser.add_argument("--backend", default="local", choices=("local", "ray"))
    parser.add_argument("--address", default=None, help="Ray cluster address, e.g. 127.0.0.1:6379 "
                        "(default: start a local Ray instance)")
    parser.add_argument("--workers", type=int, default=None, help="local processes (default: CPU count)")
    parser.add_argument("--peers-python", default=None, help="the peer venv's python (default .venv-peers/bin/python)")
    parser.set_defaults(func=_run)


def study_settings(env_id: str, args: argparse.Namespace) -> dict[str, Any]:
    """Budgets and conditions of one task: the task table's ``transfer`` entry, then the options."""
    from feature4irl_ros.cli.experiments import GRID_IRL_FIELDS, grid_budget
    from feature4irl_ros.cli.key_values import irl_config_overrides
    from feature4irl_ros.core.perturbation import Condition, parse_perturbations
    from feature4irl_ros.core.transfer import conditions_of

    entry = task_settings(env_id).get("transfer", {})
    if args.perturb or args.reset_noise is not None:
        extra = Condition(parse_perturbations(args.perturb or []),
                          1.0 if args.reset_noise is None else float(args.reset_noise))
        conditions = conditions_of([extra.to_dict()])
    else:
        conditions = conditions_of(entry.get("conditions", []))
    budget = grid_budget(env_id, quick=(args.irl_budget or entry.get("irl", "full")) == "quick")
    overrides = {key: value for key, value in entry.get("irl_overrides", {}).items() if not key.startswith("_")}
    unknown = sorted(set(overrides) - set(budget))
    if unknown:
        raise InputError(f"task table: {env_id}'s transfer irl_overrides has unknown key(s) {', '.join(unknown)}; "
                         f"valid are {', '.join(sorted(budget))}")
    budget.update(overrides)
    if args.irl_epochs is not None:
        budget["epochs"] = int(args.irl_epochs)
    if args.irl_steps is not None:
        budget["timesteps_per_epoch"] = int(args.irl_steps)
    irl_overrides = irl_config_overrides(args.irl or [], "--irl", fixed=GRID_IRL_FIELDS)
    if irl_overrides:  # only when given, so the cells of before keep their config
        budget["irl_overrides"] = irl_overrides
    steps = int(args.budget if args.budget is not None else entry.get("retrain_steps", 50_000))
    if steps < 1:
        raise InputError(f"--budget {steps}: the retrain budget must be >= 1 env step")
    return {"retrain_steps": steps, "irl_budget": budget, "conditions": conditions}


def check_conditions(env_id: str, conditions: list[Any]) -> None:
    """Builds each condition's env once: an unknown key or a breaking value fails here, before any work."""
    from feature4irl_ros.core.tasks import make_perturbed_env

    for condition in conditions:
        make_perturbed_env(env_id, condition.settings, condition.reset_noise).close()


def choose_methods(requested: list[str] | None, peers_option: str | None) -> tuple[list[str], str | None, str]:
    """Methods (random and expert always), the peer python when peers run, and a note on what was left out."""
    from feature4irl_ros.cli.transfer_peers import SETUP, find_peers_python, peers_python

    if requested:
        methods = list(dict.fromkeys(["random", "expert", *requested]))
        wanted = [m for m in methods if m in PEERS]
        return methods, str(peers_python(peers_option)) if wanted else None, ""
    python = find_peers_python(peers_option)
    if python is None:
        return [m for m in METHODS if m not in PEERS], None, f"bc, gail, airl left out: no peer venv (`{SETUP}`)"
    return list(METHODS), str(python), ""


def _run(args: argparse.Namespace) -> int:
    from feature4irl_ros.cli.transfer_report import write_results

    check_backend(args.backend)
    envs = args.env or tasks_with("transfer")
    if (args.perturb or args.reset_noise is not None) and len(envs) != 1:
        raise InputError("--perturb/--reset-noise define a condition of one task: pass a single --env")
    settings = {env_id: study_settings(env_id, args) for env_id in envs}
    for env_id, entry in settings.items():
        check_conditions(env_id, entry["conditions"])
    methods, python, note = choose_methods(args.methods, args.peers_python)
    seeds = list(args.seeds or DEFAULT_SEEDS)
    out = args.out or locate.work_dir() / "results" / args.name
    cells_dir = out / "cells"
    cells_dir.mkdir(parents=True, exist_ok=True)
    cells = [cell for env_id, entry in settings.items()
             for cell in make_cells(env_id, methods, seeds, entry["conditions"],
                                    retrain_steps=entry["retrain_steps"], irl_budget=entry["irl_budget"])]
    print(f"[transfer] {len(cells)} cells -> {out} (backend {args.backend}"
          f"{', address ' + args.address if args.address else ''}); methods {' '.join(methods)}; "
          f"seeds {' '.join(map(str, seeds))}" + (f"; {note}" if note else ""), flush=True)
    for env_id, entry in settings.items():
        b = entry["irl_budget"]
        print(f"[transfer] {env_id}: retrain B = {entry['retrain_steps']} env steps; IRL {b['epochs']} epochs × "
              f"{b['timesteps_per_epoch']} steps (stop at rel. gap {b['stop_rel_gap']}, "
              + (f"≤ {b['max_wall_s']} s)" if b["max_wall_s"] else "no wall-time cap)")
              + overrides_label(b.get("irl_overrides"))
              + f"; conditions {', '.join(c.name for c in entry['conditions'])}", flush=True)

    changed = overrides_label(next(iter(settings.values()))["irl_budget"].get("irl_overrides"))
    results: dict[str, dict[str, Any]] = {}
    jobs: list[Job] = []
    grid_features = CellFeatures() if args.irl_from is not None else None
    for cell in cells:
        hit = cached(cell, cells_dir)
        if hit is None and cell.method == "irl" and grid_features is not None:
            hit, how = irl_from_grid(cell, args.irl_from, grid_features)
            print(f"[transfer] {cell.name}: {how}", flush=True)
            if hit is not None:
                (cells_dir / f"{cell.name}.json").write_text(_dumps(hit))
        if hit is not None:
            results[cell.name] = hit
            continue
        if cell.method == "irl" and (cells_dir / f"{cell.name}.json").exists():  # stale: its checkpoints too
            shutil.rmtree(out / "runs" / cell.irl_spec().name, ignore_errors=True)
        jobs.append(_job(cell, str(out), python))
    print(f"[transfer] {len(results)} cells reused, {len(jobs)} to run", flush=True)

    def write(complete: bool) -> None:
        order = {cell.name: i for i, cell in enumerate(cells)}
        rows = sorted((r for r in results.values() if r["name"] in order), key=lambda r: order[r["name"]])
        rows += earlier_cells(cells_dir, settings, skip=set(order))
        ran = table_seeds(rows) or seeds
        write_results(rows, out, label=f"transfer study, seeds {', '.join(map(str, ran))} (n per method below)"
                      + changed + ("" if complete else " (PARTIAL: interrupted)"),
                      command="feature4irl " + " ".join(sys.argv[1:]), complete=complete,
                      settings={env: {**entry, "conditions": [c.to_dict() for c in entry["conditions"]],
                                      "methods": methods, "seeds": seeds} for env, entry in settings.items()})

    try:
        for key, result in run_jobs(jobs, backend=args.backend, workers=args.workers, address=args.address,
                                    done=results, spread=True):
            (cells_dir / f"{key}.json").write_text(_dumps(result))
            results[key] = result
            print(_progress(result), flush=True)
    except KeyboardInterrupt as stop:
        write(complete=False)
        print(f"[transfer] interrupted: {len(results)} finished cells kept in {cells_dir}; rerun to resume",
              file=sys.stderr, flush=True)
        return exit_code(stop)
    write(complete=True)
    print((out / "table.md").read_text())
    return 0


def table_seeds(rows: Sequence[Mapping[str, Any]]) -> list[int]:
    """The seeds the table has a row for: those of retrained or peer cells. random and expert run once,
    and an irl cell (kept from an earlier run or taken with --irl-from) is no row of its own."""
    return sorted({int(r["seed"]) for r in rows if r["method"] not in ("random", "expert", "irl")})


def earlier_cells(cells_dir: Path, settings: dict[str, Any], *, skip: set[str]) -> list[dict[str, Any]]:
    """Finished cells of these tasks from earlier runs into the same folder (other methods or seeds) whose
    settings still match and whose conditions are this run's: the report covers everything done so far."""
    rows = []
    for path in sorted(cells_dir.glob("*.json")):
        data = json.loads(path.read_text())
        if data.get("name") in skip or data.get("env_id") not in settings or "cell" not in data:
            continue
        known = {c.name for c in settings[data["env_id"]]["conditions"]}
        cell = Cell.from_dict(data["cell"])
        if cell.method in ("irl", "ours") and not same_reward_settings(cell, settings[data["env_id"]]["irl_budget"]):
            continue  # a reward learned with other IRL settings is another study's
        if {c["name"] for c in cell.conditions} <= known and cached(cell, cells_dir) is not None:
            rows.append(data)
    return rows


def _job(cell: Cell, out: str, python: str | None) -> Job:
    """The job of a cell; an ``ours`` cell waits on its ``irl`` cell (whose result it gets)."""
    if cell.method == "irl":
        return Job(cell.name, run_irl, (cell.to_dict(), out))
    if cell.method == "ours":
        return Job(cell.name, run_retrain, (cell.to_dict(), out), after=cell.irl_cell.name)
    if cell.method == "ceiling":
        return Job(cell.name, run_retrain, (cell.to_dict(), out))
    if cell.method in PEERS:
        return Job(cell.name, run_peer, (cell.to_dict(), out, python))
    return Job(cell.name, run_reference, (cell.to_dict(), out))


def _dumps(result: dict[str, Any]) -> str:
    return json.dumps(result, indent=2) + "\n"


def _progress(result: dict[str, Any]) -> str:
    node = result.get("ran_on", {}).get("ray_node_id") or result.get("ran_on", {}).get("host", "?")
    where = f"{result['wall_s']:.0f} s on {str(node)[:12]}"
    if result["method"] == "irl":
        irl = result["irl"]
        return (f"[transfer] {result['env_id']} irl seed {result['seed']}: features {' '.join(irl['features'])}; "
                f"nominal {irl['true_return_mean']:.1f} ± {irl['true_return_std']:.1f}; {irl['env_steps']} env "
                f"steps; {where}")
    parts = [f"{name} {r['return_mean']:.1f} ± {r['return_std']:.1f}" for name, r in result["conditions"].items()]
    return f"[transfer] {result['env_id']} {result['method']} seed {result['seed']}: {'; '.join(parts)}; {where}"
