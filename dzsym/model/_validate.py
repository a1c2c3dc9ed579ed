"""Small argument checks shared by the model modules (numbers only; symbols pass through)."""

from __future__ import annotations

import numbers

import sympy as sp

from dzsym.errors import ModelError


def numeric_value(value):
    """The float value of ``value`` if it is a plain or sympy number, else ``None`` (a symbol)."""
    if isinstance(value, bool):
        raise ModelError(f"expected a number or a sympy expression, got the bool {value!r}")
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, sp.Basic):
        if value.is_number:
            if value.is_real is False:
                raise ModelError(f"expected a real value, got {value!r}")
            return float(value)
        return None
    raise ModelError(f"expected a number or a sympy expression, got {type(value).__name__} {value!r}")


def require(field: str, value, predicate, requirement: str):
    """Raise ``ModelError`` naming ``field`` when a numeric ``value`` fails ``predicate``."""
    number = numeric_value(value)
    if number is not None and not (number == number and predicate(number)):
        raise ModelError(f"{field}={value!r} must be {requirement}")
    return value
