"""phevsim.simulate's runs are independent: runs in threads at once (a study's threaded workers, the GUI's
sessions) each give what the run gives alone (the compiled loop releases the GIL, so nothing it writes may
be shared between runs)."""
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import phevsim

JOBS = [("pttr", "udds", 0.9), ("thesis", "us06", 0.3), ("pttr", "hwfet", 0.25), ("stock", "udds", None)]


def _accounts(job):
    veh, cyc, soc0 = job
    return phevsim.simulate(veh, cyc, dt_s=0.1, soc0=soc0).accounts


def test_runs_in_threads_at_once_equal_the_runs_alone():
    alone = [_accounts(j) for j in JOBS]
    with ThreadPoolExecutor(4) as ex:
        together = list(ex.map(_accounts, JOBS * 3))
    for i, acc in enumerate(together):
        np.testing.assert_array_equal(acc, alone[i % len(JOBS)], err_msg=str(JOBS[i % len(JOBS)]))
