<!-- The simulated Q.bo as a robot on this master:
       ROS_PACKAGE_PATH=$PWD roslaunch qbo_prolog qbo_sim.launch scenario:=experiment1
     (run from the repository, after make setup).  It stays up until roslaunch is
     stopped: /clock, /odom, /tf, the sonars, the eye, /robot_description; it obeys
     /cmd_vel and /cmd_joints, and offers stop_base. -->
<launch>
  <arg name="scenario" default="experiment1" doc="a name under data/scenarios/ or a TOML file"/>
  <arg name="real_time_factor" default="1.0" doc="robot seconds per wall second at most"/>
  <node pkg="qbo_prolog" type="qbo_sim_node" name="qbo_sim" output="screen" required="true"
        args="$(arg scenario) --real-time-factor $(arg real_time_factor)"/>
</launch>
