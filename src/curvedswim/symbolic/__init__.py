"""Symbolic (SymPy) models derived from a layout."""

from .kinematics import mass_position, rotation_z
from .shape_dynamics import ShapeDynamics

__all__ = ["ShapeDynamics", "mass_position", "rotation_z"]
