"""What the server's side and the simulated node say to each other beside the robot's
topics: the node's command line, and the lockstep exchange as typed messages.

Both processes import it, and it imports no ROS: `NodeOptions` is parsed by `qbo sim-node`
and `python -m server.ros.node` alike and written by the session that starts a node; a
`LockstepRequest` goes from the server to a `--lockstep` node and a `LockstepReply` comes
back, each one JSON line on a TCP connection of their own (`Lines`; JSON keeps every bit of
a float; `encode` and the `decode_*` are the one codec).
"""

from __future__ import annotations

import json
import socket
import time
from dataclasses import dataclass, field
from pathlib import Path

from sim.errors import ProtocolError, UsageError
from sim.truth import Collision, Contact


@dataclass(frozen=True)
class NodeOptions:
    """The simulated node's command line (`qbo sim-node`, `python -m server.ros.node`),
    to and from its flags in one place: the server's session starts the node with
    `argv()`, and both ways in parse with `add_arguments`."""

    scenario: str | None = None  # a name under data/scenarios/ or a TOML file; None: stdin
    interface_file: Path | None = None  # other topic names, frames or rates
    seed: int | None = None  # the disturbances' seed instead of the scenario's
    start_time_s: float = 1.0  # ROS time at the start (0 is 'no clock yet' to rospy)
    real_time_factor: float | None = 1.0  # robot s per wall s at most; None: as fast as it can
    paused: bool = False  # the world stands until /qbo_sim/unpause (as Gazebo's -u)
    lockstep: bool = False  # the world moves only at the controller's requests
    parent: int | None = None  # the process it ends with, even killed outright

    @staticmethod
    def add_arguments(parser, kinds=None) -> None:
        """The node's flags on `parser`; `kinds`: the command line's checked kinds of
        value (server/cli_values.py, for `qbo sim-node`), else plain numbers and paths
        (the node's own parser, whose flags the session writes)."""
        scenario, factor, interface, seed, start, parent = (None, float, Path, int, float, int) \
            if kinds is None else (kinds.scenario, kinds.non_negative, kinds.existing_file(
                ".toml"), kinds.seed, kinds.positive, kinds.pid)
        parser.add_argument("scenario", nargs="?", default=None, type=scenario,
                            metavar="SCENARIO",
                            help="a name under data/scenarios/ (qbo scenarios lists them) or "
                                 "a TOML file; left out: a scenario's TOML on standard input")
        parser.add_argument("--real-time-factor", type=factor, default=1.0, metavar="X",
                            help="robot seconds per wall second at most (default 1: real "
                                 "time; 0: as fast as it can, as Gazebo's update rate 0)")
        parser.add_argument("--lockstep", action="store_true",
                            help="stand still until a controller asks for each tick (`qbo "
                                 "run --robot ros --no-ros-sim --lockstep`): reproducible runs")
        parser.add_argument("--paused", action="store_true",
                            help="start paused, until a message on /qbo_sim/unpause")
        parser.add_argument("--ros-interface", type=interface, default=None,
                            metavar="FILE.toml",
                            help="other topic names, frames or rates ([ros] table)")
        parser.add_argument("--seed", type=seed, default=None,
                            help="the disturbances' seed (default: the scenario's)")
        parser.add_argument("--start-time", type=start, default=1.0, metavar="S",
                            help="ROS time (s) at the start (default 1; 0 means 'no clock "
                                 "yet' to rospy)")
        parser.add_argument("--parent", type=parent, default=None, metavar="PID",
                            help="end when this process ends, even killed outright")

    @classmethod
    def from_args(cls, args) -> NodeOptions:
        """From what `add_arguments` parsed; UsageError names a bad value."""
        if args.real_time_factor < 0:
            raise UsageError(f"--real-time-factor must be 0 or more, got "
                             f"{args.real_time_factor:g}")
        if args.start_time <= 0:
            raise UsageError(f"--start-time must be positive, got {args.start_time:g}")
        return cls(args.scenario, args.ros_interface, args.seed, args.start_time,
                   args.real_time_factor or None, args.paused, args.lockstep, args.parent)

    def argv(self) -> list[str]:
        """The flags that make these options again."""
        flags = [] if self.scenario is None else [self.scenario]
        flags += ["--real-time-factor", repr(self.real_time_factor or 0.0),
                  "--start-time", repr(self.start_time_s)]
        for flag, given in (("--lockstep", self.lockstep), ("--paused", self.paused)):
            flags += [flag] if given else []
        for flag, value in (("--ros-interface", self.interface_file), ("--seed", self.seed),
                            ("--parent", self.parent)):
            flags += [] if value is None else [flag, str(value)]
        return flags


LOCKSTEP_REQUESTS = ("tick", "sonar", "image", "reset_odometry", "sense")


class LockstepMessageError(ProtocolError):
    """A lockstep message that is not one: bad JSON, a field missing or of a wrong type;
    `seq` the request's number when it had one (its reply is the refusal)."""

    def __init__(self, message: str, seq: int | None = None):
        super().__init__(message)
        self.seq = seq


@dataclass(frozen=True)
class LockstepRequest:
    """Do one thing (`do`, one of LOCKSTEP_REQUESTS) with these commands holding from now."""

    seq: int
    do: str
    velocity: tuple[float, float] = (0.0, 0.0)  # m/s, rad/s
    head: tuple[float, float] | None = None  # a new target, pan and tilt in degrees
    begin_action: bool = False  # an atomic action begins: draw its motor gains
    # the controller took the sonar reading a tick's reply read ahead: its noise is
    # drawn now, before `do`, and it goes out on the sonar topics
    took_sonar: bool = False


@dataclass(frozen=True)
class LockstepReply:
    """What the body reads after a request, or `error` for a request refused."""

    seq: int | None
    time_s: float = 0.0  # robot time
    odometry: tuple[float, float, float] = (0.0, 0.0, 0.0)  # x m, y m, heading deg
    head: tuple[float, float] = (0.0, 0.0)  # measured pan, tilt in degrees
    truth: tuple[float, float, float] = (0.0, 0.0, 0.0)  # true x m, y m, yaw deg
    path_length_m: float = 0.0
    collisions: list[Collision] = field(default_factory=list)  # begun since the last reply
    contacts: list[Contact] = field(default_factory=list)
    sonar: tuple[float, float] | None = None  # for a sonar request: left, right in metres
    images: int | None = None  # for an image request: the frames published so far
    # for a tick: the sonar reading a sonar request would get now, its noise not yet
    # drawn (a request that says took_sonar draws it); it saves that request's trip
    sonar_ahead: tuple[float, float] | None = None
    error: str | None = None


def encode(message: LockstepRequest | LockstepReply) -> str:
    # the fields as they stand (tuples, lists of named tuples): the JSON of asdict's
    # deep copy, in a fifth of the time
    return json.dumps(vars(message))


def decode_request(text: str) -> LockstepRequest:
    """A request from its JSON; LockstepMessageError names what is wrong."""
    fields_ = _fields(text, ("seq", "do", "velocity"))
    if fields_["do"] not in LOCKSTEP_REQUESTS:
        raise LockstepMessageError(f"no such lockstep request: {fields_['do']!r}",
                                   seq=fields_["seq"])
    try:
        head = fields_.get("head")
        return LockstepRequest(int(fields_["seq"]), fields_["do"], _pair(fields_["velocity"]),
                               None if head is None else _pair(head),
                               bool(fields_.get("begin_action", False)),
                               bool(fields_.get("took_sonar", False)))
    except (TypeError, ValueError) as exc:
        raise LockstepMessageError(f"not a lockstep request ({exc}): {text[:200]}") from exc


def decode_reply(text: str) -> LockstepReply:
    """A reply from its JSON; LockstepMessageError names what is wrong."""
    fields_ = _fields(text, ("seq",))
    if fields_.get("error") is not None:
        return LockstepReply(fields_["seq"], error=str(fields_["error"]))
    try:
        return LockstepReply(
            fields_["seq"], float(fields_["time_s"]), _triple(fields_["odometry"]),
            _pair(fields_["head"]), _triple(fields_["truth"]), float(fields_["path_length_m"]),
            [Collision(*c) for c in fields_["collisions"]],
            [Contact(*c) for c in fields_["contacts"]],
            _pair_or_none(fields_.get("sonar")), fields_.get("images"),
            sonar_ahead=_pair_or_none(fields_.get("sonar_ahead")))
    except (KeyError, TypeError, ValueError) as exc:
        raise LockstepMessageError(f"not a lockstep reply ({exc!r}): {text[:200]}") from exc


def _fields(text: str, required: tuple[str, ...]) -> dict:
    try:
        fields_ = json.loads(text)
    except ValueError as exc:
        raise LockstepMessageError(f"not JSON ({exc}): {text[:200]}") from exc
    if not isinstance(fields_, dict) or any(key not in fields_ for key in required):
        raise LockstepMessageError(f"not a lockstep message (it needs {', '.join(required)}): "
                                   f"{text[:200]}")
    return fields_


def _pair(values) -> tuple[float, float]:
    first, second = values
    return float(first), float(second)


def _pair_or_none(values) -> tuple[float, float] | None:
    return None if values is None else _pair(values)


def _triple(values) -> tuple[float, float, float]:
    first, second, third = values
    return float(first), float(second), float(third)


class Lines:
    """A TCP connection that carries one message a line, for either end of lockstep.
    TCP_NODELAY: a request and its reply each go out at once, as one segment."""

    def __init__(self, connected: socket.socket):
        connected.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.socket = connected
        self._buffer = bytearray()

    def send(self, text: str) -> None:
        self.socket.sendall(text.encode() + b"\n")

    def buffered(self) -> str | None:
        """The next whole line already read, if there is one."""
        end = self._buffer.find(b"\n")
        if end < 0:
            return None
        line = self._buffer[:end].decode()
        del self._buffer[:end + 1]
        return line

    def read_some(self, timeout_s: float) -> None:
        """What has arrived within `timeout_s` (a timeout, or nothing there at 0, reads
        nothing); EOFError once the other end has closed."""
        self.socket.settimeout(timeout_s)
        try:
            data = self.socket.recv(1 << 16)
        except (TimeoutError, BlockingIOError):  # at 0 the socket does not block: EAGAIN
            return
        if not data:
            raise EOFError("the other end closed the connection")
        self._buffer += data

    def receive(self, timeout_s: float) -> str | None:
        """The next line, or None when none came within `timeout_s`."""
        give_up = time.monotonic() + timeout_s
        while (line := self.buffered()) is None:
            left = give_up - time.monotonic()
            if left <= 0:
                return None
            self.read_some(left)
        return line

    def close(self) -> None:
        self.socket.close()
