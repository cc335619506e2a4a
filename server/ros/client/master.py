"""A ROS master for one run: `python -m server.ros.client.master --parent PID --port N`.

rosmaster itself (Debian's python3-rosmaster), in a process that ends with the run that
started it (sim/host/lifetime.py): a bare rosmaster ignores SIGINT and outlives a killed
parent.  It listens where ROS_IP says (server/ros/client/session.py sets 127.0.0.1).
"""

from __future__ import annotations

import argparse
import signal
import sys

from sim.host.lifetime import end_with_parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m server.ros.client.master")
    parser.add_argument("--parent", type=int, required=True)
    parser.add_argument("--port", type=int, required=True)
    args = parser.parse_args(argv)
    end_with_parent(args.parent, signal.SIGKILL)  # a master keeps nothing on disk
    import rosmaster

    rosmaster.rosmaster_main(["rosmaster", "--core", "-p", str(args.port)])
    return 0


if __name__ == "__main__":
    sys.exit(main())
