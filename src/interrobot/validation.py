"""One declarative way to validate an estimator's hyper-parameters.

Every estimator of the package (learners and transfer maps) declares its hyper-parameters'
valid values in a class attribute ``_parameter_constraints``, in scikit-learn's vocabulary
(:class:`Interval`, :class:`StrOptions`, ``"boolean"``, ``"array-like"``, ``None``, ...), and
calls :func:`validate_params` at the start of ``fit``/``partial_fit``. A bad value raises this
package's :class:`~interrobot.exceptions.InvalidParameterError`, whose message names the
parameter, the estimator, the valid values and the value given.
"""

from __future__ import annotations

from numbers import Integral, Real
from typing import Any

from sklearn.utils._param_validation import (
    Interval,
    StrOptions,
    validate_parameter_constraints,
)
from sklearn.utils._param_validation import (
    InvalidParameterError as _SklearnInvalidParameterError,
)

from interrobot.exceptions import InvalidParameterError

__all__ = ["Integral", "Interval", "Real", "StrOptions", "validate_params"]


def validate_params(estimator: Any) -> None:
    """Check ``estimator.get_params(deep=False)`` against its ``_parameter_constraints``.

    Raises:
        InvalidParameterError: a hyper-parameter is outside its declared constraints.
    """
    constraints = getattr(type(estimator), "_parameter_constraints", None)
    if constraints is None:
        raise TypeError(f"{type(estimator).__name__} declares no _parameter_constraints")
    try:
        validate_parameter_constraints(
            constraints, estimator.get_params(deep=False), caller_name=type(estimator).__name__
        )
    except _SklearnInvalidParameterError as exc:
        raise InvalidParameterError(str(exc)) from None
