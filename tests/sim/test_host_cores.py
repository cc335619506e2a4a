"""sim/host/cores.py: one thread for the numerical libraries, numpy loaded before or after."""

import json
import os
import subprocess
import sys

import pytest

from tests.support.paths import REPO

PROGRAM = """
import json, sys
if sys.argv[1] == "numpy first":
    import numpy  # a remote worker's numpy is loaded before its first task
from sim.host.cores import limit_to_one_core
limit_to_one_core()
import numpy
from threadpoolctl import threadpool_info
print(json.dumps([(pool["internal_api"], pool["num_threads"]) for pool in threadpool_info()]))
"""


@pytest.mark.parametrize("order", ["limit first", "numpy first"])
def test_numerical_libraries_run_one_thread(order):
    """On a machine of more than one core (CI: two), where OpenBLAS would start one a core."""
    environment = {name: value for name, value in os.environ.items()
                   if not name.endswith("_NUM_THREADS")}
    done = subprocess.run([sys.executable, "-c", PROGRAM, order], capture_output=True,
                          text=True, timeout=60, cwd=REPO, env=environment)
    assert done.returncode == 0, done.stderr
    pools = json.loads(done.stdout)
    assert pools and all(threads == 1 for _, threads in pools), pools
