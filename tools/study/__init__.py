"""Comparative studies: a matrix of scene variations, run in parallel, resumable, summarised.

A study file (``docs/study.md``) names a scene, the variants and overrides of every run and a
matrix over variant lists and override values; :func:`load_study` reads it into a
:class:`Study`, :func:`run_study` runs its points (local worker processes or a Dask cluster),
each in its own run directory, and keeps one summary table (CSV and HDF5) up to date.
"""

from .driver import plan, run_study
from .spec import Study, load_study

__all__ = ["Study", "load_study", "plan", "run_study"]
