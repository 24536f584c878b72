<?xml version="1.0"?>
<!--
  gridnav grid-cell localization node.

  roslaunch ros1_node/launch/gridnav.launch                      (from a source checkout;
      ROS_PACKAGE_PATH must contain ros1_node, see ../README.md)
  roslaunch gridnav_ros gridnav.launch                           (catkin workspace)

  Arguments:
    config        parameter file loaded first (default: the documented template ../config/gridnav.yaml)
    extra_config  optional second parameter file loaded over it (site / vehicle overrides)
    node_name     node name, and so the output namespace (/NAME/grid/odom, /NAME/ekf/odom, ...)
    dvl_topic, imu_topic, dvl_type, publish_tf
                  override the parameter of that name when not empty
    fix_topics    position-fix topics (USBL, GPS), one or several: fix_topics:=/gps/fix,
                  fix_topics:=/usbl/pose,/gps/fix or the YAML list fix_topics:="[/usbl/pose, /gps/fix]"
    depth_topic   depth topic (e.g. the Bar30's sensor_msgs/FluidPressure)
    datum         ENU origin of NavSatFix fixes: datum:=LAT,LON or LAT,LON,ALT (deg, deg, m),
                  or the YAML list datum:="[47.6062, -122.349]"
                  (these three, too, override the parameter when not empty; see ../README.md)
    use_sim_time  true: set /use_sim_time (to run on a bag played with its clock option); false: leave it alone
    respawn       false (default): the node is required, roslaunch stops when it exits;
                  true: roslaunch restarts it respawn_delay seconds after it exits (for any
                  reason, bad parameters included: exit status 2, restarted every respawn_delay s)
    respawn_delay seconds before a respawn (default 2.0)
-->
<launch>
  <arg name="config" default="$(dirname)/../config/gridnav.yaml"/>
  <arg name="extra_config" default=""/>
  <arg name="node_name" default="gridnav"/>
  <arg name="dvl_topic" default=""/>
  <arg name="imu_topic" default=""/>
  <arg name="dvl_type" default=""/>
  <arg name="publish_tf" default=""/>
  <arg name="fix_topics" default=""/>
  <arg name="depth_topic" default=""/>
  <arg name="datum" default=""/>
  <arg name="use_sim_time" default="false"/>
  <arg name="respawn" default="false"/>
  <arg name="respawn_delay" default="2.0"/>

  <param if="$(arg use_sim_time)" name="/use_sim_time" value="true"/>

  <!-- roslaunch refuses required and respawn together: required is "not respawn". -->
  <node pkg="gridnav_ros" type="gridnav_node.py" name="$(arg node_name)" output="screen"
        required="$(eval not arg('respawn'))" respawn="$(arg respawn)"
        respawn_delay="$(arg respawn_delay)">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval arg('extra_config') != '')" command="load" file="$(arg extra_config)"/>
    <param if="$(eval arg('dvl_topic') != '')" name="dvl_topic" value="$(arg dvl_topic)"/>
    <param if="$(eval arg('imu_topic') != '')" name="imu_topic" value="$(arg imu_topic)"/>
    <param if="$(eval arg('dvl_type') != '')" name="dvl_type" value="$(arg dvl_type)"/>
    <param if="$(eval arg('publish_tf') != '')" name="publish_tf" value="$(arg publish_tf)"
           type="bool"/>
    <!-- A list parameter: "a,b" and "a" are made the YAML list "[a,b]"; "[...]" is taken as it is. -->
    <param if="$(eval arg('fix_topics') != '')" name="fix_topics" type="yaml"
           value="$(eval arg('fix_topics') if arg('fix_topics').strip().startswith('[') else '[' + arg('fix_topics') + ']')"/>
    <param if="$(eval arg('depth_topic') != '')" name="depth_topic" value="$(arg depth_topic)" type="str"/>
    <param if="$(eval arg('datum') != '')" name="datum" type="yaml"
           value="$(eval arg('datum') if arg('datum').strip().startswith('[') else '[' + arg('datum') + ']')"/>
  </node>
</launch>
