"""Design studies on dask.distributed: sweeps, Monte Carlo, sensitivity (SALib) and calibration.

    from phevsim.studies import run_study, load_study
    res = run_study("examples/udds_lhs.yaml", workers=2, out="results/udds_lhs")
    res.table        # one row per sample: sample, the inputs, the outputs, status, error, run_time_s, worker
    res.analyses     # monte_carlo / sobol / morris / pareto, as asked by the study file

docs/studies.md describes the study file, the results folder and every analysis.
"""
from .cluster import version_fingerprint
from .runner import run_study
from .spec import Study, StudyError, load_study
from .storage import StudyResult, load_results

__all__ = ["run_study", "load_study", "load_results", "Study", "StudyResult", "StudyError", "version_fingerprint"]
