"""Running many cases: study files, the parallel runner (local processes or Dask) and the
report. The result cache lives in :mod:`cpva_mbs.run.cache`; its names stay importable from here."""
from cpva_mbs.run.cache import ResultCache, cache_key, default_cache_dir
from cpva_mbs.workflows.studies.paper_tables import plot_comparison
from cpva_mbs.workflows.studies.report import write_report
from cpva_mbs.workflows.studies.pool import make_executor
from cpva_mbs.workflows.studies.runner import StudyRun, run_study
from cpva_mbs.workflows.studies.spec import PaperValue, Study, StudyCase, load_study
from cpva_mbs.workflows.studies.table import StudyTable

__all__ = [
    "PaperValue",
    "ResultCache",
    "Study",
    "StudyCase",
    "StudyRun",
    "StudyTable",
    "cache_key",
    "default_cache_dir",
    "load_study",
    "make_executor",
    "plot_comparison",
    "run_study",
    "write_report",
]
