<!--
  SpaceArmGrasp scene: a section of a space-station cabin with a wall-mounted 7-DoF arm
  (Franka-Panda kinematics and joint limits, primitive collision geoms) and a parallel two-finger
  gripper with fingertip pads, a stowage locker whose top carries a velcro pad, and a target cube
  on a free joint.

  Frames: MuJoCo world z is the normal of the wall panel the arm is mounted on and of the stowage
  surface; it is the paper's Y ("up", lift) axis. The paper's X-Z plane is MuJoCo's x-y plane.
  Microgravity: gravity is zero.

  Collision groups (contype / conaffinity bits):
    1 cabin structure (wall, locker)   contype 1  conaffinity 10 (arm, object)
    2 arm and gripper                  contype 2  conaffinity 9  (cabin, object): no self-collision
    4 velcro pad                       contype 4  conaffinity 8  (object only)
    8 target object                    contype 8  conaffinity 7  (cabin, arm, velcro)

  The object's size, mass and colour are set per episode by the environment (gym_spacearm/objects.py);
  the values here are the defaults of the middle kind.
-->
<mujoco model="spacearm_grasp">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.004" gravity="0 0 0" integrator="implicitfast" cone="elliptic" impratio="1"
          iterations="50" ls_iterations="10"/>
  <!-- Grasp stability: elliptic friction cones, box pads (box-box contacts give up to 4 points per
       pad), condim 4 (torsional friction) on the pads. impratio 10 (the modeling guide's slip remedy)
       kept the Newton solver from converging during a squeeze and ejected the cube: 1 of 30 scripted
       lifts held with 50 or 100 iterations, against 30 of 30 with impratio 1
       (python benchmarks/grasp_stability.py). -->
  <size memory="2M"/>

  <visual>
    <global offwidth="640" offheight="480" azimuth="150" elevation="-25"/>
    <quality shadowsize="2048"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="panel" type="2d" builtin="checker" rgb1="0.78 0.80 0.82" rgb2="0.72 0.74 0.77"
             width="256" height="256" mark="edge" markrgb="0.55 0.57 0.6"/>
    <material name="panel" texture="panel" texrepeat="6 6" reflectance="0.05"/>
    <material name="cabin_side" rgba="0.86 0.87 0.88 1"/>
    <material name="locker" rgba="0.55 0.6 0.68 1"/>
    <material name="velcro" rgba="0.2 0.22 0.25 1"/>
    <material name="handrail" rgba="0.95 0.75 0.1 1"/>
    <material name="arm_white" rgba="0.93 0.93 0.93 1"/>
    <material name="arm_dark" rgba="0.25 0.25 0.28 1"/>
    <material name="pad" rgba="0.9 0.35 0.1 1"/>
    <material name="object" rgba="0.1 0.55 0.85 1"/>
  </asset>

  <default>
    <default class="cabin">
      <geom type="box" contype="1" conaffinity="10" material="cabin_side" friction="0.6 0.005 0.0001"/>
    </default>
    <default class="visual">
      <geom contype="0" conaffinity="0" group="1" density="0"/>
    </default>
    <default class="arm">
      <geom type="capsule" contype="2" conaffinity="9" material="arm_white" group="2" friction="0.8 0.005 0.0001"/>
      <joint type="hinge" axis="0 0 1" armature="0.1" damping="2"/>
      <position kp="2500" kv="120" ctrlrange="-3.0718 3.7525"/>
      <default class="wrist">
        <joint armature="0.05"/>
        <position kp="1000" kv="40"/>
      </default>
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0 0.06" armature="0.05" damping="5"/>
        <geom type="box" material="arm_dark"/>
        <position kp="1000" kv="200" ctrlrange="0 0.06" forcerange="-20 20"/>
      </default>
      <default class="fingertip_pad">
        <geom type="box" material="pad" condim="4" friction="1.2 0.02 0.0002" solref="0.01 1"
              solimp="0.95 0.99 0.001"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="cabin_light" pos="0.4 -0.6 1.6" dir="-0.1 0.4 -1" directional="false" castshadow="true"
           diffuse="0.5 0.5 0.5"/>
    <camera name="overview" pos="1.55 -1.05 1.05" xyaxes="0.56 0.83 0 -0.36 0.24 0.9" fovy="45"/>
    <camera name="side" pos="0.5 -1.5 0.3" xyaxes="1 0 0 0 0.2 1" fovy="45"/>

    <!-- Cabin structure: the wall panel the arm is mounted on, two side panels, handrails, the locker. -->
    <body name="cabin">
      <geom name="wall_panel" class="cabin" size="0.9 0.8 0.01" pos="0.35 0 -0.01" material="panel"/>
      <geom name="side_panel_left" class="cabin" size="0.9 0.01 0.6" pos="0.35 0.81 0.6"/>
      <geom name="side_panel_right" class="visual" type="box" size="0.9 0.01 0.6" pos="0.35 -0.81 0.6"
            rgba="0.86 0.87 0.88 0.15"/>
      <geom name="handrail_1" class="visual" type="capsule" size="0.012" fromto="-0.35 -0.55 0.05 -0.35 0.55 0.05" material="handrail"/>
      <geom name="handrail_2" class="visual" type="capsule" size="0.012" fromto="1.05 -0.55 0.05 1.05 0.55 0.05" material="handrail"/>
      <geom name="locker" class="cabin" size="0.2 0.28 0.055" pos="0.55 0 0.055" material="locker"/>
    </body>

    <!-- The velcro pad on the locker top: only the object collides with it; the adhesion actuator
         acts on its contacts. -->
    <body name="velcro">
      <geom name="velcro_pad" type="box" size="0.18 0.26 0.0025" pos="0.55 0 0.1125" contype="4" conaffinity="8"
            material="velcro" friction="1.0 0.005 0.0001" margin="0.002" gap="0.002"/>
    </body>

    <!-- The arm: Franka-Panda kinematic chain (link lengths 0.333 / 0.316 / 0.0825 / 0.384 / 0.088 /
         0.107 m and its joint limits), capsules as collision geoms. -->
    <body name="link0" childclass="arm">
      <geom name="base_mount" type="cylinder" size="0.09 0.015" pos="0 0 0.015" material="arm_dark"/>
      <geom name="link0_col" size="0.06" fromto="0 0 0.03 0 0 0.2"/>
      <body name="link1" pos="0 0 0.333">
        <joint name="joint1" range="-2.8973 2.8973"/>
        <geom name="link1_col" size="0.06" fromto="0 0 -0.13 0 0 0"/>
        <body name="link2" quat="1 -1 0 0">
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom name="link2_col" size="0.06" fromto="0 0 -0.04 0 0 0.04"/>
          <geom name="upper_arm_col" size="0.055" fromto="0 0 0 0 -0.25 0"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
            <joint name="joint3" range="-2.8973 2.8973"/>
            <geom name="link3_col" size="0.055" fromto="0 0 -0.08 0.0825 0 0"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0">
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom name="link4_col" size="0.055" fromto="0 0 -0.04 0 0 0.04"/>
              <geom name="forearm_col" size="0.05" fromto="0 0 0 -0.0825 0.3 0"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0">
                <joint name="joint5" range="-2.8973 2.8973"/>
                <geom name="link5_col" size="0.045" fromto="0 0 -0.1 0 0 0"/>
                <body name="link6" quat="1 1 0 0">
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom name="link6_col" size="0.045" fromto="0 0 -0.03 0.088 0 0"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0">
                    <joint name="joint7" range="-2.8973 2.8973"/>
                    <geom name="link7_col" size="0.04" fromto="0 0 -0.03 0 0 0.08" material="arm_dark"/>
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
                      <geom name="hand_col" type="box" size="0.025 0.095 0.028" pos="0 0 0.028"/>
                      <site name="grip_site" pos="0 0 0.1014" size="0.006" rgba="1 0 0 0.6" group="3"/>
                      <!-- The palm face's corners: with the fingertip ends, the points farthest from the
                           gripper centre that can touch the object (the speed limit holds at each). -->
                      <site name="palm_corner_1" pos="0.025 0.095 0.056" size="0.003" rgba="1 1 0 0.6" group="4"/>
                      <site name="palm_corner_2" pos="-0.025 0.095 0.056" size="0.003" rgba="1 1 0 0.6" group="4"/>
                      <site name="palm_corner_3" pos="0.025 -0.095 0.056" size="0.003" rgba="1 1 0 0.6" group="4"/>
                      <site name="palm_corner_4" pos="-0.025 -0.095 0.056" size="0.003" rgba="1 1 0 0.6" group="4"/>
                      <body name="left_finger" pos="0 0 0.0584">
                        <joint name="finger_left" class="finger"/>
                        <geom name="left_finger_col" class="finger" size="0.01 0.005 0.027" pos="0 0.009 0.027"/>
                        <geom name="left_pad" class="fingertip_pad" size="0.009 0.002 0.012" pos="0 0.002 0.043"/>
                        <site name="left_tip" pos="0 0 0.043" size="0.004" rgba="0 1 0 0.6" group="3"/>
                        <site name="left_end" pos="0 0.002 0.055" size="0.003" rgba="1 1 0 0.6" group="4"/>
                      </body>
                      <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                        <joint name="finger_right" class="finger"/>
                        <geom name="right_finger_col" class="finger" size="0.01 0.005 0.027" pos="0 0.009 0.027"/>
                        <geom name="right_pad" class="fingertip_pad" size="0.009 0.002 0.012" pos="0 0.002 0.043"/>
                        <site name="right_tip" pos="0 0 0.043" size="0.004" rgba="0 1 0 0.6" group="3"/>
                        <site name="right_end" pos="0 0.002 0.055" size="0.003" rgba="1 1 0 0.6" group="4"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>

    <!-- The target: a cube on an undamped free joint. Cabin air drag is MuJoCo's fluid model: the
         environment writes opt.density and opt.viscosity from its MicrogravityConfig. -->
    <body name="object" pos="0.5 0 0.14">
      <joint name="object_free" type="free"/>
      <geom name="object_geom" type="box" size="0.025 0.025 0.025" mass="0.3" contype="8" conaffinity="7"
            material="object" friction="1.0 0.01 0.0001" condim="4"/>
      <site name="object_site" size="0.005" rgba="1 1 0 0.6" group="3"/>
    </body>
  </worldbody>

  <actuator>
    <position name="act_joint1" class="arm" joint="joint1" ctrlrange="-2.8973 2.8973"/>
    <position name="act_joint2" class="arm" joint="joint2" ctrlrange="-1.7628 1.7628"/>
    <position name="act_joint3" class="arm" joint="joint3" ctrlrange="-2.8973 2.8973"/>
    <position name="act_joint4" class="arm" joint="joint4" ctrlrange="-3.0718 -0.0698"/>
    <position name="act_joint5" class="wrist" joint="joint5" ctrlrange="-2.8973 2.8973"/>
    <position name="act_joint6" class="wrist" joint="joint6" ctrlrange="-0.0175 3.7525"/>
    <position name="act_joint7" class="wrist" joint="joint7" ctrlrange="-2.8973 2.8973"/>
    <position name="act_finger_left" class="finger" joint="finger_left"/>
    <position name="act_finger_right" class="finger" joint="finger_right"/>
    <!-- The velcro: its gain (the pull-off force, N) is set per episode to 15 m/s^2 x the object's
         mass by the environment (MicrogravityConfig.velcro_hold_acceleration); 6 N is the middle kind's. -->
    <adhesion name="velcro_adhesion" body="velcro" ctrlrange="0 1" gain="6"/>
  </actuator>

  <sensor>
    <contact name="left_pad_contact" geom1="left_pad" body2="object" data="found force" reduce="netforce" num="1"/>
    <contact name="right_pad_contact" geom1="right_pad" body2="object" data="found force" reduce="netforce" num="1"/>
    <!-- The net force of each part of the gripper on the object (a finger: its pad and its side). -->
    <contact name="left_finger_contact" body1="left_finger" body2="object" data="found force" reduce="netforce" num="1"/>
    <contact name="right_finger_contact" body1="right_finger" body2="object" data="found force" reduce="netforce" num="1"/>
    <contact name="hand_contact" body1="hand" body2="object" data="found force" reduce="netforce" num="1"/>
    <contact name="arm_cabin_contact" subtree1="link1" body2="cabin" data="found" reduce="mindist" num="1"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 -0.3 0 -2.4 0 2.1 0.785 0.04 0.04 0.5 0 0.14 1 0 0 0"
         ctrl="0 -0.3 0 -2.4 0 2.1 0.785 0.04 0.04 1"/>
  </keyframe>
</mujoco>
