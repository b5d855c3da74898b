"""The paper's robot arms (and users' own, from MJCF) simulated in MuJoCo."""

from __future__ import annotations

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
    "robot_names",
]


def robot_names() -> list[str]:
    """Names of the robots in the registry."""
    from interrobot.robots.registry import ROBOTS

    return ROBOTS.names()


def get_spec(name: str) -> RobotSpec:
    """The registry entry of a robot; an unknown name lists the valid ones."""
    from interrobot.robots.registry import ROBOTS

    return ROBOTS.get(name)


def load_robot(name: str, **kwargs) -> Robot:
    """A fresh simulated instance of a registry robot."""
    return Robot.from_spec(get_spec(name), **kwargs)
