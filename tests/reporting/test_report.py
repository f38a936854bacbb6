"""`phevsim report`: a self-contained HTML report (figures embedded as PNG data URIs, no external
reference, no script), with the measured-log comparison; not overwritten without --force; rendered
by a headless browser when one is installed."""
import base64
import io
import json
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from matplotlib import image as mpimg
from typer.testing import CliRunner

from phevsim.cli import app
from phevsim.reporting.report import png_data_uri, table
from test_scoreboard import eec_log

runner = CliRunner()


class Collect(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags = []          # (tag, attrs)
        self.text = []
        self.errors = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_startendtag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))

    def handle_data(self, data):
        self.text.append(data)


def parse(path: Path) -> Collect:
    p = Collect()
    p.feed(path.read_text(encoding="utf-8"))
    p.close()
    return p


def decode_png(uri: str) -> np.ndarray:
    head, b64 = uri.split(",", 1)
    assert head == "data:image/png;base64"
    raw = base64.b64decode(b64, validate=True)
    assert raw[:8] == b"\x89PNG\r\n\x1a\n"
    return mpimg.imread(io.BytesIO(raw), format="png")


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    csv, cmap = eec_log(d)
    out = d / "rep"
    r = runner.invoke(app, ["report", "--vehicle", "thesis", "--out", str(out), "--data", str(csv), "--map", str(cmap),
                            "--filter", "moving_average:3", "--json"])
    assert r.exit_code == 0, r.output
    info = json.loads(r.stdout)
    assert info["report"] == str(out / "index.html")
    return out, info


def test_report_is_self_contained(report_dir):
    out, info = report_dir
    p = parse(out / "index.html")
    tags = [t for t, _ in p.tags]
    assert "script" not in tags and "link" not in tags and "iframe" not in tags and "object" not in tags
    imgs = [a for t, a in p.tags if t == "img"]
    assert len(imgs) == info["figures"] == 5
    for t, a in p.tags:
        for k, v in a.items():
            if k == "href" and t == "a" and v.startswith("#"):
                continue                                  # the contents: links within the page
            if k in ("src", "href", "srcset", "data", "action", "poster"):
                assert v.startswith("data:image/png;base64,"), (t, k, v[:60])
            assert "http://" not in (v or "") and "https://" not in (v or "")
    html_text = (out / "index.html").read_text(encoding="utf-8")
    assert "url(" not in html_text and "@import" not in html_text
    for a in imgs:
        im = decode_png(a["src"])
        assert im.shape[0] > 200 and im.shape[1] > 500
        assert float(np.std(im[..., :3])) > 0.02          # not a blank canvas
        assert a.get("alt")


def test_report_sections_and_tables(report_dir):
    out, info = report_dir
    text = " ".join(parse(out / "index.html").text)
    for s in ("Scoreboard: the measured figures of the calibration set", "Performance events", "Emissions & Energy Consumption event",
              "Energy audit of the E&EC event", "Comparison with the measured log", "trace following: performance, hybrid",
              "trace following: E&EC", "alignment (offset = t_measured - t_simulated)", "per signal", "per segment"):
        assert s in text, s
    for s in ("0-60 mph, motor only", "CD -> CS switch", "SOC used, period 1", "AC charging efficiency",
              "rear_differential", "inverter", "closure residual", "tractive energy, positive", "city_highway_6",
              "battery_current_a", "moving_average:3", "Contents", "Plausibility warnings"):
        assert s in text, s
    rows = {r["metric"]: r for r in info["scoreboard"]}
    assert len(rows) == 13
    assert f"{rows['cd_range_km']['simulated']:.2f}" in text


def test_report_refuses_to_overwrite_without_force(report_dir, tmp_path):
    out, _ = report_dir
    index = out / "index.html"
    before = index.read_bytes()
    r = runner.invoke(app, ["report", "--out", str(out)])
    assert r.exit_code == 2 and "--force" in r.output and len(r.output.strip().splitlines()) == 1
    assert index.read_bytes() == before
    r = runner.invoke(app, ["report", "--out", str(tmp_path / "x"), "--map", "m.yaml"])
    assert r.exit_code == 2 and "--data" in r.output
    # with --force it is rewritten (here without a log: 4 figures, no comparison section)
    r = runner.invoke(app, ["report", "--out", str(out), "--force", "--vehicle", "original", "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["figures"] == 4
    text = " ".join(parse(index).text)
    assert "phevsim validation report: original" in text and "Comparison with the measured log" not in text


def test_table_escapes_and_png_uri():
    h = table(["a", "b"], [["<x>", 1.5]])
    assert "&lt;x&gt;" in h and "<x>" not in h
    with pytest.raises(ValueError):
        png_data_uri(b"GIF89a")


def _browser():
    for c in ("/usr/bin/chromium", shutil.which("chromium"), shutil.which("chromium-browser"),
              shutil.which("google-chrome")):
        if c and Path(c).exists():
            return c
    return None


@pytest.mark.skipif(_browser() is None, reason="no headless browser (/usr/bin/chromium) installed")
def test_report_renders_in_headless_chromium(report_dir, tmp_path):
    out, _ = report_dir
    shot = tmp_path / "shot.png"
    cmd = [_browser(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={tmp_path / 'profile'}",
           f"--screenshot={shot}", "--window-size=1200,4000", (out / "index.html").resolve().as_uri()]
    subprocess.run(cmd, check=True, timeout=120, capture_output=True)
    im = mpimg.imread(shot)
    assert im.shape[0] >= 3000 and im.shape[1] >= 1000
    rgb = im[..., :3]
    assert float(np.std(rgb)) > 0.05
    assert float(np.mean(rgb.min(axis=-1) < 0.9)) > 0.02         # a visible share of non-white pixels


def test_the_report_plots_every_compared_signal_eight_a_figure(tmp_path):
    """A log with 11 mapped channels: the report's comparison plots all 11, in two figures (1-8, 9-11),
    and its per-signal table has a row for each."""
    import pandas as pd
    import yaml
    import phevsim
    ts = phevsim.simulate("thesis", "505", output_dt_s=0.1).timeseries
    names = ["speed_mps", "gear", "battery_current_a", "battery_voltage_v", "soc", "motor_torque_nm",
             "motor_speed_rpm", "motor_temp_c", "inverter_temp_c", "coolant_temp_c", "engine_speed_rpm"]
    log = pd.DataFrame({"t": ts.time_s, **{f"col {i}": ts[n] for i, n in enumerate(names)}})
    csv = tmp_path / "log.csv"
    log.to_csv(csv, index=False)
    cmap = tmp_path / "map.yaml"
    cmap.write_text(yaml.safe_dump({"time": {"column": "t", "unit": "s"},
                                    "channels": {n: f"col {i}" for i, n in enumerate(names)}}))
    out = tmp_path / "rep"
    r = runner.invoke(app, ["report", "--vehicle", "thesis", "--out", str(out), "--data", str(csv), "--map", str(cmap),
                            "--cycle", "505", "--json"])
    assert r.exit_code == 0, r.output
    p = parse(out / "index.html")
    alts = [a.get("alt", "") for t, a in p.tags if t == "img"]
    assert "measured against simulated traces 1-8" in alts and "measured against simulated traces 9-11" in alts
    text = " ".join(p.text)
    assert all(n in text for n in names)


def test_the_report_ends_with_a_design_studys_section(tmp_path):
    """`phevsim report --study DIR` embeds the study's section (its inputs, Monte Carlo table and plots, as
    data URIs) after the report's own, listed in the contents; a folder that holds no study is one line, exit 2,
    before anything runs."""
    from distributed import Client, LocalCluster
    from phevsim.studies.cluster import QUIET_SCHEDULER
    from phevsim.studies.runner import run_study
    spec = {"name": "mass_mc", "vehicle": "thesis", "events": [{"type": "cycle", "cycle": "505", "dt_s": 0.1}],
            "outputs": ["505.electric_wh_per_km"], "inputs": {"chassis.mass_kg": {"dist": "normal", "mean": 2250, "sd": 60}},
            "sampling": {"method": "random", "samples": 6, "seed": 3}, "analysis": ["monte_carlo"]}
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None,
                      scheduler_kwargs=QUIET_SCHEDULER) as cluster, Client(cluster) as client:
        st = run_study(spec, client=client, out=tmp_path / "study")
    section = (st.out_dir / "_analysis" / "section.html").read_text(encoding="utf-8")
    n_study = section.count("<img ")
    assert n_study >= 1 and "Monte Carlo" in section
    bad = runner.invoke(app, ["report", "--vehicle", "thesis", "--out", str(tmp_path / "r0"), "--study", str(tmp_path)])
    assert bad.exit_code == 2 and "--study" in bad.output and "_analysis" in bad.output
    assert not (tmp_path / "r0" / "index.html").exists()
    out = tmp_path / "rep"
    r = runner.invoke(app, ["report", "--vehicle", "thesis", "--out", str(out), "--study", str(st.out_dir), "--json"])
    assert r.exit_code == 0, r.output
    info = json.loads(r.stdout)
    html = (out / "index.html").read_text(encoding="utf-8")
    assert '<a href="#study">Design study</a>' in html and '<section id="study">' in html
    assert section.strip() in html and "mass_mc" in html
    p = parse(out / "index.html")
    assert len([a for t, a in p.tags if t == "img"]) == info["figures"] >= n_study + 3
