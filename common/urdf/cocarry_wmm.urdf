<?xml version="1.0"?>
<!--
  cocarry wheeled mobile manipulator: Kinova Gen3 7-DOF (spherical wrist, no vision module) on a 4-wheel
  mecanum platform, with an ATI Axia80 F/T sensor and a Robotiq 2F-85 gripper at the wrist.
  THE one robot model of the project: the plant, the kinematics library, the observer, the controller and the
  tools all read this file through urdfdom. No numbers of it are repeated in code.

  Sources: ../shared/robot-facts.md (Kinova ros_kortex gen3_macro.xacro [K1/K2] for joint origins, axes,
  inertials and velocity limits; [MEC] for the mecanum kinematics).

  Frames and conventions
  - Task (world) frame: the paper's world frame. Its origin is the arm base (base_link) at the initial platform
    pose, x forward, y left, z up. At q0 = [0,0,0,0, 0,44,0,101,0,-55,0] deg the flange (end_effector_link) is at
    (0.640, -0.025, 0.330) m, 2 mm from the paper's x0 = (0.640, -0.025, 0.332) (rounding of the quoted angles).
  - platform_link: the platform frame, coincident with base_link (arm mounted at the platform origin, no offset).
    Its pose in the task frame is (x, y, yaw); z is fixed (planar motion). The ground is 0.35 m below it.
  - Wheels, in the order the 11-vector uses: FL, FR, RL, RR (front = +x, left = +y). Each wheel joint axis is
    +y of the platform, so a positive wheel rate rolls the platform forward (+x).
    Rollers at 45 deg in the "X" pattern seen from above (FL and RR rollers along x+y on the ground contact line,
    FR and RL along x-y). Inverse kinematics: w = (1/r)[[1,-1,-(a+b)],[1,1,(a+b)],[1,1,-(a+b)],[1,-1,(a+b)]] [vx,vy,wz].
    Wheel radius r = the wheel collision cylinder radius; a, b = |x|, |y| of the wheel joint origins.
    r = 0.0762 m and a = b = 0.25 m are assumed typical values (not sourced).
  - Joint effort limits: the paper's experiment values 40 N m (joints 1-4) and 16 N m (joints 5-7).
    The Gen3's rated values (URDF [K1]) are 39 N m and 9 N m; they are kept in the comment of each joint.
  - Tool: flange -> ft_sensor_link (Axia80, 0.283 kg, 25.4 mm thick, public datasheet figures)
    -> gripper_base_link (Robotiq 2F-85, 0.925 kg with fingers, COM 0.06 m, public figure ~0.9 kg)
    -> tool_frame (grasp point, 0.120 m beyond the gripper base [K5]): where objects are held.
-->
<robot name="cocarry_wmm">
  <link name="platform_link">
    <inertial>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <mass value="60.0"/>
      <inertia ixx="2.0" ixy="0" ixz="0" iyy="2.5" iyz="0" izz="3.5"/>
    </inertial>
    <collision>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><box size="0.7 0.6 0.25"/></geometry>
    </collision>
  </link>
  <link name="wheel_fl_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0022" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0022"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0762" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wheel_fl_joint" type="continuous">
    <parent link="platform_link"/>
    <child link="wheel_fl_link"/>
    <origin xyz="0.25 0.25 -0.2738" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="20"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="wheel_fr_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0022" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0022"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0762" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wheel_fr_joint" type="continuous">
    <parent link="platform_link"/>
    <child link="wheel_fr_link"/>
    <origin xyz="0.25 -0.25 -0.2738" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="20"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="wheel_rl_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0022" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0022"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0762" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wheel_rl_joint" type="continuous">
    <parent link="platform_link"/>
    <child link="wheel_rl_link"/>
    <origin xyz="-0.25 0.25 -0.2738" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="20"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="wheel_rr_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.0022" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0022"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0762" length="0.05"/></geometry>
    </collision>
  </link>
  <joint name="wheel_rr_joint" type="continuous">
    <parent link="platform_link"/>
    <child link="wheel_rr_link"/>
    <origin xyz="-0.25 -0.25 -0.2738" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" velocity="20"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="arm_mount" type="fixed">
    <parent link="platform_link"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="-0.000648 -0.000166 0.084487" rpy="0 0 0"/>
      <mass value="1.697"/>
      <inertia ixx="0.004622" ixy="9e-06" ixz="6e-05" iyy="0.004495" iyz="9e-06" izz="0.002079"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 0.075" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.045" length="0.15"/></geometry>
    </collision>
  </link>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="-2.3e-05 -0.010364 -0.07336" rpy="0 0 0"/>
      <mass value="1.3773"/>
      <inertia ixx="0.00457" ixy="1e-06" ixz="2e-06" iyy="0.004831" iyz="0.000448" izz="0.001409"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.07" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.045" length="0.12"/></geometry>
    </collision>
  </link>
  <link name="half_arm_1_link">
    <inertial>
      <origin xyz="-4.4e-05 -0.09958 -0.013278" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.011088" ixy="5e-06" ixz="0" iyy="0.001072" iyz="-0.000691" izz="0.011255"/>
    </inertial>
    <collision>
      <origin xyz="0.0 -0.1 0.0" rpy="1.5708 0.0 0.0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="half_arm_2_link">
    <inertial>
      <origin xyz="-4.4e-05 -0.006641 -0.117892" rpy="0 0 0"/>
      <mass value="1.1636"/>
      <inertia ixx="0.010932" ixy="0" ixz="-7e-06" iyy="0.011127" iyz="0.000606" izz="0.001043"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.1" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.045" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-1.8e-05 -0.075478 -0.015006" rpy="0 0 0"/>
      <mass value="0.9302"/>
      <inertia ixx="0.008147" ixy="-1e-06" ixz="0" iyy="0.000631" iyz="-0.0005" izz="0.008316"/>
    </inertial>
    <collision>
      <origin xyz="0.0 -0.1 0.0" rpy="1.5708 0.0 0.0"/>
      <geometry><cylinder radius="0.04" length="0.2"/></geometry>
    </collision>
  </link>
  <link name="spherical_wrist_1_link">
    <inertial>
      <origin xyz="1e-06 -0.009432 -0.063883" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.001596" ixy="0" ixz="0" iyy="0.001607" iyz="0.000256" izz="0.000399"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.05" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.035" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="spherical_wrist_2_link">
    <inertial>
      <origin xyz="1e-06 -0.045483 -0.00965" rpy="0 0 0"/>
      <mass value="0.6781"/>
      <inertia ixx="0.001641" ixy="0" ixz="0" iyy="0.00041" iyz="-0.000278" izz="0.001641"/>
    </inertial>
    <collision>
      <origin xyz="0.0 -0.05 0.0" rpy="1.5708 0.0 0.0"/>
      <geometry><cylinder radius="0.035" length="0.1"/></geometry>
    </collision>
  </link>
  <link name="bracelet_link">
    <inertial>
      <origin xyz="-9.3e-05 0.000132 -0.022905" rpy="0 0 0"/>
      <mass value="0.364"/>
      <inertia ixx="0.000214" ixy="0" ixz="1e-06" iyy="0.000223" iyz="-2e-06" izz="0.00024"/>
    </inertial>
    <collision>
      <origin xyz="0.0 0.0 -0.03" rpy="0.0 0.0 0.0"/>
      <geometry><cylinder radius="0.035" length="0.06"/></geometry>
    </collision>
  </link>
  <!-- rated effort (Gen3 URDF [K1]): 39 N m; paper's experiment limit used here: 40 N m -->
  <joint name="joint_1" type="continuous">
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <origin xyz="0.0 0.0 0.15643" rpy="3.1416 2.7629e-18 -4.9305e-36"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" velocity="1.3963"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- rated effort (Gen3 URDF [K1]): 39 N m; paper's experiment limit used here: 40 N m -->
  <joint name="joint_2" type="revolute">
    <parent link="shoulder_link"/>
    <child link="half_arm_1_link"/>
    <origin xyz="0.0 0.005375 -0.12838" rpy="1.5708 2.1343e-17 -1.1102e-16"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.24" upper="2.24" effort="40" velocity="1.3963"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- rated effort (Gen3 URDF [K1]): 39 N m; paper's experiment limit used here: 40 N m -->
  <joint name="joint_3" type="continuous">
    <parent link="half_arm_1_link"/>
    <child link="half_arm_2_link"/>
    <origin xyz="0.0 -0.21038 -0.006375" rpy="-1.5708 1.2326e-32 -2.9122e-16"/>
    <axis xyz="0 0 1"/>
    <limit effort="40" velocity="1.3963"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- rated effort (Gen3 URDF [K1]): 39 N m; paper's experiment limit used here: 40 N m -->
  <joint name="joint_4" type="revolute">
    <parent link="half_arm_2_link"/>
    <child link="forearm_link"/>
    <origin xyz="0.0 0.006375 -0.21038" rpy="1.5708 -6.6954e-17 -1.6653e-16"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.57" upper="2.57" effort="40" velocity="1.3963"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- rated effort (Gen3 URDF [K1]): 9 N m; paper's experiment limit used here: 16 N m -->
  <joint name="joint_5" type="continuous">
    <parent link="forearm_link"/>
    <child link="spherical_wrist_1_link"/>
    <origin xyz="0.0 -0.20843 -0.006375" rpy="-1.5708 2.2204e-16 -6.373e-17"/>
    <axis xyz="0 0 1"/>
    <limit effort="16" velocity="1.2218"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- rated effort (Gen3 URDF [K1]): 9 N m; paper's experiment limit used here: 16 N m -->
  <joint name="joint_6" type="revolute">
    <parent link="spherical_wrist_1_link"/>
    <child link="spherical_wrist_2_link"/>
    <origin xyz="0.0 0.00017505 -0.10593" rpy="1.5708 9.2076e-28 -8.2157e-15"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.09" upper="2.09" effort="16" velocity="1.2218"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <!-- rated effort (Gen3 URDF [K1]): 9 N m; paper's experiment limit used here: 16 N m -->
  <joint name="joint_7" type="continuous">
    <parent link="spherical_wrist_2_link"/>
    <child link="bracelet_link"/>
    <origin xyz="0.0 -0.10593 -0.00017505" rpy="-1.5708 -5.5511e-17 9.6396e-17"/>
    <axis xyz="0 0 1"/>
    <limit effort="16" velocity="1.2218"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <link name="end_effector_link"/>
  <joint name="end_effector" type="fixed">
    <parent link="bracelet_link"/>
    <child link="end_effector_link"/>
    <origin xyz="0 0 -0.061525" rpy="3.141592653589793 1.0994e-32 0"/>
  </joint>
  <link name="ft_sensor_link">
    <inertial>
      <origin xyz="0 0 0.0127" rpy="0 0 0"/>
      <mass value="0.283"/>
      <inertia ixx="0.000134" ixy="0" ixz="0" iyy="0.000134" iyz="0" izz="0.000238"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.0127" rpy="0 0 0"/>
      <geometry><cylinder radius="0.041" length="0.0254"/></geometry>
    </collision>
  </link>
  <joint name="ft_sensor_mount" type="fixed">
    <parent link="end_effector_link"/>
    <child link="ft_sensor_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="gripper_base_link">
    <inertial>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <mass value="0.925"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0006"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.06" rpy="0 0 0"/>
      <geometry><box size="0.08 0.06 0.12"/></geometry>
    </collision>
  </link>
  <joint name="gripper_mount" type="fixed">
    <parent link="ft_sensor_link"/>
    <child link="gripper_base_link"/>
    <origin xyz="0 0 0.0254" rpy="0 0 1.57"/>
  </joint>
  <link name="tool_frame"/>
  <joint name="tool_frame_joint" type="fixed">
    <parent link="gripper_base_link"/>
    <child link="tool_frame"/>
    <origin xyz="0 0 0.120" rpy="0 0 0"/>
  </joint>
</robot>
