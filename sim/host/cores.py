"""One core per run.

numpy's OpenBLAS starts a thread per core and spins them on the recogniser's small
matrix products, for no gain: measured on a 2-core Xeon (issue 16), 12 `paper-python`
runs took 39.2 s with one worker and 34.7 s with two (1.13x), user time 63 s for
39 s of wall; with one BLAS thread per process, 22.3 s with two workers.  So every
process that runs runs (qbo run, serve, eval, bench, every evaluation worker, on
any engine) keeps its numerical libraries to one thread.
"""

from __future__ import annotations

import os
import sys

# Read by OpenBLAS, OpenMP and MKL when they load: this process's later imports and
# every child process (spawned workers) inherit them.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def limit_to_one_core() -> None:
    """One thread for the numerical libraries of this process and of its children."""
    for name in THREAD_VARIABLES:
        os.environ[name] = "1"
    if "numpy" in sys.modules:  # loaded already (a remote worker's): limit its libraries
        from threadpoolctl import threadpool_limits  # (20 ms a start, when they are not)

        threadpool_limits(limits=1)
