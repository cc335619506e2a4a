"""The server's side of ROS 1: the Robot over a Q.bo's topics, a mission's body over ROS,
the processes of a run (a master, the simulated node) and the run's rosbag.

It drives a real Q.bo or the simulated node (server/ros/node/) alike, through the topics
of server/ros/interface.py; options.py alone imports no ROS.
"""
