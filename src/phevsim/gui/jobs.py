"""The GUI's background runs: a pool of worker processes that simulate while the page stays responsive.

Each worker is a separate Python process (``spawn``), started with the server and warmed up by a
short simulation (the compiled loop is loaded, or compiled on the very first start), so that a
drive-cycle run then takes only its simulation time. The server talks to a worker over a pipe: it
sends one job at a time, the worker answers with progress messages and then the result (or an
error's one line). A job waits in a first-in first-out queue until a worker is free.

Cancelling a running job ends its worker process (a compiled simulation cannot be interrupted
from outside) and starts a fresh one; a queued job is just dropped. A worker that dies by itself
(out of memory, a crash) fails its job with a message and is replaced; the server goes on.

:func:`execute` is what a worker runs for a job; it is a plain function, testable without processes.
"""
from __future__ import annotations

import itertools
import multiprocessing as mp
import threading
import time
import traceback
from dataclasses import dataclass, field

QUEUED, RUNNING, DONE, FAILED, CANCELLED = "queued", "running", "done", "failed", "cancelled"
FINISHED = (DONE, FAILED, CANCELLED)
KINDS = ("cycle", "performance", "eec", "four_cycle", "report", "validate")
PROGRESS_EVERY_S = 0.1   # a worker sends at most one progress message per this interval
MAX_BOOT_FAILURES = 3    # workers that die before they are ready this often in a row: the pool gives up


class JobError(Exception):
    """A job ended with a one-line message; ``kind`` is "input" (bad input) or "simulation"."""

    def __init__(self, message: str, kind: str = "input"):
        super().__init__(message)
        self.kind = kind


# ------------------------------------------------------------------------------------------------
# what a worker runs

def _warm_up():
    """Load (or, on the very first start, compile) the simulation loop with a 2 s cycle."""
    import numpy as np

    import phevsim
    from phevsim.vehicle.config import DEFAULT_VEHICLE
    c = phevsim.Cycle("warm-up", np.array([0.0, 1.0, 2.0]), np.array([0.0, 1.0, 0.0]))
    phevsim.simulate(DEFAULT_VEHICLE, c)


def _payload(kind, res, extra=None) -> dict:
    """What the server keeps of a run: plain data (a Result holds closures and cannot be pickled)."""
    from phevsim.vehicle.config import dump_yaml
    return {"kind": kind, "summary": res.summary, "audit": res.audit.as_dict(), "timeseries": res.timeseries,
            "vehicle": res.vehicle, "vehicle_yaml": dump_yaml(res.vehicle), "cycle": res.cycle.name,
            "segments": list(res.cycle.segments), "dt_s": res.dt_s, "output_dt_s": res.output_dt_s,
            "figures": extra}


def execute(kind: str, params: dict, progress=None) -> dict:
    """Run one job: ``kind`` (see :data:`KINDS`) with ``params`` (built by the app); ``progress(fraction)``
    is called now and then where the event reports it. Returns a picklable payload."""
    from phevsim.errors import InputError, SimulationError
    try:
        return _execute(kind, params, progress)
    except InputError as e:
        raise JobError(" ".join(str(e).split()), "input") from None
    except SimulationError as e:
        raise JobError(" ".join(str(e).split()), "simulation") from None


def _steps_progress(progress):
    if progress is None:
        return None
    return lambda done, total: progress(done / total if total else 1.0)


def _execute(kind, p, progress):
    run = _RUNNERS.get(kind)
    if run is None:
        raise JobError(f"unknown job kind {kind!r}")
    return run(p, progress)


def _run_cycle(p, progress):
    import phevsim
    from phevsim import cycles as cycmod
    cyc = cycmod.load_cycle(p["cycle"], p.get("speed_unit"))
    res = phevsim.simulate(p["vehicle"], cyc, dt_s=p["dt_s"], output_dt_s=p.get("output_dt_s"),
                           soc0=p.get("soc0"), fault=p.get("fault"), progress=_steps_progress(progress))
    return _payload("cycle", res)


def _run_performance(p, progress):
    from phevsim.events import performance as perfmod
    overrides = ["traction.enabled=true"] if p.get("traction") else None
    figs, res = perfmod.run_performance(p["vehicle"], p["mode"], overrides, dt_s=p["dt_s"],
                                        soc0=p.get("soc0", 0.9), launch_target_mph=p["launch_target_mph"])
    return _payload("performance", res, figs)


def _run_eec(p, progress):
    """eec.run_eec, with the output interval the GUI lets the user choose."""
    import phevsim
    from phevsim import cycles as cycmod
    from phevsim.events import eec as eecmod
    from phevsim.events.metrics import energy_factors, utility_factor
    utility_factor(1.0, p["uf_curve"])       # a bad curve or factor set fails before the simulation
    energy_factors(p["factors"])
    veh = eecmod.eec_vehicle(p["vehicle"], None, trailer=p["trailer"])
    res = phevsim.simulate(veh, cycmod.load_cycle("eec"), dt_s=p["dt_s"], output_dt_s=p.get("output_dt_s"),
                           soc0=eecmod.EEC_SOC0, fault=p.get("fault"), progress=_steps_progress(progress))
    return _payload("eec", res, eecmod.eec_metrics(res, p["uf_curve"], p["factors"]))


def _run_four_cycle(p, progress):
    from phevsim.events import eec as eecmod
    from phevsim.vehicle.config import dump_yaml
    r = eecmod.four_cycle(p["vehicle"], None, dt_s=p["dt_s"])
    return {"kind": "four_cycle", "figures": r, "vehicle": p["vehicle"], "vehicle_yaml": dump_yaml(p["vehicle"]),
            "cycle": "4-cycle", "dt_s": p["dt_s"]}


def _run_report(p, progress):
    import tempfile
    from pathlib import Path

    from phevsim.reporting.report import build_report
    with tempfile.TemporaryDirectory(prefix="phevsim-report-", dir=p.get("tmp_dir")) as d:
        out = build_report(p["vehicle_file"], None, Path(d) / "report", dt_s=p["dt_s"],
                           eec_progress=_steps_progress(progress))
        # the page names the vehicle file by its own name, not the server's temporary folder
        html = Path(out["report"]).read_bytes().replace(str(p["vehicle_file"]).encode(),
                                                        Path(p["vehicle_file"]).name.encode())
    return {"kind": "report", "html": html, "vehicle": out["vehicle"], "figures": out["figures"]}


def _run_validate(p, progress):
    from phevsim.calibration.scoreboard import compare_log
    cmp = compare_log(p["vehicle"], None, p["data"], p.get("channel_map"), cycle=p.get("cycle"),
                      segments=p.get("segments", "auto"), filter=p.get("filter"), offset_s=p.get("offset_s"),
                      soc0=p.get("soc0"), dt_s=p["dt_s"])
    cols = ["time_s"] + [c for c in cmp.signals if c != "time_s"]
    sim = cmp.result.timeseries
    return {"kind": "validate", "comparison": cmp.as_dict(), "simulated": sim[[c for c in cols if c in sim.columns]],
            "measured": cmp.aligned[[c for c in cols if c in cmp.aligned.columns]],
            "vehicle": cmp.result.vehicle.name}


_RUNNERS = {"cycle": _run_cycle, "performance": _run_performance, "eec": _run_eec, "four_cycle": _run_four_cycle,
            "report": _run_report, "validate": _run_validate}


WORKER_NICENESS = 5   # workers yield the CPU to the server and the browser: the page stays responsive


def _worker_main(conn):
    """A worker process: warm up, then run the jobs the server sends until the pipe closes."""
    import os
    if hasattr(os, "nice"):
        try:
            os.nice(WORKER_NICENESS)
        except OSError:
            pass
    try:
        _serve_jobs(conn)
    except (BrokenPipeError, EOFError, ConnectionResetError):   # the server has gone: so does the worker
        return


def _serve_jobs(conn):
    try:
        _warm_up()
        conn.send(("ready",))
    except (BrokenPipeError, EOFError, ConnectionResetError):
        raise
    except Exception as e:   # noqa: BLE001 - reported to the server, which carries on without this worker
        conn.send(("broken", f"{type(e).__name__}: {e}"))
        return
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        job_id, kind, params = msg
        last = [0.0]

        def progress(frac, job_id=job_id):
            now = time.monotonic()
            if now - last[0] >= PROGRESS_EVERY_S or frac >= 1.0:
                last[0] = now
                conn.send(("progress", job_id, float(frac)))

        try:
            out = execute(kind, params, progress)
            conn.send(("result", job_id, out))
        except JobError as e:
            conn.send(("error", job_id, e.kind, str(e)))
        except (BrokenPipeError, ConnectionResetError):
            raise
        except MemoryError:
            conn.send(("error", job_id, "internal", "out of memory: choose a longer output interval"))
        except Exception as e:   # noqa: BLE001 - a bug: one line to the page, the traceback to the console
            traceback.print_exc()
            conn.send(("error", job_id, "internal", f"internal error: {type(e).__name__}: {e}"))


# ------------------------------------------------------------------------------------------------
# the server's side

@dataclass
class Job:
    id: str
    session: str
    kind: str
    params: dict
    label: str = ""
    state: str = QUEUED
    progress: float | None = None
    submitted: float = field(default_factory=time.monotonic)
    started: float | None = None
    finished: float | None = None
    result: dict | None = None
    error: str | None = None
    error_kind: str | None = None

    def status(self) -> dict:
        now = time.monotonic()
        return {"id": self.id, "kind": self.kind, "label": self.label, "state": self.state,
                "progress": self.progress, "error": self.error, "error_kind": self.error_kind,
                "elapsed_s": (self.finished or now) - (self.started or self.submitted)}


class _Worker:
    def __init__(self, pool, n):
        self.pool, self.n = pool, n
        self.ready = False
        self.booted = False
        self.job: Job | None = None
        # one thread at a time waits for the process: two threads reaping one child race on waitpid, and
        # the loser sees a dead process as alive
        self.reaping = threading.Lock()
        parent, child = pool.ctx.Pipe()
        self.conn = parent
        self.proc = pool.ctx.Process(target=_worker_main, args=(child,), name=f"phevsim-gui-worker-{n}",
                                     daemon=True)
        self.proc.start()
        child.close()
        self.reader = threading.Thread(target=self._read, name=f"phevsim-gui-reader-{n}", daemon=True)
        self.reader.start()

    def _read(self):
        while True:
            try:
                msg = self.conn.recv()
            except (EOFError, OSError):
                break
            self.pool._message(self, msg)
        with self.reaping:
            self.proc.join(timeout=5)
        self.pool._worker_gone(self)

    def send(self, job: Job):
        self.job = job
        self.conn.send((job.id, job.kind, job.params))

    def stop(self):
        with self.reaping:
            if self.proc.is_alive():
                self.proc.terminate()
                self.proc.join(timeout=3)
                if self.proc.is_alive():
                    self.proc.kill()
                    self.proc.join(timeout=10)   # reaped, so that is_alive() is False on return
        self.conn.close()

    def exitcode(self):
        with self.reaping:
            return self.proc.exitcode


class WorkerPool:
    """``n_workers`` warm worker processes and a job queue (see the module docstring)."""

    KEEP_FINISHED = 200   # finished jobs remembered for their status; the oldest are forgotten

    def __init__(self, n_workers: int = 2):
        if n_workers < 1:
            raise ValueError("n_workers must be at least 1")
        self.ctx = mp.get_context("spawn")
        self.lock = threading.RLock()
        self.jobs: dict[str, Job] = {}
        self.queue: list[Job] = []
        self.closed = False
        self._ids = itertools.count(1)
        self._n = itertools.count(1)
        self.workers = [_Worker(self, next(self._n)) for _ in range(n_workers)]
        self.broken: str | None = None
        self.boot_failures = 0

    # -- queries
    def status(self, job_id: str) -> dict | None:
        with self.lock:
            j = self.jobs.get(job_id)
            if j is None:
                return None
            st = j.status()
            if j.state == QUEUED and self.broken and not self.workers:
                j.state, j.error_kind, j.error = FAILED, "internal", f"no worker could start: {self.broken}"
                j.finished = time.monotonic()
                if j in self.queue:
                    self.queue.remove(j)
                st = j.status()
            if j.state == QUEUED:
                st["position"] = self.queue.index(j) + 1 if j in self.queue else None
                st["workers_ready"] = sum(w.ready for w in self.workers)
            return st

    def take_result(self, job_id: str) -> dict | None:
        """The finished job's payload, handed over once (the pool then forgets it)."""
        with self.lock:
            j = self.jobs.get(job_id)
            if j is None or j.state != DONE:
                return None
            out, j.result = j.result, None
            return out

    # -- actions
    def submit(self, session: str, kind: str, params: dict, label: str = "") -> str:
        if kind not in KINDS:
            raise ValueError(f"unknown job kind {kind!r}")
        with self.lock:
            if self.closed:
                raise RuntimeError("the worker pool is shut down")
            job = Job(f"j{next(self._ids)}", session, kind, params, label)
            self.jobs[job.id] = job
            self.queue.append(job)
            self._forget_old()
            self._dispatch()
            return job.id

    def cancel(self, job_id: str) -> bool:
        """Cancel a queued or running job; False if it had already finished (or is unknown)."""
        with self.lock:
            j = self.jobs.get(job_id)
            if j is None or j.state in FINISHED:
                return False
            was_running = j.state == RUNNING
            j.state, j.finished = CANCELLED, time.monotonic()
            if j in self.queue:
                self.queue.remove(j)
            if was_running:
                for w in self.workers:
                    if w.job is j:
                        w.ready = False    # its reader sees the pipe close and replaces it
                        threading.Thread(target=w.stop, daemon=True).start()
            return True

    def cancel_session(self, session: str):
        with self.lock:
            for j in list(self.jobs.values()):
                if j.session == session and j.state not in FINISHED:
                    self.cancel(j.id)

    def shutdown(self):
        with self.lock:
            self.closed = True
            for j in self.queue:
                j.state, j.finished = CANCELLED, time.monotonic()
            self.queue.clear()
            workers = list(self.workers)
        for w in workers:
            try:
                w.conn.close()
            except OSError:
                pass
            w.stop()
        for w in workers:   # their readers end once the pipes close: nothing reaps a process after this returns
            w.reader.join(timeout=15)

    # -- internals (called with or without the lock; they take it)
    def _forget_old(self):
        done = [j for j in self.jobs.values() if j.state in FINISHED]
        for j in done[:max(0, len(done) - self.KEEP_FINISHED)]:
            del self.jobs[j.id]

    def _dispatch(self):
        with self.lock:
            for w in self.workers:
                if not self.queue:
                    return
                if w.ready and w.job is None:
                    job = self.queue.pop(0)
                    job.state, job.started, job.progress = RUNNING, time.monotonic(), None
                    try:
                        w.send(job)
                    except (OSError, ValueError):   # the worker died just now: its reader replaces it
                        w.ready = False
                        job.state = QUEUED
                        self.queue.insert(0, job)

    def _message(self, w: _Worker, msg):
        with self.lock:
            tag = msg[0]
            if tag == "ready":
                w.ready = True
                w.booted = True
                self.boot_failures = 0
            elif tag == "broken":
                self.broken = msg[1]
            elif tag in ("progress", "result", "error"):
                j = w.job
                if j is None or j.id != msg[1] or j.state != RUNNING:
                    return
                if tag == "progress":
                    j.progress = msg[2]
                    return
                if tag == "result":
                    j.state, j.result, j.progress = DONE, msg[2], 1.0
                else:
                    j.state, j.error_kind, j.error = FAILED, msg[2], msg[3]
                j.finished = time.monotonic()
                w.job = None
            self._dispatch()

    def _worker_gone(self, w: _Worker):
        with self.lock:
            j = w.job
            if j is not None and j.state == RUNNING:
                code = w.exitcode()
                j.state, j.error_kind, j.finished = FAILED, "internal", time.monotonic()
                j.error = (f"the worker process stopped unexpectedly (exit code {code}); "
                           "it has been restarted")
            if not w.booted and not self.closed:   # it died before it was ready: do not restart it for ever
                self.boot_failures += 1
                if self.boot_failures >= MAX_BOOT_FAILURES and not self.broken:
                    self.broken = (f"the worker processes stop before they are ready (exit code {w.exitcode()}); "
                                   "see the server's console")
            if w in self.workers:
                i = self.workers.index(w)
                if self.closed or self.broken:
                    self.workers.pop(i)
                    return
                self.workers[i] = _Worker(self, next(self._n))
