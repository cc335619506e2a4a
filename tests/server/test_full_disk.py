"""A run whose record's disk fills up ends at once, says which file in one line, and
leaves what it wrote readable: summary.json with the status and why (room was kept for
it), transcript and trace up to their last whole line, run.mcap up to its last whole
chunk.  The disk is a 256 KiB tmpfs mounted for the test (the machines run as root)."""

import contextlib
import json
import subprocess
import sys

import pytest

from tests.support.mcap_files import recover_messages
from tests.support.paths import REPO


@contextlib.contextmanager
def _small_disk(folder, size="256k"):
    folder.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
                   check=True)
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=False)


def _whole_record_on_a_full_disk(tmp_path, *robot) -> dict:
    with _small_disk(tmp_path / "disk") as disk:
        out = disk / "run"
        done = subprocess.run([sys.executable, "-m", "server.cli", "run", "experiment1",
                               "--out", str(out), *robot], cwd=REPO, capture_output=True,
                              text=True, timeout=300)
        said = done.stderr.strip().splitlines()
        assert done.returncode == 1, done.stderr[-3000:]
        assert "Traceback" not in done.stderr and len(said) == 1, done.stderr[-3000:]
        assert "cannot write " + str(out) in said[0] and "the record is cut" in said[0], said
        left = sorted(path.name for path in out.iterdir())
        assert not [name for name in left if name.startswith(".")
                    or name.endswith((".partial", ".active", ".tmp"))], left
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == "server_error", summary
        assert summary["reason"].startswith("cannot write " + str(out)), summary
        for name in ("transcript.txt", "trace.jsonl"):
            text = (out / name).read_text()
            assert text.endswith("\n"), f"{name} ends in a cut line: {text[-200:]!r}"
        decisions = [json.loads(line) for line in (out / "trace.jsonl").open()]
        assert len(decisions) == summary["decisions"], (len(decisions), summary)
        assert recover_messages(out / "run.mcap"), "run.mcap holds no whole chunk"
        return summary


@pytest.mark.slow
def test_a_run_whose_disk_fills_ends_with_a_whole_record(tmp_path):
    assert _whole_record_on_a_full_disk(tmp_path)["decisions"] > 0


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_a_lockstep_run_over_ros_whose_disk_fills_ends_with_a_whole_record(tmp_path):
    """The bag fills the disk first here: its writes in rospy's threads are kept for the
    robot's next tick to raise; the bag is closed and named run.bag all the same."""
    summary = _whole_record_on_a_full_disk(tmp_path, "--robot", "ros", "--lockstep")
    assert "run.bag" in summary["reason"] or "run.mcap" in summary["reason"], summary
