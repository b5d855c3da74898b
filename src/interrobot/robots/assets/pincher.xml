<!--
  PhantomX Pincher arm (4 DoF), MuJoCo model for interrobot.  Robot card: docs/robots.md#pincher.

  Kinematics, masses and inertias: turtlebot/turtlebot_arm (melodic-devel fd6aa08)
  pincher_arm.urdf.xacro / arm_hardware.xacro, the fixed bracket and servo parts lumped per moving
  body (robot-facts.md 2.1-2.2).  q = 0 is the arm straight up; the world frame is arm_base_link.
  The gripper (servo, bracket, fingers) is lumped into the wrist link; the tool point is the URDF
  gripper_link, 0.112 m past the wrist axis.
  Joints: URDF ranges; Coulomb friction 0.13 N*m (URDF); viscous damping 0.24 N*m*s/rad and
  armature 0.002 kg*m^2 chosen (no published values, see the robot card).
  Actuators: torque motors clipped at the paper's 2.5 N*m.  No contacts.
-->
<mujoco model="pincher">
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
    <joint type="hinge" damping="0.24" frictionloss="0.13" armature="0.002"/>
    <geom contype="0" conaffinity="0" rgba="0.15 0.15 0.15 1"/>
    <motor gear="1" ctrlrange="-2.5 2.5"/>
  </default>

  <worldbody>
    <!-- scene: visual only -->
    <light name="key" pos="0.5 0.5 1.0" dir="-0.3 -0.4 -1" directional="true" diffuse="0.5 0.5 0.5"
           specular="0.1 0.1 0.1" castshadow="false"/>
    <light name="fill" pos="0 0 1.0" dir="0.5 0.6 -0.6" directional="true" diffuse="0.25 0.25 0.25"
           specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.083" pos="0 0 -0.019" material="floor" rgba="1 1 1 1"
          contype="0" conaffinity="0" group="2"/>
    <camera name="stars" pos="0.4264 0.2653 0.2383" xyaxes="-0.6428 0.7660 0.0000 -0.2620 -0.2198 0.9397"/>
    <!-- /scene -->
    <!-- fixed pan servo (AX-12, 0.055 kg), part of the world -->
    <geom name="pan_servo" type="box" size="0.019 0.025 0.019" pos="0 0 0.0" rgba="0.1 0.1 0.1 1"/>
    <body name="pan_link" pos="0 0 0.019">
      <joint name="j1" axis="0 0 1" range="-2.617 2.617"/>
      <!-- F3 bracket + shoulder-lift servo -->
      <inertial pos="0 0 0.0362" mass="0.0630" diaginertia="2.95e-5 2.67e-5 1.05e-5"/>
      <geom type="box" size="0.019 0.025 0.019" pos="0 0 0.0362"/>
      <body name="lift_link" pos="0 0 0.0415">
        <joint name="j2" axis="0 1 0" range="-2.2 2.16"/>
        <!-- F4, 3 x F10, F3, elbow servo -->
        <inertial pos="0 0 0.0779" mass="0.0880" diaginertia="1.707e-4 1.664e-4 2.03e-5"/>
        <geom type="box" size="0.012 0.02 0.053" pos="0 0 0.053" rgba="0.7 0.7 0.7 1"/>
        <body name="elbow_link" pos="0 0 0.106">
          <joint name="j3" axis="0 1 0" range="-2.42 2.38"/>
          <inertial pos="0 0 0.0779" mass="0.0880" diaginertia="1.707e-4 1.664e-4 2.03e-5"/>
          <geom type="box" size="0.012 0.02 0.053" pos="0 0 0.053" rgba="0.7 0.7 0.7 1"/>
          <body name="wrist_link" pos="0 0 0.106">
            <joint name="j4" axis="0 1 0" range="-1.72 1.68"/>
            <!-- F2, F3, gripper servo, fingers -->
            <inertial pos="0 0 0.0377" mass="0.0700" diaginertia="2.97e-5 3.86e-5 1.70e-5"/>
            <geom type="box" size="0.019 0.025 0.03" pos="0 0 0.035"/>
            <geom type="box" size="0.004 0.012 0.02" pos="0.008 0 0.09" rgba="0.7 0.7 0.7 1"/>
            <geom type="box" size="0.004 0.012 0.02" pos="-0.008 0 0.09" rgba="0.7 0.7 0.7 1"/>
            <!-- tool point: URDF gripper_link, 0.112 m past the wrist axis -->
            <site name="ee" pos="0 0 0.112" size="0.005" rgba="1 0 0 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="m1" joint="j1"/>
    <motor name="m2" joint="j2"/>
    <motor name="m3" joint="j3"/>
    <motor name="m4" joint="j4"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0.4 1.2 0.7"/>
  </keyframe>
</mujoco>
