"""The results folder of a study as a parquet dataset: ``pandas.read_parquet(DIR)`` reads every finished
sample once, after a finished study, a stopped one (parts written, no merge), a merge stopped between
its two steps, a resumed one, and a folder of the earlier layout moved by ``--resume``. The study is
the thesis on UDDS (tests/studies/studies_common.py), on in-process workers."""
import copy
import json
import os
import shutil

import numpy as np
import pandas as pd
import pytest

from phevsim.studies import StudyError, load_results, run_study
from phevsim.studies import storage
from phevsim.studies.storage import Store, clear_folder, holds_results

from studies_common import COMPARED, UDDS_STUDY, client  # noqa: F401

COLUMNS = ["sample", *UDDS_STUDY["inputs"], *UDDS_STUDY["outputs"], "status", "error", "run_time_s", "worker"]
STOPPED = dict(copy.deepcopy(UDDS_STUDY), batch_size=2)   # 12 batches of 2: a stop leaves several parts


class Killed(BaseException):
    """Stands for a SIGKILL: nothing after it runs (not caught as an error by the runner)."""


def _folder(d) -> pd.DataFrame:
    """The folder as a user reads it, sorted by sample, without the run's own time and worker."""
    df = pd.read_parquet(d)
    assert list(df.columns) == COLUMNS
    assert df["sample"].is_unique, "a sample read twice"
    return df.sort_values("sample", ignore_index=True).drop(columns=["run_time_s", "worker"])


@pytest.fixture(scope="module")
def whole(client, tmp_path_factory):  # noqa: F811
    return run_study(copy.deepcopy(STOPPED), client=client, out=tmp_path_factory.mktemp("whole") / "out")


def test_a_finished_study_reads_as_its_table_each_sample_once(whole):
    d = whole.out_dir
    df = pd.read_parquet(d)
    assert list(df.columns) == COLUMNS and len(df) == 24 and sorted(df["sample"]) == list(range(24))
    assert df[COMPARED].equals(whole.table[COMPARED]) and df[COMPARED].equals(load_results(d)[COMPARED])
    # what pyarrow reads is results.parquet alone: the rest is under names it skips
    assert sorted(p.name for p in d.iterdir()) == ["_analysis", "_design.parquet", "_study.json", "_summary.json",
                                                   "results.parquet"]
    assert {"analysis.json", "report.html", "plots"} <= {p.name for p in (d / "_analysis").iterdir()}
    assert json.loads((d / "_study.json").read_text())["samples"] == 24
    assert pd.read_parquet(d / "_design.parquet")["sample"].tolist() == list(range(24))
    assert json.loads((d / "_summary.json").read_text())["samples"] == 24


def _stop_after(monkeypatch, n_parts):
    real = Store.write_part
    written = []

    def write_part(self, frame):
        if len(written) == n_parts:
            raise Killed()
        written.append(real(self, frame))
        return written[-1]
    monkeypatch.setattr(Store, "write_part", write_part)
    return written


def test_a_stopped_study_reads_as_its_finished_samples_and_resumes_to_the_whole(client, tmp_path, whole,  # noqa: F811
                                                                               monkeypatch):
    out = tmp_path / "o"
    written = _stop_after(monkeypatch, 3)
    with pytest.raises(Killed):
        run_study(copy.deepcopy(STOPPED), client=client, out=out)
    monkeypatch.undo()
    assert len(written) == 3 and len(list((out / "parts").glob("part-*.parquet"))) == 3
    assert len(pd.read_parquet(out / "results.parquet")) == 0   # no merge happened
    kept = _folder(out)
    assert len(kept) == 6 and kept.equals(load_results(out).drop(columns=["run_time_s", "worker"]))
    assert kept.equals(_folder(whole.out_dir).set_index("sample").loc[kept["sample"]].reset_index())
    resumed = run_study(copy.deepcopy(STOPPED), client=client, out=out, resume=True)
    assert resumed.reused == 6 and resumed.computed == 18
    assert _folder(out).equals(_folder(whole.out_dir)) and not (out / "parts").exists()


def test_a_study_stopped_before_its_first_part_reads_as_an_empty_table(client, tmp_path, monkeypatch):  # noqa: F811
    out = tmp_path / "o"
    _stop_after(monkeypatch, 0)
    with pytest.raises(Killed):
        run_study(copy.deepcopy(STOPPED), client=client, out=out)
    df = pd.read_parquet(out)
    assert list(df.columns) == COLUMNS and len(df) == 0


class _Module:
    """A module with some of its functions replaced, for the storage module alone."""

    def __init__(self, module, **replaced):
        self._module, self._replaced = module, replaced

    def __getattr__(self, name):
        return self._replaced[name] if name in self._replaced else getattr(self._module, name)


@pytest.mark.parametrize("step", ["parts moved out", "parts deleted"])
def test_a_merge_stopped_between_its_steps_counts_each_sample_once(client, tmp_path, whole, monkeypatch, step):  # noqa: F811
    """The merge writes results.parquet, then renames parts/ to _parts.merged/, then deletes that: a stop
    before the rename leaves both (the loader takes results.parquet), a stop before the delete leaves
    _parts.merged/ (which pyarrow skips); --resume finishes the merge."""
    out = tmp_path / "o"
    if step == "parts moved out":
        def replace(src, dst):
            if os.path.basename(src) == storage.PARTS:
                raise Killed()
            return os.replace(src, dst)
        monkeypatch.setattr(storage, "os", _Module(os, replace=replace))
    else:
        def rmtree(path, *a, **k):
            raise Killed()
        monkeypatch.setattr(storage, "shutil", _Module(shutil, rmtree=rmtree))
    with pytest.raises(Killed):
        run_study(copy.deepcopy(STOPPED), client=client, out=out)
    monkeypatch.undo()
    assert len(pd.read_parquet(out / "results.parquet")) == 24
    if step == "parts moved out":
        assert len(list((out / "parts").glob("part-*.parquet"))) == 12
    else:
        assert not (out / "parts").exists() and (out / "_parts.merged").is_dir()
        assert _folder(out).equals(_folder(whole.out_dir))
    t = load_results(out)
    assert len(t) == 24 and t[COMPARED].equals(whole.table[COMPARED])
    again = run_study(copy.deepcopy(STOPPED), client=client, out=out, resume=True)
    assert again.computed == 0 and again.reused == 24
    assert _folder(out).equals(_folder(whole.out_dir))
    assert not (out / "parts").exists() and not (out / "_parts.merged").exists()


def _earlier_layout(whole, d, finished: bool):
    """The folder as phevsim wrote it before the dataset layout: study.json, design.parquet, the parts
    written by pandas (an error column of None only is parquet's null type), results.parquet once the
    study had ended, and the analyses beside them."""
    shutil.copytree(whole.out_dir, d)
    os.replace(d / "_study.json", d / "study.json")
    os.replace(d / "_design.parquet", d / "design.parquet")
    os.replace(d / "_summary.json", d / "summary.json")
    (d / "_analysis" / "section.html").unlink()   # (written since)
    for p in (d / "_analysis").iterdir():
        os.replace(p, d / p.name)
    (d / "_analysis").rmdir()
    (d / "results.parquet").unlink()
    t = whole.table.copy()
    for c in ("status", "error", "worker"):
        t[c] = np.array([None if isinstance(v, float) else v for v in t[c]], object)
    (d / "parts").mkdir()
    n = 24 if finished else 10
    for a in range(0, n, 5):
        t.iloc[a:min(a + 5, n)].to_parquet(d / "parts" / f"part-{a:07d}-{min(a + 5, n) - 1:07d}-0000abcd.parquet",
                                          index=False)
    if finished:
        t.to_parquet(d / "results.parquet", index=False)
    return t.iloc[:n]


@pytest.mark.parametrize("finished", [False, True], ids=["stopped", "finished"])
def test_resume_moves_a_folder_of_the_earlier_layout_and_goes_on(client, tmp_path, whole, finished):  # noqa: F811
    d = tmp_path / "old"
    old = _earlier_layout(whole, d, finished)
    with pytest.raises(StudyError, match="holds a study already; pass --resume"):
        run_study(copy.deepcopy(STOPPED), client=client, out=d)
    pd.testing.assert_frame_equal(load_results(d)[COMPARED], old[COMPARED].reset_index(drop=True), check_dtype=False)
    r = run_study(copy.deepcopy(STOPPED), client=client, out=d, resume=True)
    assert r.reused == len(old) and r.computed == 24 - len(old)
    assert _folder(d).equals(_folder(whole.out_dir))
    # the finished samples were kept as they were (their run times are the earlier run's)
    assert pd.read_parquet(d).set_index("sample").loc[old["sample"], "run_time_s"].tolist() == old["run_time_s"].tolist()
    assert sorted(p.name for p in d.iterdir()) == ["_analysis", "_design.parquet", "_study.json", "_summary.json",
                                                   "results.parquet"]
    assert (d / "_analysis" / "report.html").exists() and (d / "_analysis" / "plots" / "sweep.png").exists()


def test_force_clears_a_folder_of_the_earlier_layout(client, tmp_path, whole):  # noqa: F811
    d = tmp_path / "old"
    _earlier_layout(whole, d, finished=True)
    (d / "notes.txt").write_text("the user's own file")
    r = run_study(copy.deepcopy(STOPPED), client=client, out=d, force=True)
    assert r.computed == 24
    assert sorted(p.name for p in d.iterdir()) == ["_analysis", "_design.parquet", "_study.json", "_summary.json",
                                                   "notes.txt", "results.parquet"]
    (d / "notes.txt").unlink()
    assert _folder(d).equals(_folder(whole.out_dir))


def test_a_calibration_folder_of_the_earlier_layout_is_found_and_cleared_of_its_own_files_only(tmp_path):
    d = tmp_path / "cal"
    (d / "plots").mkdir(parents=True)
    names = ["vehicle.yaml", "calibration.json", "calibration.csv", "figures.csv", "evaluations.parquet",
             "report.html", "plots/calibration.png"]
    for n in names:
        (d / n).write_text("x")
    (d / "notes.txt").write_text("the user's own file")
    assert holds_results(d)
    clear_folder(d)
    assert [p.name for p in d.iterdir()] == ["notes.txt"] and not holds_results(d)
