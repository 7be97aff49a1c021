"""Checks shared by every package: field validation of parameters and read-only array copies.

One internal module, so that no package reaches into another's private code: the parameter
dataclasses, the road profiles, the state-space types and the controllers all validate and
freeze their inputs here.
"""

from __future__ import annotations

import dataclasses
import math
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from .errors import ParameterError


def frozen_array(a) -> np.ndarray:
    """A float copy of ``a`` that cannot be written (the arrays of frozen result types)."""
    a = np.array(a, dtype=float, copy=True)
    a.setflags(write=False)
    return a


def rebuilt(cls, values: dict[str, Any]):
    """``cls(**values)``: how :func:`frozen_reduce` unpickles an instance."""
    return cls(**values)


def frozen_reduce(obj, protocol: int = 2) -> tuple:
    """``__reduce_ex__`` of a frozen dataclass that keeps mappings as read-only views
    (``types.MappingProxyType``, which does not pickle): the instance is rebuilt by its
    constructor from its init fields, each view passed as a plain dict, so the copy is
    checked and frozen as a new instance is (a designed controller or a plant sent to a
    process pool, or saved with pickle). An instance of a subclass that is not a
    dataclass pickles as Python pickles any object."""
    if not dataclasses.is_dataclass(obj):
        return object.__reduce_ex__(obj, protocol)
    values = {}
    for f in dataclasses.fields(obj):
        if f.init:
            value = getattr(obj, f.name)
            values[f.name] = dict(value) if isinstance(value, MappingProxyType) else value
    return rebuilt, (type(obj), values)


def _as_float(owner: str, name: str, value: Any, expected: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(owner, name, expected, value)
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(owner, name, expected, value)
    return value


def positive(owner: str, name: str, value: Any) -> float:
    expected = "a finite number > 0"
    value = _as_float(owner, name, value, expected)
    if value <= 0:
        raise ParameterError(owner, name, expected, value)
    return value


def non_negative(owner: str, name: str, value: Any) -> float:
    expected = "a finite number >= 0"
    value = _as_float(owner, name, value, expected)
    if value < 0:
        raise ParameterError(owner, name, expected, value)
    return value


def finite(owner: str, name: str, value: Any) -> float:
    return _as_float(owner, name, value, "a finite number")


def in_range(owner: str, name: str, value: Any, low: float, high: float, *,
             low_open: bool = False, high_open: bool = False) -> float:
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    expected = f"a finite number in {lo}{low:g}, {high:g}{hi}"
    value = _as_float(owner, name, value, expected)
    if (value < low or (low_open and value == low) or value > high
            or (high_open and value == high)):
        raise ParameterError(owner, name, expected, value)
    return value


def from_mapping(cls, data: Mapping[str, Any], owner: str | None = None):
    """Build dataclass ``cls`` from a mapping, rejecting unknown and missing keys.

    Fields with defaults may be omitted.
    """
    owner = owner or cls.__name__
    if not isinstance(data, Mapping):
        raise ParameterError(owner, "<section>", "a table of key = value pairs", data)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in data:
        if key not in fields:
            raise ParameterError(owner, str(key), f"one of the known keys ({', '.join(fields)})",
                                 f"unknown key {key!r}")
    for name, f in fields.items():
        has_default = (f.default is not dataclasses.MISSING
                       or f.default_factory is not dataclasses.MISSING)
        if name not in data and not has_default:
            raise ParameterError(owner, name, "present (it has no default)", "nothing (missing key)")
    return cls(**dict(data))
