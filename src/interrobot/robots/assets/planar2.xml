<!--
  Custom 2-link planar arm, MuJoCo model for interrobot.  Robot card: docs/robots.md#planar2.
  The paper's arm is "custom made" and undocumented: every number here is CHOSEN
  (robot-facts.md 4, light variant geometry, link masses halved so that the static shoulder
  torque with the arm horizontal is ~1 N*m).  The arm moves in the vertical x-z plane (both joint
  axes along y), so gravity acts in its plane.  q = 0 is the arm straight up; the world frame is
  the base frame (shoulder axis through the origin).  Links are solid rods:
  I_perp = m (3 r^2 + L^2) / 12, I_axis = m r^2 / 2, CoM at mid-length.
  Actuators: torque motors clipped at the paper's 40 N*m.  No contacts.
-->
<mujoco model="planar2">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>

  <!-- scene: visual only (lights, floor, camera); no contact, mass or inertia, so the physics is
       that of the model without it (tests/test_render.py checks a trial bit for bit) -->
  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4" specular="0.1 0.1 0.1"/>
    <quality offsamples="4"/>
  </visual>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.96 0.97 0.99" rgb2="0.72 0.77 0.84"
             width="64" height="64"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.9 0.9 0.9" rgb2="0.8 0.81 0.83"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="6 6" reflectance="0"/>
  </asset>
  <!-- /scene -->

  <default>
    <joint type="hinge" axis="0 1 0" damping="0.05" frictionloss="0.05" armature="0.005"/>
    <geom contype="0" conaffinity="0" rgba="0.3 0.7 0.3 1"/>
    <motor gear="1" ctrlrange="-40 40"/>
  </default>

  <worldbody>
    <!-- scene: visual only -->
    <light name="key" pos="1.2 1.2 2.4" dir="-0.3 -0.4 -1" directional="true" diffuse="0.5 0.5 0.5"
           specular="0.1 0.1 0.1" castshadow="false"/>
    <light name="fill" pos="0 0 2.4" dir="0.5 0.6 -0.6" directional="true" diffuse="0.25 0.25 0.25"
           specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" size="1.2 1.2 0.2" pos="0 0 -0.56" material="floor" rgba="1 1 1 1"
          contype="0" conaffinity="0" group="2"/>
    <camera name="stars" pos="0.5168 0.8211 0.4837" xyaxes="-0.9397 0.3420 0.0000 -0.1170 -0.3214 0.9397"/>
    <!-- /scene -->
    <geom name="mount" type="cylinder" size="0.04 0.03" euler="1.5708 0 0" pos="0 0.05 0"
          rgba="0.3 0.3 0.3 1"/>
    <body name="link1" pos="0 0 0">
      <joint name="j1" range="-3.14159 3.14159"/>
      <!-- rod L 0.30, r 0.03, m 0.2 -->
      <inertial pos="0 0 0.15" mass="0.2" diaginertia="1.545e-3 1.545e-3 9.0e-5"/>
      <geom type="capsule" size="0.03" fromto="0 0 0 0 0 0.30"/>
      <body name="link2" pos="0 0 0.30">
        <joint name="j2" range="-2.6 2.6"/>
        <!-- rod L 0.25, r 0.03, m 0.15 (tool lumped in) -->
        <inertial pos="0 0 0.125" mass="0.15" diaginertia="8.15e-4 8.15e-4 6.75e-5"/>
        <geom type="capsule" size="0.03" fromto="0 0 0 0 0 0.25" rgba="0.4 0.8 0.4 1"/>
        <site name="ee" pos="0 0 0.25" size="0.01" rgba="1 0 0 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="m1" joint="j1"/>
    <motor name="m2" joint="j2"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0.5 1.4"/>
  </keyframe>
</mujoco>
