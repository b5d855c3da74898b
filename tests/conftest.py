"""Shared fixtures: tiny inline MuJoCo arms, so core tests do not depend on the shipped models."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from interrobot import studies
from interrobot.robots.robot import Robot
from interrobot.robots.spec import PIDGains, StarSpec

# Every study's entries, as the command line has them (a test of one study lives in its folder).
studies.load()

# A light two-link arm in the vertical x-z plane (joint axes along y), like the project's planar2.
TWO_LINK_XML = """
<mujoco model="two_link">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <body name="l1">
      <joint name="j1" axis="0 1 0" range="-3.1 3.1" damping="0.05" frictionloss="0.02"
             armature="0.005"/>
      <inertial pos="0 0 0.15" mass="0.4" diaginertia="0.003 0.003 0.0002"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.3" size="0.02" contype="0" conaffinity="0"/>
      <body name="l2" pos="0 0 0.3">
        <joint name="j2" axis="0 1 0" range="-2.6 2.6" damping="0.05" frictionloss="0.02"
               armature="0.005"/>
        <inertial pos="0 0 0.125" mass="0.3" diaginertia="0.0016 0.0016 0.0001"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.25" size="0.02" contype="0" conaffinity="0"/>
        <site name="ee" pos="0 0 0.25"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="j1" ctrlrange="-40 40"/>
    <motor joint="j2" ctrlrange="-40 40"/>
  </actuator>
</mujoco>
"""

# A spatial three-joint arm (yaw, pitch, pitch), for 3-D kinematics.
THREE_JOINT_XML = """
<mujoco model="three_joint">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <worldbody>
    <body name="b1">
      <joint name="yaw" axis="0 0 1" range="-3 3" damping="0.05" armature="0.005"/>
      <inertial pos="0 0 0.05" mass="0.3" diaginertia="0.001 0.001 0.001"/>
      <body name="b2" pos="0 0 0.1">
        <joint name="pitch1" axis="0 1 0" range="-2 2" damping="0.05" armature="0.005"/>
        <inertial pos="0 0 0.15" mass="0.4" diaginertia="0.003 0.003 0.0002"/>
        <body name="b3" pos="0 0 0.3">
          <joint name="pitch2" axis="0 1 0" range="-2.5 2.5" damping="0.05" armature="0.005"/>
          <inertial pos="0 0 0.12" mass="0.3" diaginertia="0.0015 0.0015 0.0001"/>
          <site name="ee" pos="0 0 0.25"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="yaw" ctrlrange="-40 40"/>
    <motor joint="pitch1" ctrlrange="-40 40"/>
    <motor joint="pitch2" ctrlrange="-40 40"/>
  </actuator>
</mujoco>
"""

PID = PIDGains(p=5.0, i=0.01, d=0.1)


@pytest.fixture
def two_link() -> Robot:
    model = mujoco.MjModel.from_xml_string(TWO_LINK_XML)
    return Robot(model, ee_site="ee", pid=PID, name="two_link", home=np.array([0.5, 1.2]))


@pytest.fixture
def three_joint() -> Robot:
    model = mujoco.MjModel.from_xml_string(THREE_JOINT_XML)
    return Robot(model, ee_site="ee", pid=PID, name="three_joint", home=np.array([0.3, 0.5, 1.0]))


@pytest.fixture
def two_link_star(two_link) -> StarSpec:
    """A small star in the arm's x-z plane around its home end-effector position."""
    rotation = ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0))  # columns: x, -z, y
    return StarSpec(
        center=tuple(two_link.fk(two_link.home)),
        rotation=rotation,
        ray_length=0.06,
        half_ray_time=0.5,
    )
