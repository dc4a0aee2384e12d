<!-- One LSS servo (joint lss_0, axis horizontal) turning an aluminium arm with a
     100 g mass 10 cm from the axis: the arm feels gravity (0 rad = horizontal).
     Run: lss-emu --servos 0 --mjcf models/single-servo-arm.xml -->
<mujoco model="lss-single-servo-arm">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>
  <size njmax="16" nconmax="8"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.75 1"/>
  </default>
  <worldbody>
    <light pos="0 0 1"/>
    <!-- the servo case, fixed to the world -->
    <geom name="case" type="box" size="0.0127 0.0254 0.019" pos="0 -0.03 0.2" rgba="0.1 0.1 0.1 1"/>
    <body name="horn" pos="0 0 0.2">
      <joint name="lss_0" type="hinge" axis="0 1 0"/>
      <!-- horn: 4 g plastic disc -->
      <geom name="horn" type="cylinder" size="0.012 0.002" zaxis="0 1 0" mass="0.004"/>
      <!-- arm: 10 cm x 1.5 cm x 2 mm aluminium bar, ~8 g -->
      <geom name="arm" type="box" size="0.05 0.002 0.0075" pos="0.05 0.003 0" mass="0.008"/>
      <!-- the load: 100 g at the end of the arm -->
      <geom name="load" type="sphere" size="0.012" pos="0.1 0.003 0" mass="0.1" rgba="0.8 0.2 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
