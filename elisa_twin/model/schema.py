"""Strict, frozen pydantic building blocks for parameter and scenario files (docs/design.md §5).

`Q("N/m", gt=0)` is a float field stored in SI that accepts `1e6` or `"1 MN/m"`; `Model` forbids
unknown keys and is frozen. `first_error(exc)` turns a pydantic ValidationError into one line
naming the dotted key and the reason.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from elisa_twin.model.units import to_si


def Q(unit: str, **constraints: Any):  # noqa: N802 - reads like a type
    """A float quantity stored in `unit` (SI); constraints as for `pydantic.Field` (gt, ge, lt, le)."""

    def convert(value: Any) -> float:
        return to_si(value, unit)

    return Annotated[float, BeforeValidator(convert), Field(strict=False, **constraints),
                     _UnitTag(unit)]


class _UnitTag:
    """Marks a field with its SI unit, so the resolved-parameter writer and `diff` can print it."""

    def __init__(self, unit: str):
        self.unit = unit

    def __repr__(self) -> str:
        return f"unit={self.unit!r}"


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True, allow_inf_nan=False,
                              str_strip_whitespace=True)


def field_unit(model: type[BaseModel], name: str) -> str | None:
    """The SI unit of a `Q` field, or None for a field without one (ints, strings, tables)."""
    info = model.model_fields[name]
    for meta in info.metadata:
        if isinstance(meta, _UnitTag):
            return meta.unit
    return None


def first_error(exc: ValidationError) -> tuple[str, str]:
    """(dotted key, reason) of the first error in a pydantic ValidationError."""
    err = exc.errors()[0]
    key = ".".join(str(p) for p in err["loc"])
    kind = err["type"]
    if kind == "extra_forbidden":
        reason = "unknown key"
    elif kind == "missing":
        reason = "missing key"
    elif kind == "value_error":
        reason = str(err.get("ctx", {}).get("error", err["msg"]))
    else:
        reason = err["msg"]
        if "input" in err and not isinstance(err["input"], dict):
            reason += f" (got {err['input']!r})"
    return key, reason
