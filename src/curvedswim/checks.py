"""Checking a number a user gave: one rule, each module raising its own error.

>>> real_number(0.5, "tau_c", ValueError, non_negative=True)
0.5
>>> real_number(-1, "v_s", ValueError, positive=True)
Traceback (most recent call last):
  ...
ValueError: v_s must be positive, not -1.0
"""

from __future__ import annotations

import math
import numbers

__all__ = ["is_symbolic", "real_number", "whole_number"]


def is_symbolic(value) -> bool:
    """Whether ``value`` is a CasADi symbol or expression (SX or MX) rather than a number."""
    return type(value).__name__ in ("SX", "MX") and type(value).__module__.startswith("casadi")


def real_number(
    value,
    what: str,
    error,
    *,
    positive: bool = False,
    non_negative: bool = False,
    symbolic: bool = False,
):
    """``value`` as a finite float (not a bool), optionally positive or non-negative, else
    ``error(message)`` naming ``what``.  With ``symbolic``, a scalar CasADi symbol passes
    unchecked: whoever gives it values checks each (a sweep checks every value it runs)."""
    if symbolic and is_symbolic(value):
        if value.shape != (1, 1):
            raise error(
                f"{what} must be a number or a scalar CasADi symbol, not shape {value.shape}"
            )
        return value
    if (
        isinstance(value, bool)
        or type(value).__name__ == "bool_"
        or not isinstance(value, numbers.Real)
    ):
        raise error(f"{what} must be a real number, not {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise error(f"{what} must be a finite number, not {value}")
    if positive and value <= 0:
        raise error(f"{what} must be positive, not {value}")
    if non_negative and value < 0:
        raise error(f"{what} must be non-negative, not {value}")
    return value


def whole_number(value, what: str, error, *, minimum: int = 1) -> int:
    """``value`` if it is an int (not a bool, not a float) of at least ``minimum``, else
    ``error(message)`` naming ``what``: "a positive integer" for ``minimum`` 1."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        kind = "a positive integer" if minimum == 1 else f"an integer of at least {minimum}"
        raise error(f"{what} must be {kind}, not {value!r}")
    return value
