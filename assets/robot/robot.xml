<!--
  Holonomic mobile manipulator ("tidybot-class"): planar base (x, y, yaw), a vertical torso lift,
  a 6-DOF arm (pan, lift, elbow, forearm roll, wrist pitch, wrist roll) and a parallel-jaw gripper
  with two independently actuated fingers carrying friction pads. See README.md beside this file.

  Conventions: metres, radians, kilograms. Base frame: +x forward, +z up, origin on the floor at
  the base centre. Collision bitmask: robot geoms are contype=4 / conaffinity=3, so they collide
  with static scenery (bit 1) and props (bit 2) but never with each other or with the floor (bit 8).
-->
<mujoco model="mobile_manipulator">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="robot">
      <geom contype="4" conaffinity="3" condim="3" friction="0.8 0.005 0.0001" rgba="0.82 0.84 0.88 1"/>
      <joint armature="0.05" damping="2" actuatorgravcomp="true"/>
      <position inheritrange="1" dampratio="1"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" mass="0"/>
      </default>
      <default class="pad">
        <geom condim="4" friction="1.6 0.02 0.0005" priority="1" solref="0.004 1" solimp="0.95 0.99 0.001"
              rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.07" armature="0.01" damping="8"/>
        <position kp="400" forcerange="-30 30" dampratio="1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="robot" gravcomp="1">
      <joint name="base_x" type="slide" axis="1 0 0" damping="0" armature="0"/>
      <joint name="base_y" type="slide" axis="0 1 0" damping="0" armature="0"/>
      <joint name="base_yaw" type="hinge" axis="0 0 1" damping="0" armature="0"/>
      <geom name="base_body" type="box" size="0.22 0.19 0.12" pos="0 0 0.15" mass="28" rgba="0.25 0.27 0.3 1"/>
      <geom name="base_bumper" type="box" size="0.225 0.195 0.02" pos="0 0 0.05" mass="2" rgba="0.1 0.1 0.1 1"/>
      <geom name="mast" type="box" size="0.045 0.06 0.78" pos="-0.16 0 1.05" mass="4"/>
      <geom name="head" type="box" size="0.05 0.09 0.04" pos="-0.13 0 1.86" mass="0.5" rgba="0.2 0.2 0.22 1"/>
      <camera name="head" pos="-0.08 0 1.86" xyaxes="0 -1 0 0.5 0 0.866" fovy="70"/>
      <site name="base_center" pos="0 0 0.02" size="0.01" rgba="1 0 0 0"/>

      <body name="lift" pos="-0.095 0 0.42" gravcomp="1">
        <joint name="torso_lift" type="slide" axis="0 0 1" range="0 0.8" damping="30" armature="1"/>
        <geom name="carriage" type="box" size="0.025 0.085 0.07" mass="2"/>

        <body name="shoulder" pos="0.07 0 0" gravcomp="1">
          <joint name="shoulder_pan" axis="0 0 1" range="-2.8 2.8"/>
          <geom name="shoulder_link" type="cylinder" size="0.055 0.05" mass="1.5" rgba="0.3 0.32 0.36 1"/>

          <body name="upper_arm" pos="0 0 0.05" gravcomp="1">
            <joint name="shoulder_lift" axis="0 1 0" range="-2.0 2.0"/>
            <geom name="upper_arm_link" type="capsule" fromto="0 0 0 0.36 0 0" size="0.04" mass="1.6"/>

            <body name="forearm" pos="0.36 0 0" gravcomp="1">
              <joint name="elbow" axis="0 1 0" range="-2.7 2.7"/>
              <geom name="forearm_link" type="capsule" fromto="0 0 0 0.20 0 0" size="0.034" mass="0.9"/>

              <body name="forearm_roll_link" pos="0.20 0 0" gravcomp="1">
                <joint name="forearm_roll" axis="1 0 0" range="-3.1 3.1"/>
                <geom name="forearm_roll_geom" type="capsule" fromto="0 0 0 0.12 0 0" size="0.03" mass="0.5"
                      rgba="0.3 0.32 0.36 1"/>

                <body name="wrist" pos="0.12 0 0" gravcomp="1">
                  <joint name="wrist_pitch" axis="0 1 0" range="-2.0 2.0"/>
                  <geom name="wrist_link" type="cylinder" size="0.03 0.035" quat="0.7071 0.7071 0 0" mass="0.3"/>

                  <body name="gripper" pos="0.04 0 0" gravcomp="1">
                    <joint name="wrist_roll" axis="1 0 0" range="-3.1 3.1"/>
                    <geom name="palm" type="box" size="0.03 0.085 0.03" pos="0.03 0 0" mass="0.5"
                          rgba="0.25 0.27 0.3 1"/>
                    <camera name="wrist" pos="0.03 0 0.05" xyaxes="0 -1 0 0.3 0 0.954" fovy="75"/>
                    <site name="grasp" pos="0.125 0 0" size="0.008" rgba="0 1 0 0.6" group="3"/>
                    <site name="fingertip" pos="0.16 0 0" size="0.006" rgba="0 0 1 0.6" group="3"/>

                    <body name="left_finger" pos="0.06 0.006 0" gravcomp="1">
                      <joint name="left_finger" class="finger" axis="0 1 0"/>
                      <geom name="left_finger_link" type="box" size="0.052 0.006 0.014" pos="0.052 0.006 0" mass="0.08"/>
                      <geom name="left_pad" class="pad" type="box" size="0.035 0.003 0.013" pos="0.065 -0.002 0"
                            mass="0.01"/>
                    </body>
                    <body name="right_finger" pos="0.06 -0.006 0" gravcomp="1">
                      <joint name="right_finger" class="finger" axis="0 -1 0"/>
                      <geom name="right_finger_link" type="box" size="0.052 0.006 0.014" pos="0.052 -0.006 0" mass="0.08"/>
                      <geom name="right_pad" class="pad" type="box" size="0.035 0.003 0.013" pos="0.065 0.002 0"
                            mass="0.01"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="base_x" joint="base_x" class="robot" kp="30000" ctrlrange="-100 100" forcerange="-4000 4000"/>
    <position name="base_y" joint="base_y" class="robot" kp="30000" ctrlrange="-100 100" forcerange="-4000 4000"/>
    <position name="base_yaw" joint="base_yaw" class="robot" kp="4000" ctrlrange="-1000 1000" forcerange="-800 800"/>
    <position name="torso_lift" joint="torso_lift" class="robot" kp="20000" forcerange="-2000 2000"/>
    <position name="shoulder_pan" joint="shoulder_pan" class="robot" kp="800" forcerange="-150 150"/>
    <position name="shoulder_lift" joint="shoulder_lift" class="robot" kp="1000" forcerange="-150 150"/>
    <position name="elbow" joint="elbow" class="robot" kp="800" forcerange="-100 100"/>
    <position name="forearm_roll" joint="forearm_roll" class="robot" kp="200" forcerange="-40 40"/>
    <position name="wrist_pitch" joint="wrist_pitch" class="robot" kp="200" forcerange="-40 40"/>
    <position name="wrist_roll" joint="wrist_roll" class="robot" kp="100" forcerange="-30 30"/>
    <position name="left_finger" joint="left_finger" class="finger"/>
    <position name="right_finger" joint="right_finger" class="finger"/>
  </actuator>
</mujoco>
