"""The optimiser's error: :class:`OptimizationError`, a request that cannot be solved or a
solve that failed (its own module, so the objectives and the problem both raise it without
importing each other)."""

from __future__ import annotations

from ..errors import CurvedswimError

__all__ = ["OptimizationError"]


class OptimizationError(CurvedswimError):
    """A request that cannot be solved, or a solve that failed (with IPOPT's status)."""
