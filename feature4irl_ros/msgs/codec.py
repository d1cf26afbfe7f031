"""Vectorised CDR decoding of N messages of one type into columns, laid out from the typestore's field list.

Fast path beside rosbags' ``deserialize_cdr``: benchmarks/bench_bags.py prints both on the same data.
The layout is not written down here: :func:`plan` walks ``typestore().fielddefs`` (built from the
``.msg`` files in ``msg_defs/``) and applies ROS 2's XCDR1 rules, as rosbags does: alignment relative
to the payload after the 4-byte encapsulation header, strings as a uint32 length (with the NUL) plus
bytes, an empty sequence not padded to its element size.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray
from rosbags.typesys.base import Nodetype

from feature4irl_ros.msgs.typestore import typestore

_DTYPES = {"bool": "u1", "byte": "u1", "char": "u1", "uint8": "u1", "int8": "i1", "int16": "<i2", "uint16": "<u2",
           "int32": "<i4", "uint32": "<u4", "int64": "<i8", "uint64": "<u8", "float32": "<f4", "float64": "<f8"}


class CodecUnsupportedError(Exception):
    """The messages are outside what the vectorised decoder handles (big endian, varying sequence sizes,
    sequences of strings or messages, a field past the message end); decode them with rosbags instead."""


@dataclass(frozen=True)
class Step:
    """One primitive read: ``kind`` is "value", "string", "sequence" (length-prefixed) or "array" (fixed)."""

    name: str  # dotted path, e.g. "header.stamp.sec"
    kind: str
    type: str = ""  # primitive type name ("float64"), empty for strings
    count: int = 1  # elements of a fixed array


@dataclass(frozen=True)
class SequenceColumn:
    """A primitive sequence field: ``values`` ``(N, k)`` (zeros where a message's sequence is empty),
    ``lengths`` ``(N,)``; every non-empty sequence has the same length k."""

    values: NDArray[Any]
    lengths: NDArray[np.int64]


@functools.cache
def plan(msgtype: str) -> tuple[Step, ...]:
    """The reads that decode one ``msgtype`` message, in wire order (nested messages flattened)."""
    store = typestore()
    steps: list[Step] = []

    def walk(name: str, prefix: str) -> None:
        for field, (node, spec_) in store.fielddefs[name][1]:
            path, spec = f"{prefix}{field}", cast(Any, spec_)
            if node == Nodetype.NAME:
                walk(spec, f"{path}.")
            elif node == Nodetype.BASE:
                steps.append(Step(path, "string") if spec[0] == "string" else Step(path, "value", spec[0]))
            elif node in (Nodetype.SEQUENCE, Nodetype.ARRAY) and spec[0][0] == Nodetype.BASE \
                    and spec[0][1][0] != "string":
                kind = "sequence" if node == Nodetype.SEQUENCE else "array"
                steps.append(Step(path, kind, spec[0][1][0], 1 if kind == "sequence" else int(spec[1])))
            else:
                raise CodecUnsupportedError(f"{msgtype}.{path}: sequences/arrays of strings or messages")

    walk(msgtype, "")
    return tuple(steps)


def _gather(buf: NDArray[np.uint8], pos: NDArray[np.int64], type_: str, count: int = 1) -> NDArray[Any]:
    """``(N,)`` (count 1) or ``(N, count)`` values of primitive ``type_`` starting at byte positions ``pos``."""
    dtype = np.dtype(_DTYPES[type_])
    rows = np.lib.stride_tricks.sliding_window_view(buf, dtype.itemsize * count)[pos]  # (N, width) copy
    values = rows.view(dtype).reshape((len(pos), count) if count != 1 else (len(pos),))
    return values != 0 if type_ == "bool" else values


def _distinct_strings(buf: NDArray[np.uint8], pos: NDArray[np.int64], lengths: NDArray[np.int64]) -> tuple[str, ...]:
    """Sorted distinct values of the strings at ``pos`` (``lengths`` without the NUL)."""
    first = int(lengths[0])
    block = buf[pos[:, None] + np.arange(first, dtype=np.int64)] if np.all(lengths == first) else None
    if block is not None and np.all(block == block[:1]):
        return (block[0].tobytes().decode("utf-8", "replace"),)  # the usual case: one value
    values: set[bytes] = set()
    for length in np.unique(lengths).tolist():
        rows = pos[lengths == length]
        block = buf[rows[:, None] + np.arange(length, dtype=np.int64)]
        values.update(row.tobytes() for row in (np.unique(block, axis=0) if length else block[:1]))
    return tuple(sorted(v.decode("utf-8", "replace") for v in values))


def decode_columns(
    msgtype: str, buf: NDArray[np.uint8], starts: NDArray[np.int64], sizes: NDArray[np.int64]
) -> dict[str, Any]:
    """Decode N ``msgtype`` messages whose CDR bytes lie at ``buf[starts[i]:starts[i] + sizes[i]]``.

    Returns one column per primitive field (dotted path): ``(N,)`` arrays for values, ``(N, count)``
    for fixed arrays, :class:`SequenceColumn` for sequences, and the sorted distinct values
    (``tuple[str, ...]``) for strings. Raises :class:`CodecUnsupportedError` for what it cannot decode.
    """
    steps = plan(msgtype)
    n = len(starts)
    if n == 0:
        raise CodecUnsupportedError("no messages")
    starts = starts.astype(np.int64)
    ends = starts + sizes.astype(np.int64)
    if np.any(sizes < 4) or np.any(buf[starts] != 0) or np.any(buf[starts + 1] != 1):
        raise CodecUnsupportedError("not little-endian CDR")
    base = starts + 4  # CDR alignment is relative to the payload start
    rel = np.zeros(n, dtype=np.int64)

    def at(size: int, width: NDArray[np.int64] | int, pad: NDArray[np.bool_] | bool = True) -> NDArray[np.int64]:
        aligned = np.where(pad, (rel + (size - 1)) & ~np.int64(size - 1), rel)
        if np.any(base + aligned + width > ends):
            raise CodecUnsupportedError("field outside message")
        return aligned

    out: dict[str, Any] = {}
    for step in steps:
        size = np.dtype(_DTYPES[step.type]).itemsize if step.type else 4
        if step.kind == "value" or step.kind == "array":
            rel = at(size, size * step.count)
            out[step.name] = _gather(buf, base + rel, step.type, step.count)
            rel = rel + size * step.count
            continue
        rel = at(4, 4)
        count = _gather(buf, base + rel, "uint32").astype(np.int64)
        rel = rel + 4
        if step.kind == "string":
            if np.any(count == 0) or np.any(base + rel + count > ends):
                raise CodecUnsupportedError(f"{step.name}: bad string length")
            out[step.name] = _distinct_strings(buf, base + rel, count - 1)
            rel = rel + count
            continue
        nonzero = np.unique(count[count > 0])
        if len(nonzero) > 1:
            raise CodecUnsupportedError(f"{step.name}: sequence length varies")
        k = int(nonzero[0]) if len(nonzero) else 0
        present = count > 0
        first = at(size, count * size, present)
        values = np.zeros((n, k), dtype=np.dtype(_DTYPES[step.type]))
        if k:
            values[present] = _gather(buf, (base + first)[present], step.type, k).reshape(-1, k)
        out[step.name] = SequenceColumn(values, count)
        rel = first + count * size
    return out
