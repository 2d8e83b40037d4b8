"""curvedswim: robots that swim on curved surfaces by changing shape.

layout (TOML) -> symbolic model (SymPy) -> numeric model -> results.
"""

from .layout import Layout, LayoutError, load_layout, shipped_layouts
from .symbolic import ShapeDynamics

__all__ = ["Layout", "LayoutError", "ShapeDynamics", "load_layout", "shipped_layouts"]
__version__ = "0.1.0"
