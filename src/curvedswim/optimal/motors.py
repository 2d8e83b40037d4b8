"""Per-motor limits: one |s_dot_j| <= v_max_j (per s) and |s_ddot_j| <= a_max_j (per s^2) for
each shape variable, from a number, a mapping or a sequence, with the layout's own keys as the
default (:func:`motor_limits`), and how a result reports them (:func:`limits_summary`)."""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..errors import CurvedswimError

__all__ = ["KEYS", "MotorLimitError", "limits_summary", "motor_limits", "parse_limits"]

KEYS = ("v_max", "a_max")


class MotorLimitError(CurvedswimError):
    """A motor limit that cannot be used (GaitProblem raises it as its OptimizationError)."""


def motor_limits(layout, key: str, value) -> np.ndarray:
    """The limit ``key`` (``v_max`` or ``a_max``) of every shape variable of ``layout``, (n,).

    ``value`` is None (the layout's own ``[shape.NAME]`` key of that name, inf where absent),
    one number (every motor), a mapping name -> number (the named motors; the others keep the
    layout's own) or a sequence of n numbers in the layout's order; inf: no limit.  Anything
    else, a name that is not a shape variable of the layout, or a limit that is not positive,
    raises :class:`MotorLimitError` naming it.

    >>> from curvedswim.model.layout import load_layout
    >>> motor_limits(load_layout("paper2022"), "v_max", {"theta_v": 0.2}).tolist()
    [inf, 0.2]
    """
    names = [variable.name for variable in layout.shape]
    limits = np.array([float(getattr(variable, key)) for variable in layout.shape])
    if value is None:
        return limits
    if isinstance(value, Mapping):
        unknown = [name for name in value if name not in names]
        if unknown:
            raise MotorLimitError(
                f"{key} names {', '.join(map(str, unknown))}, not a shape variable of "
                f"{layout.name} (its variables: {', '.join(names)})"
            )
        for name, limit in value.items():
            limits[names.index(name)] = _positive(key, limit, f" of {name}")
        return limits
    if isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
        return np.full(len(names), _positive(key, value, ""))
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != len(names):
        raise MotorLimitError(
            f"{key} must be a number, a mapping of shape variables to numbers or {len(names)} "
            f"numbers ({', '.join(names)}), not {value!r}"
        )
    return np.array(
        [_positive(key, limit, f" of {name}") for name, limit in zip(names, value)], dtype=float
    )


def _positive(key: str, value, where: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise MotorLimitError(f"{key}{where} must be a positive number, not {value!r}") from None
    if not number > 0:  # NaN too
        raise MotorLimitError(f"{key}{where} must be positive, not {value}")
    return number


def parse_limits(text: str):
    """A limit as the command line gives it: one number (``0.3``: every motor) or NAME=VALUE
    pairs (``theta_h=0.3,theta_v=0.2``) -> a float or a dict; ValueError on anything else.

    >>> parse_limits("theta_h=0.3, theta_v=inf")
    {'theta_h': 0.3, 'theta_v': inf}
    >>> parse_limits("0.3")
    0.3
    """
    if "=" not in text:
        return float(text)
    limits = {}
    for item in text.split(","):
        name, equals, number = item.partition("=")
        name = name.strip()
        if not equals or not name:
            raise ValueError(f"{item.strip()!r} is not NAME=VALUE")
        if name in limits:
            raise ValueError(f"{name} is given twice")
        limits[name] = float(number)
    return limits


def limits_summary(names, v_max: np.ndarray, a_max: np.ndarray) -> dict:
    """The limits a result reports: ``v_max`` and ``a_max`` as before, one number (None: no
    limit) that every motor keeps to (the largest of the per-motor limits; the common one when
    all are equal), and beside them ``v_max_per_motor``, ``a_max_per_motor`` (name -> number
    or None)."""
    summary = {}
    for key, limits in (("v_max", v_max), ("a_max", a_max)):
        largest = float(np.max(limits))
        summary[key] = largest if math.isfinite(largest) else None
    for key, limits in (("v_max", v_max), ("a_max", a_max)):
        summary[f"{key}_per_motor"] = {
            name: float(limit) if math.isfinite(limit) else None
            for name, limit in zip(names, limits)
        }
    return summary
