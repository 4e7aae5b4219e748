"""A Gymnasium environment of a simulated team (``pip install proficio[gym]``).

An episode is a session of ``rounds`` rounds with a team whose hidden learning
curves are drawn around the problem's priors; a step is a round. The action is
the round's exploration weight in the paper's units (50 is the paper's
explore-exploit weight; 0 exploits). The observation is, for every person and
task they can do, in the problem's order of skills: the expected duration of
their next repetition under the current estimate, its predictive standard
deviation, and the repetitions done so far. The reward is minus the round's
observed makespan in seconds, or minus its planned 95% makespan bound with
``reward="robust"``.
"""

from __future__ import annotations

import math
from typing import Any, Optional

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from . import Problem, Session, SimulatedTeam

__all__ = ["TeamEnv"]


class TeamEnv(gym.Env):
    """A session with a simulated team; seeded through ``reset(seed=...)``."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        problem: Optional[Problem] = None,
        rounds: int = 5,
        generations: int = 60,
        max_lambda: float = 200.0,
        reward: str = "makespan",
        spread: float = 1.0,
        shared: float = 0.7,
    ) -> None:
        if reward not in ("makespan", "robust"):
            raise ValueError(f"reward must be 'makespan' or 'robust', found {reward!r}")
        if not (math.isfinite(max_lambda) and max_lambda > 0):
            raise ValueError(f"max_lambda must be a positive number, found {max_lambda}")
        self.problem = problem if problem is not None else Problem.lego_cell()
        self.rounds = rounds
        self.generations = generations
        self.reward_kind = reward
        self.spread = spread
        self.shared = shared
        people = set(self.problem.people)
        self._pairs = [
            (s["agent"], s["task"])
            for s in self.problem.skills
            if s["agent"] in people
        ]
        self.action_space = spaces.Box(
            low=0.0, high=float(max_lambda), shape=(1,), dtype=np.float32
        )
        self.observation_space = spaces.Box(
            low=0.0, high=np.inf, shape=(3 * len(self._pairs),), dtype=np.float32
        )
        self.session: Optional[Session] = None
        self.team: Optional[SimulatedTeam] = None

    def _observation(self) -> np.ndarray:
        by_pair = {(s["agent"], s["task"]): s for s in self.session.estimates}
        values = []
        for pair in self._pairs:
            s = by_pair[pair]
            mean = s["c"] + s["k"] * math.exp(-s["beta"] * s["practice"])
            values += [mean, s["sd"], float(s["practice"])]
        return np.asarray(values, dtype=np.float32)

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        # One draw from the environment's generator seeds both the session and
        # the team, so `reset(seed=s)` fixes the whole episode.
        episode_seed = int(self.np_random.integers(0, 2**63 - 1))
        self.session = Session(
            self.problem,
            strategy="custom",
            rounds=self.rounds,
            seed=episode_seed,
            generations=self.generations,
        )
        self.team = SimulatedTeam(
            self.problem, seed=episode_seed, spread=self.spread, shared=self.shared
        )
        return self._observation(), {"round": self.session.round}

    def step(self, action: Any):
        if self.session is None or self.session.finished:
            raise RuntimeError("call reset() before step(), and after an episode ends")
        weight = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0],
                               self.action_space.low[0], self.action_space.high[0]))
        self.session.choose(weight)
        round_ = self.session.round
        planned = self.session.history[-1]["expected"]
        times = self.team.perform(self.session)
        self.session.record(round_, times)
        done_round = self.session.history[round_ - 1]
        if self.reward_kind == "robust" and planned.get("quantile") is not None:
            reward = -float(planned["quantile"])
        else:
            reward = -float(done_round["makespan"])
        terminated = self.session.finished
        info = {
            "round": round_,
            "lambda": weight,
            "makespan": done_round["makespan"],
            "explore": done_round["explore"],
        }
        return self._observation(), reward, terminated, False, info
