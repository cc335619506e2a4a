<?xml version="1.0"?>
<!-- This repository as a ROS 1 package, so that roslaunch finds launch/qbo_sim.launch
     and scripts/qbo_sim_node: ROS_PACKAGE_PATH=/path/to/this/repository.  Nothing is
     built (no catkin): the node runs from the repository's .venv (make setup). -->
<package format="2">
  <name>qbo_prolog</name>
  <version>0.1.0</version>
  <description>A simulated Q.bo (PyBullet) behind the real robot's ROS 1 topics, and the
    Prolog action decision making it is driven by.</description>
  <maintainer email="qbo-prolog@example.invalid">qbo-prolog developers</maintainer>
  <license>MIT</license>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
</package>
