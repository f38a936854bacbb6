"""Shared by the study tests: an in-process dask cluster (threads) and small study definitions."""
import pytest

UDDS_STUDY = {
    "name": "udds4",
    "vehicle": "thesis",
    "events": [{"type": "cycle", "cycle": "udds", "dt_s": 0.1, "soc0": 0.9}],
    "outputs": ["udds.electric_wh_per_km", "udds.soc_end", "udds.battery_energy_out_kwh"],
    "inputs": {"chassis.mass_kg": {"low": 2100, "high": 2400},
               "chassis.drag_coefficient": {"low": 0.27, "high": 0.33},
               "motor.efficiency_scale": {"low": 0.75, "high": 0.9},
               "battery.cell_capacity_ah": {"low": 18, "high": 23}},
    "sampling": {"method": "lhs", "samples": 24, "seed": 7},
}

COMPARED = ["sample", *UDDS_STUDY["inputs"], *UDDS_STUDY["outputs"], "status"]


@pytest.fixture(scope="module")
def client():
    """Two single-threaded in-process workers: the same dask pipeline without starting processes."""
    from distributed import Client, LocalCluster
    from phevsim.studies.cluster import QUIET_SCHEDULER
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None,
                           scheduler_kwargs=QUIET_SCHEDULER)
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()
