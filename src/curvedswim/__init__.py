"""curvedswim: robots that swim on curved surfaces by changing shape.

layout (TOML) -> symbolic model (SymPy) -> numeric model (CasADi) -> results.

>>> from curvedswim import Scenario, Swimmer
>>> Swimmer.from_layout("paper2022").names
('theta_h', 'theta_v')

The names below are imported when first used, so that ``import curvedswim`` (and
``curvedswim --help``) costs no SymPy, CasADi or NumPy start-up.
"""

import importlib

__version__ = "0.1.0"

_HOMES = {  # name -> the module that defines it
    "CurvedswimError": "errors",
    "Layout": "model.layout_schema",
    "LayoutError": "model.layout_schema",
    "load_layout": "model.layout",
    "shipped_layouts": "model.layout",
    "ShapeDynamics": "model.symbolic",
    "SO3Dynamics": "model.symbolic",
    "Swimmer": "swimmer",
    "Scenario": "scenario",
}
__all__ = sorted(_HOMES)


def __getattr__(name):
    if name in _HOMES:
        value = getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
        globals()[name] = value  # once
        return value
    raise AttributeError(f"module 'curvedswim' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + __all__)
