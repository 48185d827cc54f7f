"""Reactive cooperation of mobile robots by satisfaction and altruism.

A Python interface to *altruist*, a fast Rust implementation of Simonin, Liégeois & Rongier,
*An Architecture for Reactive Cooperation of Mobile Distributed Robots* (DARS 2000)::

    import altruist

    scenario = altruist.Scenario.builtin("extractor")
    scenario.set("model.alpha", 0.4)
    sim = altruist.Simulation(scenario, seed=1)
    sim.step(500)                      # the GIL is released; Ctrl-C stops it
    xy = sim.positions()               # float32 array (n, 2), row i = robot i
    p, i = sim.satisfaction()          # P and I, float32 arrays (n,)
    print(sim.metrics()["delivered"])

    result = altruist.experiment("corridor", runs=50, seed=1)
    print(result.runs.describe())      # one row per run, as runs.csv

Errors are Python exceptions carrying the library's messages: ``ValueError`` for bad keys, values,
TOML or map files, ``FileNotFoundError`` for a missing map, ``InternalError`` (a ``RuntimeError``)
for a bug inside the library.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Dict, List, Optional

from . import _native
from ._native import (
    ACTIVITY_NAMES,
    InternalError,
    Map,
    Scenario,
    Simulation,
    load_map,
)

__all__ = [
    "ACTIVITY_NAMES",
    "ExperimentResult",
    "InternalError",
    "Map",
    "Scenario",
    "Simulation",
    "experiment",
    "experiment_names",
    "load_map",
]

__version__ = "0.1.0"


@dataclass(frozen=True)
class ExperimentResult:
    """What an experiment produced: the same numbers as ``altruist experiment NAME``.

    Attributes:
        name: the experiment's name.
        runs: one row per run of every arm, every measured quantity, as ``runs.csv``.
        summary: the summary, as ``summary.json`` (per-arm statistics, intervals, the paper's values).
        table: the text table the command line prints.
    """

    name: str
    runs: Any
    summary: Dict[str, Any]
    table: str

    def __str__(self) -> str:
        return self.table


def experiment_names() -> List[str]:
    """The experiments :func:`experiment` runs: ``corridor``, ``deadlock``, ``recruitment``, ``alpha``."""
    return list(_native.experiment_names())


def _column(kind: str, values: List[Any]) -> Any:
    import numpy as np
    import pandas as pd

    missing = any(v is None for v in values)
    if kind == "float":
        return np.array([np.nan if v is None else v for v in values], dtype=np.float64)
    if kind in ("int", "uint"):
        if missing:
            return pd.array(values, dtype="Int64" if kind == "int" else "UInt64")
        return np.array(values, dtype=np.int64 if kind == "int" else np.uint64)
    if kind == "bool":
        return pd.array(values, dtype="boolean") if missing else np.array(values, dtype=bool)
    return pd.array(values, dtype=object)


def experiment(
    name: str,
    runs: Optional[int] = None,
    seed: int = 1,
    threads: Optional[int] = None,
    **overrides: Any,
) -> ExperimentResult:
    """Runs one of the paper's experiments, as ``altruist experiment NAME --runs R --seed S``.

    Args:
        name: ``"corridor"`` (§4.2, Fig. 6), ``"deadlock"``, ``"recruitment"`` or ``"alpha"``.
        runs: runs per arm (at least 2); ``None``: the experiment's default (500 for the corridor).
        seed: the batch seed; run ``i`` of every arm is seeded from ``(seed, i)``, so the numbers
            are those of the command line with the same seed, to the bit, on any number of threads.
        threads: worker threads; ``None``: one per core.
        **overrides: scenario keys, as ``--set KEY=VALUE``: dots written as ``__``
            (``model__alpha=0.4``), or passed as ``**{"model.alpha": 0.4}``; ``experiment.`` keys
            are the experiment's own knobs.

    Returns:
        An :class:`ExperimentResult` whose ``runs`` is a ``pandas.DataFrame``.

    Raises:
        ValueError: an unknown experiment, fewer than 2 runs, 0 threads, a bad override; more
            threads than the command line takes, or more runs than this process's memory holds
            (the command line's limits, from the same library).
    """
    import pandas as pd

    pairs = [(key.replace("__", "."), value) for key, value in overrides.items()]
    raw = _native.run_experiment(name, runs=runs, seed=seed, threads=threads, overrides=pairs)
    frame = pd.DataFrame({column: _column(kind, values) for column, kind, values in raw["columns"]})
    return ExperimentResult(
        name=raw["name"],
        runs=frame,
        summary=json.loads(raw["summary_json"]),
        table=raw["table"],
    )
