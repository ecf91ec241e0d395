<?xml version="1.0"?>
<!-- default actor: typical adult proportions (wasou_ik.actor.template) -->
<robot name="actor25">
  <!-- wasou-ik actor on rig paper25: conventions in skeleton_urdf/README.md -->
  <link name="hip"/>
  <link name="right_pelvis"/>
  <link name="right_knee"/>
  <link name="right_ankle"/>
  <link name="right_toe_base"/>
  <link name="right_toe_end"/>
  <link name="left_pelvis"/>
  <link name="left_knee"/>
  <link name="left_ankle"/>
  <link name="left_toe_base"/>
  <link name="left_toe_end"/>
  <link name="lower_spine"/>
  <link name="middle_spine"/>
  <link name="upper_spine"/>
  <link name="right_clavicle"/>
  <link name="right_shoulder"/>
  <link name="right_elbow"/>
  <link name="right_wrist"/>
  <link name="left_clavicle"/>
  <link name="left_shoulder"/>
  <link name="left_elbow"/>
  <link name="left_wrist"/>
  <link name="neck"/>
  <link name="head"/>
  <link name="head_top"/>
  <!-- bone hip -> right_pelvis: 110.000 mm -->
  <link name="right_pelvis_rx_link"/>
  <link name="right_pelvis_ry_link"/>
  <joint name="right_pelvis_rx" type="revolute">
    <parent link="hip"/><child link="right_pelvis_rx_link"/>
    <origin xyz="0 -0.066 -0.088" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_pelvis_ry" type="revolute">
    <parent link="right_pelvis_rx_link"/><child link="right_pelvis_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_pelvis_rz" type="revolute">
    <parent link="right_pelvis_ry_link"/><child link="right_pelvis"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone right_pelvis -> right_knee: 430.000 mm -->
  <link name="right_knee_rx_link"/>
  <link name="right_knee_ry_link"/>
  <joint name="right_knee_rx" type="revolute">
    <parent link="right_pelvis"/><child link="right_knee_rx_link"/>
    <origin xyz="0 0 -0.43" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="100" velocity="20"/>
  </joint>
  <joint name="right_knee_ry" type="revolute">
    <parent link="right_knee_rx_link"/><child link="right_knee_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.17453292519943295" upper="2.792526803190927" effort="100" velocity="20"/>
  </joint>
  <joint name="right_knee_rz" type="revolute">
    <parent link="right_knee_ry_link"/><child link="right_knee"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="100" velocity="20"/>
  </joint>
  <!-- bone right_knee -> right_ankle: 420.000 mm -->
  <link name="right_ankle_rx_link"/>
  <link name="right_ankle_ry_link"/>
  <joint name="right_ankle_rx" type="revolute">
    <parent link="right_knee"/><child link="right_ankle_rx_link"/>
    <origin xyz="0 0 -0.42" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_ankle_ry" type="revolute">
    <parent link="right_ankle_rx_link"/><child link="right_ankle_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_ankle_rz" type="revolute">
    <parent link="right_ankle_ry_link"/><child link="right_ankle"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone right_ankle -> right_toe_base: 140.000 mm -->
  <link name="right_toe_base_rx_link"/>
  <link name="right_toe_base_ry_link"/>
  <joint name="right_toe_base_rx" type="revolute">
    <parent link="right_ankle"/><child link="right_toe_base_rx_link"/>
    <origin xyz="0.12521980673998823 0 -0.06260990336999411" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_toe_base_ry" type="revolute">
    <parent link="right_toe_base_rx_link"/><child link="right_toe_base_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_toe_base_rz" type="revolute">
    <parent link="right_toe_base_ry_link"/><child link="right_toe_base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone right_toe_base -> right_toe_end: 60.000 mm -->
  <joint name="right_toe_end_fixed" type="fixed">
    <parent link="right_toe_base"/><child link="right_toe_end"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
  </joint>
  <!-- bone hip -> left_pelvis: 110.000 mm -->
  <link name="left_pelvis_rx_link"/>
  <link name="left_pelvis_ry_link"/>
  <joint name="left_pelvis_rx" type="revolute">
    <parent link="hip"/><child link="left_pelvis_rx_link"/>
    <origin xyz="0 0.066 -0.088" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_pelvis_ry" type="revolute">
    <parent link="left_pelvis_rx_link"/><child link="left_pelvis_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_pelvis_rz" type="revolute">
    <parent link="left_pelvis_ry_link"/><child link="left_pelvis"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone left_pelvis -> left_knee: 430.000 mm -->
  <link name="left_knee_rx_link"/>
  <link name="left_knee_ry_link"/>
  <joint name="left_knee_rx" type="revolute">
    <parent link="left_pelvis"/><child link="left_knee_rx_link"/>
    <origin xyz="0 0 -0.43" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="100" velocity="20"/>
  </joint>
  <joint name="left_knee_ry" type="revolute">
    <parent link="left_knee_rx_link"/><child link="left_knee_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.17453292519943295" upper="2.792526803190927" effort="100" velocity="20"/>
  </joint>
  <joint name="left_knee_rz" type="revolute">
    <parent link="left_knee_ry_link"/><child link="left_knee"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="100" velocity="20"/>
  </joint>
  <!-- bone left_knee -> left_ankle: 420.000 mm -->
  <link name="left_ankle_rx_link"/>
  <link name="left_ankle_ry_link"/>
  <joint name="left_ankle_rx" type="revolute">
    <parent link="left_knee"/><child link="left_ankle_rx_link"/>
    <origin xyz="0 0 -0.42" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_ankle_ry" type="revolute">
    <parent link="left_ankle_rx_link"/><child link="left_ankle_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_ankle_rz" type="revolute">
    <parent link="left_ankle_ry_link"/><child link="left_ankle"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone left_ankle -> left_toe_base: 140.000 mm -->
  <link name="left_toe_base_rx_link"/>
  <link name="left_toe_base_ry_link"/>
  <joint name="left_toe_base_rx" type="revolute">
    <parent link="left_ankle"/><child link="left_toe_base_rx_link"/>
    <origin xyz="0.12521980673998823 0 -0.06260990336999411" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_toe_base_ry" type="revolute">
    <parent link="left_toe_base_rx_link"/><child link="left_toe_base_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_toe_base_rz" type="revolute">
    <parent link="left_toe_base_ry_link"/><child link="left_toe_base"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone left_toe_base -> left_toe_end: 60.000 mm -->
  <joint name="left_toe_end_fixed" type="fixed">
    <parent link="left_toe_base"/><child link="left_toe_end"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
  </joint>
  <!-- bone hip -> lower_spine: 110.000 mm -->
  <link name="lower_spine_rx_link"/>
  <link name="lower_spine_ry_link"/>
  <joint name="lower_spine_rx" type="revolute">
    <parent link="hip"/><child link="lower_spine_rx_link"/>
    <origin xyz="0 0 0.11" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="lower_spine_ry" type="revolute">
    <parent link="lower_spine_rx_link"/><child link="lower_spine_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="lower_spine_rz" type="revolute">
    <parent link="lower_spine_ry_link"/><child link="lower_spine"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone lower_spine -> middle_spine: 120.000 mm -->
  <link name="middle_spine_rx_link"/>
  <link name="middle_spine_ry_link"/>
  <joint name="middle_spine_rx" type="revolute">
    <parent link="lower_spine"/><child link="middle_spine_rx_link"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="middle_spine_ry" type="revolute">
    <parent link="middle_spine_rx_link"/><child link="middle_spine_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="middle_spine_rz" type="revolute">
    <parent link="middle_spine_ry_link"/><child link="middle_spine"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone middle_spine -> upper_spine: 120.000 mm -->
  <link name="upper_spine_rx_link"/>
  <link name="upper_spine_ry_link"/>
  <joint name="upper_spine_rx" type="revolute">
    <parent link="middle_spine"/><child link="upper_spine_rx_link"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="upper_spine_ry" type="revolute">
    <parent link="upper_spine_rx_link"/><child link="upper_spine_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="upper_spine_rz" type="revolute">
    <parent link="upper_spine_ry_link"/><child link="upper_spine"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone upper_spine -> right_clavicle: 130.000 mm -->
  <link name="right_clavicle_rx_link"/>
  <link name="right_clavicle_ry_link"/>
  <joint name="right_clavicle_rx" type="revolute">
    <parent link="upper_spine"/><child link="right_clavicle_rx_link"/>
    <origin xyz="0 -0.05279800058694819 0.11879550132063343" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_clavicle_ry" type="revolute">
    <parent link="right_clavicle_rx_link"/><child link="right_clavicle_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_clavicle_rz" type="revolute">
    <parent link="right_clavicle_ry_link"/><child link="right_clavicle"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone right_clavicle -> right_shoulder: 150.000 mm -->
  <link name="right_shoulder_rx_link"/>
  <link name="right_shoulder_ry_link"/>
  <joint name="right_shoulder_rx" type="revolute">
    <parent link="right_clavicle"/><child link="right_shoulder_rx_link"/>
    <origin xyz="0 -0.15 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_shoulder_ry" type="revolute">
    <parent link="right_shoulder_rx_link"/><child link="right_shoulder_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="right_shoulder_rz" type="revolute">
    <parent link="right_shoulder_ry_link"/><child link="right_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone right_shoulder -> right_elbow: 290.000 mm -->
  <link name="right_elbow_rx_link"/>
  <link name="right_elbow_ry_link"/>
  <joint name="right_elbow_rx" type="revolute">
    <parent link="right_shoulder"/><child link="right_elbow_rx_link"/>
    <origin xyz="0 -0.29 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="100" velocity="20"/>
  </joint>
  <joint name="right_elbow_ry" type="revolute">
    <parent link="right_elbow_rx_link"/><child link="right_elbow_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="100" velocity="20"/>
  </joint>
  <joint name="right_elbow_rz" type="revolute">
    <parent link="right_elbow_ry_link"/><child link="right_elbow"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.17453292519943295" upper="2.792526803190927" effort="100" velocity="20"/>
  </joint>
  <!-- bone right_elbow -> right_wrist: 260.000 mm -->
  <joint name="right_wrist_fixed" type="fixed">
    <parent link="right_elbow"/><child link="right_wrist"/>
    <origin xyz="0 -0.26 0" rpy="0 0 0"/>
  </joint>
  <!-- bone upper_spine -> left_clavicle: 130.000 mm -->
  <link name="left_clavicle_rx_link"/>
  <link name="left_clavicle_ry_link"/>
  <joint name="left_clavicle_rx" type="revolute">
    <parent link="upper_spine"/><child link="left_clavicle_rx_link"/>
    <origin xyz="0 0.05279800058694819 0.11879550132063343" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_clavicle_ry" type="revolute">
    <parent link="left_clavicle_rx_link"/><child link="left_clavicle_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_clavicle_rz" type="revolute">
    <parent link="left_clavicle_ry_link"/><child link="left_clavicle"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone left_clavicle -> left_shoulder: 150.000 mm -->
  <link name="left_shoulder_rx_link"/>
  <link name="left_shoulder_ry_link"/>
  <joint name="left_shoulder_rx" type="revolute">
    <parent link="left_clavicle"/><child link="left_shoulder_rx_link"/>
    <origin xyz="0 0.15 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_shoulder_ry" type="revolute">
    <parent link="left_shoulder_rx_link"/><child link="left_shoulder_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="left_shoulder_rz" type="revolute">
    <parent link="left_shoulder_ry_link"/><child link="left_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone left_shoulder -> left_elbow: 290.000 mm -->
  <link name="left_elbow_rx_link"/>
  <link name="left_elbow_ry_link"/>
  <joint name="left_elbow_rx" type="revolute">
    <parent link="left_shoulder"/><child link="left_elbow_rx_link"/>
    <origin xyz="0 0.29 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="100" velocity="20"/>
  </joint>
  <joint name="left_elbow_ry" type="revolute">
    <parent link="left_elbow_rx_link"/><child link="left_elbow_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="100" velocity="20"/>
  </joint>
  <joint name="left_elbow_rz" type="revolute">
    <parent link="left_elbow_ry_link"/><child link="left_elbow"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.792526803190927" upper="0.17453292519943295" effort="100" velocity="20"/>
  </joint>
  <!-- bone left_elbow -> left_wrist: 260.000 mm -->
  <joint name="left_wrist_fixed" type="fixed">
    <parent link="left_elbow"/><child link="left_wrist"/>
    <origin xyz="0 0.26 0" rpy="0 0 0"/>
  </joint>
  <!-- bone upper_spine -> neck: 160.000 mm -->
  <link name="neck_rx_link"/>
  <link name="neck_ry_link"/>
  <joint name="neck_rx" type="revolute">
    <parent link="upper_spine"/><child link="neck_rx_link"/>
    <origin xyz="0 0 0.16" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="neck_ry" type="revolute">
    <parent link="neck_rx_link"/><child link="neck_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="neck_rz" type="revolute">
    <parent link="neck_ry_link"/><child link="neck"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone neck -> head: 100.000 mm -->
  <link name="head_rx_link"/>
  <link name="head_ry_link"/>
  <joint name="head_rx" type="revolute">
    <parent link="neck"/><child link="head_rx_link"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="head_ry" type="revolute">
    <parent link="head_rx_link"/><child link="head_ry_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <joint name="head_rz" type="revolute">
    <parent link="head_ry_link"/><child link="head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="100" velocity="20"/>
  </joint>
  <!-- bone head -> head_top: 140.000 mm -->
  <joint name="head_top_fixed" type="fixed">
    <parent link="head"/><child link="head_top"/>
    <origin xyz="0 0 0.14" rpy="0 0 0"/>
  </joint>
</robot>
