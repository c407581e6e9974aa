<?xml version="1.0"?>
<!-- The arm robot.py simulates: two pendulums (2 kg at 0.3 m, 1 kg at 0.25 m) on horizontal
     axes, side by side on one base; viscous and Coulomb friction as robot.py has them. -->
<robot name="pendulums">
  <link name="base"/>
  <link name="rod1">
    <inertial><origin xyz="0.3 0 0"/><mass value="2.0"/>
      <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="rod2">
    <inertial><origin xyz="0.25 0 0"/><mass value="1.0"/>
      <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="rod1"/><origin xyz="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="30" velocity="2"/>
    <dynamics damping="0.5" friction="1.0"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="base"/><child link="rod2"/><origin xyz="0 0.5 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="15" velocity="2"/>
    <dynamics damping="0.3" friction="0.5"/>
  </joint>
</robot>
