<?xml version="1.0"?>
<!-- KUKA LBR iiwa 14 R820, 7 revolute joints, written for pdmission from published data:
     - kinematics: KUKA's published dimensions (base to shoulder 360 mm, shoulder to elbow 420 mm, elbow to wrist
       400 mm, wrist to flange 126 mm), with the joint frames of iiwa_stack's iiwa14.xacro (below);
     - joint ranges (170, 120, 170, 120, 170, 120, 175 deg), speeds (85, 85, 100, 75, 130, 135, 135 deg/s) and
       torques (320, 320, 176, 176, 110, 40, 40 N m): KUKA's LBR iiwa 14 R820 specification;
     - inertials (masses, centres of mass, inertias): iiwa_stack's iiwa14.xacro (IFL-CAMP/iiwa_stack,
       iiwa_description; BSD 2-Clause licence, notice below); they are that description's estimates, and its
       moving links weigh 17.5 kg of the arm's published 29.9 kg;
     - collision geometry: primitives written here (the repository ships no meshes): a cylinder along each link's
       DH segment, a sphere at each joint where the segment has no length; radii are estimates.
     Not KUKA's own description. base_link: iiwa_link_0 (joint 1's axis is its z); tip: iiwa_link_ee (the flange).

     iiwa_stack's notice, for the inertials and joint frames taken from it:
     Copyright (c) 2016-2017, Salvatore Virga - salvo.virga@tum.de, Marco Esposito - marco.esposito@tum.de
     Technische Universitaet Muenchen, Chair for Computer Aided Medical Procedures and Augmented Reality
     All rights reserved.
     Copyright (c) 2015, Robert Krug & Todor Stoyanov, AASS Research Center, Orebro University, Sweden
     All rights reserved.
     Redistribution and use in source and binary forms, with or without modification, are permitted provided that
     the following conditions are met:
     1. Redistributions of source code must retain the above copyright notice, this list of conditions and the
        following disclaimer.
     2. Redistributions in binary form must reproduce the above copyright notice, this list of conditions and the
        following disclaimer in the documentation and/or other materials provided with the distribution.
     THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS" AND ANY EXPRESS OR IMPLIED
     WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR
     PURPOSE ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE LIABLE FOR ANY DIRECT,
     INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
     SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS INTERRUPTION) HOWEVER CAUSED AND ON ANY
     THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING
     IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE. -->
<robot name="iiwa14">
  <link name="iiwa_link_0">
    <inertial><origin xyz="-0.1 0 0.07" rpy="0 0 0"/><mass value="5"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.03"/></inertial>
    <collision><origin xyz="0 0 0.07875" rpy="0 0 0"/><geometry><cylinder radius="0.11" length="0.1575"/></geometry></collision>
  </link>
  <link name="iiwa_link_1">
    <inertial><origin xyz="0 -0.03 0.12" rpy="0 0 0"/><mass value="4"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.09" iyz="0" izz="0.02"/></inertial>
    <collision><origin xyz="0 0 0.0225" rpy="0 0 0"/><geometry><cylinder radius="0.09" length="0.36"/></geometry></collision>
  </link>
  <link name="iiwa_link_2">
    <inertial><origin xyz="0.0003 0.059 0.042" rpy="0 0 0"/><mass value="4"/><inertia ixx="0.05" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.044"/></inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.09"/></geometry></collision>
  </link>
  <link name="iiwa_link_3">
    <inertial><origin xyz="0 0.03 0.13" rpy="0 0 0"/><mass value="3"/><inertia ixx="0.08" ixy="0" ixz="0" iyy="0.075" iyz="0" izz="0.01"/></inertial>
    <collision><origin xyz="0 0 0.0055" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.42"/></geometry></collision>
  </link>
  <link name="iiwa_link_4">
    <inertial><origin xyz="0 0.067 0.034" rpy="0 0 0"/><mass value="2.7"/><inertia ixx="0.03" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.029"/></inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.08"/></geometry></collision>
  </link>
  <link name="iiwa_link_5">
    <inertial><origin xyz="0.0001 0.021 0.076" rpy="0 0 0"/><mass value="1.7"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.018" iyz="0" izz="0.005"/></inertial>
    <collision><origin xyz="0 0 0.0155" rpy="0 0 0"/><geometry><cylinder radius="0.07" length="0.4"/></geometry></collision>
  </link>
  <link name="iiwa_link_6">
    <inertial><origin xyz="0 0.0006 0.0004" rpy="0 0 0"/><mass value="1.8"/><inertia ixx="0.005" ixy="0" ixz="0" iyy="0.0036" iyz="0" izz="0.0047"/></inertial>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <link name="iiwa_link_7">
    <inertial><origin xyz="0 0 0.02" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 -0.018" rpy="0 0 0"/><geometry><cylinder radius="0.045" length="0.126"/></geometry></collision>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/><child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/><child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="1.5707963267948966 0 3.141592653589793"/><axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/><child link="iiwa_link_3"/>
    <origin xyz="0 0.2045 0" rpy="1.5707963267948966 0 3.141592653589793"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.7453292519943295"/>
  </joint>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/><child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.3089969389957472"/>
  </joint>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/><child link="iiwa_link_5"/>
    <origin xyz="0 0.1845 0" rpy="-1.5707963267948966 3.141592653589793 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="110" velocity="2.2689280275926285"/>
  </joint>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/><child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="40" velocity="2.356194490192345"/>
  </joint>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/><child link="iiwa_link_7"/>
    <origin xyz="0 0.081 0" rpy="-1.5707963267948966 3.141592653589793 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="40" velocity="2.356194490192345"/>
  </joint>
  <link name="iiwa_link_ee"/>
  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/><child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
</robot>
