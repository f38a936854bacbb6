"""The GUI's parts without a browser: sessions and uploads, decimation, the audit's Sankey flows, the
parameter editor's checks, the worker pool (results, errors, cancel, a crashed worker), the
``phevsim gui`` command's address handling, the jobs built from the page's inputs (and where a wrong
input's message goes), and the page's groups with their callbacks."""
from __future__ import annotations

import base64
import io
import os
import signal
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import phevsim
from phevsim.vehicle import config as cfgmod
from phevsim.gui import editor as ed
from phevsim.gui import figures as F
from phevsim.gui import jobs
from phevsim.gui.sessions import SessionStore, UploadError, decode_upload, safe_name


def data_url(raw: bytes) -> str:
    return "data:application/octet-stream;base64," + base64.b64encode(raw).decode()


# ------------------------------------------------------------------------------------- sessions

def _payload(n_rows=10):
    return {"timeseries": pd.DataFrame({"time_s": np.arange(n_rows, dtype=float)}), "summary": {}}


def test_runs_per_session_are_capped_oldest_first(tmp_path):
    st = SessionStore(tmp_path / "root", max_runs=3)
    sid = st.new_id()
    runs = [st.add_run(sid, "cycle", f"r{i}", {}, _payload()) for i in range(5)]
    s = st.get(sid)
    assert list(s.runs) == [r.id for r in runs[2:]] and s.dropped == 2
    assert [r.label for r in s.runs.values()] == ["#3 r2", "#4 r3", "#5 r4"]
    other = st.new_id()
    st.add_run(other, "cycle", "x", {}, _payload())
    assert len(st.get(other).runs) == 1 and len(st.get(sid).runs) == 3   # sessions do not share runs


def test_sessions_are_capped_and_take_their_files_with_them(tmp_path):
    dropped = []
    st = SessionStore(tmp_path / "root", max_sessions=2, on_drop=dropped.append)
    a, b, c = st.new_id(), st.new_id(), st.new_id()
    _, pa = st.save_upload(a, data_url(b"time_s,speed_mps\n0,0\n1,1\n"), "c.csv", "cycles")
    st.get(b)
    st.get(c)                      # a is the one seen longest ago
    assert dropped == [a] and not pa.exists() and set(st.sessions) == {b, c}


def test_kept_bytes_are_capped_across_sessions(tmp_path):
    row = _payload(1000)["timeseries"].memory_usage(index=False).sum()
    st = SessionStore(tmp_path / "root", max_bytes=int(2.5 * row))
    a, b = st.new_id(), st.new_id()
    r1 = st.add_run(a, "cycle", "a1", {}, _payload(1000))
    st.add_run(a, "cycle", "a2", {}, _payload(1000))
    st.add_run(b, "cycle", "b1", {}, _payload(1000))     # over the budget: a's oldest goes
    assert r1.id not in st.get(a).runs and len(st.get(a).runs) == 1 and len(st.get(b).runs) == 1


def test_uploads_stay_in_the_temporary_folder(tmp_path):
    st = SessionStore(tmp_path / "root")
    sid = st.new_id()
    for name in ("../../evil.yaml", "/etc/passwd", "..\\..\\win.yaml", ".hidden", ""):
        _, path = st.save_upload(sid, data_url(b"x"), name, "vehicles")
        assert path.resolve().is_relative_to((tmp_path / "root").resolve()), name
    assert safe_name("../../evil.yaml") == "evil.yaml" and safe_name("a b;c.csv") == "a_b_c.csv"
    with pytest.raises(ValueError):
        st.save_upload(sid, data_url(b"x"), "a.csv", "../out")
    with pytest.raises(KeyError):
        st.get("../../not-an-id")
    st.cleanup()
    assert not (tmp_path / "root").exists()


def test_an_upload_over_the_limit_is_refused_before_decoding():
    with pytest.raises(UploadError, match=r"big\.csv: 1\.2 MB, over the 1 MB upload limit"):
        decode_upload(data_url(b"0" * 1_200_000), "big.csv", limit=10**6)
    assert decode_upload(data_url(b"0" * 999_000), "ok.csv", limit=10**6) == b"0" * 999_000
    with pytest.raises(UploadError, match="could not be decoded"):
        decode_upload("data:text/csv;base64,@@@@", "bad.csv")


# ------------------------------------------------------------------------------------- decimation

def test_minmax_decimation_keeps_every_bucket_extreme():
    rng = np.random.default_rng(1)
    n, k = 1_000_003, 1500
    x = np.arange(n) * 0.01
    y = rng.normal(size=n)
    y[123_456] = 40.0            # a spike must survive
    y[700_001] = np.nan
    xd, yd = F.minmax_decimate(x, y, k)
    assert len(xd) <= 2 * k + 2 and np.all(np.diff(xd) > 0)
    assert 40.0 in yd and xd[0] == x[0] and xd[-1] == x[-1]
    step = n // k
    for b in (0, 17, 1499):      # each bucket's min and max are drawn
        seg = y[b * step:(b + 1) * step]
        assert np.nanmin(seg) in yd and np.nanmax(seg) in yd
    xz, yz = F.minmax_decimate(x, y, k, x_range=(5000.0, 5010.0))
    assert len(xz) == 1003 and xz[1] == pytest.approx(5000.0) and xz[-2] == pytest.approx(5010.0)


def test_relayout_ranges():
    assert F.x_range_from_relayout({"xaxis.range[0]": 10, "xaxis.range[1]": 20}) == (10.0, 20.0)
    assert F.x_range_from_relayout({"xaxis3.range": [1, 2]}) == (1.0, 2.0)
    assert F.x_range_from_relayout({"xaxis.autorange": True}) is None
    assert F.x_range_from_relayout({"autosize": True}) is None
    assert F.x_range_from_relayout({"xaxis.range[0]": 5, "xaxis.range[1]": 1}) is None


# ------------------------------------------------------------------------------------- energy audit

COMPONENT_NODES = {"engine": ("engine", "engine (dragged)"), "clutch": ("clutch", "clutch (back-driven)"),
                   "transmission": ("transmission", "transmission (back-driven)"),
                   "front_differential": ("front differential", "front differential (back-driven)"),
                   "battery": ("battery", "battery (charging)"), "hv_wiring": ("HV wiring", "HV wiring (charging)"),
                   "inverter": ("inverter", "inverter (back-driven)"), "motor": ("motor", "motor (generating)"),
                   "reducer": ("reducer", "reducer (back-driven)"),
                   "rear_differential": ("rear differential", "rear differential (back-driven)"),
                   "dcdc": ("DC-DC",), "alternator": ("alternator",), "generator": ("generator",), "tyres": ("tyres",)}


@pytest.mark.parametrize("vehicle,soc0", [("thesis", 0.25), ("stock", None), ("series", 0.2)])
def test_sankey_books_every_loss_and_balances_the_bus(sim, vehicle, soc0):
    a = sim(vehicle, "udds", 0.01, soc0).audit.as_dict()
    links = F.sankey_links(a, floor_kwh=0.0)
    assert all(v > 0 for _, _, v, _ in links)
    for row in a["components"]:
        nodes = COMPONENT_NODES[row["component"]]
        booked = sum(v for s, t, v, k in links if s in nodes and t == "losses")
        assert booked == pytest.approx(row["loss_kwh"], abs=1e-9), row["component"]
    into_bus = sum(v for s, t, v, _ in links if t == "DC bus")
    out_of_bus = sum(v for s, t, v, _ in links if s == "DC bus")
    assert into_bus == pytest.approx(out_of_bus, rel=1e-9, abs=1e-9)
    fuel = sum(v for s, t, v, _ in links if s == "fuel")
    assert fuel == pytest.approx(a["sources_kwh"]["fuel"], abs=1e-9)
    assert F.sankey(a).data[0].type == "sankey"


# ------------------------------------------------------------------------------------- the editor

def test_editor_checks_each_field_and_blames_rules_on_their_field():
    out = ed.resolve("thesis", {"chassis.mass_kg": "50", "motor.peak_torque_nm": "abc"})
    assert out["vehicle"] is None
    assert out["errors"]["chassis.mass_kg"] == "Input should be greater than 100"
    assert "valid number" in out["errors"]["motor.peak_torque_nm"]
    out = ed.resolve("thesis", {"accessories.supply": "alternator"})
    assert "controller.mode" in out["errors"]["accessories.supply"]
    out = ed.resolve("thesis", {"accessories.supply": "alternator", "controller.mode": "cs"})
    assert out["errors"] == {} and out["vehicle"].accessories.supply == "alternator"
    out = ed.resolve("thesis", {"engine.wot_torque_nm": "[160, 165]"})
    assert "same length" in out["errors"]["engine.wot_torque_nm"]
    out = ed.resolve("thesis", {"chassis.mass_kg": ".nan"})
    assert "finite" in out["errors"]["chassis.mass_kg"]


def test_an_advancement_switched_off_moves_what_it_governs_unless_edited():
    base = phevsim.load_vehicle("thesis")
    orig = phevsim.load_vehicle("original")
    off = ed.resolve("thesis", {"advancements.brake_split": "false"})["vehicle"]
    assert off.brakes.front_share == orig.brakes.front_share != base.brakes.front_share
    kept = ed.resolve("thesis", {"advancements.brake_split": "false", "brakes.front_share": "0.8"})["vehicle"]
    assert kept.brakes.front_share == 0.8
    shown = ed.values(off)
    assert shown["advancements.brake_split"] == "false" and shown["advancements.all"] == "true"


def test_every_field_shows_a_text_that_reads_back_to_its_value():
    cfg = phevsim.load_vehicle("thesis")
    rows = ed.catalogue(cfg)
    assert len(rows) > 200 and all(r["unit"] for r in rows)
    for r in rows:
        assert ed.parse(ed.show(r["value"], r), r) == r["value"], r["path"]


def test_the_edited_vehicle_as_yaml_loads_back_identical(tmp_path):
    out = ed.resolve("thesis", {"name": "mine", "chassis.mass_kg": "2400", "advancements.regen_map": "false",
                                "thermal.initial_c": "30"})
    cfg = out["vehicle"]
    path = tmp_path / "mine.yaml"
    path.write_text(cfgmod.dump_yaml(cfg))
    assert phevsim.load_vehicle(str(path)) == cfg


# ------------------------------------------------------------------------------------- jobs

def test_every_job_kind_has_its_runner():
    assert set(jobs.KINDS) == set(jobs._RUNNERS)
    with pytest.raises(jobs.JobError, match="unknown job kind 'warp'"):
        jobs.execute("warp", {})


def test_execute_turns_library_errors_into_one_line():
    veh = phevsim.load_vehicle("thesis")
    with pytest.raises(jobs.JobError, match=r"^soc0 1.5: SOC must be between 0 and 1$") as e:
        jobs.execute("cycle", {"vehicle": veh, "cycle": "udds", "dt_s": 0.01, "soc0": 1.5})
    assert e.value.kind == "input"
    with pytest.raises(jobs.JobError, match="--mode motor"):
        jobs.execute("performance", {"vehicle": phevsim.load_vehicle("stock"), "mode": "motor", "dt_s": 0.01,
                                     "launch_target_mph": 70.0})


def _wait(pool, jid, states, timeout=180):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        st = pool.status(jid)
        if st["state"] in states:
            return st
        time.sleep(0.05)
    raise AssertionError(f"job {jid} still {pool.status(jid)}")


def test_worker_pool_runs_cancels_and_survives_a_dead_worker():
    veh = phevsim.load_vehicle("thesis")
    pool = jobs.WorkerPool(1)
    try:
        j1 = pool.submit("s", "cycle", {"vehicle": veh, "cycle": "505", "dt_s": 0.01, "soc0": 0.8}, "a")
        assert _wait(pool, j1, jobs.FINISHED)["state"] == jobs.DONE
        res = pool.take_result(j1)
        ref = phevsim.simulate(veh, "505", soc0=0.8)
        assert res["summary"] == ref.summary and pool.take_result(j1) is None
        # a long run, cancelled while it runs: its worker is replaced and the next job runs
        long = pool.submit("s", "eec", {"vehicle": veh, "dt_s": 0.0005, "trailer": True, "uf_curve": "fleet",
                                        "factors": "ecocar_reference"}, "long")
        queued = pool.submit("s", "cycle", {"vehicle": veh, "cycle": "505", "dt_s": 0.01}, "q")
        st = _wait(pool, long, (jobs.RUNNING,))
        while (pool.status(long)["progress"] or 0) <= 0:
            time.sleep(0.05)
        assert pool.cancel(queued) and pool.status(queued)["state"] == jobs.CANCELLED
        assert pool.cancel(long) and not pool.cancel(long)
        j2 = pool.submit("s", "cycle", {"vehicle": veh, "cycle": "505", "dt_s": 0.01, "soc0": 0.8}, "b")
        assert _wait(pool, j2, jobs.FINISHED)["state"] == jobs.DONE
        # a worker that dies (here: killed) fails its job with a message; the pool goes on
        j3 = pool.submit("s", "eec", {"vehicle": veh, "dt_s": 0.0005, "trailer": True, "uf_curve": "fleet",
                                      "factors": "ecocar_reference"}, "c")
        _wait(pool, j3, (jobs.RUNNING,))
        os.kill(pool.workers[0].proc.pid, signal.SIGKILL)
        st = _wait(pool, j3, jobs.FINISHED)
        assert st["state"] == jobs.FAILED and "stopped unexpectedly" in st["error"]
        j4 = pool.submit("s", "cycle", {"vehicle": veh, "cycle": "505", "dt_s": 0.01, "soc0": 1.5}, "d")
        st = _wait(pool, j4, jobs.FINISHED)
        assert st["state"] == jobs.FAILED and st["error_kind"] == "input" and "SOC must be" in st["error"]
    finally:
        last = list(pool.workers)
        pool.shutdown()
    assert last and all(not w.proc.is_alive() for w in last)
    assert pool.workers == []   # each reader saw its worker go and, the pool being closed, did not replace it


# ------------------------------------------------------------------------------------- the command

def test_gui_command_warns_off_loopback_and_prints_its_address(monkeypatch):
    import phevsim.gui as G
    import phevsim.gui.app as A
    import waitress

    class FakeGui:
        closed = False

        def __init__(self, workers):
            self.app = type("App", (), {"server": object()})()

        def close(self):
            FakeGui.closed = True

    class FakeServer:
        effective_port = 8123

        def run(self):
            raise KeyboardInterrupt

        def close(self):
            pass

    seen = {}
    monkeypatch.setattr(A, "Gui", FakeGui)
    monkeypatch.setattr(waitress, "create_server", lambda app, **kw: seen.update(kw) or FakeServer())
    out, err = io.StringIO(), io.StringIO()
    G.serve(host="0.0.0.0", port=0, workers=1, out=out, err=err)
    assert seen["host"] == "0.0.0.0" and seen["port"] == 0 and FakeGui.closed
    assert "http://0.0.0.0:8123/" in out.getvalue()
    assert "not a loopback address" in err.getvalue() and "no authentication" in err.getvalue()
    out, err = io.StringIO(), io.StringIO()
    G.serve(host="127.0.0.1", port=0, workers=1, out=out, err=err)
    assert "http://127.0.0.1:8123/" in out.getvalue() and err.getvalue() == ""
    assert G.is_loopback("localhost") and G.is_loopback("::1") and not G.is_loopback("192.0.2.1")


def test_gui_command_refuses_a_bad_port():
    import subprocess
    import sys
    exe = str(Path(sys.executable).with_name("phevsim"))
    r = subprocess.run([exe, "gui", "--port", "70000"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and r.stderr.strip() == "phevsim: error: --port 70000: must be between 0 and 65535"


# ------------------------------------------------------------------------------------- the page's jobs

class _SpecGui:
    """What the job specs ask of the GUI: the session's vehicle and its uploads."""

    def __init__(self, store, vehicle="thesis"):
        self.store, self.vehicle = store, vehicle

    def current_vehicle(self, s):
        return phevsim.load_vehicle(self.vehicle)


def _inputs(**kw):
    st = {"event": "cycle", "cycle": "udds", "speed_unit": None, "soc0": "0.9", "dt": "0.01", "output_dt": "",
          "cycle_fault": "", "perf_mode": "hybrid", "perf_traction": [], "perf_launch": "70", "eec_trailer": ["on"],
          "eec_fault": "", "eec_uf": "fleet", "eec_factors": "ecocar_reference", "val_cycle": "eec",
          "val_segments": "auto", "val_filter": "", "val_offset": "", "val_soc0": ""}
    return {**st, **kw}


def test_job_specs_carry_the_inputs_and_name_the_input_that_is_wrong(tmp_path):
    from phevsim.gui.page import FieldError
    from phevsim.gui.specs import job_spec
    store = SessionStore(root=tmp_path)
    s = store.get(store.new_id())
    gui = _SpecGui(store)
    spec = job_spec(gui, "run", s, _inputs(soc0=" 0.5 ", cycle_fault="inverter@100"))
    assert spec["label"] == "thesis · udds · SOC 0.5 · fault inverter@100" and spec["kind"] == "cycle"
    assert spec["params"]["soc0"] == 0.5 and spec["params"]["fault"] == "inverter@100"
    assert spec["public"] == {"dt_s": 0.01, "soc0": 0.5, "output_dt_s": None, "fault": "inverter@100", "cycle": "udds"}
    perf = job_spec(gui, "run", s, _inputs(event="performance", perf_mode="motor", perf_traction=["on"]))
    assert perf["label"] == "thesis · performance, motor, traction limit" and perf["params"]["launch_target_mph"] == 70
    eec = job_spec(gui, "run", s, _inputs(event="eec", eec_trailer=[]))
    assert eec["label"] == "thesis · E&EC (no trailer)" and eec["params"]["trailer"] is False
    assert job_spec(gui, "run", s, _inputs(event="four_cycle"))["label"] == "thesis · 4-cycle"
    report = job_spec(gui, "report", s, _inputs())
    assert Path(report["params"]["vehicle_file"]).name == "thesis.yaml"
    assert phevsim.load_vehicle(report["params"]["vehicle_file"]) == phevsim.load_vehicle("thesis")
    for bad, where, msg in [({"soc0": "x"}, "soc0", "the initial SOC: 'x' is not a number"),
                            ({"dt": ""}, "dt", "the time step: a number is needed"),
                            ({"output_dt": "inf"}, "output-dt", "the output interval: 'inf' is not a finite number"),
                            ({"cycle_fault": "brakes@3"}, "cycle-fault", None),
                            ({"cycle": "upload:gone"}, "cycle", "the uploaded cycle is no longer kept: upload it again")]:
        with pytest.raises(FieldError) as e:
            job_spec(gui, "run", s, _inputs(**bad))
        assert e.value.field == where and (msg is None or e.value.message == msg), (bad, e.value.message)
    with pytest.raises(FieldError, match="upload the measured log first") as e:
        job_spec(gui, "validate", s, _inputs())
    assert e.value.field == "val"
    store.cleanup()


def test_a_library_message_goes_beside_the_input_it_names():
    from phevsim.gui.run_panel import error_target
    assert error_target("--soc0 1.5: SOC must be between 0 and 1", {"kind": "cycle"}) == (
        "soc0", "1.5: SOC must be between 0 and 1")
    assert error_target("dt_s 0.7: too long", {"kind": "cycle"}) == ("dt", "0.7: too long")
    assert error_target("fault brakes@3: unknown", {"kind": "eec"})[0] == "eec-fault"
    assert error_target("fault brakes@3: unknown", {"kind": "cycle"})[0] == "cycle-fault"
    assert error_target("cycle x.csv row 3: speed is NaN", {"kind": "cycle"}) == (
        "cycle", "cycle x.csv row 3: speed is NaN")
    assert error_target("--mode warp: choose hybrid, motor or engine", {"kind": "performance"}) is None
    assert error_target("the vehicle has 2 field(s) in error", {"kind": "cycle"}) is None


def test_each_group_of_the_page_registers_its_callbacks_and_no_gui_function_is_long():
    import ast

    import phevsim.gui.app as A
    gui = A.Gui(workers=1)
    try:
        outputs = " ".join(gui.app.callback_map)
        for group_output in ("vehicle-status.children", "panel-eec.style", "finished.data", "view.children",
                             "compare-table.children", "val-result.children", "dl-vehicle.data", "upload-js.data"):
            assert group_output in outputs, group_output
    finally:
        gui.close()
    for path in Path(A.__file__).parent.glob("*.py"):
        for n in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                assert n.end_lineno - n.lineno + 1 <= 100, f"{path.name}: {n.name} is {n.end_lineno - n.lineno + 1} lines"
