<?xml version="1.0"?>
<!-- Pan-tilt robotic laser pointer (RLP), docs/design.md section 4 and the paper's Table 1.
     rlp_base: REP 103, origin on the pan axis at the mounting surface.
     pan_joint about z; tilt_joint about a horizontal axis at h = 0.119 m (the paper's d1),
     positive = beam up (axis -y); the beam leaves laser_link's origin along its +x.
     Masses and inertias: small hobby servos and a 12 mm laser module (solid-box inertias). -->
<robot name="rlp">
  <link name="rlp_base">
    <inertial>
      <!-- at the link origin: pybullet places a base by its inertial frame -->
      <origin xyz="0 0 0"/>
      <mass value="0.40"/>
      <inertia ixx="3.33e-4" ixy="0" ixz="0" iyy="3.33e-4" iyz="0" izz="4.27e-4"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03"/>
      <geometry><box size="0.08 0.08 0.06"/></geometry>
      <material name="dark"><color rgba="0.15 0.15 0.17 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.03"/>
      <geometry><box size="0.08 0.08 0.06"/></geometry>
    </collision>
  </link>

  <joint name="pan_joint" type="revolute">
    <parent link="rlp_base"/>
    <child link="pan_link"/>
    <origin xyz="0 0 0.06"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966" effort="1.5" velocity="5.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="pan_link">
    <inertial>
      <origin xyz="0 0 0.03"/>
      <mass value="0.12"/>
      <inertia ixx="5.2e-5" ixy="0" ixz="0" iyy="5.2e-5" iyz="0" izz="3.6e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03"/>
      <geometry><box size="0.06 0.04 0.06"/></geometry>
      <material name="grey"><color rgba="0.5 0.5 0.55 1"/></material>
    </visual>
  </link>

  <joint name="tilt_joint" type="revolute">
    <parent link="pan_link"/>
    <child link="tilt_link"/>
    <origin xyz="0 0 0.059"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.0471975511965976" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>

  <link name="tilt_link">
    <inertial>
      <origin xyz="0.01 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.0e-6" ixy="0" ixz="0" iyy="1.1e-5" iyz="0" izz="1.1e-5"/>
    </inertial>
    <visual>
      <origin xyz="0.01 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.006" length="0.05"/></geometry>
      <material name="brass"><color rgba="0.7 0.6 0.3 1"/></material>
    </visual>
  </link>

  <!-- The beam frame: origin at the tilt axis, +x along the beam. -->
  <joint name="laser_joint" type="fixed">
    <parent link="tilt_link"/>
    <child link="laser_link"/>
    <origin xyz="0 0 0"/>
  </joint>
  <link name="laser_link">
    <inertial>
      <mass value="0.001"/>
      <inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/>
    </inertial>
  </link>
</robot>
