"""The layouts that ship inside the package, found without importing SymPy or NumPy.

>>> "paper2022" in shipped_layouts()
True
"""

from importlib import resources

__all__ = ["shipped_layouts"]


def shipped_layouts() -> list[str]:
    """Names of the layouts that ship inside the package (its layouts/*.toml), sorted."""
    folder = resources.files("curvedswim") / "layouts"
    return sorted(
        entry.name[: -len(".toml")] for entry in folder.iterdir() if entry.name.endswith(".toml")
    )
