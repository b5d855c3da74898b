import numpy as np
import pytest
from sklearn.base import BaseEstimator

from interrobot.exceptions import InvalidParameterError
from interrobot.validation import Integral, Interval, Real, StrOptions, validate_params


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


class _Every(BaseEstimator):
    _parameter_constraints = {
        "n": [Interval(Integral, 1, 10, closed="both")],
        "x": [Interval(Real, 0, None, closed="neither"), "array-like"],
        "flag": ["boolean"],
        "seed": ["random_state"],
        "sub": "no_validation",
    }

    def __init__(self, n=1, x=1.0, flag=False, seed=None, sub=None):
        self.n, self.x, self.flag, self.seed, self.sub = n, x, flag, seed, sub


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"n": 0}, "The 'n' parameter of _Every must be an int in the range [1, 10]. Got 0 "),
        ({"n": True}, "an int in the range [1, 10]. Got True"),  # a bool is not a number here
        ({"n": 2.0}, "Got 2.0"),
        ({"x": float("inf")}, "a float in the range (0.0, inf) or an array-like. Got inf"),
        ({"x": float("nan")}, "Got nan"),
        ({"x": "1"}, "Got '1'"),
        ({"flag": 1}, "must be an instance of 'bool'. Got 1"),
        ({"seed": -1}, "a seed (an int >= 0), a NumPy Generator or None. Got -1"),
    ],
)
def test_each_kind_of_constraint_refuses_what_it_should(kwargs, message):
    with pytest.raises(InvalidParameterError) as info:
        validate_params(_Every(**kwargs))
    assert message in str(info.value)


def test_each_kind_of_constraint_accepts_what_it_should():
    for kwargs in ({"n": 10}, {"x": [1.0, 2.0]}, {"x": np.ones(3)}, {"flag": np.bool_(True)},
                   {"seed": 3}, {"seed": np.random.default_rng(0)}, {"sub": object()}):  # fmt: skip
        validate_params(_Every(**kwargs))


def test_an_undeclared_parameter_is_a_programming_error():
    class Partial(_Every):
        _parameter_constraints = {"n": [Interval(Integral, 1, 10)]}

    with pytest.raises(TypeError, match="does not declare flag, seed, sub, x"):
        validate_params(Partial())


def test_every_package_estimator_declares_every_parameter():
    from interrobot.learners import ISSGPR, LWPR, LocalGPR
    from interrobot.transfer import LocalProcrustes, PCAProcrustes
    from interrobot.transfer.maps import GroupwiseProcrustes, OrthogonalProcrustes, RidgeMap

    for cls in (LWPR, ISSGPR, LocalGPR, PCAProcrustes, LocalProcrustes, OrthogonalProcrustes,
                GroupwiseProcrustes, RidgeMap):  # fmt: skip
        validate_params(cls())  # defaults are valid, and every parameter is declared
