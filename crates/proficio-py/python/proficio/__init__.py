"""proficio: scheduling human-robot teams whose people get faster with practice.

The functions and classes here are the Rust library's, with the command line's
defaults and messages: ``evaluate``, ``solve``, ``update`` and ``simulate``
give exactly what ``proficio evaluate``, ``solve``, ``update`` and
``simulate --json`` print, read as Python values. Bad input raises
``InputError`` (a ``ValueError``) with the command line's message.

>>> import proficio
>>> cell = proficio.Problem.lego_cell()
>>> schedule = proficio.solve(cell, generations=50, seed=1)
>>> proficio.evaluate(cell, schedule)["robust"]
True
"""

from __future__ import annotations

import json as _json
import os as _os
import pathlib as _pathlib

import numpy as _np

from ._proficio import (
    InputError,
    Observations,
    Problem,
    Schedule,
    Session,
    SimulatedTeam,
    analyze_study,
    evaluate,
    generate,
    prior,
    simulate,
    solve,
    strategies,
    study_power,
    update,
)
from ._proficio import experiment as _experiment
from ._proficio import montecarlo_makespans as _montecarlo_makespans

__all__ = [
    "InputError",
    "Observations",
    "Problem",
    "Schedule",
    "Session",
    "SimulatedTeam",
    "analyze_study",
    "evaluate",
    "experiment",
    "generate",
    "montecarlo_makespans",
    "prior",
    "simulate",
    "solve",
    "strategies",
    "study_power",
    "update",
]


def montecarlo_makespans(
    problem: Problem, schedule: Schedule, samples: int = 100_000, seed: int = 0
) -> _np.ndarray:
    """The makespans of ``samples`` simulated executions of ``schedule``, in
    sample order, as a float64 numpy array (the Monte Carlo evaluator's own
    samples: the same seed gives the same array)."""
    return _np.asarray(
        _montecarlo_makespans(problem, schedule, samples, seed), dtype=_np.float64
    )


def experiment(
    name: str,
    out: str | _os.PathLike[str],
    problem: Problem | None = None,
    **options: object,
) -> _pathlib.Path:
    """Runs the experiment ``name`` (``"bound"``, ``"learning"``, ``"search"``,
    ``"study"`` or ``"power"``) and writes its report into the folder ``out``, as
    ``proficio experiment NAME --out OUT`` does, and returns the path of its
    ``report.md``. ``options`` are the command's flags with underscores
    (``sessions=3``, ``lambdas=[0, 50]``, ``sweep_strategy="annealed"``); those
    not given take the command's defaults. The study and power experiments run on ``problem`` (default:
    the bundled LEGO cell). The same settings and seed give the same report as the
    command (the bound experiment's timings and the search's time limits aside).

    >>> import proficio, tempfile
    >>> with tempfile.TemporaryDirectory() as out:
    ...     report = proficio.experiment("study", out, sessions=3, rounds=2,
    ...                                  generations=5, no_replan=True, no_sweep=True)
    ...     report.name
    'report.md'
    """
    _experiment(name, _os.fspath(out), _json.dumps(options), problem)
    return _pathlib.Path(out) / "report.md"
