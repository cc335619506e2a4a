"""What goes wrong with a robot over ROS, importable without ROS installed."""

from sim.errors import RobotError, SetupError


class RosError(RobotError):
    """ROS is missing, a master cannot be had, or a ROS process died."""


class RobotLost(RosError):
    """The robot stopped answering: a topic went silent, or ROS time stood still."""


class RosSetupError(RosError, SetupError):
    """ROS is not installed, or no master answers where one is expected: set-up to
    fix, not a run to try again."""

    exit_code = SetupError.exit_code
