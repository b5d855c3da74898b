"""One declarative way to validate an estimator's hyper-parameters.

Every estimator of the package (learners and transfer maps) declares each hyper-parameter's
valid values in a class attribute ``_parameter_constraints`` and calls :func:`validate_params`
at the start of ``fit``/``partial_fit``. The vocabulary is scikit-learn's (its developer guide's
``_parameter_constraints``), implemented here on public Python only:

- :class:`Interval` ``(Integral | Real, left, right, closed=...)``: a number in a range;
- :class:`StrOptions` ``({...})``: one of these strings; a class: an instance of it;
- ``"boolean"``, ``"array-like"`` (a list, tuple or array, not a string), ``None``,
  ``"random_state"`` (None, a seed >= 0, or a NumPy ``Generator``/``RandomState``/``SeedSequence``);
- ``"no_validation"`` (instead of a list): the parameter is not checked (a sub-estimator).

A bad value raises this package's :class:`~interrobot.exceptions.InvalidParameterError`, whose
message names the parameter, the estimator, the valid values and the value given, e.g. "The
'w_gen' parameter of LocalGPR must be a float in the range (0.0, 1.0). Got 2 instead."
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from numbers import Integral, Real
from typing import Any

import numpy as np

from interrobot.exceptions import InvalidParameterError

__all__ = ["Integral", "Interval", "Real", "StrOptions", "validate_params"]


@dataclass(frozen=True)
class Interval:
    """A number of ``kind`` (Integral or Real; never a bool, a Real never inf or NaN) between
    ``left`` and ``right`` (None: unbounded); ``closed`` is "left", "right", "both" or
    "neither"."""

    kind: type
    left: float | None
    right: float | None
    closed: str = "both"

    def __post_init__(self) -> None:
        if self.kind not in (Integral, Real):
            raise TypeError(f"Interval kind must be Integral or Real, got {self.kind!r}")
        if self.closed not in ("left", "right", "both", "neither"):
            raise ValueError(f"closed must be left, right, both or neither, got {self.closed!r}")

    def is_satisfied_by(self, value: Any) -> bool:
        if isinstance(value, bool | np.bool_) or not isinstance(value, self.kind):
            return False
        if self.kind is Real and not math.isfinite(value):
            return False  # a hyper-parameter is a finite number (the range may be unbounded)
        lo_ok = self.left is None or (
            value >= self.left if self.closed in ("left", "both") else value > self.left
        )
        hi_ok = self.right is None or (
            value <= self.right if self.closed in ("right", "both") else value < self.right
        )
        return lo_ok and hi_ok

    def __str__(self) -> str:
        what = "an int" if self.kind is Integral else "a float"

        def bound(v, inf: str) -> str:
            if v is None:
                return inf
            return str(float(v)) if self.kind is Real else str(v)

        left = "[" if self.left is not None and self.closed in ("left", "both") else "("
        right = "]" if self.right is not None and self.closed in ("right", "both") else ")"
        lo, hi = bound(self.left, "-inf"), bound(self.right, "inf")
        return f"{what} in the range {left}{lo}, {hi}{right}"


@dataclass(frozen=True)
class StrOptions:
    """One of the given strings (``ignore_case``: in any letter case)."""

    options: frozenset[str]
    ignore_case: bool = False

    def __init__(self, options, ignore_case: bool = False) -> None:
        object.__setattr__(self, "options", frozenset(options))
        object.__setattr__(self, "ignore_case", ignore_case)

    def is_satisfied_by(self, value: Any) -> bool:
        if not isinstance(value, str):
            return False
        return (value.lower() if self.ignore_case else value) in self.options

    def __str__(self) -> str:
        return "a str among {" + ", ".join(repr(o) for o in sorted(self.options)) + "}"


def _satisfied(constraint: Any, value: Any) -> bool:
    if constraint is None:
        return value is None
    if constraint == "boolean":
        return isinstance(value, bool | np.bool_)
    if constraint == "array-like":
        return isinstance(value, list | tuple | np.ndarray)
    if constraint == "random_state":
        seeds = (np.random.Generator, np.random.RandomState, np.random.SeedSequence)
        return value is None or isinstance(value, seeds) or _SEED.is_satisfied_by(value)
    if isinstance(constraint, type):
        return isinstance(value, constraint)
    if hasattr(constraint, "is_satisfied_by"):
        return constraint.is_satisfied_by(value)
    raise TypeError(f"unknown parameter constraint {constraint!r}")


_SEED = Interval(Integral, 0, None, closed="left")


def _describe(constraint: Any) -> str:
    names = {None: "None", "boolean": "an instance of 'bool'", "array-like": "an array-like",
             "random_state": "a seed (an int >= 0), a NumPy Generator or None"}  # fmt: skip
    if isinstance(constraint, type):
        return f"an instance of {constraint.__name__!r}"
    return names[constraint] if constraint in names else str(constraint)


def validate_params(estimator: Any) -> None:
    """Check ``estimator.get_params(deep=False)`` against its ``_parameter_constraints``.

    Raises:
        InvalidParameterError: a hyper-parameter is outside its declared constraints.
        TypeError: the estimator declares no constraints, or not one for every parameter
            (a programming error: every hyper-parameter is declared).
    """
    name = type(estimator).__name__
    constraints = getattr(type(estimator), "_parameter_constraints", None)
    if constraints is None:
        raise TypeError(f"{name} declares no _parameter_constraints")
    params = estimator.get_params(deep=False)
    undeclared = sorted(set(params) - set(constraints))
    if undeclared:
        raise TypeError(f"{name}._parameter_constraints does not declare {', '.join(undeclared)}")
    for key, value in params.items():
        allowed = constraints[key]
        if allowed == "no_validation" or any(_satisfied(c, value) for c in allowed):
            continue
        texts = [_describe(c) for c in allowed]
        expected = texts[0] if len(texts) == 1 else f"{', '.join(texts[:-1])} or {texts[-1]}"
        raise InvalidParameterError(
            f"The {key!r} parameter of {name} must be {expected}. Got {value!r} instead."
        )
