"""The paper's robot arms (and users' own, from MJCF) simulated in MuJoCo."""

from __future__ import annotations

import os

from interrobot.exceptions import UnknownRobotError
from interrobot.robots.card import is_card, load_card
from interrobot.robots.card import robot_key as _key
from interrobot.robots.registry import ROBOTS
from interrobot.robots.robot import Robot, StepResult
from interrobot.robots.spec import PIDGains, RobotSpec, StarSpec

__all__ = [
    "PIDGains",
    "Robot",
    "RobotSpec",
    "StarSpec",
    "StepResult",
    "get_spec",
    "load_robot",
    "robot_key",
    "robot_names",
]


def robot_names() -> list[str]:
    """Names of the robots in the registry."""

    return ROBOTS.names()


def get_spec(name: str | os.PathLike | RobotSpec) -> RobotSpec:
    """The spec of a robot: a registry name, or the path of a robot card (``*.toml``, see
    :mod:`interrobot.robots.card`); an unknown name lists the valid ones."""

    if isinstance(name, RobotSpec):
        return name
    if is_card(name):
        return load_card(name)
    if name not in ROBOTS.names():

        raise UnknownRobotError(
            f"unknown robot {name!r}; valid robots are: {', '.join(ROBOTS.names())}, or the "
            "path of a robot card (*.toml; 'interrobot setup ARM.xml' writes one)"
        )
    return ROBOTS.get(name)


def load_robot(name: str | os.PathLike | RobotSpec, **kwargs) -> Robot:
    """A fresh simulated instance of a registry robot or a robot card's arm."""
    return Robot.from_spec(get_spec(name), **kwargs)


def robot_key(name: str) -> str:
    """A robot's name in run keys and file names: a registry name, or a card's name and
    content hash (``my_arm-0123456789``)."""

    return _key(name)
