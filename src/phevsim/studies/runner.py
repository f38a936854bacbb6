"""Running a study on dask.distributed.

``run_study(STUDY.yaml, samples=None, workers=None, scheduler=None, out=None, resume=False)``:

1. the study file is checked and its design drawn (``samplers.design``);
2. the results folder is opened (``storage.Store``, which describes the folder's layout): a new study
   writes its description and design first; ``resume`` reads the finished samples from the folder and
   runs only the others;
3. a ``LocalCluster`` of ``workers`` single-threaded worker processes (default: the machine's cores) is
   started, or the client connects to an existing scheduler (``scheduler="tcp://HOST:PORT"``);
   every worker must run the same phevsim as the client (its version and a hash of its source files,
   :func:`version_fingerprint`), else the study is refused with the worker named; each worker then
   loads (or compiles) the kernel once;
4. the samples go out in batches (many samples per task: a worker keeps the study's fixed parts
   between them, ``events.Context``); each finished batch is written as a part file at once, with a
   progress bar and ETA;
5. the parts are merged into ``results.parquet`` (``pandas.read_parquet(DIR)`` reads the folder as the
   table) and the study's analyses run (``analysis``), written to ``DIR/_analysis/``.
"""
from __future__ import annotations

import json
import math
import time
from pathlib import Path

import pandas as pd

from ..errors import InputError
from ..reporting.atomic import write_text
from ..reporting.jsonsafe import clean
from .cluster import VersionMismatch, _worker_name, _worker_version, check_workers, open_client, version_fingerprint
from .samplers import design as make_design
from .samplers import sample_count
from .spec import Study, StudyError, load_study
from .storage import SUMMARY, Store, StudyResult, default_out

_CONTEXTS: dict = {}


def run_batch(payload: dict, client_version: str, rows: list) -> list[dict]:
    """A worker task: run the samples ``rows`` ([(sample, {input: value})]) of the study ``payload``;
    one record per sample: sample, the outputs, status, error, run_time_s, worker."""
    mine = _worker_version()
    if mine != client_version:
        raise VersionMismatch(f"worker {_worker_name()} runs phevsim {mine}, the client {client_version}")
    from .events import Context, run_sample
    ctx = _CONTEXTS.get(payload["fingerprint"])
    if ctx is None:
        _CONTEXTS.clear()
        ctx = _CONTEXTS[payload["fingerprint"]] = Context(payload)
    worker = _worker_name()
    out = []
    for sample, inputs in rows:
        t0 = time.perf_counter()
        outputs, status, error = run_sample(ctx, inputs)
        rec = {"sample": int(sample), **outputs, "status": status, "error": error,
               "run_time_s": time.perf_counter() - t0, "worker": worker}
        out.append(rec)
    return out


def batch_size_for(study: Study, n_todo: int, n_workers: int) -> int:
    """Samples per worker task, unless the study file sets ``batch_size``. Samples of seconds (an E&EC,
    a 4-cycle, a performance event) go in batches of at most 4, about 8 per worker, so that a stopped
    study loses little and the workers finish together; samples of milliseconds (a cycle run, the
    test function) in about 4 batches per worker, so that dispatching tasks and writing parts costs
    little beside them."""
    if study.spec.batch_size is not None:
        return study.spec.batch_size
    w = max(n_workers, 1)
    if any(e.type in ("eec", "four_cycle", "performance") for e in study.events):
        return max(1, min(4, math.ceil(n_todo / (8 * w))))
    return max(1, min(2048 if study.is_ishigami else 256, math.ceil(n_todo / (4 * w))))


def _batches(todo: list, size: int) -> list:
    return [todo[i:i + size] for i in range(0, len(todo), size)]


def run_study(source, samples: int | None = None, workers: int | None = None, scheduler: str | None = None,
              out=None, resume: bool = False, force: bool = False, progress: bool = False, console=None,
              processes: bool = True, client=None) -> StudyResult:
    """Run a study file (or a checked :class:`Study`) and return its table and analyses.

    ``samples`` replaces the file's ``sampling.samples``; ``workers`` the LocalCluster's size;
    ``scheduler`` an existing cluster's address; ``out`` the results folder (default results/NAME);
    ``resume`` continues a study the folder holds; ``force`` starts it again there; ``progress`` shows
    a rich progress bar on ``console``; ``client``: an already connected dask client to use."""
    study = load_study(source)
    if scheduler is not None and workers is not None:
        raise StudyError("--workers and --scheduler: the cluster at --scheduler has its own workers")
    if study.spec.calibrate is not None:
        if samples is not None or resume:
            raise StudyError(f"{'--samples' if samples is not None else '--resume'}: a calibration's size is its "
                             "calibrate.budget, and it starts afresh (its evaluations are kept in evaluations.parquet)")
        from .calibrate import run_calibration
        return run_calibration(study, workers=workers, scheduler=scheduler, out=out, force=force,
                               progress=progress, console=console, processes=processes, client=client)
    if samples is not None and samples < 1:
        raise StudyError(f"--samples {samples}: at least 1")
    if samples is not None and study.method == "grid":
        raise StudyError("--samples: a grid's size is the product of its inputs' levels")
    t0 = time.perf_counter()
    des, unit = make_design(study, samples)
    out_dir = Path(out) if out is not None else default_out(study)
    store = Store(out_dir, study.input_paths, study.outputs)
    meta = {"study": study.spec.name, "file": study.label, "fingerprint": study.fingerprint(),
            "method": study.method, "samples": sample_count(study, samples) if study.method != "grid" else len(des),
            "rows": len(des), "inputs": study.input_paths, "outputs": study.outputs,
            "phevsim": version_fingerprint()}
    store.open(meta, des, resume=resume, force=force)
    done = store.done_samples() if resume else set()
    todo = [int(s) for s in des["sample"] if int(s) not in done]
    computed = failed = 0
    n_workers = 0
    compute_s = 0.0
    if todo:
        own = client is None
        cluster = None
        if own:
            client, cluster, n_workers = open_client(workers, scheduler, processes)
        else:
            n_workers = len(client.scheduler_info()["workers"])
        try:
            check_workers(client, compile_kernel=not study.is_ishigami)
            t1 = time.perf_counter()
            computed, failed = _run_batches(client, study, des, store, todo, n_workers, progress, console)
            compute_s = time.perf_counter() - t1
        finally:
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
    table = store.merge(des)
    res = StudyResult(study, table, out_dir, computed=computed, reused=len(done),
                      failed=int((table["status"] == "failed").sum()), elapsed_s=time.perf_counter() - t0,
                      compute_s=compute_s, workers=n_workers)
    from .analysis import run_analyses
    res.analyses, res.files = run_analyses(study, table, unit, store.analysis_dir)
    write_text(out_dir / SUMMARY, json.dumps(clean(res.as_dict()), indent=2) + "\n")
    return res


def _run_batches(client, study: Study, des: pd.DataFrame, store: Store, todo: list, n_workers: int,
                 progress: bool, console) -> tuple[int, int]:
    from distributed import as_completed
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                               TimeRemainingColumn)
    payload = study.worker_payload()
    mine = version_fingerprint()
    by_sample = des.set_index("sample")
    from .samplers import value_of
    batches = _batches(todo, batch_size_for(study, len(todo), n_workers))
    futures = []
    for b in batches:
        rows = [(s, {p: value_of(by_sample.at[s, p]) for p in study.input_paths}) for s in b]
        futures.append(client.submit(run_batch, payload, mine, rows, pure=False))
    computed = failed = 0
    with Progress(TextColumn(f"study {study.spec.name}"), BarColumn(), MofNCompleteColumn(),
                  TextColumn("samples"), TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                  console=console, transient=True, disable=not progress) as prog:
        task = prog.add_task("run", total=len(todo))
        try:
            for fut in as_completed(futures):
                try:
                    records = fut.result()
                except VersionMismatch as e:
                    raise StudyError(f"{e}: start the workers from the same phevsim installation as the client") from None
                except InputError:
                    raise
                except Exception as e:   # a worker lost (killed, out of memory): the finished parts are kept
                    raise StudyError(f"a batch of the study could not run ({type(e).__name__}: "
                                     f"{' '.join(str(e).split())}); the finished samples are kept in "
                                     f"{store.dir}, --resume continues") from None
                store.write_part(store.frame(des, records))
                computed += len(records)
                failed += sum(1 for r in records if r["status"] != "ok")
                prog.update(task, advance=len(records))
        finally:
            for f in futures:
                if not f.done():
                    f.cancel()
    return computed, failed
