"""Typed stubs of the extension module (re-exported by ``proficio``)."""

from typing import Any, Callable, Optional, Sequence, Union

class InputError(ValueError):
    """Input that proficio cannot use; the message is the command line's."""

class Problem:
    @staticmethod
    def from_json(text: str) -> Problem: ...
    @staticmethod
    def from_file(path: str) -> Problem: ...
    @staticmethod
    def lego_cell() -> Problem: ...
    def to_json(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    @property
    def risk(self) -> float: ...
    @property
    def agents(self) -> list[dict[str, Any]]: ...
    @property
    def people(self) -> list[str]: ...
    @property
    def jobs(self) -> list[dict[str, Any]]: ...
    @property
    def skills(self) -> list[dict[str, Any]]: ...

class Schedule:
    @staticmethod
    def from_json(text: str) -> Schedule: ...
    @staticmethod
    def from_file(path: str) -> Schedule: ...
    def to_json(self) -> str: ...
    @property
    def agents(self) -> dict[str, list[str]]: ...
    @property
    def pinned(self) -> list[str]: ...

class Observations:
    @staticmethod
    def from_json(text: str) -> Observations: ...
    @staticmethod
    def from_file(path: str) -> Observations: ...
    def to_json(self) -> str: ...
    @property
    def observations(self) -> list[dict[str, Any]]: ...
    @property
    def round(self) -> Optional[int]: ...
    def __len__(self) -> int: ...

Plan = Union[float, Schedule, None]
"""What a callable strategy returns for a round: a weight in the paper's units
(50 is explore-exploit's, 0 exploits), a whole schedule, or None (exploit)."""

StrategyFn = Callable[[int, list[dict[str, Any]], list[dict[str, Any]]], Plan]
"""``strategy(round, estimates, history)``: the round from 1, every skill's current
estimate (curve, predictive ``sd``, ``practice``), and the finished rounds."""

class Session:
    def __init__(
        self,
        problem: Problem,
        strategy: Union[str, StrategyFn, None] = None,
        rounds: int = 5,
        seed: int = 0,
        generations: int = 300,
        population: int = 24,
        time_limit: Optional[float] = None,
        estimator: str = "posterior",
        person_effect: str = "generator",
        name: Optional[str] = None,
    ) -> None: ...
    @staticmethod
    def from_json(text: str, strategy: Optional[StrategyFn] = None) -> Session: ...
    def to_json(self) -> str: ...
    def record(self, round: int, observations: Observations) -> None: ...
    def choose(self, plan: Union[float, Schedule]) -> None: ...
    @property
    def round(self) -> int: ...
    @property
    def rounds(self) -> int: ...
    @property
    def finished(self) -> bool: ...
    @property
    def strategy(self) -> str: ...
    @property
    def schedule(self) -> Optional[Schedule]: ...
    @property
    def announcement(self) -> Optional[str]: ...
    @property
    def estimates(self) -> list[dict[str, Any]]: ...
    @property
    def history(self) -> list[dict[str, Any]]: ...
    @property
    def problem(self) -> Problem: ...

class SimulatedTeam:
    def __init__(
        self,
        problem: Problem,
        seed: int = 0,
        spread: float = 1.0,
        shared: float = 0.7,
        transfer: float = 0.0,
    ) -> None: ...
    def perform(self, session: Session) -> Observations: ...
    def true_makespan(self, session: Session) -> float: ...

def evaluate(
    problem: Problem,
    schedule: Schedule,
    method: str = "bound",
    risk_allocation: str = "uniform",
    samples: int = 100000,
    seed: int = 0,
    grid_step: Optional[float] = None,
    memory_budget: int = 2**31,
) -> dict[str, Any]: ...
def montecarlo_makespans(
    problem: Problem, schedule: Schedule, samples: int = 100000, seed: int = 0
) -> list[float]: ...
def solve(
    problem: Problem,
    lambda_: float = 0.0,
    time_limit: float = 10.0,
    generations: Optional[int] = None,
    seed: int = 0,
    start: Optional[Schedule] = None,
    pin: Sequence[str] = (),
    population: int = 24,
    makespan: str = "bound",
    risk_allocation: str = "optimized",
    cp_start_jobs: int = 20,
    cp_repair_jobs: int = 60,
) -> Schedule: ...
def update(
    problem: Problem,
    observations: Observations,
    estimator: str = "posterior",
    alpha: float = ...,
) -> Problem: ...
def prior(
    csv_path: str,
    agent: str,
    tasks: Optional[Sequence[str]] = None,
    bootstrap: int = 100,
    seed: int = 0,
) -> dict[str, Any]: ...
def generate(
    jobs: int = 20,
    agents: int = 3,
    seed: int = 0,
    humans: Optional[int] = None,
    repetitions: int = 4,
    risk: float = 0.05,
) -> Problem: ...
def simulate(
    problem: Problem,
    strategy: str = "exploit",
    rounds: int = 5,
    seed: int = 0,
    generations: int = 300,
    population: int = 24,
    time_limit: Optional[float] = None,
    estimator: str = "posterior",
    person_effect: str = "generator",
    spread: float = 1.0,
    shared: float = 0.7,
    replan: bool = False,
    transfer: float = 0.0,
    model_transfer: Optional[float] = None,
) -> dict[str, Any]: ...
def strategies() -> list[str]: ...
def experiment(name: str, out: str, options: str, problem: Problem | None = None) -> None: ...
def analyze_study(data: str, survey: Optional[str] = None) -> dict[str, Any]: ...
def study_power(
    data: str,
    sessions: Optional[list[int]] = None,
    alpha: float = 0.05,
    replicates: int = 2000,
    seed: int = 1,
) -> dict[str, Any]: ...
