"""Run a command on a busy machine: N processes burning a core each beside it.

    python -m tests.support.busy [--burners N] -- COMMAND ...

`make test-loaded` runs the whole suite so: a test that passes only on an idle machine
tests the machine, not the code, and CI runs on whatever machine the developer had.
The burners are started before the command and stopped by their pids after it, also when
this process gets SIGINT or SIGTERM, and they end with it if it is killed outright
(PR_SET_PDEATHSIG).  Exit status: the command's.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys

# a core's worth of pure-Python work that ends with its parent
BURNER = ("import signal, sys; from sim.host.lifetime import end_with_parent; "
          "end_with_parent(int(sys.argv[1]), signal.SIGKILL)\n"
          "while True: pass")


def start_burners(count: int) -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", BURNER, str(os.getpid())])
            for _ in range(count)]


def stop(processes: list[subprocess.Popen]) -> None:
    """SIGKILL each by its pid (a burner has nothing to save), then reap it."""
    for process in processes:
        if process.poll() is None:
            process.kill()
    for process in processes:
        process.wait()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m tests.support.busy", description=__doc__.split(
        "\n\n")[0])
    parser.add_argument("--burners", type=int, default=2,
                        help="how many CPU-burning processes run beside the command (2)")
    parser.add_argument("command", nargs=argparse.REMAINDER,
                        help="the command to run, after --")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command given (put it after --)")
    if args.burners < 0:
        parser.error(f"--burners {args.burners}: must be 0 or more")

    # SIGTERM as SIGINT: both reach the finally below (a background shell job also
    # inherits SIGINT ignored, hence the explicit handler)
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    burners = start_burners(args.burners)
    print(f"busy: {len(burners)} burners (pids {', '.join(str(b.pid) for b in burners)}) "
          f"beside: {' '.join(command)}", file=sys.stderr, flush=True)
    try:
        return subprocess.run(command).returncode
    except KeyboardInterrupt:
        return 130
    finally:
        stop(burners)


if __name__ == "__main__":
    sys.exit(main())
