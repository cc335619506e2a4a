"""qbo serve's set-up errors: a port in use, a host that is not loopback, a malformed
scenario: one line and exit 2, nothing run."""

import socket
import subprocess
import sys

import pytest


@pytest.mark.parametrize("options, message", [
    (["--port", "{port}"], "cannot listen on 127.0.0.1:{port}: address already in use"),
    (["--port", "0", "--live", "--live-port", "{port}"],
     "cannot serve the live view on 127.0.0.1:{port}"),
])
def test_a_port_in_use_is_a_clear_error_exit_2(options, message):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        done = subprocess.run([sys.executable, "-m", "server.cli", "serve", "experiment1",
                               *(option.format(port=port) for option in options)],
                              capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert message.format(port=port) in done.stderr, done.stderr


def test_non_loopback_host_needs_allow_remote():
    done = subprocess.run([sys.executable, "-m", "server.cli", "serve", "experiment1",
                           "--host", "0.0.0.0", "--port", "0"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    assert "not a loopback address" in done.stderr and "--allow-remote" in done.stderr


@pytest.mark.parametrize("body, reason", [
    ("name = \n", "not valid TOML"),
    ('name = "x"\n[target]\nx = 1.0\ny = 0.0\nspeed = 3\n', "target.speed: unknown key"),
    ('name = "x"\n[target]\nx = "far"\ny = 0.0\n', "target.x: must be a number"),
    ('name = "x"\n[target]\nx = 2.0\ny = 0.0\n[noise]\nscale = -1\n', "noise.scale: must be >="),
    ('name = "x"\n', "target: missing"),
])
def test_malformed_scenario_file_exits_2_and_runs_nothing(tmp_path, body, reason):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    done = subprocess.run([sys.executable, "-m", "server.cli", "run", str(path), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert str(path) in done.stderr and reason in done.stderr, done.stderr
    assert not (tmp_path / "out").exists(), "nothing should have run"


def test_qbo_run_says_the_server_s_reason_in_one_line(tmp_path):
    """The handshake carries the failure: `qbo run` on a port in use prints the server's
    reason once, as its own one line, and exits with its code; no traceback."""
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        done = subprocess.run([sys.executable, "-m", "server.cli", "run", "experiment1",
                               "--port", str(port), "--out", str(tmp_path / "run")],
                              capture_output=True, text=True, timeout=120)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert lines == [f"qbo run: cannot listen on 127.0.0.1:{port}: address already in use"], \
        done.stderr


def test_the_options_go_to_the_command_line_and_back(tmp_path, monkeypatch):
    """ServeOptions and RosOptions, written as flags (how `qbo run` starts its server) and
    parsed by `qbo serve`'s own parser, are what they were."""
    from dataclasses import replace

    from server.cli import build_parser
    from server.ros.client.options import RosOptions
    from server.serve import LiveOptions, ServeOptions

    (tmp_path / "p.pl").write_text("top(_, _).\n")
    monkeypatch.setenv("DISPLAY", ":99")  # --gui wants one (nothing opens a window here)
    for options in (ServeOptions(),
                    ServeOptions(port=50123, out=tmp_path / "o", runs=3, gui=True,
                                 idle_timeout_s=12.5, mcap=False, pictures=False,
                                 live=LiveOptions(port=0, pace=2.5), program=tmp_path / "p.pl"),
                    ServeOptions(ros=RosOptions(simulate=True, real_time_factor=3.0)),
                    ServeOptions(ros=RosOptions(simulate=False, lockstep=True))):
        args = build_parser().parse_args(["serve", "experiment1", *options.argv()])
        assert replace(ServeOptions.from_args(args), handshake=None) == options
