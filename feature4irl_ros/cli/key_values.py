"""``KEY=VALUE`` command-line pairs: one parser for every option that overrides a config's fields."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Collection, Mapping, Sequence
from typing import Any

from feature4irl_ros.errors import InputError


def key_values(pairs: Sequence[str], flag: str, valid: Sequence[str] | None = None) -> dict[str, Any]:
    """``KEY=VALUE`` pairs as a dict, VALUE parsed as JSON, else kept as text; a pair without ``=`` or
    (when ``valid`` is given) with another key is an InputError naming ``flag`` and the valid keys."""
    values: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key or (valid is not None and key not in valid):
            keys = f"KEY one of {', '.join(valid)}" if valid is not None else "e.g. gamma=0.95 or n_steps=256"
            raise InputError(f"{flag} {pair!r}: write KEY=VALUE, {keys}")
        try:
            values[key] = json.loads(text)
        except json.JSONDecodeError:
            values[key] = text
    return values


def irl_config_overrides(pairs: Sequence[str], flag: str, *, fixed: Collection[str] = ()) -> dict[str, Any]:
    """``KEY=VALUE`` pairs as IrlConfig overrides (``theta_init=zero``, ``learning_rate=0.1``, ...); a key
    that is no IrlConfig field, or one of ``fixed`` (set by the command itself), is an InputError
    naming the keys ``flag`` takes."""
    from feature4irl_ros.core.maxent import IrlConfig

    return key_values(pairs, flag, sorted(f.name for f in dataclasses.fields(IrlConfig) if f.name not in fixed))


def learner_config_overrides(pairs: Sequence[str], flag: str) -> dict[str, Any]:
    """``KEY=VALUE`` pairs as ``LearnerConfig.from_task`` overrides: a LearnerConfig field (``gamma``,
    ``n_envs``, ...) or else an SB3 constructor argument (``n_steps``, ``gae_lambda``, ...), which goes
    to ``algo_kwargs``."""
    from feature4irl_ros.core.learners import LearnerConfig

    fields = {f.name for f in dataclasses.fields(LearnerConfig)} - {"algo_kwargs", "timesteps_per_epoch"}
    values = key_values(pairs, flag)
    overrides = {key: value for key, value in values.items() if key in fields}
    algo_kwargs = {key: value for key, value in values.items() if key not in fields}
    return {**overrides, "algo_kwargs": algo_kwargs} if algo_kwargs else overrides


def overrides_label(overrides: Mapping[str, Any] | None, *, section: str = "IRL") -> str:
    """``"; IRL key = value"`` per override (``section`` names the config), sorted by key, SB3 arguments
    (``algo_kwargs``) one by one (``""`` for none): the tables' headings."""
    flat = {key: value for key, value in (overrides or {}).items() if key != "algo_kwargs"}
    flat.update((overrides or {}).get("algo_kwargs", {}))
    return "".join(f"; {section} {key} = {value}" for key, value in sorted(flat.items()))
