"""ROS 1, split by process: node/ is the simulated Q.bo's process, client/ the server's
side that drives it (or a real Q.bo); beside them what both speak: the interface (topics,
frames, rates, messages), the model (robot_description), the lockstep messages and the
errors.  Only a `--robot ros` run imports it (rospy comes from Debian: make setup);
errors.py and lockstep_messages.py import no ROS."""
