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

import numpy as _np

from ._proficio import (
    InputError,
    Observations,
    Problem,
    Schedule,
    Session,
    SimulatedTeam,
    evaluate,
    generate,
    prior,
    simulate,
    solve,
    strategies,
    update,
)
from ._proficio import montecarlo_makespans as _montecarlo_makespans

__all__ = [
    "InputError",
    "Observations",
    "Problem",
    "Schedule",
    "Session",
    "SimulatedTeam",
    "evaluate",
    "generate",
    "montecarlo_makespans",
    "prior",
    "simulate",
    "solve",
    "strategies",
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
