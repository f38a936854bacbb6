"""A 1-hour, 100 Hz, 50-signal log imports in seconds (CSV and MDF4). Times are printed, not asserted."""
from __future__ import annotations

import time

import numpy as np
import pytest

from phevsim import validation as v

N = 360_000           # 1 h at 100 Hz
N_SIGNALS = 50


@pytest.fixture(scope="module")
def big(tmp_path_factory):
    d = tmp_path_factory.mktemp("big")
    t = np.arange(N) / 100.0
    rng = np.random.default_rng(0)
    data = {f"Sig{j:02d} [A]": np.round(100.0 * np.sin(t / (10.0 + j)) + rng.normal(size=N), 4)
            for j in range(N_SIGNALS)}
    return d, t, data


def test_one_hour_100hz_50_signal_csv(big, capsys):
    import pyarrow as pa
    import pyarrow.csv as pc

    d, t, data = big
    pc.write_csv(pa.table({"Time [s]": t, **data}), str(d / "big.csv"))
    cmap = {"time": {"column": "Time [s]"}, "channels": {f"signal{j:02d}_a": f"Sig{j:02d} [A]" for j in range(N_SIGNALS)}}
    t0 = time.perf_counter()
    df = v.load_measured(d / "big.csv", cmap)
    dt = time.perf_counter() - t0
    with capsys.disabled():
        print(f"\n[validation] 1 h x 100 Hz x 50 signals CSV ({(d / 'big.csv').stat().st_size / 1e6:.0f} MB): "
              f"imported in {dt:.2f} s")
    assert df.shape == (N, N_SIGNALS + 1)
    assert np.array_equal(df["time_s"].to_numpy(), t)
    assert np.allclose(df["signal07_a"].to_numpy(), data["Sig07 [A]"])
    assert df.attrs["source"]["native_rate_hz"] == 100.0


def test_one_hour_100hz_50_signal_mdf4(big, capsys):
    from asammdf import MDF, Signal

    d, t, data = big
    mdf = MDF(version="4.10")
    mdf.append([Signal(data[f"Sig{j:02d} [A]"], t, name=f"Sig{j:02d}", unit="A") for j in range(N_SIGNALS)])
    mdf.save(str(d / "big.mf4"), overwrite=True)
    mdf.close()
    cmap = {"channels": {f"signal{j:02d}_a": f"Sig{j:02d}" for j in range(N_SIGNALS)}}
    t0 = time.perf_counter()
    df = v.load_measured(d / "big.mf4", cmap, chunk_rows=100_000)
    dt = time.perf_counter() - t0
    with capsys.disabled():
        print(f"\n[validation] 1 h x 100 Hz x 50 signals MDF4 ({(d / 'big.mf4').stat().st_size / 1e6:.0f} MB): "
              f"imported in {dt:.2f} s")
    assert df.shape == (N, N_SIGNALS + 1)
    assert np.allclose(df["time_s"].to_numpy(), t)
    assert np.array_equal(df["signal42_a"].to_numpy(), data["Sig42 [A]"])
