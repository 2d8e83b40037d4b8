"""Symbolic (SymPy) models derived from a layout."""

from .kinematics import mass_position, rotation_z
from .potential import LayoutWell
from .rotating_wave import RotatingWave
from .shape_dynamics import ShapeDynamics
from .so3_dynamics import SO3Dynamics

__all__ = [
    "LayoutWell",
    "RotatingWave",
    "SO3Dynamics",
    "ShapeDynamics",
    "mass_position",
    "rotation_z",
]
