"""What a run builds, remembered in this process by the content it is built from.

A study solves the same scenario many times (a sweep's values, a benchmark's repeats, a
curve's orbits): :func:`memoized` keeps the last :data:`KEPT` things built (integrators,
period maps, rates), keyed by the model object (held, so that its id stays its own), the
layout's and the gait's content hashes, every law and number of the environment, and the
caller's settings.  Never by a name.
"""

from __future__ import annotations

__all__ = ["KEPT", "memoized"]

KEPT = 32
_BUILT: dict = {}  # key -> (the model, what was built)


def memoized(kind: str, numeric, gait, environment, build, *settings):
    """build(), or what it returned before for the same ``kind``, model, layout and gait
    content, environment (its repr names every law and number) and ``settings``.  A gait with
    symbols (a sweep's) has no content hash and is built afresh every time."""
    try:
        key = (kind, id(numeric), numeric.layout.content_hash, gait.content_hash)
    except (AttributeError, TypeError, ValueError):  # a symbolic gait: not remembered
        return build()
    key += (repr(environment), *settings)
    if key not in _BUILT:
        if len(_BUILT) >= KEPT:
            _BUILT.pop(next(iter(_BUILT)))
        _BUILT[key] = (numeric, build())
    return _BUILT[key][1]
