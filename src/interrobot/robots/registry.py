"""The paper's four robots: MJCF files, Table I settings and star tasks (each home posture is its
MJCF's ``home`` keyframe).

Every number and its source is in ``docs/robots.md`` (one robot card per robot). Star centres are
in the robot's base frame (= the MuJoCo world frame of its model) [m]; ``rotation`` has the two
in-plane directions as its first two columns and the plane normal as its third.

``posture_weight`` is 0 for the redundant youbot and pincher: the IK's null-space step gave
trajectory transients (docs/robots.md, "IK posture term"); the redundancy follows the
minimum-norm DLS step from the previous sample instead.
"""

from __future__ import annotations

import numpy as np

from interrobot.exceptions import UnknownRobotError
from interrobot.registry import Registry
from interrobot.robots.spec import PIDGains, RobotSpec, StarSpec

__all__ = ["ROBOTS", "plane_rotation"]


def plane_rotation(u, v) -> tuple[tuple[float, float, float], ...]:
    """Right-handed rotation whose first two columns span the plane of u and v.

    Column 1 is u normalised, column 2 is v made orthogonal to u and normalised, column 3 is
    their cross product (the plane normal).
    """
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    u = u / np.linalg.norm(u)
    v = v - u * (u @ v)
    v = v / np.linalg.norm(v)
    r = np.column_stack([u, v, np.cross(u, v)])
    return tuple(tuple(float(x) for x in row) for row in r)


#: Vertical plane facing the robot (rays sideways and up/down), normal +x.
_YZ = plane_rotation((0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
#: Vertical plane containing the forward direction (rays in/out and up/down), normal -y.
_XZ = plane_rotation((1.0, 0.0, 0.0), (0.0, 0.0, 1.0))

_LIGHT_PID = PIDGains(p=5.0, i=0.01, d=0.1)

_PAPER_ROBOTS = (
    RobotSpec(
        name="youbot",
        xml="youbot.xml",
        ee_site="ee",
        pid=PIDGains(p=100.0, i=0.01, d=2.0),
        stars={
            # Star 1: vertical plane facing the arm, elbow bent, ~0.28 m in front of J2.
            "1": StarSpec(center=(0.30, 0.0, 0.25), rotation=_YZ, ray_length=0.10),
            # Star 2: lower and further out, rays in/out and up/down (against gravity).
            "2": StarSpec(center=(0.35, 0.10, 0.10), rotation=_XZ, ray_length=0.10),
            # E3 (youbot <-> planar2): stars in the vertical x-z plane through the base.
            "p1": StarSpec(
                center=(0.30, 0.0, 0.30), rotation=_XZ, ray_length=0.10, half_ray_time=0.5
            ),
            "p2": StarSpec(
                center=(0.40, 0.0, 0.10), rotation=_XZ, ray_length=0.10, half_ray_time=0.5
            ),
        },
        posture_weight=0.0,
        description="KUKA youBot arm, 5 DoF, 5.2 kg moving, 100 N·m limit",
    ),
    RobotSpec(
        name="pincher",
        xml="pincher.xml",
        ee_site="ee",
        pid=_LIGHT_PID,
        stars={
            "1": StarSpec(center=(0.18, 0.0, 0.12), rotation=_YZ, ray_length=0.045),
            "2": StarSpec(center=(0.22, 0.05, 0.05), rotation=_XZ, ray_length=0.045),
        },
        posture_weight=0.0,
        description="PhantomX Pincher arm, 4 DoF, 0.31 kg moving, 2.5 N·m limit",
    ),
    RobotSpec(
        name="arm3",
        xml="arm3.xml",
        ee_site="ee",
        pid=_LIGHT_PID,
        stars={
            "1": StarSpec(center=(0.30, 0.0, 0.35), rotation=_YZ, ray_length=0.10),
            "2": StarSpec(center=(0.40, 0.10, 0.15), rotation=_XZ, ray_length=0.10),
        },
        description="custom 3-DoF arm (yaw, pitch, pitch), 0.9 kg moving, 40 N·m limit",
    ),
    RobotSpec(
        name="planar2",
        xml="planar2.xml",
        ee_site="ee",
        pid=_LIGHT_PID,
        stars={
            "1": StarSpec(
                center=(0.25, 0.0, 0.30), rotation=_XZ, ray_length=0.10, half_ray_time=0.5
            ),
            "2": StarSpec(
                center=(0.38, 0.0, 0.05), rotation=_XZ, ray_length=0.10, half_ray_time=0.5
            ),
        },
        description="custom 2-link arm in the vertical x-z plane, 0.35 kg moving, 40 N·m limit",
    ),
)

#: The robots by name. A new robot is its MJCF in ``assets/`` plus one ``ROBOTS.add`` line.
ROBOTS: Registry[RobotSpec] = Registry("robot", UnknownRobotError)
for _spec in _PAPER_ROBOTS:
    ROBOTS.add(_spec.name, _spec)
