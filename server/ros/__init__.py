"""The ROS 1 backend: the Robot interface over a Q.bo's own topics (robot.py), the
processes of a run (session.py, master.py), a mission's body over ROS (bodies.py,
missions.py), the run's rosbag (bag.py).  Only a `--robot ros` run imports it (rospy
comes from Debian's packages: make setup); errors.py alone imports no ROS."""
