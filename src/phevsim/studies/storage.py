"""A study's results folder: a parquet dataset of its samples, and nothing finished is lost.

``pandas.read_parquet(DIR)`` (pyarrow's dataset discovery) reads the folder itself as the study's
table: every finished sample once. pyarrow skips every file and folder whose name starts with ``_`` or
``.``, so everything that is not a table of samples is kept under such names:

    DIR/_study.json           what the study is (its fingerprint, sample count, inputs, outputs);
                              written first: it marks the folder as this study's
    DIR/_design.parquet       every sample's inputs, written before the first sample runs
    DIR/results.parquet       the merged samples: empty (the table's columns, no row) until the study
                              ends, then every sample, sorted by sample
    DIR/parts/part-*.parquet  the finished samples of a study that is running or was stopped, one file
                              per finished batch; merged into results.parquet when the study ends
    DIR/_summary.json         what ``phevsim study --json`` prints
    DIR/_analysis/            the analyses: analysis.json, the CSVs, plots/*.png, report.html, section.html

Every file is written under a temporary name (``.NAME.*.tmp``, skipped by pyarrow) and moved into
place with :func:`os.replace`, so a killed study leaves whole files only. Every table has the same
parquet schema (the design's column types; float64 outputs and run time; strings for status, error
and worker), so the parts of a killed study read together. At the end the study writes the merged
``results.parquet`` first and only then moves ``parts/`` out of the dataset (one rename, to
``_parts.merged/``, then deleted): a merge interrupted between the two steps loses nothing, and
:func:`read_samples` (what ``load_results`` and ``--resume`` read) takes a sample from
``results.parquet`` before its part, so it counts it once; ``--resume`` then finishes the merge.

A folder of the earlier layout (``study.json``, ``design.parquet``, ``parts/``, ``results.parquet``
and the analyses beside them) is moved to this one by ``--resume`` (:meth:`Store.migrate`), and then
continues as usual.

Columns of the results: ``sample``, one per input (its ``section.field``), one per output
(``EVENT.KEY``), ``status`` ("ok" or "failed"), ``error`` (the one-line message of a failed
sample), ``run_time_s`` (the sample's own time on its worker) and ``worker`` (its address).
"""
from __future__ import annotations

import io
import json
import os
import shutil
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .spec import Study, StudyError

META = "_study.json"
DESIGN = "_design.parquet"
SUMMARY = "_summary.json"
ANALYSIS = "_analysis"
SECTION = "section.html"   # in ANALYSIS: the study's section alone, which `phevsim report --study DIR` embeds
PARTS = "parts"
MERGED_PARTS = "_parts.merged"
RESULTS = "results.parquet"
EXTRA = ("status", "error", "run_time_s", "worker")

# the earlier layout: everything beside the table (moved by Store.migrate, removed by --force)
OLD_META = "study.json"
OLD_DESIGN = "design.parquet"
OLD_SUMMARY = "summary.json"
OLD_ANALYSIS_FILES = ("analysis.json", "monte_carlo.csv", "monte_carlo_convergence.csv", "sobol.csv", "morris.csv",
                      "pareto_front.csv", "report.html")
OLD_PLOTS = ("sweep.png", "monte_carlo.png", "monte_carlo_convergence.png", "sobol.png", "morris.png",
             "pareto.png", "calibration.png")
# a calibration's folder (studies.calibrate): its evaluations are the dataset
CAL_VEHICLE = "_vehicle.yaml"
CAL_EVALUATIONS = "evaluations.parquet"
OLD_CAL_FILES = ("vehicle.yaml", "calibration.json", "calibration.csv", "figures.csv")


def _fsync_dir(path: Path):
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write_bytes(path: Path, data: bytes):
    tmp = path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def atomic_parquet(df: pd.DataFrame, path: Path, schema: pa.Schema | None = None):
    """``df`` as a parquet file at ``path``, atomically; with ``schema``, in exactly those column types
    (and no pandas metadata, so that every file of the folder reads back alike)."""
    buf = io.BytesIO()
    if schema is None:
        df.to_parquet(buf, index=False)
    else:
        try:
            table = pa.Table.from_pandas(df, schema=schema, preserve_index=False)
        except (pa.ArrowInvalid, pa.ArrowTypeError, KeyError) as e:
            raise StudyError(f"{path}: its samples do not fit the study's columns ({' '.join(str(e).split())})") from None
        pq.write_table(table.replace_schema_metadata(None), buf)
    atomic_write_bytes(path, buf.getvalue())


def atomic_text(path: Path, text: str):
    atomic_write_bytes(path, text.encode("utf-8"))


def results_schema(design: pd.DataFrame, outputs: list[str]) -> pa.Schema:
    """The parquet schema of every table of the study: the design's columns in their types (``sample``
    int64, each input float64, bool or string), the outputs float64, then status, error, run_time_s and
    worker."""
    base = pa.Schema.from_pandas(design, preserve_index=False)
    fields = []
    for c in design.columns:
        f = base.field(c)
        t = pa.string() if pa.types.is_large_string(f.type) or pa.types.is_null(f.type) else f.type
        fields.append(pa.field(c, t))
    fields += [pa.field(o, pa.float64()) for o in outputs]
    fields += [pa.field("status", pa.string()), pa.field("error", pa.string()),
               pa.field("run_time_s", pa.float64()), pa.field("worker", pa.string())]
    return pa.schema(fields)


def _read(path: Path) -> pd.DataFrame:
    return pd.read_parquet(path)


def read_samples(out_dir) -> pd.DataFrame | None:
    """The finished samples of a folder, each once, sorted by sample: ``results.parquet`` and the part
    files, a sample found in both (a merge interrupted after writing results.parquet) taken from
    results.parquet. None when the folder holds neither. It only reads (a study writing into the folder
    meanwhile is not disturbed)."""
    d = Path(out_dir)
    parts = d / PARTS
    files = ([d / RESULTS] if (d / RESULTS).is_file() else []) + (sorted(parts.glob("part-*.parquet"))
                                                                  if parts.is_dir() else [])
    if not files:
        return None
    frames = [_read(f) for f in files]
    rows = [f for f in frames if len(f)]
    df = pd.concat(rows, ignore_index=True) if rows else frames[0]
    df = df.drop_duplicates("sample", keep="first")
    return df.sort_values("sample", kind="stable").reset_index(drop=True)


def old_layout(out_dir) -> bool:
    """Whether the folder holds a study in the earlier layout (study.json beside the table)."""
    d = Path(out_dir)
    return (d / OLD_META).is_file() and not (d / META).exists()


def holds_results(out_dir) -> list[Path]:
    """The files of a study (of either layout) or a calibration found in the folder."""
    d = Path(out_dir)
    names = [META, RESULTS, DESIGN, SUMMARY, CAL_VEHICLE, CAL_EVALUATIONS, OLD_META, OLD_DESIGN, *OLD_CAL_FILES]
    found = [d / n for n in names if (d / n).exists()]
    if (d / PARTS).is_dir() and any((d / PARTS).glob("part-*.parquet")):
        found.append(d / PARTS)
    if (d / ANALYSIS).is_dir() and any((d / ANALYSIS).iterdir()):
        found.append(d / ANALYSIS)
    return found


def clear_folder(out_dir):
    """Delete what a study or a calibration wrote in the folder (either layout), nothing else."""
    d = Path(out_dir)
    for n in (PARTS, MERGED_PARTS, ANALYSIS):
        if (d / n).is_dir():
            shutil.rmtree(d / n)
    for n in (RESULTS, DESIGN, META, SUMMARY, CAL_VEHICLE, CAL_EVALUATIONS, OLD_META, OLD_DESIGN, OLD_SUMMARY,
              *OLD_ANALYSIS_FILES, *OLD_CAL_FILES):
        if (d / n).is_file():
            (d / n).unlink()
    plots = d / "plots"
    if plots.is_dir():
        for n in OLD_PLOTS:
            (plots / n).unlink(missing_ok=True)
        try:
            plots.rmdir()
        except OSError:
            pass   # something else is in it: kept
    for tmp in d.glob(".*.tmp"):
        tmp.unlink(missing_ok=True)


class Store:
    """The results folder of one study."""

    def __init__(self, out_dir, inputs: list[str], outputs: list[str]):
        self.dir = Path(out_dir)
        self.parts = self.dir / PARTS
        self.analysis_dir = self.dir / ANALYSIS
        self.inputs = list(inputs)
        self.outputs = list(outputs)
        self.schema: pa.Schema | None = None

    # ---- opening -----------------------------------------------------------------------------------
    def open(self, meta: dict, design: pd.DataFrame, resume: bool, force: bool) -> None:
        """Start a new study in the folder, or (``resume``) continue the one it holds, refusing a folder
        that holds another study, or this one run with other settings."""
        self.schema = results_schema(design, self.outputs)
        if self.dir.exists() and not self.dir.is_dir():
            raise StudyError(f"--out {self.dir}: is a file, not a folder")
        if resume:
            for tmp in [*self.dir.glob(".*.tmp"), *self.parts.glob(".*.tmp")]:
                tmp.unlink(missing_ok=True)   # a file that was being written when the study stopped
            old = old_layout(self.dir)
            meta_path = self.dir / (OLD_META if old else META)
            if not meta_path.exists():
                raise StudyError(f"--resume: {self.dir} holds no study to resume (no {META})")
            try:
                before = json.loads(meta_path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as e:
                raise StudyError(f"--resume: {meta_path}: not a study's description ({e}); start the study in a "
                                 "new --out folder, or pass --force to start it again there") from None
            for k in ("fingerprint", "samples", "method"):
                if before.get(k) != meta.get(k):
                    what = {"fingerprint": "the study file (or the vehicle or cycle files it names) changed",
                            "samples": f"it was started with {before.get('samples')} samples, not {meta.get('samples')}",
                            "method": "its sampling method changed"}[k]
                    raise StudyError(f"--resume: {self.dir} holds this study run otherwise: {what}; "
                                     "resume with the same settings, or start it in a new --out folder")
            if old:
                self.migrate()
            if (self.dir / MERGED_PARTS).is_dir():
                shutil.rmtree(self.dir / MERGED_PARTS)   # parts already in results.parquet, being deleted
            if not (self.dir / DESIGN).exists():
                atomic_parquet(design, self.dir / DESIGN)
            if not (self.dir / RESULTS).exists():
                self.write_results(self.frame(design, []))
            self.parts.mkdir(parents=True, exist_ok=True)
            return
        if holds_results(self.dir):
            if not force:
                raise StudyError(f"--out {self.dir}: holds a study already; pass --resume to continue it "
                                 "or --force to start it again (its results are then deleted)")
            self.clear()
        self.dir.mkdir(parents=True, exist_ok=True)
        atomic_text(self.dir / META, json.dumps(meta, indent=2) + "\n")   # first: the folder is this study's
        self.write_results(self.frame(design, []))   # the columns, no row: the folder reads as an empty table
        atomic_parquet(design, self.dir / DESIGN)
        self.parts.mkdir(parents=True, exist_ok=True)

    def clear(self):
        clear_folder(self.dir)

    def migrate(self):
        """Move a folder of the earlier layout to this one; each step can be run again, and the last
        (study.json renamed _study.json) marks it done. The samples are rewritten in place, in the
        study's column types; the design, the summary and the analyses move under their ``_`` names."""
        d = self.dir
        for f in ([d / RESULTS] if (d / RESULTS).is_file() else []) + sorted(self.parts.glob("part-*.parquet")):
            atomic_parquet(_read(f), f, self.schema)
        if (d / OLD_DESIGN).is_file():
            os.replace(d / OLD_DESIGN, d / DESIGN)
        if (d / OLD_SUMMARY).is_file():
            os.replace(d / OLD_SUMMARY, d / SUMMARY)
        for n in OLD_ANALYSIS_FILES:
            if (d / n).is_file():
                self.analysis_dir.mkdir(exist_ok=True)
                os.replace(d / n, self.analysis_dir / n)
        plots = d / "plots"
        if plots.is_dir():
            for n in OLD_PLOTS:
                if (plots / n).is_file():
                    (self.analysis_dir / "plots").mkdir(parents=True, exist_ok=True)
                    os.replace(plots / n, self.analysis_dir / "plots" / n)
            try:
                plots.rmdir()
            except OSError:
                pass
        os.replace(d / OLD_META, d / META)

    # ---- parts ---------------------------------------------------------------------------------------
    def write_part(self, frame: pd.DataFrame) -> Path:
        self.parts.mkdir(parents=True, exist_ok=True)
        s = frame["sample"]
        path = self.parts / f"part-{int(s.min()):07d}-{int(s.max()):07d}-{uuid.uuid4().hex[:8]}.parquet"
        atomic_parquet(frame, path, self.schema)
        return path

    def write_results(self, frame: pd.DataFrame):
        atomic_parquet(frame, self.dir / RESULTS, self.schema)

    def read_parts(self) -> pd.DataFrame | None:
        return read_samples(self.dir)

    def done_samples(self) -> set:
        df = read_samples(self.dir)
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
        """Every finished sample, sorted by sample, written to results.parquet; then the parts leave the
        dataset. Returns the table as the folder reads it."""
        df = read_samples(self.dir)
        if df is None:
            df = self.frame(design, [])
        self.write_results(df)
        if self.parts.is_dir():
            gone = self.dir / MERGED_PARTS
            if gone.is_dir():
                shutil.rmtree(gone)
            os.replace(self.parts, gone)   # one rename: the parts are out of the dataset at once
            _fsync_dir(self.dir)
            shutil.rmtree(gone)
        return pd.read_parquet(self.dir / RESULTS)


def load_results(out_dir) -> pd.DataFrame:
    """The table of a study's folder, sorted by sample: every sample of a finished study, or the finished
    ones of a study still running or stopped (``pandas.read_parquet(out_dir)`` reads the same rows)."""
    d = Path(out_dir)
    df = read_samples(d)
    if df is None:
        raise StudyError(f"{d}: no results yet" if (d / META).exists() or (d / OLD_META).exists()
                         else f"{d}: holds no study results (no {RESULTS}, no {PARTS}/)")
    return df


def ok_values(table: pd.DataFrame, col: str) -> np.ndarray:
    v = table.loc[table["status"] == "ok", col].to_numpy(dtype=float)
    return v[np.isfinite(v)]


@dataclass
class StudyResult:
    """A finished (or, if interrupted, partial) study: its table, analyses and folder."""
    study: Study
    table: pd.DataFrame
    out_dir: Path
    computed: int = 0            # samples run by this call
    reused: int = 0              # samples found finished in the folder (resume)
    failed: int = 0
    elapsed_s: float = 0.0
    compute_s: float = 0.0       # from the first batch sent to the last part written
    workers: int = 0
    analyses: dict = field(default_factory=dict)
    files: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"study": self.study.spec.name, "out": str(self.out_dir), "samples": int(len(self.table)),
                "computed": self.computed, "reused": self.reused, "failed": self.failed,
                "elapsed_s": self.elapsed_s, "compute_s": self.compute_s, "workers": self.workers,
                "samples_per_s": (self.computed / self.compute_s) if self.compute_s > 0 else None,
                "analyses": self.analyses, "files": [str(f) for f in self.files]}


def default_out(study: Study) -> Path:
    return Path("results") / study.spec.name
