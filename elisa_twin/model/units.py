"""Unit handling at the edge: inputs are SI numbers or strings with units, converted once with pint.

`to_si("207 bar", "Pa")` -> 2.07e7. Inside the twin every value is a plain SI float. Offset units
(`"40 degC"`) are accepted for temperatures and converted to kelvin. A wrong dimension, a string
pint cannot read, a non-finite number or a boolean is a `ValueError` with the reason in one line;
the parameter loaders add the file and the key.
"""

from __future__ import annotations

import math
import re
import tokenize
from functools import lru_cache

import pint

UREG = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
_NUMBER_UNIT = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")
#: a power of a power ("m**9**9**9") or a bracketed exponent: pint would compute it, for hours
_NESTED_POWER = re.compile(r"(\*\*|\^)\s*[-+]?(\(|[\w.]+\s*(\*\*|\^))")


@lru_cache(maxsize=None)
def _unit(unit: str) -> pint.Unit:
    return UREG.Unit(unit) if unit else UREG.dimensionless


def to_si(value: object, unit: str) -> float:
    """Convert `value` (a number already in `unit`, or a string "<number> <unit>") to a float in `unit`.

    `unit` is the SI unit the parameter is stored in ("" for dimensionless).
    """
    if isinstance(value, bool) or value is None:
        raise ValueError(f"expected a number or a quantity string in {unit or 'dimensionless'}, got {value!r}")
    if isinstance(value, (int, float)):
        try:
            out = float(value)
        except OverflowError:
            raise ValueError(f"an integer of {value.bit_length()} bits is too large for a float") from None
    elif isinstance(value, str):
        m = _NUMBER_UNIT.match(value)
        if not m:
            raise ValueError(f"cannot read {value!r} as '<number> <unit>'")
        number, unit_text = float(m.group(1)), m.group(2)
        try:
            if _NESTED_POWER.search(unit_text):
                raise ValueError(unit_text)
            q = UREG.Quantity(number, UREG.Unit(unit_text) if unit_text else UREG.dimensionless)
        except (pint.errors.UndefinedUnitError, pint.errors.DefinitionSyntaxError, AttributeError, TypeError,
                ValueError, AssertionError, tokenize.TokenError, ArithmeticError, LookupError) as exc:
            raise ValueError(f"unknown unit {unit_text!r} in {value!r}") from exc
        target = _unit(unit)
        if q.dimensionality != target.dimensionality:
            raise ValueError(
                f"{value!r} has dimension {q.dimensionality}, expected {unit or 'dimensionless'} "
                f"({target.dimensionality})")
        out = float(q.to(target).magnitude)
    else:
        raise ValueError(f"expected a number or a quantity string in {unit or 'dimensionless'}, got {value!r}")
    if not math.isfinite(out):
        raise ValueError(f"value {value!r} is not finite")
    return out

