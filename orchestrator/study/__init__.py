"""Studies: parameter sweeps and Monte Carlo runs of any scenario (``pcosim study``).

:mod:`.spec` reads a study file and expands its cases, :mod:`.execute` runs them in this
process, in local worker processes or on a Dask cluster, :mod:`.runner` writes each case and
the table, :mod:`.plots` draws it. Other batches of runs may use the same executors
(:func:`make_executor`).
"""
from .execute import make_executor
from .runner import STATISTICS, StudyResult, run_study
from .spec import Study, StudyError, load_study, parse_study

__all__ = ["run_study", "StudyResult", "STATISTICS", "Study", "StudyError", "load_study", "parse_study",
           "make_executor"]
