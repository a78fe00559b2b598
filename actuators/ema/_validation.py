"""Parameter-record validation shared by the E-brake dataclasses (no physics here).

`check_fields(obj, ...)` walks the fields of a frozen dataclass of SI floats, converts each to a
Python float and raises ``ValueError("<Class>.<field> must be ...")`` naming the field when a value
is not a real number, not finite, or out of its range. Every field is strictly positive unless it
is listed as ``nonneg`` (>= 0), ``unit`` (0 < v <= 1), ``flag`` (0 or 1), ``integer`` (whole
number >= 1) or in ``choices`` (name -> the allowed values).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import fields

import numpy as np


def check_fields(obj, *, nonneg=(), unit=(), flag=(), integer=(), choices=None) -> None:
    choices = choices or {}
    cls = type(obj).__name__
    for f in fields(obj):
        name = f.name
        v = getattr(obj, name)
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real):
            raise ValueError(f"{cls}.{name} must be a real number, got {v!r}")
        v = float(v)
        if not math.isfinite(v):
            raise ValueError(f"{cls}.{name} must be finite, got {v!r}")
        if name in choices:
            if v not in choices[name]:
                raise ValueError(f"{cls}.{name} must be one of {', '.join(f'{c:g}' for c in choices[name])}, got {v!r}")
        elif name in nonneg:
            if v < 0.0:
                raise ValueError(f"{cls}.{name} must be >= 0, got {v!r}")
        elif name in unit:
            if not (0.0 < v <= 1.0):
                raise ValueError(f"{cls}.{name} must be in (0, 1], got {v!r}")
        elif name in flag:
            if v not in (0.0, 1.0):
                raise ValueError(f"{cls}.{name} must be 0 or 1, got {v!r}")
        elif name in integer:
            if v < 1.0 or v != round(v):
                raise ValueError(f"{cls}.{name} must be a whole number >= 1, got {v!r}")
        elif v <= 0.0:
            raise ValueError(f"{cls}.{name} must be > 0, got {v!r}")
        object.__setattr__(obj, name, v)


def check_type(owner: str, name: str, value, cls) -> None:
    if not isinstance(value, cls):
        raise ValueError(f"{owner}.{name} must be a {cls.__name__}, got {type(value).__name__}")
