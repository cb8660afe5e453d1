<!-- AquaEV live stereo event odometry (docs/ros.md).
     source build/release/ros/setup.bash
     roslaunch aquaev aquaev.launch calib:=CALIB_DIR [config:=FILE] [out:=DIR] [left:=... right:=...
               imu:=...] [no_imu:=true] [gt:=FILE] [rviz:=true]
     (or roslaunch ros/aquaev.launch ... with the same ROS_PACKAGE_PATH). -->
<launch>
  <arg name="calib" doc="Kalibr calibration: a folder with camchain-imucam.yaml [+ imu.yaml] or the camchain file"/>
  <arg name="config" default="" doc="AquaEV YAML configuration (as aquaev run --config); empty: built-in defaults"/>
  <arg name="out" default="" doc="folder for trajectory.tum, diagnostics.csv, map.ply, summary.json (written on shutdown); empty: none"/>
  <arg name="gt" default="" doc="ground truth (TUM or EuRoC) for the ATE in summary.json"/>
  <arg name="left" default="" doc="left event topic; empty: the configuration's input.left_topic (/davis_left/events)"/>
  <arg name="right" default="" doc="right event topic; empty: input.right_topic (/davis_right/events); none: monocular"/>
  <arg name="imu" default="" doc="IMU topic; empty: input.imu_topic (/davis_left/imu)"/>
  <arg name="no_imu" default="false" doc="stereo events only"/>
  <arg name="node_name" default="aquaev" doc="node name; the outputs are published under /NAME/"/>
  <arg name="rviz" default="false" doc="also start rviz with aquaev.rviz (needs the rviz package)"/>
  <arg name="launch_prefix" default="" doc="command the node is started under (nice -n 5, gdb -ex run --args, ...)"/>

  <node pkg="aquaev" type="aquaev_node" name="$(arg node_name)" output="screen" required="true"
        launch-prefix="$(arg launch_prefix)">
    <param name="calib" value="$(arg calib)"/>
    <param name="config" value="$(arg config)"/>
    <param name="out" value="$(arg out)"/>
    <param name="gt" value="$(arg gt)"/>
    <param name="left_topic" value="$(arg left)"/>
    <param name="right_topic" value="$(arg right)"/>
    <param name="imu_topic" value="$(arg imu)"/>
    <param name="no_imu" value="$(arg no_imu)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="aquaev_rviz"
        args="-d $(find aquaev)/aquaev.rviz"/>
</launch>
