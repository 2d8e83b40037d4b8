"""The averaged (rotating-wave) theory: its laws for a layout, a gait and an environment.

* ``averaged``: :class:`Theory`, the averaged laws evaluated (the paper's Eq. 2 and its exact
  and general forms), with its :class:`Assumption` list and :class:`AveragedTrajectory`.
* ``well``: the averaged tilt well of the gravity law "layout".
* ``generated_rotating_wave``: the closed forms derived by ``derivations/rotating_wave.py``.
"""

from .averaged import AveragedTrajectory, Assumption, Theory, TheoryError

__all__ = ["Assumption", "AveragedTrajectory", "Theory", "TheoryError"]
