<mujoco model="arm6">
  <!-- A 6-DoF UR-like test arm (not shipped with the package): yaw, 3 pitches, yaw, pitch.
       Torque motors whose limits are their forcerange; no home keyframe. 7.3 kg moving. -->
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <default>
    <joint damping="0.5" armature="0.02" frictionloss="0.05"/>
    <geom type="capsule" size="0.04" contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0.1">
      <joint name="shoulder_pan" axis="0 0 1" range="-3.0 3.0"/>
      <inertial pos="0 0 0" mass="3.0" diaginertia="0.01 0.01 0.008"/>
      <geom fromto="0 0 -0.1 0 0 0"/>
      <body name="upper_arm" pos="0 0.08 0">
        <joint name="shoulder_lift" axis="0 1 0" range="-2.6 2.6"/>
        <inertial pos="0 0 0.175" mass="2.0" diaginertia="0.025 0.025 0.003"/>
        <geom fromto="0 0 0 0 0 0.35"/>
        <body name="forearm" pos="0 -0.06 0.35">
          <joint name="elbow" axis="0 1 0" range="-2.7 2.7"/>
          <inertial pos="0 0 0.15" mass="1.2" diaginertia="0.01 0.01 0.001"/>
          <geom fromto="0 0 0 0 0 0.3" size="0.03"/>
          <body name="wrist1" pos="0 0 0.3">
            <joint name="wrist_1" axis="0 1 0" range="-2.8 2.8"/>
            <inertial pos="0 0 0.04" mass="0.5" diaginertia="0.0008 0.0008 0.0004"/>
            <geom fromto="0 0 0 0 0 0.08" size="0.025"/>
            <body name="wrist2" pos="0 0 0.08">
              <joint name="wrist_2" axis="0 0 1" range="-2.8 2.8"/>
              <inertial pos="0.03 0 0.02" mass="0.4" diaginertia="0.0005 0.0005 0.0003"/>
              <geom fromto="0 0 0 0.06 0 0.04" size="0.025"/>
              <body name="wrist3" pos="0.06 0 0.04">
                <joint name="wrist_3" axis="0 1 0" range="-2.8 2.8"/>
                <inertial pos="0 0 0.03" mass="0.2" diaginertia="0.0002 0.0002 0.0001"/>
                <geom fromto="0 0 0 0 0 0.06" size="0.02"/>
                <site name="tool" pos="0 0 0.06"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="shoulder_pan" forcerange="-80 80"/>
    <motor joint="shoulder_lift" forcerange="-80 80"/>
    <motor joint="elbow" forcerange="-40 40"/>
    <motor joint="wrist_1" forcerange="-12 12"/>
    <motor joint="wrist_2" forcerange="-12 12"/>
    <motor joint="wrist_3" forcerange="-12 12"/>
  </actuator>
</mujoco>
