"""Candidate feature bases: polynomial (any degree, or explicit signed sums of monomials), RBF, Fourier.

Every basis maps normalised states ``z`` of shape ``(N, d)`` to ``(N, n_outputs)`` in one vectorised call,
names each output, and serialises to a plain dict that rebuilds the same numbers exactly. Normalisation
``z = (s - offset) / scale`` is a separate :class:`Normalization` fitted on the demonstration states.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from feature4irl_ros.errors import InputError

FloatArray = NDArray[np.float64]
NORMALIZATIONS = ("none", "scale", "zscore")


class BasisError(InputError):
    """A basis spec or feature expression that cannot be used; the message names the fix."""


def check_states(states: object, state_dim: int, *, what: str = "states") -> FloatArray:
    """``states`` as a finite float64 ``(N, state_dim)`` array (a single ``(d,)`` state becomes ``(1, d)``)."""
    array = np.asarray(states, dtype=np.float64)
    if array.ndim == 1:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != state_dim:
        raise BasisError(f"{what} must have shape (N, {state_dim}), got {array.shape}: pass one row per state")
    if not np.all(np.isfinite(array)):
        raise BasisError(f"{what} contain NaN or inf: drop or repair those states first")
    return array


# ---------------------------------------------------------------------------------------------- normalisation


@dataclass(frozen=True)
class Normalization:
    """``z = (s - offset) / scale`` per state entry; ``mode`` records how it was fitted."""

    mode: str
    offset: tuple[float, ...]
    scale: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.mode not in NORMALIZATIONS:
            raise BasisError(f"normalization '{self.mode}' unknown: use one of {', '.join(NORMALIZATIONS)}")
        offset = tuple(float(v) for v in self.offset)
        scale = tuple(float(v) for v in self.scale)
        if len(offset) != len(scale):
            raise BasisError(f"normalization offset has {len(offset)} entries, scale {len(scale)}")
        if not all(np.isfinite(offset)) or not all(np.isfinite(scale)) or any(s <= 0 for s in scale):
            raise BasisError("normalization offsets must be finite and scales finite and > 0")
        object.__setattr__(self, "offset", offset)
        object.__setattr__(self, "scale", scale)

    @classmethod
    def identity(cls, state_dim: int) -> Normalization:
        return cls("none", (0.0,) * state_dim, (1.0,) * state_dim)

    @classmethod
    def fit(cls, states: FloatArray, mode: str = "none") -> Normalization:
        """Fit on ``(N, d)`` states. ``scale`` divides by the std, ``zscore`` also subtracts the mean.

        A constant state entry (std 0) keeps scale 1 so it stays finite; ranking then excludes it.
        """
        states = np.asarray(states, dtype=np.float64)
        d = states.shape[1]
        if mode not in NORMALIZATIONS:
            raise BasisError(f"normalization '{mode}' unknown: use one of {', '.join(NORMALIZATIONS)}")
        if mode == "none":
            return cls.identity(d)
        std = states.std(axis=0)
        scale = np.where(std > 0, std, 1.0)
        offset = states.mean(axis=0) if mode == "zscore" else np.zeros(d)
        return cls(mode, tuple(offset.tolist()), tuple(scale.tolist()))

    @property
    def state_dim(self) -> int:
        return len(self.offset)

    def apply(self, states: FloatArray) -> FloatArray:
        """``(N, d)`` -> ``(N, d)`` normalised states."""
        if self.mode == "none":
            return states
        return (states - np.asarray(self.offset)) / np.asarray(self.scale)

    def to_dict(self) -> dict[str, Any]:
        return {"mode": self.mode, "offset": list(self.offset), "scale": list(self.scale)}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Normalization:
        return cls(str(data["mode"]), tuple(data["offset"]), tuple(data["scale"]))


# ---------------------------------------------------------------------------------------------- interface


@runtime_checkable
class Basis(Protocol):
    """A family of candidate features on normalised states."""

    @property
    def kind(self) -> str:
        """Family name: polynomial, rbf, fourier or a "+"-joined mix."""
        ...

    @property
    def state_dim(self) -> int: ...

    @property
    def n_outputs(self) -> int: ...

    def names(self) -> tuple[str, ...]:
        """Canonical output names (``s<i>`` syntax for polynomials)."""
        ...

    def readable_names(self, state_names: Sequence[str]) -> tuple[str, ...]:
        """Names with state names substituted, e.g. ``x_dot^2``."""
        ...

    def evaluate(self, z: FloatArray, columns: Sequence[int] | None = None) -> FloatArray:
        """``(N, d)`` normalised states -> ``(N, n_outputs)`` (or only ``columns``)."""
        ...

    def to_dict(self) -> dict[str, Any]: ...


def _columns(columns: Sequence[int] | None, n: int) -> list[int]:
    if columns is None:
        return list(range(n))
    cols = [int(c) for c in columns]
    if any(c < 0 or c >= n for c in cols):
        raise BasisError(f"column indices {cols} out of range for a basis with {n} outputs")
    return cols


# ---------------------------------------------------------------------------------------------- polynomials

# One feature = signed sum of monomials: ((coefficient, exponents), ...), exponents of length d.
Term = tuple[float, tuple[int, ...]]
Expression = tuple[Term, ...]


def monomial_name(exponents: Sequence[int], state_names: Sequence[str] | None = None) -> str:
    """``(0, 2, 0, 0)`` -> ``s1^2``; ``(0, 1, 0, 1)`` -> ``s1*s3``; all zero -> ``1``."""
    parts = []
    for i, e in enumerate(exponents):
        if e == 0:
            continue
        base = state_names[i] if state_names else f"s{i}"
        parts.append(base if e == 1 else f"{base}^{e}")
    return "*".join(parts) if parts else "1"


def expression_name(expression: Expression, state_names: Sequence[str] | None = None) -> str:
    """Signed sum, e.g. ``s0*s2-s1*s3``; coefficients other than ±1 are written ``0.5*s1``."""
    out = ""
    for index, (coefficient, exponents) in enumerate(expression):
        mono = monomial_name(exponents, state_names)
        magnitude = abs(coefficient)
        body = mono if magnitude == 1.0 else (repr(magnitude) if mono == "1" else f"{magnitude!r}*{mono}")
        sign = "-" if coefficient < 0 else ("+" if index else "")
        out += sign + body
    return out or "0"


_NUMBER = r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_SPLIT = re.compile(r"(?<![eE])(?=[+-])")


def parse_expression(text: str, state_dim: int, state_names: Sequence[str] = ()) -> Expression:
    """Parse ``s3``, ``s1^2``, ``s1*s3``, ``1``, ``2*s0``, ``s0*s2-s1*s3`` (or state names) into monomials."""
    source = text.replace(" ", "")
    if not source:
        raise BasisError("empty feature name: use e.g. 's1^2', 's1*s3', 's0' or '1'")
    lookup = {f"s{i}": i for i in range(state_dim)}
    lookup.update({name: i for i, name in enumerate(state_names)})
    terms: dict[tuple[int, ...], float] = {}
    order: list[tuple[int, ...]] = []
    for chunk in _SPLIT.split(source):
        if not chunk:
            continue
        sign = -1.0 if chunk[0] == "-" else 1.0
        body = chunk[1:] if chunk[0] in "+-" else chunk
        if not body:
            raise BasisError(f"feature '{text}': dangling sign")
        coefficient = sign
        exponents = [0] * state_dim
        for factor in body.split("*"):
            match = re.fullmatch(rf"({_NUMBER})|([A-Za-z_][A-Za-z0-9_]*)(?:\^(\d+))?", factor)
            if match is None:
                raise BasisError(
                    f"feature '{text}': cannot read '{factor}'; write monomials like s1^2 or s1*s3 "
                    f"(state entries s0..s{state_dim - 1})"
                )
            if match.group(1) is not None:
                coefficient *= float(match.group(1))
                continue
            name = match.group(2)
            if name not in lookup:
                raise BasisError(
                    f"feature '{text}': unknown state entry '{name}'; use s0..s{state_dim - 1}"
                    + (f" or {', '.join(state_names)}" if state_names else "")
                )
            exponents[lookup[name]] += int(match.group(3) or 1)
        key = tuple(exponents)
        if key not in terms:
            order.append(key)
            terms[key] = 0.0
        terms[key] += coefficient
    expression = tuple((terms[key], key) for key in order if terms[key] != 0.0)
    if not expression:
        raise BasisError(f"feature '{text}' is identically zero")
    return expression


def polynomial_expressions(state_dim: int, degree: int, include_constant: bool) -> tuple[Expression, ...]:
    """All monomials of total degree 1..degree (degree 0 first if ``include_constant``), graded order.

    Degree 2 on d entries gives ``d + d(d+1)/2`` candidates: s0..s(d-1), then s_i*s_j with i <= j.
    """
    if degree < 1 and not include_constant:
        raise BasisError("a polynomial basis needs degree >= 1 or include_constant=True")
    expressions: list[Expression] = []
    if include_constant:
        expressions.append(((1.0, (0,) * state_dim),))
    for total in range(1, degree + 1):
        for combo in itertools.combinations_with_replacement(range(state_dim), total):
            exponents = [0] * state_dim
            for i in combo:
                exponents[i] += 1
            expressions.append(((1.0, tuple(exponents)),))
    return tuple(expressions)


def _power(column: FloatArray, exponent: int) -> FloatArray:
    # Repeated multiplication, not np.power, so the numbers never depend on a pow implementation.
    out = column
    for _ in range(exponent - 1):
        out = out * column
    return out


@dataclass(frozen=True)
class PolynomialBasis:
    """Signed sums of monomials. :meth:`full` builds all monomials up to a degree (the paper's basis)."""

    expressions: tuple[Expression, ...]
    dim: int
    degree: int = 0
    include_constant: bool = False
    given_names: tuple[str, ...] = ()
    kind: str = "polynomial"

    def __post_init__(self) -> None:
        expressions = tuple(
            tuple((float(c), tuple(int(e) for e in exps)) for c, exps in expression) for expression in self.expressions
        )
        if not expressions:
            raise BasisError("a polynomial basis needs at least one feature")
        for expression in expressions:
            for _, exps in expression:
                if len(exps) != self.dim or any(e < 0 for e in exps):
                    raise BasisError(f"monomial exponents {exps} do not fit state size {self.dim}")
        object.__setattr__(self, "expressions", expressions)
        if self.given_names and len(self.given_names) != len(expressions):
            raise BasisError(f"{len(self.given_names)} names for {len(expressions)} polynomial features")

    @classmethod
    def full(cls, state_dim: int, degree: int = 2, include_constant: bool = False) -> PolynomialBasis:
        return cls(polynomial_expressions(state_dim, degree, include_constant), state_dim, degree, include_constant)

    @classmethod
    def from_names(cls, names: Sequence[str], state_dim: int, state_names: Sequence[str] = ()) -> PolynomialBasis:
        expressions = tuple(parse_expression(name, state_dim, state_names) for name in names)
        degree = max(sum(exps) for expression in expressions for _, exps in expression)
        constant = any(sum(exps) == 0 for expression in expressions for _, exps in expression)
        return cls(expressions, state_dim, degree, constant, tuple(name.replace(" ", "") for name in names))

    @property
    def state_dim(self) -> int:
        return self.dim

    @property
    def n_outputs(self) -> int:
        return len(self.expressions)

    def names(self) -> tuple[str, ...]:
        return self.given_names or tuple(expression_name(e) for e in self.expressions)

    def readable_names(self, state_names: Sequence[str]) -> tuple[str, ...]:
        return tuple(expression_name(e, list(state_names) or None) for e in self.expressions)

    def evaluate(self, z: FloatArray, columns: Sequence[int] | None = None) -> FloatArray:
        cols = _columns(columns, self.n_outputs)
        out = np.zeros((z.shape[0], len(cols)), dtype=np.float64)
        powers: dict[tuple[int, int], FloatArray] = {}
        for j, index in enumerate(cols):
            for coefficient, exponents in self.expressions[index]:
                value = np.ones(z.shape[0], dtype=np.float64)
                for i, e in enumerate(exponents):
                    if e:
                        if (i, e) not in powers:
                            powers[(i, e)] = _power(z[:, i], e)
                        value = value * powers[(i, e)]
                out[:, j] += coefficient * value
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "state_dim": self.dim,
            "degree": self.degree,
            "include_constant": self.include_constant,
            "names": list(self.given_names),
            "expressions": [[[c, list(exps)] for c, exps in expression] for expression in self.expressions],
        }


# ---------------------------------------------------------------------------------------------- RBF and Fourier


@dataclass(frozen=True)
class RBFBasis:
    """Gaussian bumps ``exp(-|z - c_m|^2 / (2 width^2))`` at centres drawn from the demonstration states."""

    centers: tuple[tuple[float, ...], ...]
    width: float
    kind: str = "rbf"

    def __post_init__(self) -> None:
        centers = tuple(tuple(float(v) for v in c) for c in self.centers)
        if not centers or len({len(c) for c in centers}) != 1:
            raise BasisError("RBF centres must be a non-empty list of equal-length vectors")
        if not (np.isfinite(self.width) and self.width > 0):
            raise BasisError(f"RBF width must be finite and > 0, got {self.width}")
        object.__setattr__(self, "centers", centers)
        object.__setattr__(self, "width", float(self.width))

    @classmethod
    def fit(cls, z: FloatArray, n_centers: int = 10, width: float | None = None, seed: int = 0) -> RBFBasis:
        """Centres: ``n_centers`` distinct random rows of ``z``; width default: median centre distance."""
        rng = np.random.default_rng(seed)
        rows = np.unique(z, axis=0)
        if rows.shape[0] < n_centers:
            raise BasisError(f"only {rows.shape[0]} distinct states for {n_centers} RBF centres: use fewer centres")
        centers = rows[np.sort(rng.choice(rows.shape[0], n_centers, replace=False))]
        if width is None:
            gaps = np.sqrt(((centers[:, None, :] - centers[None, :, :]) ** 2).sum(-1))
            positive = gaps[np.triu_indices(n_centers, 1)]
            width = float(np.median(positive)) if positive.size and np.median(positive) > 0 else 1.0
        return cls(tuple(map(tuple, centers.tolist())), width)

    @property
    def state_dim(self) -> int:
        return len(self.centers[0])

    @property
    def n_outputs(self) -> int:
        return len(self.centers)

    def names(self) -> tuple[str, ...]:
        return tuple(f"rbf{m}" for m in range(self.n_outputs))

    def readable_names(self, state_names: Sequence[str]) -> tuple[str, ...]:
        return self.names()

    def evaluate(self, z: FloatArray, columns: Sequence[int] | None = None) -> FloatArray:
        cols = _columns(columns, self.n_outputs)
        centers = np.asarray(self.centers)[cols]
        sq = ((z[:, None, :] - centers[None, :, :]) ** 2).sum(-1)
        return np.exp(-sq / (2.0 * self.width**2))

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "centers": [list(c) for c in self.centers], "width": self.width}


@dataclass(frozen=True)
class FourierBasis:
    """Random Fourier features ``sqrt(2) cos(z . w_m + b_m)``, ``w ~ N(0, I / lengthscale^2)``, ``b ~ U[0, 2 pi)``."""

    frequencies: tuple[tuple[float, ...], ...]
    phases: tuple[float, ...]
    kind: str = "fourier"

    def __post_init__(self) -> None:
        freqs = tuple(tuple(float(v) for v in w) for w in self.frequencies)
        if not freqs or len({len(w) for w in freqs}) != 1 or len(self.phases) != len(freqs):
            raise BasisError("Fourier frequencies must be equal-length vectors, one phase each")
        object.__setattr__(self, "frequencies", freqs)
        object.__setattr__(self, "phases", tuple(float(p) for p in self.phases))

    @classmethod
    def random(cls, state_dim: int, n_features: int = 10, lengthscale: float = 1.0, seed: int = 0) -> FourierBasis:
        if lengthscale <= 0:
            raise BasisError(f"Fourier lengthscale must be > 0, got {lengthscale}")
        rng = np.random.default_rng(seed)
        freqs = rng.normal(0.0, 1.0 / lengthscale, size=(n_features, state_dim))
        phases = rng.uniform(0.0, 2.0 * np.pi, size=n_features)
        return cls(tuple(map(tuple, freqs.tolist())), tuple(phases.tolist()))

    @property
    def state_dim(self) -> int:
        return len(self.frequencies[0])

    @property
    def n_outputs(self) -> int:
        return len(self.frequencies)

    def names(self) -> tuple[str, ...]:
        return tuple(f"fourier{m}" for m in range(self.n_outputs))

    def readable_names(self, state_names: Sequence[str]) -> tuple[str, ...]:
        return self.names()

    def evaluate(self, z: FloatArray, columns: Sequence[int] | None = None) -> FloatArray:
        cols = _columns(columns, self.n_outputs)
        freqs = np.asarray(self.frequencies)[cols]
        phases = np.asarray(self.phases)[cols]
        # Elementwise products, not a GEMM, so a column's value does not depend on which others are asked for.
        return np.sqrt(2.0) * np.cos((z[:, None, :] * freqs[None, :, :]).sum(-1) + phases)

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "frequencies": [list(w) for w in self.frequencies], "phases": list(self.phases)}


# ---------------------------------------------------------------------------------------------- mixtures


@dataclass(frozen=True)
class MixedBasis:
    """Concatenation of bases on the same state size; names must stay unique."""

    parts: tuple[Basis, ...]

    def __post_init__(self) -> None:
        parts = tuple(self.parts)
        if not parts:
            raise BasisError("a mixed basis needs at least one part")
        if len({p.state_dim for p in parts}) != 1:
            raise BasisError("all parts of a mixed basis must use the same state size")
        object.__setattr__(self, "parts", parts)
        names = self.names()
        if len(set(names)) != len(names):
            raise BasisError(f"mixed basis has duplicate feature names {names}: mix distinct bases only")

    @property
    def kind(self) -> str:
        return "+".join(p.kind for p in self.parts)

    @property
    def state_dim(self) -> int:
        return self.parts[0].state_dim

    @property
    def n_outputs(self) -> int:
        return sum(p.n_outputs for p in self.parts)

    def names(self) -> tuple[str, ...]:
        return tuple(n for p in self.parts for n in p.names())

    def readable_names(self, state_names: Sequence[str]) -> tuple[str, ...]:
        return tuple(n for p in self.parts for n in p.readable_names(state_names))

    def evaluate(self, z: FloatArray, columns: Sequence[int] | None = None) -> FloatArray:
        cols = _columns(columns, self.n_outputs)
        starts = np.cumsum([0] + [p.n_outputs for p in self.parts])
        blocks: list[FloatArray] = []
        order: list[int] = []
        for k, part in enumerate(self.parts):
            local = [c - starts[k] for c in cols if starts[k] <= c < starts[k + 1]]
            if local:
                blocks.append(part.evaluate(z, local))
                order.extend(c for c in cols if starts[k] <= c < starts[k + 1])
        stacked = np.concatenate(blocks, axis=1) if blocks else np.zeros((z.shape[0], 0))
        position = {c: j for j, c in enumerate(order)}
        return stacked[:, [position[c] for c in cols]]

    def to_dict(self) -> dict[str, Any]:
        return {"kind": "mixed", "parts": [p.to_dict() for p in self.parts]}


def basis_from_dict(data: Mapping[str, Any]) -> Basis:
    """Rebuild any basis from its :meth:`to_dict` output."""
    kind = data.get("kind")
    if kind == "polynomial":
        expressions = tuple(
            tuple((float(c), tuple(int(e) for e in exps)) for c, exps in expression)
            for expression in data["expressions"]
        )
        return PolynomialBasis(
            expressions,
            int(data["state_dim"]),
            int(data["degree"]),
            bool(data["include_constant"]),
            tuple(data.get("names", ())),
        )
    if kind == "rbf":
        return RBFBasis(tuple(map(tuple, data["centers"])), float(data["width"]))
    if kind == "fourier":
        return FourierBasis(tuple(map(tuple, data["frequencies"])), tuple(data["phases"]))
    if kind == "mixed":
        return MixedBasis(tuple(basis_from_dict(p) for p in data["parts"]))
    raise BasisError(f"unknown basis kind {kind!r}: expected polynomial, rbf, fourier or mixed")


def polynomial_parts(basis: Basis) -> tuple[int, bool]:
    """``(degree, include_constant)`` of the polynomial part(s) of a basis; ``(0, False)`` without one."""
    if isinstance(basis, PolynomialBasis):
        return basis.degree, basis.include_constant
    if isinstance(basis, MixedBasis):
        found = [polynomial_parts(p) for p in basis.parts]
        return max(d for d, _ in found), any(c for _, c in found)
    return 0, False


BASIS_KINDS = ("polynomial", "rbf", "fourier")


def basis_parts(spec: str) -> list[str]:
    """The basis kinds of a "+"-joined spec such as ``polynomial+rbf``; BasisError unless distinct and known."""
    kinds = [part.strip() for part in spec.split("+")]
    unknown = [k for k in kinds if k not in BASIS_KINDS]
    if unknown or len(set(kinds)) != len(kinds):
        raise BasisError(f"basis spec '{spec}': use distinct parts among {', '.join(BASIS_KINDS)} joined by '+'")
    return kinds


def build_basis(
    spec: str,
    z: FloatArray,
    *,
    degree: int = 2,
    include_constant: bool = False,
    n_rbf: int = 10,
    rbf_width: float | None = None,
    n_fourier: int = 10,
    fourier_lengthscale: float = 1.0,
    seed: int = 0,
) -> Basis:
    """A basis from a "+"-joined spec such as ``polynomial`` or ``polynomial+rbf+fourier``.

    ``z``: ``(N, d)`` normalised demonstration states (RBF centres are drawn from them). Each part gets
    its own seed derived from ``seed`` so adding a part does not change the others.
    """
    d = z.shape[1]
    parts: list[Basis] = []
    for kind in basis_parts(spec):
        if kind == "polynomial":
            parts.append(PolynomialBasis.full(d, degree, include_constant))
        elif kind == "rbf":
            parts.append(RBFBasis.fit(z, n_rbf, rbf_width, seed=seed + 1))
        else:
            parts.append(FourierBasis.random(d, n_fourier, fourier_lengthscale, seed=seed + 2))
    return parts[0] if len(parts) == 1 else MixedBasis(tuple(parts))
