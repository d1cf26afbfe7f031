"""The selected reward features φ(s): a frozen value object that rebuilds the exact callable from JSON."""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.core.bases import (
    Basis,
    BasisError,
    Normalization,
    PolynomialBasis,
    basis_from_dict,
    check_states,
    polynomial_parts,
)
from feature4irl_ros.errors import InputError

FloatArray = NDArray[np.float64]
SCHEMA_VERSION = 1


class FeatureSetError(InputError):
    """An inconsistent feature set or spec; the message names the fix."""


def _float_or_none(value: float) -> float | str | None:
    """JSON has no NaN/inf: NaN (excluded candidate) -> None, ±inf (perfect fit) -> "inf"/"-inf"."""
    if math.isnan(value):
        return None
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return float(value)


def _float_from_json(value: float | str | None) -> float:
    return float("nan") if value is None else float(value)


@dataclass(frozen=True, eq=False)
class FeatureSet:
    """Selected features ``fs.names`` over candidates of ``basis`` on normalised states.

    ``fs(states)`` maps ``(N, state_dim)`` raw states to ``(N, k)``: ``basis(normalization(s))[:, selected]``.
    ``candidate_scores`` holds one F-statistic per candidate (NaN where excluded, e.g. zero variance).
    ``metadata`` is JSON-able provenance (bandwidth, rule details, ...) and is part of the content ``id``.
    """

    basis: Basis
    normalization: Normalization
    selected_indices: tuple[int, ...]
    candidate_scores: tuple[float, ...]
    env_id: str = ""
    state_names: tuple[str, ...] = ()
    num_trajectories: int = 0
    selection_rule: str = ""
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        d = self.basis.state_dim
        if self.normalization.state_dim != d:
            raise FeatureSetError(f"normalization is for {self.normalization.state_dim} entries, basis for {d}")
        names = tuple(self.state_names) or tuple(f"s{i}" for i in range(d))
        if len(names) != d:
            raise FeatureSetError(f"{len(names)} state names for state size {d}")
        object.__setattr__(self, "state_names", tuple(str(n) for n in names))
        indices = tuple(int(i) for i in self.selected_indices)
        n = self.basis.n_outputs
        if not indices:
            raise FeatureSetError("a feature set needs at least one selected feature")
        if any(i < 0 or i >= n for i in indices) or len(set(indices)) != len(indices):
            raise FeatureSetError(f"selected indices {indices} must be distinct and in 0..{n - 1}")
        object.__setattr__(self, "selected_indices", indices)
        scores = tuple(float(s) for s in self.candidate_scores) if self.candidate_scores else (float("nan"),) * n
        if len(scores) != n:
            raise FeatureSetError(f"{len(scores)} candidate scores for {n} candidates")
        object.__setattr__(self, "candidate_scores", scores)
        metadata = json.loads(json.dumps(dict(self.metadata), sort_keys=True))
        object.__setattr__(self, "metadata", metadata)
        object.__setattr__(self, "num_trajectories", int(self.num_trajectories))

    # ------------------------------------------------------------------------------------------ views

    @property
    def state_dim(self) -> int:
        return self.basis.state_dim

    @property
    def k(self) -> int:
        return len(self.selected_indices)

    @property
    def candidate_names(self) -> tuple[str, ...]:
        return self.basis.names()

    @property
    def names(self) -> tuple[str, ...]:
        """Selected feature names, in the order of the reward weights."""
        candidates = self.candidate_names
        return tuple(candidates[i] for i in self.selected_indices)

    @property
    def readable_names(self) -> tuple[str, ...]:
        """Selected names with state names, e.g. ``x_dot^2``."""
        candidates = self.basis.readable_names(self.state_names)
        return tuple(candidates[i] for i in self.selected_indices)

    @property
    def selected_scores(self) -> tuple[float, ...]:
        return tuple(self.candidate_scores[i] for i in self.selected_indices)

    @property
    def id(self) -> str:
        """Hex SHA-256 prefix (16 digits) of the canonical JSON spec."""
        canonical = json.dumps(self._content(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(canonical.encode()).hexdigest()[:16]

    # ------------------------------------------------------------------------------------------ φ

    def __call__(self, states: NDArray[Any]) -> FloatArray:
        """``(N, state_dim)`` raw states -> ``(N, k)`` features (a ``(d,)`` state gives ``(1, k)``)."""
        try:
            array = check_states(states, self.state_dim)
        except BasisError as error:
            raise FeatureSetError(f"feature set {self.id}: {error}") from error
        return self.basis.evaluate(self.normalization.apply(array), self.selected_indices)

    def candidates(self, states: NDArray[Any]) -> FloatArray:
        """``(N, state_dim)`` -> ``(N, n_candidates)`` every candidate feature."""
        array = check_states(states, self.state_dim)
        return self.basis.evaluate(self.normalization.apply(array))

    def with_selection(self, indices: Sequence[int], rule: str) -> FeatureSet:
        """Same candidates and scores, another subset (e.g. a different k)."""
        return FeatureSet(
            self.basis, self.normalization, tuple(indices), self.candidate_scores, self.env_id,
            self.state_names, self.num_trajectories, rule, self.metadata,
        )

    # ------------------------------------------------------------------------------------------ building

    @classmethod
    def from_names(
        cls,
        names: Sequence[str],
        *,
        state_dim: int,
        env_id: str = "",
        state_names: Sequence[str] = (),
    ) -> FeatureSet:
        """Fixed features on raw states from names like ``s3``, ``s1^2``, ``s1*s3``, ``1``, ``s0*s2-s1*s3``."""
        if isinstance(names, str):
            raise FeatureSetError(f"names must be a list of feature names, got the string {names!r}")
        if not names:
            raise FeatureSetError("no feature names given: pass e.g. ['s1^2', 's1*s3']")
        try:
            basis = PolynomialBasis.from_names(list(names), state_dim, tuple(state_names))
        except BasisError as error:
            raise FeatureSetError(str(error)) from error
        if len(set(basis.names())) != len(basis.names()):
            raise FeatureSetError(f"duplicate feature names in {list(names)}")
        return cls(
            basis, Normalization.identity(state_dim), tuple(range(len(names))), (), env_id,
            tuple(state_names), 0, "given",
        )

    # ------------------------------------------------------------------------------------------ (de)serialising

    def _content(self) -> dict[str, Any]:
        return {
            "schema": SCHEMA_VERSION,
            "env_id": self.env_id,
            "state_names": list(self.state_names),
            "basis": self.basis.to_dict(),
            "normalization": self.normalization.to_dict(),
            "selected_indices": list(self.selected_indices),
            "candidate_scores": [_float_or_none(s) for s in self.candidate_scores],
            "num_trajectories": self.num_trajectories,
            "selection_rule": self.selection_rule,
            "metadata": dict(self.metadata),
        }

    def to_dict(self) -> dict[str, Any]:
        """JSON-able dict (NaN scores as ``None``); also carries derived ``id``/``names`` for readers."""
        data = self._content()
        data["id"] = self.id
        data["names"] = list(self.names)
        data["candidate_names"] = list(self.candidate_names)
        degree, constant = polynomial_parts(self.basis)
        data["basis_kind"] = self.basis.kind
        data["degree"] = degree
        data["include_constant"] = constant
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FeatureSet:
        """Inverse of :meth:`to_dict`; checks the stored ``id`` when present."""
        try:
            if int(data.get("schema", SCHEMA_VERSION)) != SCHEMA_VERSION:
                raise FeatureSetError(f"feature set schema {data['schema']} unsupported (expected {SCHEMA_VERSION})")
            fs = cls(
                basis_from_dict(data["basis"]),
                Normalization.from_dict(data["normalization"]),
                tuple(data["selected_indices"]),
                tuple(_float_from_json(s) for s in data["candidate_scores"]),
                str(data.get("env_id", "")),
                tuple(data.get("state_names", ())),
                int(data.get("num_trajectories", 0)),
                str(data.get("selection_rule", "")),
                dict(data.get("metadata", {})),
            )
        except KeyError as error:
            raise FeatureSetError(
                f"feature set spec lacks the field {error}: write it with FeatureSet.to_json"
            ) from error
        except BasisError as error:
            raise FeatureSetError(str(error)) from error
        stored = data.get("id")
        if stored is not None and stored != fs.id:
            raise FeatureSetError(f"feature set id {stored} does not match its content ({fs.id}): the spec was edited")
        return fs

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, allow_nan=False)

    @classmethod
    def from_json(cls, text: str) -> FeatureSet:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as error:
            raise FeatureSetError(f"feature set JSON unreadable: {error}") from error
        if not isinstance(data, dict):
            raise FeatureSetError("feature set JSON must be an object written by FeatureSet.to_json")
        return cls.from_dict(data)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, FeatureSet):
            return NotImplemented
        return self.to_json() == other.to_json()

    def __hash__(self) -> int:
        return hash(self.id)

    def __repr__(self) -> str:
        return f"FeatureSet(id={self.id}, env_id={self.env_id!r}, names={list(self.names)})"
