<?xml version="1.0"?>
<!-- The Q.bo Lite Evo in primitive shapes, from docs/reference/qbo-facts.md.

     Frames: base_link sits on the wheel axle, midway between the wheels, x forward,
     z up.  Figures and their sources:
       wheel radius 0.102 m, track 0.2736 m      firmware ArduBot QBO(0.102, 0.2736, 1440)
       caster sphere r 0.03 m, 0.11 m ahead      community URDF
       body cylinder r 0.13 m, 0.32 m tall       community URDF (bottom 0.04 m above the floor)
       overall height about 0.46 m, 8 kg         estimates: base 6.4 kg, wheels 0.5 kg each,
                                                 head 0.5 kg, caster 0.1 kg
       (sensor frames weigh 5 g each: a link without <inertial> would weigh 1 kg)
       head pan +-66 deg, tilt -37.8..+20 deg    Dynamixel head config (tilt > 0 looks up)
       eyes 0.06-0.10 m above the pan axis       estimate; the community model puts the pan
                                                 axis at 0.25 m, which does not fit a 0.32 m
                                                 body on 0.04 m clearance, so the head sits on
                                                 top of the body here (pan axis 0.36 m)
       stereo baseline 0.08 m: left eye +0.04 m  qbo_camera calibration
       SRF10 sonars front left/right             front_left_srf10, front_right_srf10
     World heights: body 0.04-0.36 m, pan axis 0.36 m, left eye 0.415 m, head top 0.465 m.
-->
<robot name="qbo">
  <material name="body_white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="wheel_black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="head_white"><color rgba="0.96 0.96 0.96 1"/></material>
  <material name="eye_black"><color rgba="0.05 0.05 0.05 1"/></material>

  <link name="base_link">
    <!-- The mass centre sits low, at the axle's height plus 4 cm (estimate): the
         batteries and the two motors are in the bottom of the base. At the shell's
         middle (0.098 m) the robot tipped over whenever it scraped a box. -->
    <inertial>
      <origin xyz="0.03 0 0.04"/>
      <mass value="6.4"/>
      <!-- solid cylinder r 0.13, h 0.32: Ixx = m(3r^2 + h^2)/12, Izz = m r^2 / 2 -->
      <inertia ixx="0.0817" iyy="0.0817" izz="0.0541" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.03 0 0.098"/>
      <geometry><cylinder radius="0.13" length="0.32"/></geometry>
      <material name="body_white"/>
    </visual>
    <collision>
      <origin xyz="0.03 0 0.098"/>
      <geometry><cylinder radius="0.13" length="0.32"/></geometry>
    </collision>
    <!-- The wheels' true outline (2 x 0.102 m long, 0.2736 + 0.025 m across), clear of
         the floor: what obstacles touch, since the wheels' contact spheres (below)
         collide with the floor only (sim/qbo.py sets their collision filter). -->
    <collision>
      <origin xyz="0 0 -0.01"/>
      <geometry><box size="0.204 0.2986 0.09"/></geometry>
    </collision>
  </link>

  <link name="left_wheel">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.0013" iyy="0.0026" izz="0.0013" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.102" length="0.025"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <!-- A sphere, not a cylinder, for contact: Bullet's cylinder-floor contact point
         jumps along the rim and scrubs; a sphere rolls with one steady contact. -->
    <collision>
      <geometry><sphere radius="0.102"/></geometry>
    </collision>
  </link>
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.1368 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <link name="right_wheel">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.0013" iyy="0.0026" izz="0.0013" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.102" length="0.025"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <!-- A sphere, not a cylinder, for contact: Bullet's cylinder-floor contact point
         jumps along the rim and scrubs; a sphere rolls with one steady contact. -->
    <collision>
      <geometry><sphere radius="0.102"/></geometry>
    </collision>
  </link>
  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.1368 0"/>
    <axis xyz="0 1 0"/>
  </joint>

  <!-- The caster, as a frictionless sphere: it rolls any way, it does not steer. -->
  <link name="caster">
    <contact><lateral_friction value="0.0"/><rolling_friction value="0.0"/></contact>
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.000036" iyy="0.000036" izz="0.000036" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="wheel_black"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="caster_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster"/>
    <origin xyz="0.11 0 -0.072"/>
  </joint>

  <link name="head_pan_link">
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.00005" iyy="0.00005" izz="0.00005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.015"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
      <material name="wheel_black"/>
    </visual>
  </link>
  <joint name="head_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="head_pan_link"/>
    <origin xyz="0.03 0 0.258"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.1519" upper="1.1519" effort="2.0" velocity="3.1416"/>
  </joint>

  <link name="head_tilt_link">
    <inertial>
      <mass value="0.4"/>
      <inertia ixx="0.0009" iyy="0.0009" izz="0.0009" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.075"/></geometry>
      <material name="head_white"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.075"/></geometry>
    </collision>
  </link>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0 0 0.03"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.6597" upper="0.3491" effort="2.0" velocity="3.1416"/>
  </joint>

  <!-- Camera frames: x along the optical axis. -->
  <link name="left_eye">
    <inertial><mass value="0.005"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual>
      <origin rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.012" length="0.01"/></geometry>
      <material name="eye_black"/>
    </visual>
  </link>
  <joint name="left_eye_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="left_eye"/>
    <origin xyz="0.07 0.04 0.025"/>
  </joint>
  <link name="right_eye">
    <inertial><mass value="0.005"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual>
      <origin rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.012" length="0.01"/></geometry>
      <material name="eye_black"/>
    </visual>
  </link>
  <joint name="right_eye_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="right_eye"/>
    <origin xyz="0.07 -0.04 0.025"/>
  </joint>

  <!-- SRF10 sonars on the front of the body, 0.15 m above the floor, facing +-15 deg. -->
  <link name="front_left_srf10"><inertial><mass value="0.005"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="front_left_srf10_joint" type="fixed">
    <parent link="base_link"/>
    <child link="front_left_srf10"/>
    <origin xyz="0.1556 0.0336 0.048" rpy="0 0 0.2618"/>
  </joint>
  <link name="front_right_srf10"><inertial><mass value="0.005"/><inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="front_right_srf10_joint" type="fixed">
    <parent link="base_link"/>
    <child link="front_right_srf10"/>
    <origin xyz="0.1556 -0.0336 0.048" rpy="0 0 -0.2618"/>
  </joint>
</robot>
