"""sim/host/lifetime.py: helper processes born ignoring Ctrl-C, their parent not."""

import json
import os
import subprocess
import sys
import textwrap

from tests.support.paths import REPO

# a program of its own: it installs a SIGINT handler, which pytest's process must keep
PROGRAM = textwrap.dedent("""
    import json, multiprocessing, os, signal, sys
    from concurrent.futures import ProcessPoolExecutor
    from sim.host.lifetime import children_ignore_ctrl_c

    def how_born():
        status = dict(line.split(":", 1) for line in open("/proc/self/status"))
        return {"SIGINT ignored by the kernel": int(status["SigIgn"], 16) >> 1 & 1 == 1,
                "SIGINT ignored by Python": signal.getsignal(signal.SIGINT) is signal.SIG_IGN,
                "executable": sys.executable, "prefix": sys.prefix}

    if __name__ == "__main__":
        caught = []
        signal.signal(signal.SIGINT, lambda number, frame: caught.append(number))
        with children_ignore_ctrl_c():
            pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
            child = pool.submit(how_born)
            os.kill(os.getpid(), signal.SIGINT)  # a Ctrl-C while the child starts
        later = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
        print(json.dumps({"child": child.result(), "parent caught": caught == [signal.SIGINT],
                          "parent": how_born(), "started later": later.submit(how_born).result(),
                          "environment left": "QBO_HELPER_PYTHON" in os.environ}))
        pool.shutdown()
        later.shutdown()
""")


def test_a_helper_is_born_ignoring_ctrl_c_and_its_parent_still_gets_one(tmp_path):
    """A Ctrl-C that came while a helper started was ignored by the server too (it went on
    listening); now only the helper ignores it, and helpers started later are as ever."""
    program = tmp_path / "program.py"
    program.write_text(PROGRAM)
    done = subprocess.run([sys.executable, str(program)], capture_output=True, text=True,
                          timeout=60, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout)
    child, parent, later = seen["child"], seen["parent"], seen["started later"]
    assert child["SIGINT ignored by the kernel"] and child["SIGINT ignored by Python"], seen
    assert seen["parent caught"], seen
    assert not parent["SIGINT ignored by the kernel"], seen
    assert not later["SIGINT ignored by the kernel"] and not later["SIGINT ignored by Python"]
    # the same interpreter and environment (the venv) as the parent's
    assert (child["executable"], child["prefix"]) == (parent["executable"], parent["prefix"])
    assert not seen["environment left"], seen
