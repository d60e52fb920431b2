"""Sweeps: a grid of runs of one experiment, one ordinary run folder per point, on Dask.

:mod:`.spec` reads and checks a sweep spec (TOML) and derives every point's seed,
:mod:`.registry` finds the experiments that can be swept (each experiment folder's
``sweep.py``), :mod:`.engine` runs the points on a Dask cluster and resumes them, and
:mod:`.results` writes the results table, the summary and the plots (docs/sweeps.md).
"""
