"""Changed dynamics: ``KEY=VALUE`` settings applied to a gymnasium env, for retraining under transfer.

A KEY is either a numeric attribute of the unwrapped env (Pendulum ``m``, ``l``, ``g``; CartPole
``length``, ``masspole``, ``force_mag``; Acrobot ``LINK_MASS_2``, ...; any other env's attributes alike)
or, for a MuJoCo env, a model field ``model.<field>[<name or index>]`` (optionally ``[column]``), e.g.
``model.body_mass[thigh]`` or ``model.geom_friction[foot_geom][0]``. Attributes that an env derives
from others in its constructor are recomputed from the task table's ``perturbation.derived``
expressions (CartPole's ``total_mass = masspole + masscart``). The env is stepped once after the
change: a value that makes it produce non-finite numbers is refused.

Start states: a reset-noise factor X widens the reset distribution X-fold, through the env's own
``reset_noise_scale`` argument (MuJoCo) or the reset options of the task table's
``perturbation.reset_options`` (classic control: CartPole's ``low``/``high``, Pendulum's ``y_init``).
"""

from __future__ import annotations

import ast
import math
import numbers
import re
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from feature4irl_ros.errors import InputError

_MODEL_KEY = re.compile(r"^model\.(?P<field>[a-z_]+)\[(?P<row>[^\]]+)\](?:\[(?P<column>\d+)\])?$")
# model field prefix -> (MuJoCo object type whose names index its rows, the model's count of them)
_FIELD_OBJECTS = {"body": ("mjOBJ_BODY", "nbody"), "geom": ("mjOBJ_GEOM", "ngeom"), "jnt": ("mjOBJ_JOINT", "njnt"),
                  "dof": ("mjOBJ_JOINT", "njnt"), "actuator": ("mjOBJ_ACTUATOR", "nu"), "site": ("mjOBJ_SITE", "nsite")}


class PerturbationError(InputError):
    """A perturbation that names no setting of the env, is not a number, or breaks the env."""


def parse_perturbations(items: Sequence[str]) -> dict[str, float]:
    """``["m=1.3", "l=1.2"]`` -> ``{"m": 1.3, "l": 1.2}``; clear errors for anything else."""
    result: dict[str, float] = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise PerturbationError(f"perturbation '{item}' is not KEY=VALUE (e.g. m=1.3 or model.body_mass[torso]=4)")
        try:
            value = float(text)
        except ValueError:
            raise PerturbationError(f"perturbation '{item}': '{text}' is not a number") from None
        if not math.isfinite(value):
            raise PerturbationError(f"perturbation '{item}': the value must be finite")
        if key in result:
            raise PerturbationError(f"perturbation key '{key}' is given twice")
        result[key] = value
    return result


@dataclass(frozen=True)
class Condition:
    """One test condition: dynamics changes (``KEY -> value``) and a reset-width factor (1 = nominal)."""

    settings: Mapping[str, float] = field(default_factory=dict)
    reset_noise: float = 1.0

    @property
    def name(self) -> str:
        """``nominal``, or e.g. ``m=1.3,l=1.2`` / ``reset_noise=2`` (sorted keys; a file-name-safe label)."""
        parts = [f"{key}={value:g}" for key, value in sorted(self.settings.items())]
        if self.reset_noise != 1.0:
            parts.append(f"reset_noise={self.reset_noise:g}")
        return ",".join(parts) or "nominal"

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "perturb": dict(self.settings), "reset_noise": self.reset_noise}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Condition:
        return cls({str(k): float(v) for k, v in dict(data.get("perturb", {})).items()},
                   float(data.get("reset_noise", 1.0)))


class ScaledReset(gym.Wrapper):
    """Passes reset options (bounds scaled by the reset-noise factor) to every ``reset``; the caller's
    own options win."""

    def __init__(self, env: gym.Env, options: Mapping[str, float]):
        super().__init__(env)
        self.scaled_options = dict(options)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        return self.env.reset(seed=seed, options={**self.scaled_options, **(options or {})})


def reset_noise_kwargs(env_id: str, factor: float) -> dict[str, float]:
    """``gym.make`` kwargs that widen the reset noise ``factor``-fold, for envs with ``reset_noise_scale``
    (MuJoCo); empty when the env has no such argument."""
    import inspect

    check_reset_noise(factor)
    if factor == 1.0:
        return {}
    env = gym.make(env_id)
    try:
        parameter = inspect.signature(type(env.unwrapped).__init__).parameters.get("reset_noise_scale")
    finally:
        env.close()
    if parameter is None or not _is_number(parameter.default):
        return {}
    return {"reset_noise_scale": float(parameter.default) * factor}


def check_reset_noise(factor: float) -> None:
    if not (math.isfinite(factor) and factor > 0):
        raise PerturbationError(f"reset noise {factor}: must be a positive factor of the nominal width (1 = nominal)")


def scale_reset(env: gym.Env, factor: float, options: Mapping[str, float] | None,
                *, made_with: Mapping[str, float]) -> gym.Env:
    """Wraps ``env`` so its resets draw from an ``factor``-times wider distribution. ``made_with``: the
    kwargs of :func:`reset_noise_kwargs` the env was made with (then nothing more is needed)."""
    check_reset_noise(factor)
    if factor == 1.0 or made_with:
        return env
    if not options:
        name = env.spec.id if env.spec else type(env.unwrapped).__name__
        raise PerturbationError(f"{name} has no reset_noise_scale argument and no perturbation.reset_options in "
                                "the task table: add the env's reset options there (e.g. {\"low\": -0.05, "
                                "\"high\": 0.05}) to use --reset-noise")
    return ScaledReset(env, {key: float(value) * factor for key, value in options.items()})


def perturbable_attributes(env: Any) -> list[str]:
    """Public numeric attributes of the unwrapped env (its own and its class's), sorted."""
    unwrapped = env.unwrapped
    names = set(vars(unwrapped)) | {n for klass in type(unwrapped).__mro__ for n in vars(klass)}
    return sorted(n for n in names if not n.startswith("_") and _is_number(getattr(unwrapped, n, None)))


def _is_number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _valid_keys_hint(env: Any) -> str:
    hint = f"valid keys of {env.spec.id if env.spec else type(env.unwrapped).__name__}: " \
           f"{', '.join(perturbable_attributes(env))}"
    if hasattr(env.unwrapped, "model") and hasattr(env.unwrapped.model, "body_mass"):
        hint += "; and model fields, e.g. model.body_mass[<body>], model.geom_friction[<geom>][0]"
    return hint


def _model_row(model: Any, field: str, row: str) -> int:
    import mujoco

    if row.isdigit():
        return int(row)
    entry = _FIELD_OBJECTS.get(field.split("_")[0])
    if entry is None:
        raise PerturbationError(f"model field '{field}' has no named rows: index it by number, e.g. {field}[0]")
    object_type = getattr(mujoco.mjtObj, entry[0])
    index = int(mujoco.mj_name2id(model, object_type, row))
    if index < 0:
        names = [mujoco.mj_id2name(model, object_type, i) for i in range(int(getattr(model, entry[1])))]
        raise PerturbationError(f"'{row}' is not a {entry[0][6:].lower()} of the model: choose from {names}")
    if field.startswith("dof_"):
        index = int(model.jnt_dofadr[index])
    return index


def _set_model_field(env: Any, key: str, value: float) -> float:
    match = _MODEL_KEY.match(key)
    model = getattr(env.unwrapped, "model", None)
    if match is None or model is None or not hasattr(model, match["field"]):
        raise PerturbationError(f"unknown perturbation key '{key}': {_valid_keys_hint(env)}")
    array = getattr(model, match["field"])
    row = _model_row(model, match["field"], match["row"])
    column = int(match["column"]) if match["column"] is not None else None
    if row >= array.shape[0] or (column is not None and (array.ndim < 2 or column >= array.shape[1])):
        raise PerturbationError(f"'{key}' is out of range: model.{match['field']} has shape {array.shape}")
    if column is None and array.ndim > 1 and array.shape[1] > 1:
        raise PerturbationError(f"model.{match['field']} has {array.shape[1]} columns: add one, e.g. {key}[0]")
    index = (row, column) if column is not None else (row,) if array.ndim == 1 else (row, 0)
    old = float(array[index])
    array[index] = value
    return old


def _evaluate(expression: str, unwrapped: Any) -> float:
    """Arithmetic (+ - * /) over the env's attribute names and numbers."""
    def walk(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return walk(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float) and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name):
            return float(getattr(unwrapped, node.id))
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Add | ast.Sub | ast.Mult | ast.Div):
            left, right = walk(node.left), walk(node.right)
            operations = {ast.Add: left + right, ast.Sub: left - right, ast.Mult: left * right}
            return operations[type(node.op)] if not isinstance(node.op, ast.Div) else left / right
        raise PerturbationError(f"task table perturbation.derived: '{expression}' is not + - * / of attributes")
    return walk(ast.parse(expression, mode="eval"))


def apply_perturbations(env: Any, settings: Mapping[str, float], *, derived: Mapping[str, str] | None = None,
                        check_steps: int = 5) -> dict[str, tuple[float, float]]:
    """Sets every ``KEY=VALUE`` on ``env`` (in place); returns ``{key: (old, new)}``."""
    unwrapped = env.unwrapped
    attributes = set(perturbable_attributes(env))
    changed: dict[str, tuple[float, float]] = {}
    for key, value in settings.items():
        if key.startswith("model."):
            changed[key] = (_set_model_field(env, key, value), float(value))
            continue
        if key not in attributes:
            raise PerturbationError(f"unknown perturbation key '{key}': {_valid_keys_hint(env)}")
        old = getattr(unwrapped, key)
        setattr(unwrapped, key, type(old)(value) if isinstance(old, int) and float(value).is_integer() else value)
        changed[key] = (float(old), float(value))
    for name, expression in (derived or {}).items():
        setattr(unwrapped, name, _evaluate(expression, unwrapped))
    if hasattr(unwrapped, "model") and hasattr(unwrapped, "data") and any(k.startswith("model.") for k in settings):
        import mujoco

        mujoco.mj_setConst(unwrapped.model, unwrapped.data)
    _check_env(env, changed, check_steps)
    return changed


def _check_env(env: Any, changed: Mapping[str, tuple[float, float]], steps: int) -> None:
    what = ", ".join(f"{k}={new:g}" for k, (_, new) in changed.items())
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):  # the env's own warnings say less than ours
            warnings.simplefilter("ignore")
            env.reset(seed=0)
            env.action_space.seed(0)
            for _ in range(steps):
                obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
                if not (np.all(np.isfinite(obs)) and np.isfinite(reward)):
                    raise PerturbationError(f"{what} breaks the env: it produced a non-finite observation or "
                                            "reward; choose a milder value")
                if terminated or truncated:
                    env.reset()
    except PerturbationError:
        raise
    except Exception as error:  # an env rejects the value in its own way (ValueError, mujoco errors, ...)
        raise PerturbationError(f"{what} breaks the env: {type(error).__name__}: {error}") from error
