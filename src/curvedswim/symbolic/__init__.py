"""Symbolic (SymPy) models derived from a layout."""

from .kinematics import mass_position, rotation_z
from .rotating_wave import RotatingWave
from .shape_dynamics import ShapeDynamics

__all__ = ["RotatingWave", "ShapeDynamics", "mass_position", "rotation_z"]
