"""A controller's camera, as the server's RosQbo uses it, in a process of its own (a rospy
node on ROS_MASTER_URI's master, where a simulated Q.bo runs): it takes IMAGES images a
third of a wall second apart, then stays subscribed for IDLE wall seconds asking for
none, and prints one JSON line: each image's stamp (ROS s), and how many frames its
subscription received while it asked and while it was idle.

    python -m tests.support.camera_client --images 5 --idle 1.5
"""

from __future__ import annotations

import argparse
import json
import time


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--images", type=int, default=5)
    parser.add_argument("--idle", type=float, default=1.5, help="wall seconds")
    args = parser.parse_args()
    import rospy

    from server.ros.client.robot import RosQbo
    from server.ros.interface import RosInterface

    rospy.init_node("camera_client", anonymous=True, disable_signals=True)
    robot = RosQbo(RosInterface())
    stamps = []
    for _ in range(args.images):
        robot.camera_image()
        stamps.append(robot.link.image.header.stamp.to_sec())
        time.sleep(1 / 3)
    while_asking = robot.link.images_received  # every frame that reached the robot
    time.sleep(args.idle)
    print(json.dumps({"stamps": stamps, "while_asking": while_asking,
                      "while_idle": robot.link.images_received - while_asking}), flush=True)
    robot.close()
    rospy.signal_shutdown("done")


if __name__ == "__main__":
    main()
