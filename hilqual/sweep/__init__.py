"""Sweeps and Monte Carlo qualification: uncertain parameters → distributions of metrics.

A sweep spec (``experiments/sweeps/*.toml``, :mod:`hilqual.sweep.spec`) names a catalogue
experiment and gives parameters as distributions (uniform, normal, log-normal, with bounds)
or grids.  :func:`run_sweep` draws each sample deterministically from (seed, index)
(:mod:`~hilqual.sweep.sampling`), runs it in this process, a local process pool or a Dask
cluster (:mod:`~hilqual.executors`), streams one SQLite row per sample
(:mod:`~hilqual.store`), and summarises: metric distributions, the probability of
passing each criterion with a Clopper-Pearson interval, a Spearman sensitivity ranking
(:mod:`~hilqual.sweep.analysis`) and plots (:mod:`~hilqual.sweep.plots`).
"""

from hilqual.sweep.runner import SweepRun, prepare_sweep, run_sweep
from hilqual.sweep.sampling import Sample, draw_sample
from hilqual.sweep.spec import Grid, LogNormal, Normal, SweepSpec, Uniform, load_sweep_spec, parse_sweep_spec

__all__ = ["SweepSpec", "Uniform", "Normal", "LogNormal", "Grid", "load_sweep_spec",
           "parse_sweep_spec", "Sample", "draw_sample", "prepare_sweep", "run_sweep", "SweepRun"]
