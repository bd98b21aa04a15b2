"""Sweeps: many simulated runs of a controller across params, worlds and seeds, here or on Ray.

The Python API (docs/sweeps.md has the file format; ``scarab sweep`` runs files)::

    from scarab.sweep import LocalBackend, load_sweep, prepare, run_sweep
    plan = prepare(load_sweep("sweeps/wanderer_near.yaml"))     # SweepError..., located
    outcome = run_sweep(plan, "near.csv", LocalBackend(jobs=2))  # a row per run, as they finish
    outcome.count("pass"), outcome.rows

Layers, lowest first: ``format`` (the file), ``table`` (the results file), ``prepare``
(plans, worlds, runs), ``work`` (a worker's run), ``pool`` and ``cluster`` (the
backends), ``run`` (the driver), ``summary``.
"""
from .cluster import RayBackend
from .format import Sweep, SweepError, load_sweep, parse_sweep
from .pool import LocalBackend
from .prepare import Job, Run, SweepPlan, prepare
from .run import SweepOutcome, run_sweep
from .summary import render, summarize
from .table import Table, TableError, read_table
from .work import Row, run_row

__all__ = ["Job", "LocalBackend", "RayBackend", "Row", "Run", "Sweep", "SweepError", "SweepOutcome", "SweepPlan",
           "Table", "TableError", "load_sweep", "parse_sweep", "prepare", "read_table", "render", "run_row",
           "run_sweep", "summarize"]
