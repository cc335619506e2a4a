"""What tf2 makes of a ROS master's /tf and /tf_static, as rviz would: run in a process
of its own (a rospy node), it prints one JSON line `{frame: true/false}`, whether each
frame transforms into TARGET within the wait.

    python -m tests.support.tf_frames --target odom front_left_addon left_camera_frame ...
"""

from __future__ import annotations

import argparse
import json
import time


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--target", required=True)
    parser.add_argument("--wait", type=float, default=20.0, help="wall seconds")
    parser.add_argument("frames", nargs="+")
    args = parser.parse_args()
    import rospy
    import tf2_ros

    rospy.init_node("tf_frames", anonymous=True, disable_signals=True)
    buffer = tf2_ros.Buffer()
    tf2_ros.TransformListener(buffer)
    found = dict.fromkeys(args.frames, False)
    give_up = time.monotonic() + args.wait
    while not all(found.values()) and time.monotonic() < give_up:
        for frame in found:
            found[frame] = found[frame] or buffer.can_transform(args.target, frame,
                                                                rospy.Time(0))
        time.sleep(0.1)
    print(json.dumps({"found": found, "frames": buffer.all_frames_as_yaml()}), flush=True)
    rospy.signal_shutdown("done")


if __name__ == "__main__":
    main()
