import pytest
from sklearn.base import BaseEstimator

from interrobot.exceptions import InvalidParameterError
from interrobot.validation import Interval, Real, StrOptions, validate_params


class _Toy(BaseEstimator):
    _parameter_constraints = {
        "scale": [Interval(Real, 0, None, closed="neither")],
        "mode": [StrOptions({"a", "b"})],
    }

    def __init__(self, scale=1.0, mode="a"):
        self.scale = scale
        self.mode = mode


def test_valid_parameters_pass():
    validate_params(_Toy(scale=2.0, mode="b"))


@pytest.mark.parametrize(
    "kwargs, words",
    [({"scale": -1.0}, ["'scale'", "_Toy", "-1.0"]), ({"mode": "c"}, ["'mode'", "'c'"])],
)
def test_bad_parameter_names_itself_and_the_value(kwargs, words):
    with pytest.raises(InvalidParameterError) as info:
        validate_params(_Toy(**kwargs))
    for w in words:
        assert w in str(info.value)


def test_estimator_without_constraints_is_a_programming_error():
    class Bare(BaseEstimator):
        pass

    with pytest.raises(TypeError, match="_parameter_constraints"):
        validate_params(Bare())
