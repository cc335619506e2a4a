"""The simulated Q.bo's process: sim/qbo.py's body behind the real robot's ROS topics.

`python -m server.ros.node` (or `qbo sim-node`) runs it.  It imports nothing of the
server's side (server/ros/client/): the two meet only on the topics of
server/ros/interface.py and the lockstep messages of server/ros/lockstep_messages.py.
"""
