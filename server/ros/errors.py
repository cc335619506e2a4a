"""What goes wrong with a robot over ROS, importable without ROS installed."""


class RosError(RuntimeError):
    """ROS is missing, a master cannot be had, or a ROS process died."""


class RobotLost(RosError):
    """The robot stopped answering: a topic went silent, or ROS time stood still."""
