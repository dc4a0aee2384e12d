<!-- A small 4-joint arm of LSS servos: base yaw (lss_1), shoulder (lss_2), elbow
     (lss_3) and wrist (lss_4) pitch, aluminium brackets and the next servo's
     mass (~60 g per LSS-ST1) on each link, a 50 g gripper payload. The pitch
     joints feel gravity and each other's motion (one kinematic chain); the
     shoulder and elbow have hard stops at ±120°.
     Run: lss-emu --servos 1-4 --mjcf models/arm-4dof.xml -->
<mujoco model="lss-arm-4dof">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>
  <size njmax="64" nconmax="16"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
    <joint type="hinge" solreflimit="0.002 1"/>
  </default>
  <worldbody>
    <light pos="0 0 1.5"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01" rgba="0.3 0.3 0.3 1"/>
    <geom name="base" type="cylinder" size="0.05 0.02" pos="0 0 0.02" mass="0.3"/>
    <body name="turret" pos="0 0 0.06">
      <joint name="lss_1" axis="0 0 1"/>
      <geom name="turret_servo" type="box" size="0.019 0.0254 0.0127" mass="0.064"/>
      <body name="upper_arm" pos="0 0 0.03">
        <joint name="lss_2" axis="0 1 0" range="-2.094 2.094"/>
        <geom name="upper_bracket" type="box" size="0.006 0.02 0.06" pos="0 0 0.06" mass="0.03"/>
        <geom name="elbow_servo" type="box" size="0.019 0.0254 0.0127" pos="0 0 0.12" mass="0.064"/>
        <body name="forearm" pos="0 0 0.12">
          <joint name="lss_3" axis="0 1 0" range="-2.094 2.094"/>
          <geom name="fore_bracket" type="box" size="0.006 0.02 0.05" pos="0 0 0.05" mass="0.025"/>
          <geom name="wrist_servo" type="box" size="0.019 0.0254 0.0127" pos="0 0 0.1" mass="0.064"/>
          <body name="hand" pos="0 0 0.1">
            <joint name="lss_4" axis="0 1 0" range="-2.094 2.094"/>
            <geom name="gripper" type="box" size="0.015 0.03 0.03" pos="0 0 0.04" mass="0.04"/>
            <geom name="payload" type="sphere" size="0.015" pos="0 0 0.08" mass="0.05" rgba="0.8 0.2 0.2 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
