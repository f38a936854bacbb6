"""A study's results folder: nothing finished is lost.

    DIR/study.json          what the study is (its fingerprint, sample count, inputs, outputs)
    DIR/design.parquet      the samples' inputs, written before the first sample runs
    DIR/parts/part-*.parquet  the finished samples, one file per finished batch, each written under a
                            temporary name and moved into place (os.replace), so a killed study leaves
                            whole parts only
    DIR/results.parquet     every sample, merged from the parts when the study ends (also atomic)

Columns of the results: ``sample``, one per input (its ``section.field``), one per output
(``EVENT.KEY``), ``status`` ("ok" or "failed"), ``error`` (the one-line message of a failed
sample), ``run_time_s`` (the sample's own time on its worker) and ``worker`` (its address).
"""
from __future__ import annotations

import json
import os
import uuid
from pathlib import Path

import numpy as np
import pandas as pd

from .spec import StudyError

META = "study.json"
DESIGN = "design.parquet"
PARTS = "parts"
RESULTS = "results.parquet"


def atomic_write_bytes(path: Path, data: bytes):
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def atomic_parquet(df: pd.DataFrame, path: Path):
    import io
    buf = io.BytesIO()
    df.to_parquet(buf, index=False)
    atomic_write_bytes(path, buf.getvalue())


def atomic_text(path: Path, text: str):
    atomic_write_bytes(path, text.encode("utf-8"))


class Store:
    """The results folder of one study."""

    def __init__(self, out_dir, inputs: list[str], outputs: list[str]):
        self.dir = Path(out_dir)
        self.parts = self.dir / PARTS
        self.inputs = list(inputs)
        self.outputs = list(outputs)

    # ---- opening -----------------------------------------------------------------------------------
    def open(self, meta: dict, design: pd.DataFrame, resume: bool, force: bool) -> None:
        """Start a new study in the folder, or (``resume``) continue the one it holds, refusing a folder
        that holds another study, or this one run with other settings."""
        meta_path = self.dir / META
        if self.dir.exists() and not self.dir.is_dir():
            raise StudyError(f"--out {self.dir}: is a file, not a folder")
        if resume:
            for tmp in self.dir.glob(".*.tmp"):
                tmp.unlink(missing_ok=True)   # a merged table that was being written when the study stopped
            if not meta_path.exists():
                raise StudyError(f"--resume: {self.dir} holds no study to resume (no {META})")
            old = json.loads(meta_path.read_text(encoding="utf-8"))
            for k in ("fingerprint", "samples", "method"):
                if old.get(k) != meta.get(k):
                    what = {"fingerprint": "the study file (or the vehicle or cycle files it names) changed",
                            "samples": f"it was started with {old.get('samples')} samples, not {meta.get('samples')}",
                            "method": "its sampling method changed"}[k]
                    raise StudyError(f"--resume: {self.dir} holds this study run otherwise: {what}; "
                                     "resume with the same settings, or start it in a new --out folder")
            return
        if meta_path.exists() or (self.dir / RESULTS).exists() or (self.parts.exists() and any(self.parts.iterdir())):
            if not force:
                raise StudyError(f"--out {self.dir}: holds a study already; pass --resume to continue it "
                                 "or --force to start it again (its results are then deleted)")
            self.clear()
        self.parts.mkdir(parents=True, exist_ok=True)
        atomic_parquet(design, self.dir / DESIGN)
        atomic_text(meta_path, json.dumps(meta, indent=2) + "\n")

    def clear(self):
        for p in ([self.dir / RESULTS, self.dir / DESIGN, self.dir / META]
                  + (list(self.parts.glob("*")) if self.parts.exists() else [])):
            if p.is_file():
                p.unlink()

    # ---- parts ---------------------------------------------------------------------------------------
    def write_part(self, frame: pd.DataFrame) -> Path:
        self.parts.mkdir(parents=True, exist_ok=True)
        s = frame["sample"]
        path = self.parts / f"part-{int(s.min()):07d}-{int(s.max()):07d}-{uuid.uuid4().hex[:8]}.parquet"
        atomic_parquet(frame, path)
        return path

    def read_parts(self) -> pd.DataFrame | None:
        files = sorted(self.parts.glob("part-*.parquet")) if self.parts.exists() else []
        for tmp in self.parts.glob(".*.tmp") if self.parts.exists() else []:
            tmp.unlink(missing_ok=True)   # a part that was being written when the study stopped
        if not files:
            return None
        df = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        return df.drop_duplicates("sample", keep="first")

    def done_samples(self) -> set:
        df = self.read_parts()
        return set() if df is None else set(int(x) for x in df["sample"])

    # ---- the table -------------------------------------------------------------------------------------
    def frame(self, design: pd.DataFrame, records: list[dict]) -> pd.DataFrame:
        """Records from the workers (sample, outputs, status, error, run_time_s, worker) joined to their
        inputs from the design, in the table's column order and types."""
        if not records:
            out = design.iloc[:0].copy()
            for o in self.outputs:
                out[o] = pd.Series(dtype=np.float64)
            for c, t in (("status", object), ("error", object), ("run_time_s", np.float64), ("worker", object)):
                out[c] = pd.Series(dtype=t)
            return out
        samples = np.fromiter((r["sample"] for r in records), np.int64, len(records))
        pos = np.searchsorted(design["sample"].to_numpy(), samples)   # the design is sorted by sample
        cols = {"sample": samples}
        for c in design.columns[1:]:
            cols[c] = design[c].to_numpy()[pos]
        for o in self.outputs:
            cols[o] = np.array([np.nan if r[o] is None else r[o] for r in records], np.float64)
        cols["status"] = np.array([r["status"] for r in records], object)
        cols["error"] = np.array([r["error"] for r in records], object)
        cols["run_time_s"] = np.array([r["run_time_s"] for r in records], np.float64)
        cols["worker"] = np.array([r["worker"] for r in records], object)
        return pd.DataFrame(cols)

    def merge(self, design: pd.DataFrame) -> pd.DataFrame:
        """Every finished sample, sorted by sample, written to results.parquet."""
        df = self.read_parts()
        if df is None:
            df = self.frame(design, [])
        df = df.sort_values("sample", kind="stable").reset_index(drop=True)
        atomic_parquet(df, self.dir / RESULTS)
        return df


def load_results(out_dir) -> pd.DataFrame:
    """The merged results of a finished study (results.parquet), or the parts of an unfinished one."""
    d = Path(out_dir)
    if (d / RESULTS).exists():
        return pd.read_parquet(d / RESULTS)
    meta = json.loads((d / META).read_text(encoding="utf-8")) if (d / META).exists() else {}
    df = Store(d, meta.get("inputs", []), meta.get("outputs", [])).read_parts()
    if df is None:
        raise StudyError(f"{d}: no results yet")
    return df.sort_values("sample").reset_index(drop=True)
