<!--
  KUKA youBot arm (5 DoF), MuJoCo model for interrobot.  Robot card: docs/robots.md#youbot.

  Kinematics: mas-group/youbot_description (kinetic-devel 65489aa) arm.urdf.xacro, rewritten in the
  "candle-zero" layout of robot-facts.md 1.5: q = 0 is the arm straight up and every link frame is
  parallel to arm_link_0 (q_here = q_urdf - (2.9671, 1.1345, -2.5482, 1.7890, 2.9234)).
  The world frame is arm_link_0 (the arm's base frame).  Joint axes and signs are the URDF's.
  Links: URDF "Alu data sheet" masses / CoMs / principal moments (robot-facts 1.2); the gripper
  (youBot-store 0.219 kg, rpg values_internet.h) is lumped into link 5.
  Joints: URDF damping / friction (1 / 0.5; joint 5: 0.5 / 0.5), reflected rotor inertia
  J_rotor*N^2 as armature (robot-facts 1.4), ranges = URDF ranges shifted to candle zero.
  Actuators: torque motors clipped at the paper's 100 N*m.  No contacts.
-->
<mujoco model="youbot">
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
    <geom contype="0" conaffinity="0" rgba="0.95 0.55 0.1 1"/>
    <motor gear="1" ctrlrange="-100 100"/>
  </default>

  <worldbody>
    <!-- scene: visual only -->
    <light name="key" pos="1.2 1.2 2.4" dir="-0.3 -0.4 -1" directional="true" diffuse="0.5 0.5 0.5"
           specular="0.1 0.1 0.1" castshadow="false"/>
    <light name="fill" pos="0 0 2.4" dir="0.5 0.6 -0.6" directional="true" diffuse="0.25 0.25 0.25"
           specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" size="1.2 1.2 0.2" pos="0 0 -0.005" material="floor" rgba="1 1 1 1"
          contype="0" conaffinity="0" group="2"/>
    <camera name="stars" pos="0.7817 0.4851 0.4321" xyaxes="-0.6428 0.7660 0.0000 -0.2620 -0.2198 0.9397"/>
    <!-- /scene -->
    <!-- arm_link_0 (fixed base plate, 0.961 kg, not simulated: fixed to the world) -->
    <geom name="link0" type="box" size="0.08 0.07 0.05" pos="0 0 0.045" rgba="0.3 0.3 0.3 1"/>
    <body name="link1" pos="0.024 0 0.096">
      <joint name="j1" type="hinge" axis="0 0 -1" range="-2.9671 2.9321"
             damping="1.0" frictionloss="0.5" armature="0.33848"/>
      <inertial pos="0.01489 0.00213 0.00213" mass="1.390"
                diaginertia="0.0029525 0.0060091 0.0058821"/>
      <geom type="cylinder" size="0.055 0.01" pos="0 0 0.0"/>
      <geom type="capsule" size="0.035" fromto="0.0 0 0.0 0.033 0 0.019"/>
      <body name="link2" pos="0.033 0 0.019">
        <joint name="j2" type="hinge" axis="0 1 0" range="-1.1345 1.5708"
               damping="1.0" frictionloss="0.5" armature="0.33848"/>
        <inertial pos="0.01053 -0.0307 0.08597" mass="1.318"
                  diaginertia="0.0031145 0.0005843 0.0031631"/>
        <geom type="capsule" size="0.03" fromto="0 0 0 0 0 0.155"/>
        <body name="link3" pos="0 0 0.155">
          <joint name="j3" type="hinge" axis="0 1 0" range="-2.6354 2.5482"
                 damping="1.0" frictionloss="0.5" armature="0.13571"/>
          <inertial pos="0.0001 0.0207 0.07107" mass="0.821"
                    diaginertia="0.00172767 0.00041967 0.0018468"/>
          <geom type="capsule" size="0.027" fromto="0 0 0 0 0 0.135"/>
          <body name="link4" pos="0 0 0.135">
            <joint name="j4" type="hinge" axis="0 1 0" range="-1.7890 1.7889"
                   damping="1.0" frictionloss="0.5" armature="0.04698"/>
            <inertial pos="0.00011 -0.0200 0.05019" mass="0.769"
                      diaginertia="0.0006764 0.0010573 0.0006610"/>
            <geom type="capsule" size="0.025" fromto="0 0 0 -0.002 0 0.130"/>
            <body name="link5" pos="-0.002 0 0.130">
              <joint name="j5" type="hinge" axis="0 0 -1" range="-2.9234 2.9235"
                     damping="0.5" frictionloss="0.5" armature="0.01799"/>
              <!-- arm_link_5 (0.687 kg, CoM 0 0.00115 -0.01683, I 1.934e-4 1.602e-4 6.89e-5)
                   + store gripper (0.219 kg, I 2.324e-4 3.629e-4 2.067e-4, CoM 0.0289 above the
                   store gripper base = 0.1997 above J4 = z 0.0697 here), combined about the
                   joint CoM with the parallel-axis theorem. -->
              <inertial pos="0 0.00087202 0.00408619" mass="0.906"
                        fullinertia="1.66940587e-03 1.76648625e-03 2.75819618e-04 0 0 1.65248375e-05"/>
              <geom type="box" size="0.02 0.045 0.02" pos="0 0 0.03"/>
              <geom type="box" size="0.008 0.006 0.025" pos="0 0.015 0.065" rgba="0.2 0.2 0.2 1"/>
              <geom type="box" size="0.008 0.006 0.025" pos="0 -0.015 0.065" rgba="0.2 0.2 0.2 1"/>
              <!-- tool point: KUKA's 0.218 m from the J4 axis to the gripper tip -->
              <site name="ee" pos="0 0 0.088" size="0.008" rgba="1 0 0 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Joint speed limits [rad/s], checked against desired trajectories (not simulated):
       pi/2 on every joint, the URDF's limit (robot-facts.md 1.4; convention: docs/reliability.md). -->
  <custom>
    <numeric name="velocity_limit:j1" data="1.5708"/>
    <numeric name="velocity_limit:j2" data="1.5708"/>
    <numeric name="velocity_limit:j3" data="1.5708"/>
    <numeric name="velocity_limit:j4" data="1.5708"/>
    <numeric name="velocity_limit:j5" data="1.5708"/>
  </custom>

  <actuator>
    <motor name="m1" joint="j1"/>
    <motor name="m2" joint="j2"/>
    <motor name="m3" joint="j3"/>
    <motor name="m4" joint="j4"/>
    <motor name="m5" joint="j5"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0.2 1.2 0.8 0"/>
  </keyframe>
</mujoco>
