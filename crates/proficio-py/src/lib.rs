//! proficio from Python: the library's file types, evaluators, learning,
//! search, sessions and simulated teams as the `proficio._proficio` extension
//! module (the `proficio` package re-exports it and adds the Gymnasium
//! environment).
//!
//! Nothing here computes: every function checks its Python arguments, calls
//! the library as the command line does, and hands back what the command line
//! would print, as Python values. Structured results go through the library's
//! own JSON and Python's `json.loads`, so a dict from here is exactly the
//! command line's output read by Python. Long calls (search, sampling, whole
//! simulated sessions) release the interpreter lock, so Python threads run
//! them in parallel.

// A Python function takes its options as keyword arguments, one per command-line
// option, so long parameter lists are the interface here, not a smell.
#![allow(clippy::too_many_arguments)]

use std::path::Path;

use proficio::evaluation::{self, EvaluateOptions};
use proficio::format::{ObservationsFile, ProblemFile, ScheduleFile};
use proficio::generate::{GeneratorConfig, generate as generate_problem};
use proficio::learning::{self, Estimator, KalmanConfig, PersonEffect, PriorConfig, UpdateConfig};
use proficio::online::limits::{SettingError, check_model_transfer};
use proficio::online::session::{DEFAULT_GENERATIONS, DEFAULT_POPULATION};
use proficio::online::{
    RoundChoice, Session as LibSession, SessionConfig, Settings, SimulationConfig, Strategy, Team,
    TeamConfig, simulate as simulate_session, simulate::draw_team,
};
use proficio::risk::RiskAllocation;
use proficio::search::objective::{MakespanMode, Objective};
use proficio::search::solve::{SolveConfig, solve as solve_problem, start_from};
use proficio::{InputError as LibInputError, Method, MonteCarlo, Plan, Problem as LibProblem};
use proficio::{Schedule as LibSchedule, montecarlo};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyList;
use rand_chacha::ChaCha8Rng;

create_exception!(
    proficio,
    InputError,
    PyValueError,
    "Input that proficio cannot use: a file, a value or an option. The message is the \
     command line's: it names the file (when there is one), the place and the problem."
);

use proficio::bundled::LEGO_CELL;
use proficio::evaluators::grid::DEFAULT_MEMORY_BUDGET;

fn input_error(message: impl Into<String>) -> PyErr {
    InputError::new_err(message.into())
}

/// A library error, prefixed with the file it came from as the command line
/// prefixes it.
fn located(origin: Option<&str>) -> impl Fn(LibInputError) -> PyErr + '_ {
    move |e| match origin {
        Some(file) => input_error(format!("{file}: {e}")),
        None => input_error(e.to_string()),
    }
}

/// Reads a file as the command line does (its messages included).
fn read_text(path: &str) -> PyResult<String> {
    let bytes = std::fs::read(Path::new(path))
        .map_err(|e| input_error(format!("{path}: cannot read: {e}")))?;
    String::from_utf8(bytes).map_err(|e| {
        input_error(format!(
            "{path}: byte {}: the file is not valid UTF-8",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// A serialisable value as Python values, through JSON.
fn to_python<T: serde::Serialize + ?Sized>(py: Python<'_>, value: &T) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(value).expect("the library's values serialise");
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

fn to_pretty_json<T: serde::Serialize>(value: &T) -> String {
    serde_json::to_string_pretty(value).expect("the library's values serialise")
}

/// A problem: agents, skills, jobs, precedences and deadlines (FORMAT.md
/// "Problem file"), checked.
#[pyclass(module = "proficio", frozen)]
#[derive(Clone)]
struct Problem {
    file: ProblemFile,
    problem: LibProblem,
    origin: Option<String>,
}

impl Problem {
    fn new(file: ProblemFile, origin: Option<String>) -> PyResult<Problem> {
        let problem = LibProblem::from_file(file.clone()).map_err(located(origin.as_deref()))?;
        Ok(Problem {
            file,
            problem,
            origin,
        })
    }

    fn parse(text: &str, origin: Option<String>) -> PyResult<Problem> {
        let file: ProblemFile =
            proficio::parse::from_text(text).map_err(located(origin.as_deref()))?;
        Problem::new(file, origin)
    }
}

#[pymethods]
impl Problem {
    /// Reads a problem from JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Problem> {
        Problem::parse(text, None)
    }

    /// Reads a problem file; errors name the file.
    #[staticmethod]
    fn from_file(path: &str) -> PyResult<Problem> {
        Problem::parse(&read_text(path)?, Some(path.to_string()))
    }

    /// The bundled LEGO cell of the paper's study: two people, a robot, six kits.
    #[staticmethod]
    fn lego_cell() -> PyResult<Problem> {
        Problem::parse(LEGO_CELL, Some("lego-cell.json".into()))
    }

    /// The problem as pretty JSON (the command line's form).
    fn to_json(&self) -> String {
        to_pretty_json(&self.file)
    }

    /// The largest acceptable probability that any deadline is missed.
    #[getter]
    fn risk(&self) -> f64 {
        self.file.risk
    }

    /// The agents: `[{"id": ..., "kind": "human" | "robot"}]`.
    #[getter]
    fn agents(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python(py, &self.file.agents)
    }

    /// The people's ids (the human agents), in file order.
    #[getter]
    fn people(&self) -> Vec<String> {
        self.file
            .agents
            .iter()
            .filter(|a| a.kind == proficio::format::AgentKind::Human)
            .map(|a| a.id.clone())
            .collect()
    }

    /// The jobs: `[{"id": ..., "task": ...}]` (with `min`/`max` clamps where set).
    #[getter]
    fn jobs(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python(py, &self.file.jobs)
    }

    /// The skills: each agent's learning curve at each task it can do.
    #[getter]
    fn skills(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python(py, &self.file.skills)
    }

    /// The problem as a dict (the JSON file read by Python).
    fn to_dict(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python(py, &self.file)
    }

    fn __repr__(&self) -> String {
        format!(
            "Problem({} agents, {} jobs, {} deadlines)",
            self.file.agents.len(),
            self.file.jobs.len(),
            self.file.deadlines.len()
        )
    }
}

/// A schedule: each agent's jobs in order (FORMAT.md "Schedule file"). It is
/// checked against a problem where it is used.
#[pyclass(module = "proficio", frozen)]
#[derive(Clone)]
struct Schedule {
    file: ScheduleFile,
    origin: Option<String>,
}

impl Schedule {
    fn checked(&self, problem: &Problem) -> PyResult<LibSchedule> {
        LibSchedule::from_file(&problem.problem, &self.file)
            .map_err(located(self.origin.as_deref()))
    }
}

#[pymethods]
impl Schedule {
    /// Reads a schedule from JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Schedule> {
        Ok(Schedule {
            file: proficio::parse::from_text(text).map_err(located(None))?,
            origin: None,
        })
    }

    /// Reads a schedule file; errors (here and where it is used) name the file.
    #[staticmethod]
    fn from_file(path: &str) -> PyResult<Schedule> {
        Ok(Schedule {
            file: proficio::parse::from_text(&read_text(path)?).map_err(located(Some(path)))?,
            origin: Some(path.to_string()),
        })
    }

    /// The schedule as pretty JSON (the command line's form).
    fn to_json(&self) -> String {
        to_pretty_json(&self.file)
    }

    /// Each agent's jobs in order: `{"alex": ["build-car#1", ...], ...}`.
    #[getter]
    fn agents(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python(py, &self.file.agents)
    }

    /// The jobs kept in place by a re-plan.
    #[getter]
    fn pinned(&self) -> Vec<String> {
        self.file.pinned.clone()
    }

    fn __repr__(&self) -> String {
        let jobs: usize = self.file.agents.0.iter().map(|(_, j)| j.len()).sum();
        format!("Schedule({} agents, {jobs} jobs)", self.file.agents.0.len())
    }
}

/// Observed durations (FORMAT.md "Observations file").
#[pyclass(module = "proficio", frozen)]
#[derive(Clone)]
struct Observations {
    file: ObservationsFile,
    origin: Option<String>,
}

#[pymethods]
impl Observations {
    /// Reads observations from JSON text.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Observations> {
        Ok(Observations {
            file: proficio::parse::from_text(text).map_err(located(None))?,
            origin: None,
        })
    }

    /// Reads an observations file; errors name the file.
    #[staticmethod]
    fn from_file(path: &str) -> PyResult<Observations> {
        Ok(Observations {
            file: proficio::parse::from_text(&read_text(path)?).map_err(located(Some(path)))?,
            origin: Some(path.to_string()),
        })
    }

    /// The observations as pretty JSON.
    fn to_json(&self) -> String {
        to_pretty_json(&self.file)
    }

    /// The entries: `[{"agent", "task", "duration", ...}]`.
    #[getter]
    fn observations(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python(py, &self.file.observations)
    }

    /// The round the times are for, if the file says.
    #[getter]
    fn round(&self) -> Option<u32> {
        self.file.round
    }

    fn __len__(&self) -> usize {
        self.file.observations.len()
    }

    fn __repr__(&self) -> String {
        format!("Observations({} entries)", self.file.observations.len())
    }
}

fn method_of(name: &str) -> PyResult<Method> {
    Method::from_name(name).ok_or_else(|| {
        input_error(format!(
            "method: unknown method `{name}` (expected one of {})",
            Method::ALL.map(Method::as_str).join(", ")
        ))
    })
}

fn allocation_of(name: &str) -> PyResult<RiskAllocation> {
    match name {
        "uniform" => Ok(RiskAllocation::Uniform),
        "optimized" => Ok(RiskAllocation::Optimized),
        _ => Err(input_error(format!(
            "risk_allocation: unknown allocation `{name}` (expected uniform or optimized)"
        ))),
    }
}

fn estimator_of(name: &str) -> PyResult<Estimator> {
    Estimator::from_name(name).ok_or_else(|| {
        input_error(format!(
            "estimator: unknown estimator `{name}` (expected posterior, map or kalman)"
        ))
    })
}

fn check_samples(samples: usize) -> PyResult<()> {
    proficio::online::limits::check_samples(samples, false).map_err(setting_error)
}

/// Evaluates `schedule` on `problem` as `proficio evaluate` does and returns its
/// evaluation (FORMAT.md "Evaluation") as a dict.
#[pyfunction]
#[pyo3(signature = (problem, schedule, method = "bound", risk_allocation = "uniform", samples = montecarlo::DEFAULT_SAMPLES, seed = 0, grid_step = None, memory_budget = DEFAULT_MEMORY_BUDGET))]
fn evaluate(
    py: Python<'_>,
    problem: &Problem,
    schedule: &Schedule,
    method: &str,
    risk_allocation: &str,
    samples: usize,
    seed: u64,
    grid_step: Option<f64>,
    memory_budget: u64,
) -> PyResult<Py<PyAny>> {
    check_samples(samples)?;
    if let Some(step) = grid_step
        && !(step.is_finite() && step > 0.0)
    {
        return Err(input_error(format!(
            "grid_step must be a positive number of seconds, found {step}"
        )));
    }
    let method = method_of(method)?;
    let allocation = allocation_of(risk_allocation)?;
    let checked = schedule.checked(problem)?;
    let lib = &problem.problem;
    let evaluation = py.detach(|| {
        let plan = Plan::new(lib, &checked);
        let options = EvaluateOptions {
            allocation,
            montecarlo: MonteCarlo { samples, seed },
            grid: proficio::evaluators::grid::GridConfig {
                step: grid_step,
                memory_budget: Some(memory_budget),
                ..Default::default()
            },
            ..EvaluateOptions::default()
        };
        evaluation::try_evaluate(lib, &plan, method, &options)
    });
    let evaluation = evaluation.map_err(|refusal| input_error(refusal.to_string()))?;
    to_python(py, &evaluation)
}

/// The makespans of `samples` simulated executions of `schedule` (the Monte
/// Carlo evaluator's samples, in sample order), as a list of floats; the
/// package's `montecarlo_makespans` turns it into a numpy array.
#[pyfunction]
#[pyo3(signature = (problem, schedule, samples = montecarlo::DEFAULT_SAMPLES, seed = 0))]
fn montecarlo_makespans(
    py: Python<'_>,
    problem: &Problem,
    schedule: &Schedule,
    samples: usize,
    seed: u64,
) -> PyResult<Vec<f64>> {
    check_samples(samples)?;
    let checked = schedule.checked(problem)?;
    let lib = &problem.problem;
    Ok(py.detach(|| {
        let plan = Plan::new(lib, &checked);
        montecarlo::sample(&plan, MonteCarlo { samples, seed }).makespans
    }))
}

/// Searches for a schedule as `proficio solve` does (same options, same
/// result for the same seed and generations).
#[pyfunction]
#[pyo3(signature = (problem, lambda_ = 0.0, time_limit = 10.0, generations = None, seed = 0, start = None, pin = Vec::new(), population = 24, makespan = "bound", risk_allocation = "optimized", cp_start_jobs = proficio::search::solve::CP_START_JOBS, cp_repair_jobs = proficio::search::solve::CP_REPAIR_JOBS))]
fn solve(
    py: Python<'_>,
    problem: &Problem,
    lambda_: f64,
    time_limit: f64,
    generations: Option<usize>,
    seed: u64,
    start: Option<&Schedule>,
    pin: Vec<String>,
    population: usize,
    makespan: &str,
    risk_allocation: &str,
    cp_start_jobs: usize,
    cp_repair_jobs: usize,
) -> PyResult<Schedule> {
    let makespan = match makespan {
        "bound" => MakespanMode::Bound,
        "mean" => MakespanMode::Mean,
        _ => {
            return Err(input_error(format!(
                "makespan: unknown makespan term `{makespan}` (expected bound or mean)"
            )));
        }
    };
    let config = SolveConfig {
        objective: Objective {
            lambda: lambda_,
            makespan,
            allocation: allocation_of(risk_allocation)?,
            ..Objective::default()
        },
        population,
        generations,
        time_limit,
        seed,
        cp_start_jobs,
        cp_repair_jobs,
    };
    let solve_error = |e: proficio::search::solve::SolveError| input_error(e.to_string());
    config.check().map_err(solve_error)?;
    let start_schedule = start.map(|s| s.checked(problem)).transpose()?;
    let start = start_from(
        &problem.problem,
        start
            .zip(start_schedule)
            .map(|(s, checked)| (&s.file, checked)),
        &pin,
    )
    .map_err(solve_error)?;
    let lib = &problem.problem;
    let solution = py
        .detach(|| solve_problem(lib, &config, start, &mut |_| {}))
        .map_err(solve_error)?;
    Ok(Schedule {
        file: solution.file,
        origin: None,
    })
}

/// Applies observed durations to the problem's skills as `proficio update`
/// does and returns the updated problem.
#[pyfunction]
#[pyo3(signature = (problem, observations, estimator = "posterior", alpha = learning::kalman::DEFAULT_ALPHA))]
fn update(
    py: Python<'_>,
    problem: &Problem,
    observations: &Observations,
    estimator: &str,
    alpha: f64,
) -> PyResult<Problem> {
    if !(alpha.is_finite() && (0.0..=1.0).contains(&alpha)) {
        return Err(input_error(format!(
            "alpha must lie in [0, 1], found {alpha}"
        )));
    }
    let estimator = estimator_of(estimator)?;
    let observed =
        proficio::observations::validate_observations(&problem.problem, &observations.file)
            .map_err(located(observations.origin.as_deref()))?;
    let config = UpdateConfig {
        estimator,
        kalman: KalmanConfig { alpha },
        ..UpdateConfig::default()
    };
    let updated = py
        .detach(|| learning::update(&problem.file, &problem.problem, &observed, &config))
        .map_err(located(problem.origin.as_deref()))?;
    Problem::new(updated, None)
}

/// A new person's skills from a population file (CSV), as `proficio prior`
/// prints them: `{"skills": [...], "person_effect": {...}}` (the person effect
/// when the file has two or more tasks).
#[pyfunction]
#[pyo3(signature = (csv_path, agent, tasks = None, bootstrap = 100, seed = 0))]
fn prior(
    py: Python<'_>,
    csv_path: &str,
    agent: &str,
    tasks: Option<Vec<String>>,
    bootstrap: usize,
    seed: u64,
) -> PyResult<Py<PyAny>> {
    if agent.is_empty() {
        return Err(input_error("agent must be a non-empty id"));
    }
    if bootstrap > 100_000 {
        return Err(input_error(format!(
            "bootstrap must be at most 100000, found {bootstrap}"
        )));
    }
    let text = read_text(csv_path)?;
    let config = PriorConfig {
        bootstrap,
        seed,
        ..PriorConfig::default()
    };
    let out = py
        .detach(|| learning::prior_output(&text, agent, tasks.as_deref(), &config))
        .map_err(located(Some(csv_path)))?;
    to_python(py, &out)
}

/// A random problem as `proficio generate` makes it.
#[pyfunction]
#[pyo3(signature = (jobs = 20, agents = 3, seed = 0, humans = None, repetitions = 4, risk = 0.05))]
fn generate(
    jobs: usize,
    agents: usize,
    seed: u64,
    humans: Option<usize>,
    repetitions: usize,
    risk: f64,
) -> PyResult<Problem> {
    let config = GeneratorConfig {
        jobs,
        agents,
        humans,
        repetitions,
        risk,
        ..GeneratorConfig::default()
    };
    let file = generate_problem(&config, seed).map_err(|e| input_error(e.to_string()))?;
    Problem::new(file, None)
}

/// The session settings from keyword arguments, checked as the command line
/// checks its options.
fn session_config(
    strategy: Strategy,
    rounds: u32,
    seed: u64,
    generations: usize,
    population: usize,
    time_limit: Option<f64>,
    estimator: &str,
    person_effect: &str,
    name: Option<String>,
) -> PyResult<SessionConfig> {
    let person_effect = PersonEffect::from_text(person_effect)
        .map_err(|e| input_error(format!("person_effect {e}")))?;
    let config = SessionConfig {
        strategy,
        rounds,
        seed,
        name,
        settings: Settings {
            generations,
            population,
            time_limit,
            estimator: estimator_of(estimator)?.as_str().into(),
            person_effect,
            ..Settings::default()
        },
    };
    // The library's limits, which the command line and the console share.
    config.check().map_err(setting_error)?;
    Ok(config)
}

/// A setting out of the library's limits, named as the keyword is.
fn setting_error(error: SettingError) -> PyErr {
    input_error(error.to_string())
}

fn strategy_of(name: &str) -> PyResult<Strategy> {
    Strategy::from_name(name).ok_or_else(|| {
        input_error(format!(
            "strategy: unknown strategy `{name}` (expected one of {}, custom, or a callable)",
            Strategy::ALL.map(Strategy::as_str).join(", ")
        ))
    })
}

/// The rounds loop (FORMAT.md "Session file"): plan a round, record its
/// times, update everyone's curves, plan the next. `strategy` is a name or a
/// callable `strategy(round, estimates, history)` that returns the round's
/// diversity weight (in the paper's units: 50 is explore-exploit's), a
/// `Schedule`, or `None` to exploit; it is asked before every round.
#[pyclass(module = "proficio")]
struct Session {
    inner: LibSession,
    chooser: Option<Py<PyAny>>,
}

impl Session {
    /// Asks the callable strategy, if any, for the open round's plan.
    fn consult(&mut self, py: Python<'_>) -> PyResult<()> {
        let Some(chooser) = &self.chooser else {
            return Ok(());
        };
        let Some(open) = self.inner.current() else {
            return Ok(());
        };
        let round = open.round;
        let estimates = to_python(py, &self.inner.file().skills)?;
        let history = to_python(py, &self.inner.file().history[..(round - 1) as usize])?;
        let answer = chooser.bind(py).call1((round, estimates, history))?;
        if answer.is_none() {
            return Ok(());
        }
        let choice = choice_of(&answer, round)
            .map_err(|e| input_error(format!("strategy: {}", e.value(py))))?;
        let inner = &mut self.inner;
        py.detach(|| inner.choose(choice))
            .map_err(|e| input_error(format!("strategy: round {round}: {e}")))
    }
}

/// A round's plan from Python: a number (the weight) or a `Schedule`.
fn choice_of(plan: &Bound<'_, PyAny>, round: u32) -> PyResult<RoundChoice> {
    if let Ok(schedule) = plan.cast::<Schedule>() {
        Ok(RoundChoice::Schedule(schedule.get().file.clone()))
    } else if let Ok(lambda) = plan.extract::<f64>() {
        Ok(RoundChoice::Lambda(lambda))
    } else {
        Err(input_error(format!(
            "round {round}: got {}, expected a number (the weight), a Schedule or None",
            plan.get_type().name()?
        )))
    }
}

#[pymethods]
impl Session {
    /// Starts a session on a round template and plans round 1.
    #[new]
    #[pyo3(signature = (problem, strategy = None, rounds = 5, seed = 0, generations = DEFAULT_GENERATIONS, population = DEFAULT_POPULATION, time_limit = None, estimator = "posterior", person_effect = "generator", name = None))]
    fn new(
        py: Python<'_>,
        problem: &Problem,
        strategy: Option<Bound<'_, PyAny>>,
        rounds: u32,
        seed: u64,
        generations: usize,
        population: usize,
        time_limit: Option<f64>,
        estimator: &str,
        person_effect: &str,
        name: Option<String>,
    ) -> PyResult<Session> {
        let (strategy, chooser) = match strategy {
            None => (Strategy::Exploit, None),
            Some(s) if s.is_callable() => (Strategy::Custom, Some(s.unbind())),
            Some(s) => {
                let name: String = s.extract().map_err(|_| {
                    input_error("strategy: expected a strategy's name or a callable")
                })?;
                if name == Strategy::Custom.as_str() {
                    (Strategy::Custom, None)
                } else {
                    (strategy_of(&name)?, None)
                }
            }
        };
        let config = session_config(
            strategy,
            rounds,
            seed,
            generations,
            population,
            time_limit,
            estimator,
            person_effect,
            name,
        )?;
        let template = problem.file.clone();
        let inner = py
            .detach(|| LibSession::new(template, config))
            .map_err(located(problem.origin.as_deref()))?;
        let mut session = Session { inner, chooser };
        session.consult(py)?;
        Ok(session)
    }

    /// Reads a session document; a `custom` session needs its callable again.
    #[staticmethod]
    #[pyo3(signature = (text, strategy = None))]
    fn from_json(text: &str, strategy: Option<Bound<'_, PyAny>>) -> PyResult<Session> {
        let inner = LibSession::from_json(text).map_err(located(None))?;
        let chooser = match strategy {
            Some(s) if s.is_callable() => Some(s.unbind()),
            Some(_) => return Err(input_error("strategy: expected a callable")),
            None => None,
        };
        Ok(Session { inner, chooser })
    }

    /// Replaces the open round's plan, before its times are recorded: a
    /// diversity weight in the paper's units (the session searches with it) or
    /// a `Schedule` (checked against the round). For sessions whose strategy is
    /// `custom` and chosen round by round.
    fn choose(&mut self, py: Python<'_>, plan: Bound<'_, PyAny>) -> PyResult<()> {
        let round = self.inner.round();
        let choice = choice_of(&plan, round)?;
        let inner = &mut self.inner;
        py.detach(|| inner.choose(choice))
            .map_err(|e| input_error(e.to_string()))
    }

    /// The session document as pretty JSON (`proficio session` reads it).
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    /// Records round `round`'s times and plans the next round.
    fn record(&mut self, py: Python<'_>, round: u32, observations: &Observations) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.record(round, &observations.file))
            .map_err(located(observations.origin.as_deref()))?;
        self.consult(py)
    }

    /// The open round, from 1 (the last once finished).
    #[getter]
    fn round(&self) -> u32 {
        self.inner.round()
    }

    /// The number of rounds.
    #[getter]
    fn rounds(&self) -> u32 {
        self.inner.rounds()
    }

    /// Whether every round has its times.
    #[getter]
    fn finished(&self) -> bool {
        self.inner.is_finished()
    }

    /// The strategy's name (`custom` for a callable).
    #[getter]
    fn strategy(&self) -> &'static str {
        self.inner.strategy().as_str()
    }

    /// The open round's schedule (`None` once finished).
    #[getter]
    fn schedule(&self) -> Option<Schedule> {
        self.inner.current().map(|r| Schedule {
            file: r.schedule.clone(),
            origin: None,
        })
    }

    /// What the robot says of the open round's schedule (`None` once finished).
    #[getter]
    fn announcement(&self) -> Option<String> {
        self.inner.current().map(|r| r.announcement.clone())
    }

    /// The current estimates: every skill with its curve, predictive sd of the
    /// next duration (`sd`) and practice.
    #[getter]
    fn estimates(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python(py, &self.inner.file().skills)
    }

    /// Every round so far (the open one last), as in the session document.
    #[getter]
    fn history(&self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        to_python(py, &self.inner.file().history)
    }

    /// The round template with the current estimates.
    #[getter]
    fn problem(&self) -> PyResult<Problem> {
        let mut file = self.inner.file().template.clone();
        file.skills = self.inner.file().skills.clone();
        Problem::new(file, None)
    }

    fn __repr__(&self) -> String {
        format!(
            "Session(strategy={}, round {} of {}{})",
            self.strategy(),
            self.inner.round(),
            self.inner.rounds(),
            if self.inner.is_finished() {
                ", finished"
            } else {
                ""
            }
        )
    }
}

/// A simulated session as `proficio simulate --json` prints it: a team drawn
/// around the problem's priors performs every round.
#[pyfunction]
#[pyo3(signature = (problem, strategy = "exploit", rounds = 5, seed = 0, generations = DEFAULT_GENERATIONS, population = DEFAULT_POPULATION, time_limit = None, estimator = "posterior", person_effect = "generator", spread = 1.0, shared = 0.7, replan = false, transfer = 0.0, model_transfer = None))]
fn simulate(
    py: Python<'_>,
    problem: &Problem,
    strategy: &str,
    rounds: u32,
    seed: u64,
    generations: usize,
    population: usize,
    time_limit: Option<f64>,
    estimator: &str,
    person_effect: &str,
    spread: f64,
    shared: f64,
    replan: bool,
    transfer: f64,
    model_transfer: Option<f64>,
) -> PyResult<Py<PyAny>> {
    let team = TeamConfig {
        spread,
        shared,
        transfer,
    };
    team.check().map_err(setting_error)?;
    let model_transfer = model_transfer.unwrap_or(transfer);
    check_model_transfer(model_transfer).map_err(setting_error)?;
    let session = session_config(
        strategy_of(strategy)?,
        rounds,
        seed,
        generations,
        population,
        time_limit,
        estimator,
        person_effect,
        None,
    )?;
    let config = SimulationConfig {
        session,
        team,
        replan,
        model_transfer: Some(model_transfer),
    };
    let template = &problem.file;
    let trace = py
        .detach(|| simulate_session(template, &config, seed))
        .map_err(located(problem.origin.as_deref()))?;
    to_python(py, &trace)
}

/// A simulated team: hidden learning curves drawn around each skill's prior
/// (as `simulate` draws them), which performs a session's rounds.
#[pyclass(module = "proficio")]
struct SimulatedTeam {
    team: Team,
    rng: ChaCha8Rng,
}

#[pymethods]
impl SimulatedTeam {
    /// Draws the team of `problem` from `seed`.
    #[new]
    #[pyo3(signature = (problem, seed = 0, spread = 1.0, shared = 0.7, transfer = 0.0))]
    fn new(
        problem: &Problem,
        seed: u64,
        spread: f64,
        shared: f64,
        transfer: f64,
    ) -> PyResult<SimulatedTeam> {
        let config = TeamConfig {
            spread,
            shared,
            transfer,
        };
        config.check().map_err(setting_error)?;
        // Seeded as `proficio simulate` seeds its team, so that a session
        // driven by this team with the same seed is the command's.
        let (team, rng) =
            draw_team(&problem.file, &config, seed).map_err(located(problem.origin.as_deref()))?;
        Ok(SimulatedTeam { team, rng })
    }

    /// Performs the session's open round and returns its times (with each
    /// job and its finish), ready for `Session.record`.
    fn perform(&mut self, py: Python<'_>, session: &Session) -> PyResult<Observations> {
        let inner = &session.inner;
        let round = inner.round();
        let schedule = inner
            .schedule_of(round)
            .filter(|_| !inner.is_finished())
            .ok_or_else(|| input_error("session: the session is finished: no round to perform"))?;
        let (team, rng) = (&mut self.team, &mut self.rng);
        let mut file = py.detach(|| team.perform(inner.problem(), &schedule, rng).observations);
        file.round = Some(round);
        Ok(Observations { file, origin: None })
    }

    /// The makespan of the open round's schedule at the people's true mean
    /// durations, seconds.
    fn true_makespan(&self, session: &Session) -> PyResult<f64> {
        let inner = &session.inner;
        let schedule = inner
            .schedule_of(inner.round())
            .ok_or_else(|| input_error("session: no round"))?;
        Ok(self.team.true_makespan(inner.problem(), &schedule))
    }
}

/// Runs one of `proficio-lab`'s experiments (`bound`, `learning`, `search`,
/// `study`) into the folder `out`, as `proficio experiment NAME --out OUT`
/// does: `options` is a JSON object of its settings (the command line's flags
/// with underscores; missing ones take the command line's defaults), and the
/// study runs on `problem` (default: the bundled LEGO cell).
#[pyfunction]
#[pyo3(signature = (name, out, options, problem = None))]
fn experiment(
    py: Python<'_>,
    name: &str,
    out: &str,
    options: &str,
    problem: Option<&Problem>,
) -> PyResult<()> {
    let mut options: serde_json::Value =
        serde_json::from_str(options).map_err(|e| input_error(format!("options: {e}")))?;
    let Some(fields) = options.as_object_mut() else {
        return Err(input_error("options: expected an object of settings"));
    };
    if fields.contains_key("out") {
        return Err(input_error(
            "options: give the folder as `out`, not as an option",
        ));
    }
    let names_problem = fields.contains_key("problem");
    fields.insert("out".into(), out.into());
    fn settings<T: serde::de::DeserializeOwned>(options: serde_json::Value) -> PyResult<T> {
        serde_json::from_value(options).map_err(|e| input_error(format!("options: {e}")))
    }
    let progress = proficio_lab::Silent;
    let outcome = match name {
        "bound" => {
            let settings = settings(options)?;
            py.detach(|| proficio_lab::bound::run(&settings, &progress))
        }
        "learning" => {
            let settings = settings(options)?;
            py.detach(|| proficio_lab::learning::run(&settings, &progress))
        }
        "search" => {
            let settings = settings(options)?;
            py.detach(|| proficio_lab::search::run(&settings, &progress))
        }
        "study" | "power" => {
            if names_problem {
                return Err(input_error(
                    "options: give the round template as `problem`, a proficio.Problem",
                ));
            }
            let template = match problem {
                Some(problem) => problem.file.clone(),
                None => proficio::parse::from_text(LEGO_CELL).map_err(located(None))?,
            };
            let origin = match problem.and_then(|p| p.origin.clone()) {
                Some(origin) => origin,
                None if problem.is_some() => "problem".into(),
                None => "the bundled LEGO cell".into(),
            };
            if name == "study" {
                let mut settings: proficio_lab::study::StudyExperiment = settings(options)?;
                settings.problem = origin;
                py.detach(|| proficio_lab::study::run(&settings, &template, &progress))
            } else {
                let mut settings: proficio_lab::power::PowerExperiment = settings(options)?;
                settings.problem = origin;
                py.detach(|| proficio_lab::power::run(&settings, &template, &progress))
            }
        }
        other => {
            return Err(input_error(format!(
                "unknown experiment `{other}` (expected bound, learning, search, study or power)"
            )));
        }
    };
    outcome.map_err(|e| {
        if e.is_usage() {
            input_error(e.to_string())
        } else {
            pyo3::exceptions::PyOSError::new_err(e.to_string())
        }
    })
}

/// The analysis of a study file (its CSV text) as `proficio study analyze
/// --json` prints it, and with `survey` (the survey CSV's text) the
/// questionnaire analysis (H2 to H4) under `questionnaire`.
#[pyfunction]
#[pyo3(signature = (data, survey = None))]
fn analyze_study(py: Python<'_>, data: &str, survey: Option<&str>) -> PyResult<Py<PyAny>> {
    let rows = proficio::study::parse_study_csv(data).map_err(located(Some("data")))?;
    let analysis = proficio::study::analyze(&rows).map_err(located(Some("data")))?;
    let mut value = serde_json::to_value(&analysis)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    if let Some(survey) = survey {
        let answers =
            proficio::survey::parse_survey_csv(survey).map_err(located(Some("survey")))?;
        let q = proficio::study::questionnaire::analyze_questionnaire(&rows, &answers)
            .map_err(located(Some("survey")))?;
        value["questionnaire"] = serde_json::to_value(&q)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    }
    to_python(py, &value)
}

/// How many sessions a study needs, from a study file (its CSV text), as
/// `proficio study power` estimates it: the whole analysis as a dict
/// (`sizes`, one per number of sessions per strategy, with `sessions`,
/// `power`, `se`, `detectable` and `pairs`; `reached`; `needed`; the data and
/// the settings).
#[pyfunction]
#[pyo3(signature = (data, sessions = None, alpha = 0.05, replicates = 2000, seed = 1))]
fn study_power(
    py: Python<'_>,
    data: &str,
    sessions: Option<Vec<usize>>,
    alpha: f64,
    replicates: usize,
    seed: u64,
) -> PyResult<Py<PyAny>> {
    use proficio::study::power::{PowerError, PowerSettings, between_power};
    let settings = PowerSettings {
        sessions: sessions.unwrap_or_else(|| PowerSettings::default().sessions),
        alpha,
        replicates,
        seed,
    };
    let refused = |e: PowerError| match e {
        PowerError::Setting { setting, message } => {
            input_error(format!("{setting} must {message}"))
        }
        other => input_error(format!("data: {other}")),
    };
    settings.check().map_err(refused)?;
    let rows = proficio::study::parse_study_csv(data).map_err(located(Some("data")))?;
    let analysis = proficio::study::analyze(&rows).map_err(located(Some("data")))?;
    let (names, groups) = analysis.improvements();
    let power = py
        .detach(|| between_power(&names, &groups, &settings, &|| {}))
        .map_err(refused)?;
    to_python(py, &power)
}

/// The strategies a session can be given by name.
#[pyfunction]
fn strategies(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    PyList::new(py, Strategy::ALL.map(Strategy::as_str))
}

#[pymodule]
fn _proficio(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add_class::<Problem>()?;
    m.add_class::<Schedule>()?;
    m.add_class::<Observations>()?;
    m.add_class::<Session>()?;
    m.add_class::<SimulatedTeam>()?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo_makespans, m)?)?;
    m.add_function(wrap_pyfunction!(solve, m)?)?;
    m.add_function(wrap_pyfunction!(update, m)?)?;
    m.add_function(wrap_pyfunction!(prior, m)?)?;
    m.add_function(wrap_pyfunction!(generate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(strategies, m)?)?;
    m.add_function(wrap_pyfunction!(experiment, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_study, m)?)?;
    m.add_function(wrap_pyfunction!(study_power, m)?)?;
    Ok(())
}
