"""The base of every curvedswim domain error: input or settings the package cannot use.

Every error class that tells the user what is wrong with a layout, a gait, a flag, a file
or a setting subclasses :class:`CurvedswimError`, directly or through its layer's own class
(``LayoutError``, ``GaitError``, ``SweepError``, ...).  So a caller catches one class, and
the command line maps this one class to a one-line message and exit status 2; anything else
that escapes (a bug, a lost connection, a full disk) keeps its traceback.

It is a ``ValueError``, as every domain error was before it, so ``except ValueError``
callers keep working.

>>> from curvedswim import CurvedswimError, LayoutError
>>> issubclass(LayoutError, CurvedswimError), issubclass(CurvedswimError, ValueError)
(True, True)
"""

from __future__ import annotations

__all__ = ["CurvedswimError"]


class CurvedswimError(ValueError):
    """Input or settings curvedswim cannot use; its message is one line naming what is wrong
    and where (file, key, row, flag)."""
