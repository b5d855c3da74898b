<mujoco model="arm7">
  <!-- A 7-DoF Panda-like test arm (not shipped with the package), Menagerie-style: position
       servos (kp) with forcerange, a home keyframe, a visual mesh relative to this file.
       2.9 kg moving. -->
  <compiler angle="radian" autolimits="true" meshdir="meshes"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <asset>
    <mesh name="link" file="link.obj" scale="0.3 0.3 0.3"/>
  </asset>
  <default>
    <joint damping="0.2" armature="0.01" frictionloss="0.02"/>
    <geom type="capsule" size="0.03" contype="0" conaffinity="0"/>
    <position kp="300" dampratio="1"/>
  </default>
  <worldbody>
    <body name="link1" pos="0 0 0.15">
      <joint name="j1" axis="0 0 1" range="-2.9 2.9"/>
      <inertial pos="0 0 0.05" mass="0.7" diaginertia="0.004 0.004 0.002"/>
      <geom type="mesh" mesh="link"/>
      <body name="link2" pos="0 0 0.12">
        <joint name="j2" axis="0 1 0" range="-1.76 1.76"/>
        <inertial pos="0 0 0.1" mass="0.6" diaginertia="0.004 0.004 0.001"/>
        <geom fromto="0 0 0 0 0 0.2"/>
        <body name="link3" pos="0 0 0.2">
          <joint name="j3" axis="0 0 1" range="-2.9 2.9"/>
          <inertial pos="0 0 0.06" mass="0.5" diaginertia="0.002 0.002 0.0008"/>
          <geom fromto="0 0 0 0 0 0.12"/>
          <body name="link4" pos="0.03 0 0.12">
            <joint name="j4" axis="0 1 0" range="-3.0 -0.07"/>
            <inertial pos="0 0 0.1" mass="0.5" diaginertia="0.002 0.002 0.0006"/>
            <geom fromto="0 0 0 0 0 0.2" size="0.025"/>
            <body name="link5" pos="-0.03 0 0.2">
              <joint name="j5" axis="0 0 1" range="-2.9 2.9"/>
              <inertial pos="0 0 0.04" mass="0.3" diaginertia="0.0006 0.0006 0.0003"/>
              <geom fromto="0 0 0 0 0 0.08" size="0.025"/>
              <body name="link6" pos="0 0 0.08">
                <joint name="j6" axis="0 1 0" range="-0.1 3.7"/>
                <inertial pos="0.02 0 0.02" mass="0.2" diaginertia="0.0003 0.0003 0.0002"/>
                <geom fromto="0 0 0 0.05 0 0.03" size="0.02"/>
                <body name="link7" pos="0.05 0 0.03">
                  <joint name="j7" axis="0 0 1" range="-2.9 2.9"/>
                  <inertial pos="0 0 0.03" mass="0.1" diaginertia="0.0001 0.0001 0.0001"/>
                  <geom fromto="0 0 0 0 0 0.06" size="0.015"/>
                  <site name="flange" pos="0.02 0 0.06"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position joint="j1" ctrlrange="-2.9 2.9" forcerange="-40 40"/>
    <position joint="j2" ctrlrange="-1.76 1.76" forcerange="-40 40"/>
    <position joint="j3" ctrlrange="-2.9 2.9" forcerange="-40 40"/>
    <position joint="j4" ctrlrange="-3.0 -0.07" forcerange="-40 40"/>
    <position joint="j5" ctrlrange="-2.9 2.9" forcerange="-6 6"/>
    <position joint="j6" ctrlrange="-0.1 3.7" forcerange="-6 6"/>
    <position joint="j7" ctrlrange="-2.9 2.9" forcerange="-6 6"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 -0.3 0 -2.2 0 1.9 0.8"/>
  </keyframe>
</mujoco>
