<?xml version="1.0"?>
<!-- UR5e written from Universal Robots' published DH parameters (d1 0.1625, a2 -0.425, a3 -0.3922, d4 0.1333,
     d5 0.0997, d6 0.0996 m; alpha 90, 0, 0, 90, -90, 0 deg), masses, joint ranges, speeds (180 deg/s) and torques.
     Each link frame sits where its joint turns: joint i's origin is DH row i-1's fixed part Tz(d) Tx(a) Rx(alpha),
     its axis z, so base_link is DH frame 0 and tool0 is DH frame 6 (the flange; z out of it).
     Collision cylinders are round estimates of the links' housings, each along its link's DH segment (so
     pdmission's capsule around that segment has the cylinder's radius);
     inertias are solid-cylinder estimates. This is not Universal Robots' own ur_description. -->
<robot name="ur5e">
  <link name="base_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="4.0"/><inertia ixx="0.00895833" ixy="0" ixz="0" iyy="0.00895833" iyz="0" izz="0.01125"/></inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.1"/></geometry></collision>
  </link>
  <link name="shoulder_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="3.761"/><inertia ixx="0.0133124" ixy="0" ixz="0" iyy="0.0133124" iyz="0" izz="0.0105778"/></inertial>
    <collision><origin xyz="0 0 0.08125" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.1625"/></geometry></collision>
  </link>
  <link name="upper_arm_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="8.058"/><inertia ixx="0.129801" ixy="0" ixz="0" iyy="0.129801" iyz="0" izz="0.0170225"/></inertial>
    <collision><origin xyz="-0.2125 0 0" rpy="0 1.570796326795 3.14159265359"/><geometry><cylinder radius="0.065" length="0.425"/></geometry></collision>
  </link>
  <link name="forearm_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="2.846"/><inertia ixx="0.0385963" ixy="0" ixz="0" iyy="0.0385963" iyz="0" izz="0.00430457"/></inertial>
    <collision><origin xyz="-0.1961 0 0" rpy="0 1.570796326795 3.14159265359"/><geometry><cylinder radius="0.055" length="0.3922"/></geometry></collision>
  </link>
  <link name="wrist_1_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.37"/><inertia ixx="0.00233756" ixy="0" ixz="0" iyy="0.00233756" iyz="0" izz="0.00138713"/></inertial>
    <collision><origin xyz="0 0 0.06665" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.1333"/></geometry></collision>
  </link>
  <link name="wrist_2_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.3"/><inertia ixx="0.00174146" ixy="0" ixz="0" iyy="0.00174146" iyz="0" izz="0.00131625"/></inertial>
    <collision><origin xyz="0 0 0.04985" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.0997"/></geometry></collision>
  </link>
  <link name="wrist_3_link">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.365"/><inertia ixx="0.000222042" ixy="0" ixz="0" iyy="0.000222042" iyz="0" izz="0.000292"/></inertial>
    <collision><origin xyz="0 0 0.0498" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.0996"/></geometry></collision>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/><child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/><child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/><child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/><child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/><child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/><child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="tool0"/>
  <joint name="wrist_3-tool0" type="fixed">
    <parent link="wrist_3_link"/><child link="tool0"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/>
  </joint>
</robot>
