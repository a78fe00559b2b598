"""Parameter checks shared by the hydraulic parameter records (each error names the field)."""

from __future__ import annotations

import math


def _value(obj, name: str) -> float:
    v = getattr(obj, name)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise ValueError(f"{type(obj).__name__}.{name} must be a real number, got {v!r}") from None
    return float(v)


def check_finite(obj, name: str) -> None:
    v = _value(obj, name)
    if not math.isfinite(v):
        raise ValueError(f"{type(obj).__name__}.{name} must be finite, got {v!r}")


def check_positive(obj, name: str) -> None:
    v = _value(obj, name)
    if not math.isfinite(v) or v <= 0.0:
        raise ValueError(f"{type(obj).__name__}.{name} must be finite and > 0, got {v!r}")


def check_nonnegative(obj, name: str) -> None:
    v = _value(obj, name)
    if not math.isfinite(v) or v < 0.0:
        raise ValueError(f"{type(obj).__name__}.{name} must be finite and >= 0, got {v!r}")
