"""Abs, sign, Min and Max of real arguments, differentiated as real functions are.

A layout's symbols (shape variables, parameters, the profile coordinate) are real numbers, but
SymPy takes a plain Symbol to be complex: its ``diff(Abs(b - 0.2), b)`` comes out in ``re(b)``,
``im(b)`` and unevaluated derivatives, ``diff(sign(b), b)`` and the second derivative of
``Max(a, b)`` in ``DiracDelta``.  The layout parser gives expressions these subclasses instead:
they keep SymPy's names, evaluation and printing, and differentiate as the real functions do
wherever they are differentiable (everywhere but a set of measure zero):

* d|x|/dx = sign(x);
* d sign(x)/dx = 0 away from x = 0;
* d Max(x, y)/dx = (1 + sign(x - y))/2 (1 where x > y, 0 where x < y; Min alike).

A continuous function with kinks (Abs, Min, Max of the shape) is a valid position: its velocity
exists almost everywhere, and the curvature of -A/I has no part concentrated on a kink (the
jump of A_j across a kink g(s) = 0 is proportional to dg/ds_j, so the delta terms of
d_i A_j - d_j A_i cancel).  ``sign`` of the shape makes a position jump; the layout loader
refuses that (:func:`curvedswim.model.layout_parser.check_continuous`).

>>> import sympy as sp
>>> b = sp.Symbol("b")
>>> sp.diff(Abs(b - 0.2), b)
sign(b - 0.2)
>>> sp.diff(Max(b, 0), b, 2)
0
"""

from __future__ import annotations

import sympy as sp
from sympy.core.function import ArgumentIndexError

__all__ = ["REAL_FUNCTIONS", "Abs", "Max", "Min", "sign"]


class Abs(sp.Abs):
    """|x| of a real x; its derivative is sign(x) (:class:`sign`)."""

    def _eval_derivative(self, x):
        argument = self.args[0]
        return sp.diff(argument, x) * sign(argument)


class sign(sp.sign):  # noqa: N801 (SymPy's name, so that it prints as SymPy's does)
    """sign(x) of a real x; its derivative is 0 wherever it has one (x != 0)."""

    def _eval_derivative(self, x):
        return sp.S.Zero


def _step(x):
    """Heaviside's step of a real x where it has a derivative (0 < x: 1, x < 0: 0; 1/2 at 0)."""
    return (1 + sign(x)) / 2


class _Extremum(sp.Function):
    """Max or Min of real arguments, kept in the order written.  Not a subclass of SymPy's
    (whose simplification tells Min from Max by identity); numbers among the arguments are
    folded into one, with SymPy's own Max or Min, and repeated arguments kept once."""

    _numeric = None  # SymPy's Max or Min, for the numbers among the arguments

    @classmethod
    def eval(cls, *arguments):
        if not arguments:
            raise TypeError(f"{cls.__name__} takes at least one argument")
        numbers = [argument for argument in arguments if argument.is_number]
        others = list(dict.fromkeys(argument for argument in arguments if not argument.is_number))
        folded = [cls._numeric(*numbers)] if numbers else []  # ValueError if not comparable
        if not others:
            return folded[0]
        if len(others) + len(folded) == 1:
            return others[0]
        if len(numbers) > 1 or len(others) < len(arguments) - len(numbers):
            return cls(*others, *folded)
        return None

    def _eval_evalf(self, precision):
        return self.func(*[argument._eval_evalf(precision) or argument for argument in self.args])

    def _rest(self, argindex: int):
        """The arguments but the one at ``argindex`` (from 1), as one term."""
        if not 0 < argindex <= len(self.args):
            raise ArgumentIndexError(self, argindex)
        others = self.args[: argindex - 1] + self.args[argindex:]
        return others[0] if len(others) == 1 else self.func(*others)


class Max(_Extremum):
    """Max of real arguments; d Max/dx_i is 1 where x_i is the largest, 0 where it is not."""

    _numeric = sp.Max

    def fdiff(self, argindex=1):
        return _step(self.args[argindex - 1] - self._rest(argindex))


class Min(_Extremum):
    """Min of real arguments; d Min/dx_i is 1 where x_i is the smallest, 0 where it is not."""

    _numeric = sp.Min

    def fdiff(self, argindex=1):
        return _step(self._rest(argindex) - self.args[argindex - 1])


# name -> the function a layout expression calls by that name
REAL_FUNCTIONS = {"Abs": Abs, "sign": sign, "Min": Min, "Max": Max}
