<!-- A six-legged walker of 18 LSS-ST1 servos on a floor (models/README.md, "The hexapod").
     Legs 1-3 on the left (front, middle, rear), 4-6 on the right (rear, middle, front):
     counter-clockwise seen from above, x forward, y left, z up. Joint J<leg><n>: n = 1 coxa
     (yaw, axis up), 2 femur (pitch, positive lifts the knee), 3 tibia (pitch, positive swings the
     foot outward). At 0 rad the coxa points straight out of its mount, the femur is horizontal
     and the tibia hangs vertically. models/hexapod.toml maps J11 ... J63 to servo IDs 11 ... 63.
     The walker (examples/hexapod/walker.py) reads the leg geometry from this file: each leg's
     mount (body leg<n>: pos and yaw), coxa length (body femur<n> pos x), femur length (body
     tibia<n> pos x), tibia length (geom foot<n> pos z).
     Masses (all assumptions, total 1.50 kg; models/README.md has the table):
       LSS-ST1 servo 0.060 kg each (vendor figure, about 60 g), 18 of them = 1.08 kg;
       body plates and screws 0.08 kg, 3S 1000 mAh LiPo 0.10 kg, LSS adapter board + host 0.03 kg;
       brackets 0.005 kg (coxa), 0.010 kg (femur), tibia tube 0.015 kg, rubber foot 0.005 kg.
     Standing height: torso centre 0.10 m above the floor (the walker's stance).
     Contacts: only the six feet and the torso's belly plate touch the floor (contype 1 against
     the floor's conaffinity 1); nothing else collides, so legs pass through each other (cheap).
     It runs with its config file, models/hexapod.toml (the command is in that file). -->
<mujoco model="lss-hexapod">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81" cone="pyramidal"/>
  <!-- Constraint rows: 18 frictionloss + up to 18 limits + 7 contacts x 4 (pyramidal, condim 3). -->
  <size njmax="160" nconmax="24"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
    <joint type="hinge" solreflimit="0.004 1"/>
    <default class="servo">
      <geom type="box" size="0.019 0.0127 0.0254" mass="0.060" rgba="0.15 0.15 0.15 1"/>
    </default>
    <default class="foot">
      <!-- Rubber foot on a hard floor: sliding friction 1.0 (assumed). -->
      <geom type="sphere" size="0.01" mass="0.005" contype="1" conaffinity="0" condim="3"
            friction="1.0 0.005 0.0001" rgba="0.1 0.1 0.1 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 2" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="3 3 0.05" conaffinity="1" friction="1.0 0.005 0.0001"
          rgba="0.35 0.35 0.38 1"/>
    <body name="torso" pos="0 0 0.125">
      <freejoint name="torso"/>
      <geom name="plate" type="box" size="0.10 0.065 0.004" pos="0 0 0.02" mass="0.08"/>
      <geom name="belly" type="box" size="0.10 0.065 0.004" pos="0 0 -0.02" mass="0.03"
            contype="1" friction="0.6 0.005 0.0001"/>
      <geom name="battery" type="box" size="0.045 0.018 0.012" pos="0 0 0.004" mass="0.10"
            rgba="0.2 0.3 0.7 1"/>
      <!-- Leg 1: front left. -->
      <body name="leg1" pos="0.09 0.055 0" euler="0 0 0.7854">
        <geom name="coxa_servo1" class="servo" pos="0 0 0"/>
        <joint name="J11" axis="0 0 1" range="-1.0 1.0"/>
        <geom name="coxa1" type="box" size="0.02 0.012 0.003" pos="0.02 0 0.0254" mass="0.005"/>
        <body name="femur1" pos="0.04 0 0">
          <geom name="femur_servo1" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
          <joint name="J12" axis="0 -1 0" range="-1.6 1.6"/>
          <geom name="femur1" type="capsule" fromto="0 0 0 0.065 0 0" size="0.006" mass="0.010"/>
          <body name="tibia1" pos="0.065 0 0">
            <geom name="tibia_servo1" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
            <joint name="J13" axis="0 -1 0" range="-1.6 1.6"/>
            <geom name="tibia1" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.006" mass="0.015"/>
            <geom name="foot1" class="foot" pos="0 0 -0.1"/>
          </body>
        </body>
      </body>
      <!-- Leg 2: middle left. -->
      <body name="leg2" pos="0 0.075 0" euler="0 0 1.5708">
        <geom name="coxa_servo2" class="servo" pos="0 0 0"/>
        <joint name="J21" axis="0 0 1" range="-1.0 1.0"/>
        <geom name="coxa2" type="box" size="0.02 0.012 0.003" pos="0.02 0 0.0254" mass="0.005"/>
        <body name="femur2" pos="0.04 0 0">
          <geom name="femur_servo2" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
          <joint name="J22" axis="0 -1 0" range="-1.6 1.6"/>
          <geom name="femur2" type="capsule" fromto="0 0 0 0.065 0 0" size="0.006" mass="0.010"/>
          <body name="tibia2" pos="0.065 0 0">
            <geom name="tibia_servo2" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
            <joint name="J23" axis="0 -1 0" range="-1.6 1.6"/>
            <geom name="tibia2" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.006" mass="0.015"/>
            <geom name="foot2" class="foot" pos="0 0 -0.1"/>
          </body>
        </body>
      </body>
      <!-- Leg 3: rear left. -->
      <body name="leg3" pos="-0.09 0.055 0" euler="0 0 2.3562">
        <geom name="coxa_servo3" class="servo" pos="0 0 0"/>
        <joint name="J31" axis="0 0 1" range="-1.0 1.0"/>
        <geom name="coxa3" type="box" size="0.02 0.012 0.003" pos="0.02 0 0.0254" mass="0.005"/>
        <body name="femur3" pos="0.04 0 0">
          <geom name="femur_servo3" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
          <joint name="J32" axis="0 -1 0" range="-1.6 1.6"/>
          <geom name="femur3" type="capsule" fromto="0 0 0 0.065 0 0" size="0.006" mass="0.010"/>
          <body name="tibia3" pos="0.065 0 0">
            <geom name="tibia_servo3" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
            <joint name="J33" axis="0 -1 0" range="-1.6 1.6"/>
            <geom name="tibia3" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.006" mass="0.015"/>
            <geom name="foot3" class="foot" pos="0 0 -0.1"/>
          </body>
        </body>
      </body>
      <!-- Leg 4: rear right. -->
      <body name="leg4" pos="-0.09 -0.055 0" euler="0 0 -2.3562">
        <geom name="coxa_servo4" class="servo" pos="0 0 0"/>
        <joint name="J41" axis="0 0 1" range="-1.0 1.0"/>
        <geom name="coxa4" type="box" size="0.02 0.012 0.003" pos="0.02 0 0.0254" mass="0.005"/>
        <body name="femur4" pos="0.04 0 0">
          <geom name="femur_servo4" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
          <joint name="J42" axis="0 -1 0" range="-1.6 1.6"/>
          <geom name="femur4" type="capsule" fromto="0 0 0 0.065 0 0" size="0.006" mass="0.010"/>
          <body name="tibia4" pos="0.065 0 0">
            <geom name="tibia_servo4" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
            <joint name="J43" axis="0 -1 0" range="-1.6 1.6"/>
            <geom name="tibia4" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.006" mass="0.015"/>
            <geom name="foot4" class="foot" pos="0 0 -0.1"/>
          </body>
        </body>
      </body>
      <!-- Leg 5: middle right. -->
      <body name="leg5" pos="0 -0.075 0" euler="0 0 -1.5708">
        <geom name="coxa_servo5" class="servo" pos="0 0 0"/>
        <joint name="J51" axis="0 0 1" range="-1.0 1.0"/>
        <geom name="coxa5" type="box" size="0.02 0.012 0.003" pos="0.02 0 0.0254" mass="0.005"/>
        <body name="femur5" pos="0.04 0 0">
          <geom name="femur_servo5" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
          <joint name="J52" axis="0 -1 0" range="-1.6 1.6"/>
          <geom name="femur5" type="capsule" fromto="0 0 0 0.065 0 0" size="0.006" mass="0.010"/>
          <body name="tibia5" pos="0.065 0 0">
            <geom name="tibia_servo5" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
            <joint name="J53" axis="0 -1 0" range="-1.6 1.6"/>
            <geom name="tibia5" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.006" mass="0.015"/>
            <geom name="foot5" class="foot" pos="0 0 -0.1"/>
          </body>
        </body>
      </body>
      <!-- Leg 6: front right. -->
      <body name="leg6" pos="0.09 -0.055 0" euler="0 0 -0.7854">
        <geom name="coxa_servo6" class="servo" pos="0 0 0"/>
        <joint name="J61" axis="0 0 1" range="-1.0 1.0"/>
        <geom name="coxa6" type="box" size="0.02 0.012 0.003" pos="0.02 0 0.0254" mass="0.005"/>
        <body name="femur6" pos="0.04 0 0">
          <geom name="femur_servo6" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
          <joint name="J62" axis="0 -1 0" range="-1.6 1.6"/>
          <geom name="femur6" type="capsule" fromto="0 0 0 0.065 0 0" size="0.006" mass="0.010"/>
          <body name="tibia6" pos="0.065 0 0">
            <geom name="tibia_servo6" class="servo" pos="0 0 0" euler="1.5708 0 0"/>
            <joint name="J63" axis="0 -1 0" range="-1.6 1.6"/>
            <geom name="tibia6" type="capsule" fromto="0 0 0 0 0 -0.1" size="0.006" mass="0.015"/>
            <geom name="foot6" class="foot" pos="0 0 -0.1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
