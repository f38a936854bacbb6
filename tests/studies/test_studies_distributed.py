"""Studies in real processes: a study killed with SIGKILL and resumed, and a study on a cluster started
by hand (a `dask scheduler` and two `dask worker` processes on localhost): each table equals an
uninterrupted run's on sample, the inputs, the outputs and status."""
import copy
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import psutil
import pytest
import yaml

from phevsim.studies import run_study

from entry_point import _entry_point
from studies_common import COMPARED, UDDS_STUDY, client  # noqa: F401

KILL_STUDY = copy.deepcopy(UDDS_STUDY)
KILL_STUDY.update(name="killed", events=[{"type": "cycle", "cycle": "udds", "dt_s": 0.01, "soc0": 0.9}],
                  sampling={"method": "lhs", "samples": 36, "seed": 11}, batch_size=2)


def _env():
    env = dict(os.environ)
    env.pop("NUMBA_DISABLE_JIT", None)
    return env


def _stop(procs):
    """End the processes this test started (and what they started), by their ids."""
    alive = []
    for p in procs:
        try:
            alive += [p, *p.children(recursive=True)]
        except psutil.NoSuchProcess:
            pass
    for p in alive:
        try:
            p.terminate()
        except psutil.NoSuchProcess:
            pass
    _, left = psutil.wait_procs(alive, timeout=10)
    for p in left:
        try:
            p.kill()
        except psutil.NoSuchProcess:
            pass


def test_a_study_killed_halfway_resumes_without_recomputing_a_finished_sample(client, tmp_path):  # noqa: F811
    path = tmp_path / "killed.yaml"
    path.write_text(yaml.safe_dump(KILL_STUDY))
    out = tmp_path / "out"
    cmd = _entry_point() + ["study", str(path), "--workers", "1", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env())
    ps = psutil.Process(proc.pid)
    parts = out / "parts"
    family = []
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 240:
            family = ps.children(recursive=True)
            if parts.exists() and len(list(parts.glob("part-*.parquet"))) >= 4:
                break
            assert proc.poll() is None, "the study ended before it could be killed"
            time.sleep(0.05)
        else:
            pytest.fail("no part file within 240 s")
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(30)
    finally:
        _stop([ps, *family])
    kept = pd.concat([pd.read_parquet(p) for p in parts.glob("part-*.parquet")], ignore_index=True)
    assert 8 <= len(kept) < 36 and len(pd.read_parquet(out / "results.parquet")) == 0   # not merged
    # the killed study's folder reads (as a parquet dataset) as its finished samples, each once
    folder = pd.read_parquet(out)
    assert folder["sample"].is_unique and sorted(folder["sample"]) == sorted(kept["sample"])
    resumed = run_study(str(path), out=out, resume=True, client=client)
    assert resumed.reused == len(kept) and resumed.computed == 36 - len(kept)
    t = resumed.table
    assert list(t["sample"]) == list(range(36)) and (t["status"] == "ok").all()
    # the finished samples were not run again: their own run time and worker are the killed run's
    before = kept.set_index("sample").sort_index()
    after = t.set_index("sample").loc[before.index]
    assert after["run_time_s"].equals(before["run_time_s"]) and after["worker"].equals(before["worker"])
    assert not after["worker"].str.startswith("inproc://").any()
    whole = run_study(str(path), out=tmp_path / "whole", client=client)
    assert t[COMPARED].equals(whole.table[COMPARED])
    # and so do the folders: the resumed one reads as the uninterrupted one (but for run times and workers)
    a, b = (pd.read_parquet(d).sort_values("sample", ignore_index=True).drop(columns=["run_time_s", "worker"])
            for d in (out, tmp_path / "whole"))
    assert len(a) == 36 and a["sample"].is_unique and a.equals(b)
    assert not parts.exists()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_same_study_on_a_scheduler_and_two_workers_started_by_hand(client, tmp_path):  # noqa: F811
    dask = str(Path(sys.executable).parent / "dask")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env())]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen([dask, "worker", addr, "--nthreads", "1", "--nworkers", "1",
                                           "--host", "127.0.0.1", "--no-dashboard"],
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=_env()))
        from distributed import Client
        deadline = time.monotonic() + 120
        while True:
            try:
                with Client(addr, timeout="5s") as c:
                    c.wait_for_workers(2, timeout=max(1.0, deadline - time.monotonic()))
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.5)
        path = tmp_path / "udds4.yaml"
        path.write_text(yaml.safe_dump(UDDS_STUDY))
        r = subprocess.run(_entry_point() + ["study", str(path), "--scheduler", addr, "--out", str(tmp_path / "remote"),
                                             "--json"], capture_output=True, text=True, timeout=600, env=_env())
        assert r.returncode == 0, r.stderr
        remote = pd.read_parquet(tmp_path / "remote")
        assert len(set(remote["worker"])) == 2 and remote["worker"].str.startswith("tcp://127.0.0.1:").all()
        local = run_study(str(path), out=tmp_path / "local", client=client)
        assert remote[COMPARED].equals(local.table[COMPARED])
        bad = subprocess.run(_entry_point() + ["study", str(path), "--scheduler", addr, "--workers", "2", "--out",
                                               str(tmp_path / "bad")], capture_output=True, text=True, timeout=120,
                             env=_env(), cwd=tmp_path)
        assert bad.returncode == 2 and "--workers and --scheduler" in bad.stderr, bad.stderr
        assert not (tmp_path / "bad").exists()
    finally:
        _stop([psutil.Process(p.pid) for p in procs if p.poll() is None])


def test_a_200_sample_latin_hypercube_from_the_command_line_on_a_2_worker_local_cluster(tmp_path):
    # 4 parameters on UDDS, `phevsim study --workers 2` (a LocalCluster of 2 worker processes), its Parquet
    # table; 3 samples picked at random equal `phevsim run --set ...` of their values
    import json
    import random
    spec = copy.deepcopy(UDDS_STUDY)
    spec.update(name="lhs200", sampling={"method": "lhs", "samples": 200, "seed": 5})
    path = tmp_path / "lhs200.yaml"
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "out"
    p = subprocess.run(_entry_point() + ["study", str(path), "--workers", "2", "--out", str(out)],
                       capture_output=True, text=True, env=_env(), timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    t = pd.read_parquet(out / "results.parquet")
    assert list(t["sample"]) == list(range(200)) and (t["status"] == "ok").all()
    assert t["worker"].nunique() == 2 and t["worker"].str.startswith("tcp://").all()   # two processes
    for s in random.Random(2).sample(range(200), 3):
        row = t.set_index("sample").loc[s]
        sets = [f"{k}={float(row[k])!r}" for k in spec["inputs"]]   # (repr: the float to the last bit)
        run = subprocess.run(_entry_point() + ["run", "--vehicle", "thesis", "--cycle", "udds", "--dt", "0.1",
                                               "--soc0", "0.9", "--json"]
                             + [a for kv in sets for a in ("--set", kv)],
                             capture_output=True, text=True, env=_env(), timeout=300)
        assert run.returncode == 0, run.stderr[-2000:]
        summary = json.loads(run.stdout)
        for o in spec["outputs"]:
            assert row[o] == summary[o.split(".", 1)[1]], (s, o, row[o], summary[o.split(".", 1)[1]])


def test_the_progress_bar_shows_the_samples_done_and_an_eta(client, tmp_path):  # noqa: F811
    import io

    from rich.console import Console
    buf = io.StringIO()
    console = Console(file=buf, force_terminal=True, width=140)
    spec = copy.deepcopy(UDDS_STUDY)
    spec.update(name="progress", sampling={"method": "lhs", "samples": 40, "seed": 3}, batch_size=2)
    res = run_study(spec, out=tmp_path / "out", client=client, progress=True, console=console)
    assert res.computed == 40
    import re
    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", buf.getvalue())   # (without the terminal's colours)
    assert "study progress" in text, text[-500:]
    # the bar redrawn as batches finish: samples done of 40, a time elapsed and an ETA
    done = {int(m) for m in re.findall(r"(\d+)/40 samples \d+:\d\d:\d\d ETA \d+:\d\d:\d\d", text)}
    assert 40 in done and any(0 < k < 40 for k in done), text[-500:]
