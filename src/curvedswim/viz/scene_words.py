"""The words of an animation's frame: the environment in one line of mathtext (each law's
own words, from its registry), parameters as numbers with mathtext powers of ten,
shape-variable names as symbols."""

from __future__ import annotations

import numbers

__all__ = ["TORQUE_UNIT", "describe_environment", "latex_name", "pretty_name", "short_number"]


def latex_name(name: str) -> str:
    head, _, tail = name.partition("_")
    greek = {"theta": r"\theta", "phi": r"\phi", "alpha": r"\alpha", "beta": r"\beta"}.get(
        head, head
    )
    return f"${greek}_{{{tail}}}$" if tail else f"${greek}$"


def short_number(value) -> str:
    """A parameter for the frame: 3 significant figures, mathtext powers of ten."""
    try:
        value = float(value)
    except (TypeError, ValueError):  # a sweep's CasADi symbol: not drawn
        return str(value)
    if value == 0:
        return "0"
    if 1e-2 <= abs(value) < 1e4:
        return f"{value:.3g}"
    mantissa, exponent = f"{value:.2e}".split("e")
    mantissa = mantissa.rstrip("0").rstrip(".")
    return rf"{mantissa}$\times$10$^{{{int(exponent)}}}$"


TORQUE_UNIT = r"kg m$^2$/s$^2$"


def _friction_words(law) -> list:
    """The friction law ``law`` in words and mathtext, one entry per part of a sum: each law
    says its own words (``FrictionLaw.figure_words``), with its parameters' symbols and units."""
    return [] if law is None else law.figure_words(short_number)


def describe_environment(environment) -> str:
    """The environment in one line of mathtext for the frame: the friction law and tau_C
    (or its own parameter), the tilt theta_g, or 'no friction, no tilt'.

    >>> describe_environment(None)
    'no friction, no tilt (force-free)'
    """
    friction = _friction_words(getattr(environment, "friction", None))
    well = getattr(environment, "potential", None)
    theta_g = getattr(well, "theta_g", None)
    tilted = well is not None and not (isinstance(theta_g, numbers.Real) and theta_g == 0)
    if not friction and not tilted:
        return "no friction, no tilt (force-free)"
    parts = [" + ".join(friction) if friction else "no friction"]
    if tilted:
        from ..dynamics.environment import GRAVITY_LAWS

        words = GRAVITY_LAWS[getattr(well, "law", "small_angle")].words
        parts.append(rf"tilt $\theta_g$ = {short_number(theta_g)} rad ({words})")
    else:
        parts.append("no tilt")
    return ";  ".join(parts)


def pretty_name(name: str) -> str:
    return name.replace("_", " ")
