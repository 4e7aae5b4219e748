//! [`solve`]: the optimisation loop that runs pumpkin on the model under
//! ever tighter makespan bounds within a time and step budget, re-times each
//! solution and keeps the best that meets every deadline; and the statistics
//! of a run.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

use pumpkin_conflict_resolvers::resolvers::ResolutionResolver;
use pumpkin_core::branching::Brancher;
use pumpkin_core::branching::branchers::dynamic_brancher::DynamicBrancher;
use pumpkin_core::branching::branchers::warm_start::WarmStart;
use pumpkin_core::predicate;
use pumpkin_core::results::{ProblemSolution, SatisfactionResultUnderAssumptions};
use pumpkin_core::termination::TimeBudget;
use pumpkin_core::variables::Literal;

use crate::ids::JobId;
use crate::model::Problem;
use crate::schedule::Schedule;
use crate::search::exact::ExactSolution;
use crate::search::greedy::earliest_deadline_first;
use crate::timing::Plan;

use super::frame::Frame;
use super::model::{Model, Var};
use super::surrogate::Data;
use super::{CpConfig, CpError, CpOutcome, check_schedule};

/// The best schedule of the surrogate by constraint programming (model in the
/// module documentation), within `config.time_limit`.
pub fn solve(problem: &Problem, config: &CpConfig) -> Result<CpOutcome, CpError> {
    solve_with_stats(problem, config).map(|(outcome, _)| outcome)
}

/// How a run of the engine went, for measurements.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CpStats {
    /// Solutions the solver found (each strictly better in the surrogate than
    /// the one before, the warm start or greedy schedule included).
    pub solutions: usize,
    /// When the solver found its first solution, from the call.
    pub first_solution: Option<Duration>,
    /// Time spent building the model, from the call.
    pub build: Duration,
    /// Time of the whole call.
    pub total: Duration,
}

/// [`solve`], with statistics of the run.
pub fn solve_with_stats(
    problem: &Problem,
    config: &CpConfig,
) -> Result<(CpOutcome, CpStats), CpError> {
    if let Some(warm) = &config.warm_start {
        check_schedule(problem, warm)?;
    }
    let frame = Frame::pinned(problem, config)?;
    let run = run(problem, config, &frame, config.warm_start.as_ref())?;
    let stats = run.stats.clone();
    Ok((run.outcome(), stats))
}

/// Stops the solver at a wall-clock moment or after a number of steps,
/// whichever comes first.
struct Budget {
    time: TimeBudget,
    steps_left: Option<u64>,
}

impl pumpkin_core::termination::TerminationCondition for Budget {
    fn should_stop(&mut self) -> bool {
        if let Some(left) = &mut self.steps_left {
            if *left == 0 {
                return true;
            }
            *left -= 1;
        }
        self.time.should_stop()
    }
}

/// A schedule found, with its CP times.
pub(super) struct Found {
    pub(super) solution: ExactSolution,
    /// The solver's start and finish of each job, in CP units (empty for the
    /// warm start). Only the tests read them: they check them against the timing.
    #[cfg_attr(not(test), allow(dead_code))]
    pub(super) cp_start: Vec<i64>,
    #[cfg_attr(not(test), allow(dead_code))]
    pub(super) cp_finish: Vec<i64>,
}

/// The result of one run of the optimisation loop.
pub(super) struct Run {
    pub(super) best: Option<Found>,
    /// The surrogate optimum was proven (or infeasibility, with no best).
    pub(super) proven: bool,
    /// Lower bound of the surrogate makespan, in time units.
    pub(super) lower_bound: f64,
    pub(super) stats: CpStats,
}

impl Run {
    pub(super) fn outcome(self) -> CpOutcome {
        match (self.best, self.proven) {
            (Some(best), true) => CpOutcome::Optimal(best.solution),
            (Some(best), false) => CpOutcome::Feasible {
                solution: best.solution,
                lower_bound: self.lower_bound,
            },
            (None, true) => CpOutcome::Infeasible,
            (None, false) => CpOutcome::Unknown {
                lower_bound: self.lower_bound,
            },
        }
    }
}

/// The solver's first guesses: variables and the values to try for them.
pub(super) type Hint = (Vec<Var>, Vec<i32>);

/// The reference schedule as the solver's first guesses: each job on its
/// reference agent, then each start at its reference time (earliest first),
/// for pumpkin's warm-start brancher, which tries them in that order (skipping
/// those that propagation has already decided) until its first solution.
/// `None` when the reference cannot be timed on the surrogate.
pub(super) fn phase_hint(
    data: &Data,
    reference: &Schedule,
    start: &[Var],
    x: &[Vec<(usize, Literal)>],
) -> Option<Hint> {
    let (s, _) = data.surrogate_times(reference.lists())?;
    let mut vars = Vec::new();
    let mut values = Vec::new();
    for (j, options) in x.iter().enumerate().filter(|(_, o)| o.len() > 1) {
        let agent = reference.agent_of(JobId::from_index(j)).index();
        for &(a, lit) in options {
            vars.push(lit.get_integer_variable());
            values.push(i32::from(a == agent));
        }
    }
    let mut order: Vec<usize> = (0..start.len()).collect();
    order.sort_by_key(|&j| (s[j], j));
    for j in order {
        vars.push(start[j]);
        values.push(i32::try_from(s[j]).ok()?);
    }
    Some((vars, values))
}

/// The schedule of `lists` re-timed, if it is valid and meets every deadline.
fn retimed(problem: &Problem, lists: Vec<Vec<JobId>>) -> Option<ExactSolution> {
    let schedule = Schedule::new(problem, lists).ok()?;
    let timing = Plan::new(problem, &schedule).expected_timing();
    timing
        .deadline_slack
        .iter()
        .all(|&s| s >= 0.0)
        .then_some(ExactSolution {
            schedule,
            makespan: timing.makespan,
        })
}

/// The optimisation loop of the parent module's documentation: `warm` (or
/// else the earliest-deadline-first schedule) is the surrogate's reference
/// and, when it meets the deadlines, the first incumbent; the model is built
/// on `frame` and solved under ever tighter makespan bounds within the
/// limits of `config`.
pub(super) fn run(
    problem: &Problem,
    config: &CpConfig,
    frame: &Frame,
    warm: Option<&Schedule>,
) -> Result<Run, CpError> {
    let began = Instant::now();
    let greedy;
    let reference = match warm {
        Some(w) => w,
        None => {
            greedy = earliest_deadline_first(problem);
            &greedy
        }
    };
    let data = Data::new(problem, config.durations, reference)?;
    let (n, m) = (data.n, data.m);
    if n == 0 {
        let solution = retimed(problem, vec![Vec::new(); m]);
        return Ok(Run {
            proven: true,
            lower_bound: 0.0,
            stats: CpStats::default(),
            best: solution.map(|solution| Found {
                solution,
                cp_start: Vec::new(),
                cp_finish: Vec::new(),
            }),
        });
    }
    let to_time = |t: i64| t as f64 / data.scale;
    // The bound of a scaled surrogate loses up to one unit per duration and
    // wait on the critical path (the durations were rounded up).
    let slack = if data.scale == 1.0 {
        0
    } else {
        (n + data.waits) as i64
    };

    // The incumbent: the warm start (or the greedy schedule) when it meets the
    // deadlines, both in the surrogate and re-timed.
    let reference_ms = data.surrogate_makespan(reference.lists());
    let mut best: Option<Found> = None;
    if let Some(solution) = retimed(problem, reference.lists().to_vec())
        && reference_ms.is_some()
    {
        best = Some(Found {
            solution,
            cp_start: Vec::new(),
            cp_finish: Vec::new(),
        });
    }
    // Keep a reference that violates the frame (it cannot, but a caller's pins
    // or free set are taken from it) out of the bound.
    let horizon = reference_ms.filter(|_| best.is_some());

    let Some(model) = Model::build(&data, frame, horizon)? else {
        // Empty windows: no schedule of makespan at most the horizon exists.
        return Ok(Run {
            proven: true,
            lower_bound: 0.0,
            best,
            stats: CpStats {
                total: began.elapsed(),
                ..CpStats::default()
            },
        });
    };
    let lower_static = to_time((model.lower - slack).max(0));
    let mut bound = match horizon {
        Some(h) => h - 1,
        None => model.horizon,
    };
    let built = began.elapsed();
    let remaining = config.time_limit.saturating_sub(built);
    let Model {
        mut solver,
        start,
        finish,
        x,
        c,
        ..
    } = model;
    // A reference that misses a deadline is no incumbent, and the solver
    // would start from nothing: its first guesses are then the reference's
    // agents and times, so that it searches near the schedule it is to
    // repair. (An incumbent's guesses would only rebuild the incumbent, which
    // the bound `C <= best - 1` refutes.)
    let hint = if best.is_none() {
        phase_hint(&data, reference, &start, &x)
    } else {
        None
    };
    let solved = catch_unwind(AssertUnwindSafe(|| {
        let mut branchers: Vec<Box<dyn Brancher>> = Vec::new();
        if let Some((vars, values)) = hint {
            branchers.push(Box::new(WarmStart::new(&vars, &values)));
        }
        branchers.push(Box::new(solver.default_brancher()));
        let mut brancher = DynamicBrancher::new(branchers);
        let mut resolver = ResolutionResolver::default();
        // One budget over every call of the loop below, so the limits bound
        // the whole solve.
        let mut termination = Budget {
            time: TimeBudget::starting_now(remaining),
            steps_left: config.step_limit,
        };
        let mut proven = false;
        let mut lists_found: Vec<(Vec<usize>, Vec<i64>, Vec<i64>)> = Vec::new();
        let mut first = None;
        loop {
            if bound < 0 {
                proven = true;
                break;
            }
            let result = solver.satisfy_under_assumptions(
                &mut brancher,
                &mut termination,
                &mut resolver,
                &[predicate![c <= bound as i32]],
            );
            match result {
                SatisfactionResultUnderAssumptions::Satisfiable(satisfiable) => {
                    let solution = satisfiable.solution();
                    let s: Vec<i64> = start
                        .iter()
                        .map(|&v| i64::from(solution.get_integer_value(v)))
                        .collect();
                    let f: Vec<i64> = finish
                        .iter()
                        .map(|&v| i64::from(solution.get_integer_value(v)))
                        .collect();
                    let agent: Vec<usize> = x
                        .iter()
                        .map(|options| {
                            options
                                .iter()
                                .find(|(_, lit)| solution.get_literal_value(*lit))
                                .map_or(usize::MAX, |&(a, _)| a)
                        })
                        .collect();
                    bound = f.iter().copied().max().unwrap_or(0) - 1;
                    first = first.or_else(|| Some(began.elapsed()));
                    lists_found.push((agent, s, f));
                }
                SatisfactionResultUnderAssumptions::UnsatisfiableUnderAssumptions(_)
                | SatisfactionResultUnderAssumptions::Unsatisfiable(_) => {
                    proven = true;
                    break;
                }
                SatisfactionResultUnderAssumptions::Unknown(_) => break,
            }
        }
        let root = i64::from(solver.lower_bound(&c));
        (proven, lists_found, root, first)
    }))
    .map_err(|_| CpError::Solver("pumpkin panicked".into()))?;
    let (proven, found, root, first_solution) = solved;
    let stats = CpStats {
        solutions: found.len(),
        first_solution,
        build: built,
        total: began.elapsed(),
    };

    for (agent, s, f) in found {
        if agent.contains(&usize::MAX) {
            return Err(CpError::Solver("a job has no agent in a solution".into()));
        }
        let mut lists: Vec<Vec<usize>> = vec![Vec::new(); m];
        for j in 0..n {
            lists[agent[j]].push(j);
        }
        for list in &mut lists {
            list.sort_by_key(|&j| (s[j], f[j], data.rank[j]));
        }
        let lists = lists
            .into_iter()
            .map(|l| l.into_iter().map(JobId::from_index).collect())
            .collect();
        if let Some(solution) = retimed(problem, lists)
            && best
                .as_ref()
                .is_none_or(|b| solution.makespan < b.solution.makespan)
        {
            best = Some(Found {
                solution,
                cp_start: s,
                cp_finish: f,
            });
        }
    }
    let lower_bound = lower_static.max(to_time((root - slack).max(0)));
    Ok(Run {
        best,
        proven,
        lower_bound,
        stats,
    })
}
