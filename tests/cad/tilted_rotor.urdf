<?xml version="1.0"?>
<robot name="test_quad">
  <link name="base_link"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.8"/><inertia ixx="0.0019466666666666669" ixy="0.0" ixz="0.0" iyy="0.002906666666666667" iyz="0.0" izz="0.004373333333333334"/></inertial><visual><geometry><mesh filename="meshes/body.stl"/></geometry></visual></link>
  <link name="battery"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.3"/><inertia ixx="8.5e-05" ixy="0.0" ixz="0.0" iyy="0.0002725" iyz="0.0" izz="0.00031250000000000006"/></inertial><visual><geometry><mesh filename="meshes/battery.stl"/></geometry></visual></link>
  <link name="arm1"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="2.0833333333333334e-06" ixy="0.0" ixz="0.0" iyy="0.0013070833333333335" iyz="0.0" izz="0.0013083333333333334"/></inertial></link>
  <link name="arm2"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.05"/><inertia ixx="2.0833333333333334e-06" ixy="0.0" ixz="0.0" iyy="0.0013070833333333335" iyz="0.0" izz="0.0013083333333333334"/></inertial></link>
  <link name="rotor1"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.02"/><inertia ixx="6.0666666666666666e-05" ixy="0.0" ixz="0.0" iyy="6.0666666666666666e-05" iyz="0.0" izz="0.00012100000000000001"/></inertial><visual><geometry><mesh filename="meshes/rotor.stl"/></geometry></visual></link>
  <link name="rotor2"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.02"/><inertia ixx="6.0666666666666666e-05" ixy="0.0" ixz="0.0" iyy="6.0666666666666666e-05" iyz="0.0" izz="0.00012100000000000001"/></inertial><visual><geometry><mesh filename="meshes/rotor.stl"/></geometry></visual></link>
  <link name="rotor3"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.02"/><inertia ixx="6.0666666666666666e-05" ixy="0.0" ixz="0.0" iyy="6.0666666666666666e-05" iyz="0.0" izz="0.00012100000000000001"/></inertial><visual><geometry><mesh filename="meshes/rotor.stl"/></geometry></visual></link>
  <link name="rotor4"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.02"/><inertia ixx="6.0666666666666666e-05" ixy="0.0" ixz="0.0" iyy="6.0666666666666666e-05" iyz="0.0" izz="0.00012100000000000001"/></inertial><visual><geometry><mesh filename="meshes/rotor.stl"/></geometry></visual></link>
  <joint name="battery_mount" type="fixed"><parent link="base_link"/><child link="battery"/><origin xyz="0.03 -0.01 -0.045" rpy="0 0 0"/></joint>
  <joint name="arm1_mount" type="fixed"><parent link="base_link"/><child link="arm1"/><origin xyz="0 0 0" rpy="0 0 0.7853981633974483"/></joint>
  <joint name="arm2_mount" type="fixed"><parent link="base_link"/><child link="arm2"/><origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/></joint>
  <joint name="rotor1_spin" type="continuous"><parent link="base_link"/><child link="rotor1"/><origin xyz="-0.2 -0.2 0.04" rpy="0.2 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="rotor2_spin" type="continuous"><parent link="base_link"/><child link="rotor2"/><origin xyz="0.2 0.2 0.04" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="rotor3_spin" type="continuous"><parent link="base_link"/><child link="rotor3"/><origin xyz="-0.2 0.2 0.04" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="rotor4_spin" type="continuous"><parent link="base_link"/><child link="rotor4"/><origin xyz="0.2 -0.2 0.04" rpy="0 0 0"/><axis xyz="0 0 1"/></joint>
</robot>
