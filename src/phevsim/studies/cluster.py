"""The dask cluster a study or a calibration runs on: the client (a LocalCluster of single-threaded
worker processes, or an existing scheduler), and the check that every worker runs the same phevsim as
the client (its version and a hash of its installed files) before it gets any sample."""
from __future__ import annotations

import hashlib
import logging
import os
import socket
from pathlib import Path

from .. import __version__
from .spec import StudyError

_FINGERPRINT: str | None = None
# the local scheduler's status server on a free loopback port, no dashboard (not the shared 8787)
QUIET_SCHEDULER = {"dashboard": False, "dashboard_address": "127.0.0.1:0"}


def version_fingerprint() -> str:
    """phevsim's version and a hash of every file of the installed package (code, presets, cycles): two
    processes with the same fingerprint compute the same results."""
    global _FINGERPRINT
    if _FINGERPRINT is None:
        root = Path(__file__).resolve().parent.parent
        h = hashlib.sha1(__version__.encode())
        for p in sorted(root.rglob("*")):
            if p.is_file() and "__pycache__" not in p.parts and p.suffix in (".py", ".yaml", ".csv", ".json"):
                h.update(p.relative_to(root).as_posix().encode())
                h.update(p.read_bytes())
        _FINGERPRINT = f"{__version__}+{h.hexdigest()[:12]}"
    return _FINGERPRINT


def _worker_version() -> str:
    return version_fingerprint()


def _worker_name() -> str:
    try:
        from distributed import get_worker
        return get_worker().address
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


class VersionMismatch(RuntimeError):
    pass


def _warm_worker(client_version: str, compile_kernel: bool) -> dict:
    """On a worker: its phevsim fingerprint and, if it matches, the kernel loaded (a 1 s run)."""
    v = _worker_version()
    if v == client_version and compile_kernel:
        import numpy as np

        from ..cycles import Cycle
        from ..core.simulate import load_vehicle, simulate
        simulate(load_vehicle("thesis"), Cycle("warm", np.array([0.0, 1.0]), np.array([0.0, 1.0])), dt_s=0.1,
                 summary_only=True)
    return {"version": v, "pid": os.getpid(), "host": socket.gethostname()}


def open_client(workers: int | None = None, scheduler: str | None = None, processes: bool = True):
    """(client, cluster, n_workers): a LocalCluster of ``workers`` single-threaded processes, or a client
    of the scheduler at ``scheduler``."""
    from distributed import Client, LocalCluster
    if scheduler is not None:
        if workers is not None:
            raise StudyError("--workers and --scheduler: the cluster at --scheduler has its own workers")
        try:
            client = Client(scheduler, timeout="15s")
        except (OSError, TimeoutError, ValueError) as e:
            raise StudyError(f"--scheduler {scheduler}: cannot reach a dask scheduler there ({e})") from None
        try:
            client.wait_for_workers(1, timeout=60)
        except TimeoutError:
            client.close()
            raise StudyError(f"--scheduler {scheduler}: no worker joined the scheduler within 60 s") from None
        return client, None, len(client.scheduler_info()["workers"])
    n = workers if workers is not None else (os.cpu_count() or 1)
    if n < 1:
        raise StudyError(f"--workers {n}: at least 1")
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes, dashboard_address=None,
                           scheduler_kwargs=QUIET_SCHEDULER, silence_logs=logging.ERROR)
    return Client(cluster), cluster, n


def check_workers(client, compile_kernel: bool = True) -> dict:
    """Every worker's fingerprint must be the client's (else StudyError naming the worker); each then
    loads the kernel once."""
    mine = version_fingerprint()
    try:
        infos = client.run(_warm_worker, mine, compile_kernel)
    except Exception as e:   # a worker without phevsim cannot even receive the check
        raise StudyError(f"the workers could not run phevsim's check ({type(e).__name__}: "
                         f"{' '.join(str(e).split())}): start them from the same phevsim installation as the client") from None
    if not infos:
        raise StudyError("the cluster has no worker")
    for addr, info in infos.items():
        if info["version"] != mine:
            raise StudyError(f"worker {addr} on {info['host']} runs phevsim {info['version']}, but this client runs "
                             f"{mine}: start the workers from the same phevsim installation as the client")
    return infos


