//! `proficio experiment search`: the evolutionary search measured on generated
//! problems (anytime curves, evaluations per second, robust schedules found).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Duration;

use proficio::generate::generated_problem;
use proficio::search::evolution::SearchResult;
use proficio::search::greedy::earliest_deadline_first;
use proficio::search::objective::{Objective, Scorer};
use proficio::search::solve::{SolveConfig, solve, start_from};
use proficio::{Plan, Problem};
use serde::Deserialize;

use crate::peer::{self, Peer, PeerSettings};
use proficio::benchmarks::{noisy_benchmark, padded_benchmark};
use proficio::stats::{mean, percentile};

use crate::chart::{Series, line_chart};
use crate::report::{prepare_out, write_file};
use crate::{LabError, Progress};

/// The settings of the search experiment (`proficio experiment search`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SearchExperiment {
    /// Directory for report.md, results.csv and the plots (created if missing).
    pub out: PathBuf,
    /// Problems per shape.
    pub problems: usize,
    /// Seconds of search per problem.
    pub time_limit: f64,
    /// Base seed.
    pub seed: u64,
    /// A peer solver to compare with on the same problems and time limits.
    pub peer: Option<PeerSolver>,
    /// Multiplies the peer comparison's time limits.
    pub peer_time_scale: f64,
    /// Problems per size in the peer comparison (`None`: `problems`).
    pub peer_problems: Option<usize>,
    /// CP-SAT's workers, and the search's threads, in the peer comparison.
    pub peer_workers: usize,
    /// The Python interpreter that runs the peer (`None`: `$PROFICIO_PYTHON`, else a
    /// virtual environment created on first use; see [`Peer::prepare`]).
    pub python: Option<PathBuf>,
    /// Only the peer comparison.
    pub peer_only: bool,
}

impl Default for SearchExperiment {
    /// The command line's defaults (`proficio experiment search --help`), with no folder.
    fn default() -> Self {
        SearchExperiment {
            out: PathBuf::new(),
            problems: 5,
            time_limit: 2.0,
            seed: 1,
            peer: None,
            peer_time_scale: 1.0,
            peer_problems: None,
            peer_workers: 1,
            python: None,
            peer_only: false,
        }
    }
}

impl SearchExperiment {
    /// The settings of the peer comparison.
    pub fn peer_settings(&self) -> PeerSettings {
        PeerSettings {
            out: self.out.clone(),
            problems: self.peer_problems.unwrap_or(self.problems),
            time_scale: self.peer_time_scale,
            workers: self.peer_workers,
            python: self.python.clone(),
            seed: self.seed,
        }
    }
}

/// A peer solver of the search experiment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PeerSolver {
    /// Google OR-Tools' CP-SAT, from PyPI.
    CpSat,
}

/// Problem shapes: jobs and agents.
const SHAPES: [(usize, usize); 6] = [(10, 2), (20, 3), (50, 3), (100, 5), (500, 10), (1000, 20)];

/// Fractions of the time limit at which the anytime curve is read.
const CHECKPOINTS: [f64; 8] = [0.0, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7, 1.0];

struct Run {
    jobs: usize,
    agents: usize,
    seed: u64,
    start_z: f64,
    start_robust: bool,
    final_z: f64,
    robust: bool,
    first_robust: Option<f64>,
    evaluations: u64,
    seconds: f64,
    /// Best z relative to the start at each checkpoint.
    curve: Vec<f64>,
    mc_quantile: f64,
}

/// The search as `proficio solve` runs it (lambda 0, the bound's quantile as
/// the makespan term, from the earliest-deadline-first schedule), so that what
/// improves `solve` shows in the experiment.
fn search(problem: &Problem, time_limit: f64, seed: u64) -> Result<SearchResult, LabError> {
    let config = SolveConfig {
        time_limit,
        seed,
        ..SolveConfig::default()
    };
    let usage = |e: proficio::search::solve::SolveError| LabError::Usage(e.to_string());
    let start = start_from(problem, None, &[]).map_err(usage)?;
    Ok(solve(problem, &config, start, &mut |_| {})
        .map_err(usage)?
        .result)
}

fn one(
    settings: &SearchExperiment,
    jobs: usize,
    agents: usize,
    index: usize,
) -> Result<Run, LabError> {
    let seed = settings.seed * 7_919 + (jobs as u64) * 101 + index as u64;
    let problem = generated_problem(jobs, agents, seed);
    let start = earliest_deadline_first(&problem);
    let start_score = Scorer::default().score(&problem, &start, &Objective::default());
    let limit = Duration::from_secs_f64(settings.time_limit);
    let result = search(&problem, settings.time_limit, seed)?;
    let curve = CHECKPOINTS
        .iter()
        .map(|&f| {
            let t = limit.mul_f64(f);
            let best = result
                .history
                .iter()
                .take_while(|(at, _)| *at <= t)
                .last()
                .map_or(start_score.z, |(_, s)| s.z);
            best / start_score.z
        })
        .collect();
    let first_robust = result
        .history
        .iter()
        .find(|(_, s)| s.robust)
        .map(|(t, _)| t.as_secs_f64());
    let plan = Plan::new(&problem, &result.best.schedule);
    let mc = proficio::montecarlo::estimate_montecarlo(
        &problem,
        &plan,
        proficio::MonteCarlo {
            samples: 20_000,
            seed,
        },
    );
    Ok(Run {
        jobs,
        agents,
        seed,
        start_z: start_score.z,
        start_robust: start_score.robust,
        final_z: result.best.score.z,
        robust: result.best.score.robust,
        first_robust,
        evaluations: result.evaluations,
        seconds: result.elapsed.as_secs_f64(),
        curve,
        mc_quantile: mc.makespan.quantile,
    })
}

/// Task counts of the benchmark-shaped deterministic problems.
const BENCHMARK_TASKS: [usize; 6] = [9, 12, 16, 20, 30, 44];

/// One benchmark-shaped problem: the search against the MILP.
struct ExactRun {
    tasks: usize,
    seed: u64,
    search: f64,
    search_seconds: f64,
    exact: Option<f64>,
    exact_optimal: bool,
    exact_seconds: f64,
}

/// Task counts of the noisy comparison against a padded exact schedule.
const PADDED_TASKS: [usize; 3] = [9, 12, 16];

/// One noisy problem: the search against the practitioner's approach.
struct PaddedRun {
    tasks: usize,
    search_q: f64,
    search_all_met: f64,
    padded_q: Option<f64>,
    padded_all_met: Option<f64>,
    /// Whether the bound certifies the search's schedule robust.
    search_robust: bool,
    /// Whether the bound certifies the padded schedule robust.
    padded_robust: Option<bool>,
}

/// A noisy benchmark-shaped problem (`proficio::benchmarks::noisy_benchmark`); the practitioner's
/// schedule is the exact optimum of the same problem with every duration
/// padded to `mean + z sd` (rounded up), `z` the normal quantile at
/// `1 - risk`; both schedules are judged by Monte Carlo on the noisy problem.
fn padded_one(
    settings: &SearchExperiment,
    tasks: usize,
    index: usize,
) -> Result<PaddedRun, LabError> {
    use proficio::search::exact::milp;
    let seed = settings.seed * 15_485_863 + (tasks as u64) * 17 + index as u64;
    let noisy = noisy_benchmark(tasks, seed);
    let padded = padded_benchmark(&noisy);
    let noisy = Problem::from_file(noisy).expect("a noisy benchmark is valid");
    let padded = Problem::from_file(padded).expect("a padded benchmark is valid");
    let judge =
        |schedule: &proficio::Schedule| proficio::montecarlo::judge(&noisy, schedule, 20_000, seed);
    let found = search(&noisy, settings.time_limit, seed)?;
    let (search_q, search_all_met) = judge(&found.best.schedule);
    let exact = milp(&padded, Duration::from_secs_f64(10.0 * settings.time_limit)).ok();
    let padded_schedule = exact
        .as_ref()
        .and_then(|o| o.solution())
        .and_then(|s| proficio::Schedule::new(&noisy, s.schedule.lists().to_vec()).ok());
    let padded_result = padded_schedule.as_ref().map(judge);
    let padded_robust = padded_schedule.as_ref().map(|s| {
        proficio::search::objective::Scorer::default()
            .score(&noisy, s, &Objective::default())
            .robust
    });
    Ok(PaddedRun {
        tasks,
        search_q,
        search_all_met,
        padded_q: padded_result.map(|r| r.0),
        padded_all_met: padded_result.map(|r| r.1),
        search_robust: found.best.score.robust,
        padded_robust,
    })
}

fn exact_one(
    settings: &SearchExperiment,
    tasks: usize,
    index: usize,
) -> Result<ExactRun, LabError> {
    use proficio::benchmarks::hri_benchmark;
    use proficio::search::exact::milp;
    let seed = settings.seed * 104_729 + (tasks as u64) * 131 + index as u64;
    let problem = Problem::from_file(hri_benchmark(tasks, seed)).expect("benchmarks are valid");
    let limit = Duration::from_secs_f64(settings.time_limit);
    let found = search(&problem, settings.time_limit, seed)?;
    let makespan = Plan::new(&problem, &found.best.schedule)
        .expected_timing()
        .makespan;
    // The exact solver gets the same time as the search on the large
    // problems, and ten times as long on the small ones (to prove optimality).
    let exact_limit = if tasks <= 20 { limit * 10 } else { limit };
    let clock = std::time::Instant::now();
    let outcome = milp(&problem, exact_limit).ok();
    let exact_seconds = clock.elapsed().as_secs_f64();
    Ok(ExactRun {
        tasks,
        seed,
        search: if found.best.score.robust {
            makespan
        } else {
            f64::INFINITY
        },
        search_seconds: found.elapsed.as_secs_f64(),
        exact: outcome
            .as_ref()
            .and_then(|o| o.solution())
            .map(|s| s.makespan),
        exact_optimal: outcome.as_ref().is_some_and(|o| o.is_optimal()),
        exact_seconds,
    })
}

/// Runs the experiment and writes the report.
pub fn run(settings: &SearchExperiment, progress: &dyn Progress) -> Result<(), LabError> {
    if settings.problems == 0 || !(settings.time_limit.is_finite() && settings.time_limit > 0.0) {
        return Err(LabError::Usage(
            "--problems must be at least 1 and --time-limit positive".into(),
        ));
    }
    if settings.peer_problems == Some(0)
        || !(settings.peer_time_scale.is_finite() && settings.peer_time_scale > 0.0)
    {
        return Err(LabError::Usage(
            "--peer-problems must be at least 1 and --peer-time-scale positive".into(),
        ));
    }
    if settings.peer_only && settings.peer.is_none() {
        return Err(LabError::Usage("--peer-only needs --peer".into()));
    }
    prepare_out(&settings.out)?;
    // The peer is checked before any table runs, so that a missing Python
    // fails at once rather than after minutes of search.
    let peer = match settings.peer {
        Some(PeerSolver::CpSat) => Some(Peer::prepare(&settings.peer_settings(), progress)?),
        None => None,
    };
    let own = if settings.peer_only {
        0
    } else {
        (SHAPES.len() + BENCHMARK_TASKS.len() + PADDED_TASKS.len()) * settings.problems
    };
    let peers = if peer.is_some() {
        peer::count(&settings.peer_settings())
    } else {
        0
    };
    progress.begin((own + peers) as u64, "searches");
    let mut runs = Vec::new();
    let mut exact_runs = Vec::new();
    let mut padded_runs = Vec::new();
    if !settings.peer_only {
        for &(jobs, agents) in &SHAPES {
            for i in 0..settings.problems {
                progress.message(&format!("{jobs} jobs, {agents} agents"));
                runs.push(one(settings, jobs, agents, i)?);
                progress.advance();
            }
        }
        for &tasks in &BENCHMARK_TASKS {
            for i in 0..settings.problems {
                progress.message(&format!("benchmark-shaped, {tasks} tasks, exact solver"));
                exact_runs.push(exact_one(settings, tasks, i)?);
                progress.advance();
            }
        }
        for &tasks in &PADDED_TASKS {
            for i in 0..settings.problems {
                progress.message(&format!(
                    "noisy benchmark-shaped, {tasks} tasks, padded exact"
                ));
                padded_runs.push(padded_one(settings, tasks, i)?);
                progress.advance();
            }
        }
    }
    let comparison = match &peer {
        Some(peer) => Some(peer::run(peer, &settings.peer_settings(), progress)?),
        None => None,
    };
    progress.finish();

    let mut report = String::new();
    let _ = writeln!(report, "# The search compared\n");
    let _ = writeln!(
        report,
        "Command: `proficio experiment search --out {} --problems {} --time-limit {} --seed {}{}`\n",
        settings.out.display(),
        settings.problems,
        settings.time_limit,
        settings.seed,
        peer_flags(settings)
    );
    if !settings.peer_only {
        own_tables(settings, &runs, &exact_runs, &padded_runs, &mut report)?;
    }
    let mut written = vec!["results.csv", "exact.csv", "anytime.svg"];
    if settings.peer_only {
        written.clear();
    }
    if let Some(comparison) = &comparison {
        // The 1,000 × 20 shape of the shapes table is the scale target's measure.
        let large: Vec<&Run> = runs.iter().filter(|r| r.jobs == 1000).collect();
        let shapes_1000 = (!large.is_empty()).then(|| {
            (
                large.iter().filter(|r| r.robust).count(),
                large.len(),
                settings.time_limit,
            )
        });
        comparison.report(&mut report, shapes_1000);
        write_file(&settings.out, "peer.csv", &comparison.csv())?;
        written.push("peer.csv");
    }
    write_file(&settings.out, "report.md", &report)?;
    progress.note(&format!(
        "wrote {}{}",
        settings.out.join("report.md").display(),
        if written.is_empty() {
            String::new()
        } else {
            format!(" (and {})", written.join(", "))
        }
    ));
    Ok(())
}

/// The flags of the peer comparison, as the report's command line shows them.
fn peer_flags(settings: &SearchExperiment) -> String {
    let Some(PeerSolver::CpSat) = settings.peer else {
        return String::new();
    };
    let mut flags = format!(
        " --peer cp-sat --peer-time-scale {}",
        settings.peer_time_scale
    );
    if let Some(n) = settings.peer_problems {
        let _ = write!(flags, " --peer-problems {n}");
    }
    let _ = write!(flags, " --peer-workers {}", settings.peer_workers);
    if settings.peer_only {
        flags.push_str(" --peer-only");
    }
    flags
}

/// The shapes table, the MILP comparison and the padded comparison, with
/// their CSV files and the anytime plot.
fn own_tables(
    settings: &SearchExperiment,
    runs: &[Run],
    exact_runs: &[ExactRun],
    padded_runs: &[PaddedRun],
    report: &mut String,
) -> Result<(), LabError> {
    let mut csv = String::from(
        "jobs,agents,seed,start_z,final_z,improvement,robust,first_robust_s,evaluations,seconds,evaluations_per_second,mc_quantile95\n",
    );
    for r in runs {
        let _ = writeln!(
            csv,
            "{},{},{},{:.3},{:.3},{:.6},{},{},{},{:.3},{:.0},{:.3}",
            r.jobs,
            r.agents,
            r.seed,
            r.start_z,
            r.final_z,
            1.0 - r.final_z / r.start_z,
            r.robust,
            r.first_robust.map_or("".into(), |t| format!("{t:.3}")),
            r.evaluations,
            r.seconds,
            r.evaluations as f64 / r.seconds,
            r.mc_quantile
        );
    }
    write_file(&settings.out, "results.csv", &csv)?;

    let _ = writeln!(
        report,
        "{} generated problems per shape (`proficio generate`), lambda = 0, the makespan term the \
         bound's 95% quantile, each searched for {} s from the earliest-deadline-first schedule \
         on the machine's threads (2 cores). Improvement is `1 - z_final / z_start`.\n",
        settings.problems, settings.time_limit
    );
    let _ = writeln!(
        report,
        "| jobs | agents | improvement (median) | robust at start | robust at end | first robust (s, worst) | evaluations per second (median) |"
    );
    let _ = writeln!(report, "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    let mut series = Vec::new();
    for &(jobs, agents) in &SHAPES {
        let of: Vec<&Run> = runs.iter().filter(|r| r.jobs == jobs).collect();
        let improvement: Vec<f64> = of.iter().map(|r| 1.0 - r.final_z / r.start_z).collect();
        let rate: Vec<f64> = of
            .iter()
            .map(|r| r.evaluations as f64 / r.seconds)
            .collect();
        let first = of
            .iter()
            .map(|r| r.first_robust)
            .try_fold(0.0f64, |acc, t| t.map(|t| acc.max(t)));
        let _ = writeln!(
            report,
            "| {jobs} | {agents} | {:.2}% | {}/{} | {}/{} | {} | {:.0} |",
            100.0 * percentile(&improvement, 0.5),
            of.iter().filter(|r| r.start_robust).count(),
            of.len(),
            of.iter().filter(|r| r.robust).count(),
            of.len(),
            first.map_or("not all".into(), |t| format!("{t:.2}")),
            percentile(&rate, 0.5)
        );
        series.push(Series {
            name: format!("{jobs} jobs, {agents} agents"),
            points: CHECKPOINTS
                .iter()
                .enumerate()
                .map(|(k, &f)| {
                    let v: Vec<f64> = of.iter().map(|r| r.curve[k]).collect();
                    (f * settings.time_limit, 100.0 * mean(&v))
                })
                .collect(),
        });
    }
    let svg = line_chart(
        "Best objective over time (mean, % of the start)",
        "seconds",
        "z / z_start (%)",
        &series,
        false,
    )
    .map_err(|e| LabError::Output(std::io::Error::other(e)))?;
    write_file(&settings.out, "anytime.svg", &svg)?;
    let _ = writeln!(report, "\n![anytime curves](anytime.svg)\n");

    let _ = writeln!(
        report,
        "## Against exact optima\n\nDeterministic problems shaped like the public human-robot \
         benchmarks (`proficio::benchmarks::hri_benchmark`: two robots, two humans, integer \
         durations 15 to 100 that differ per agent, minimum waits, absolute deadlines). The \
         search runs {} s; the MILP (good_lp with microlp) gets ten times that on up to 20 \
         tasks and the same time beyond. Gap is `(search - exact) / exact` on the makespan.\n",
        settings.time_limit
    );
    let _ = writeln!(
        report,
        "| tasks | problems | exact proved optimal | search within 1% of exact | median gap | worst gap | search better than exact's best | exact time (median) |"
    );
    let _ = writeln!(
        report,
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    let mut csv_exact = String::from(
        "tasks,seed,search_makespan,search_seconds,exact_makespan,exact_optimal,exact_seconds\n",
    );
    for r in exact_runs {
        let _ = writeln!(
            csv_exact,
            "{},{},{:.3},{:.3},{},{},{:.3}",
            r.tasks,
            r.seed,
            r.search,
            r.search_seconds,
            r.exact.map_or("".into(), |e| format!("{e:.3}")),
            r.exact_optimal,
            r.exact_seconds
        );
    }
    write_file(&settings.out, "exact.csv", &csv_exact)?;
    for &tasks in &BENCHMARK_TASKS {
        let of: Vec<&ExactRun> = exact_runs.iter().filter(|r| r.tasks == tasks).collect();
        let gaps: Vec<f64> = of
            .iter()
            .filter_map(|r| r.exact.map(|e| (r.search - e) / e))
            .collect();
        let within = gaps.iter().filter(|&&g| g <= 0.01).count();
        let better = gaps.iter().filter(|&&g| g < -1e-9).count();
        let times: Vec<f64> = of.iter().map(|r| r.exact_seconds).collect();
        let _ = writeln!(
            report,
            "| {tasks} | {} | {} | {within}/{} | {:+.2}% | {:+.2}% | {better} | {:.2} s |",
            of.len(),
            of.iter().filter(|r| r.exact_optimal).count(),
            gaps.len(),
            100.0 * percentile(&gaps, 0.5),
            100.0 * gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            percentile(&times, 0.5)
        );
    }
    let _ = writeln!(
        report,
        "\n## Against a padded exact schedule (noisy problems)\n\nThe benchmark-shaped problems \
         with noise (sd 15% of each duration). The practitioner's schedule is the exact optimum \
         with every duration padded to `mean + z sd` (`z` at 1 - risk); the search minimises the \
         bound's 95% quantile with lambda = 0. Both are judged by Monte Carlo (20,000 samples): \
         the 95% makespan quantile and the probability that every deadline is met. Where the exact \
         solver finds no padded schedule in its time (the padded problem may have none), only the \
         search's side is there; the columns say which problems are compared.\n"
    );
    let _ = writeln!(
        report,
        "| tasks | problems | padded found | search q95 no worse | search q95 / padded q95 (median) | P(all met) search (min, all) | P(all met) search (min, where padded found) | P(all met) padded (min) | robust by the bound: search | padded | search where padded is |"
    );
    let _ = writeln!(
        report,
        "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for &tasks in &PADDED_TASKS {
        let of: Vec<&PaddedRun> = padded_runs.iter().filter(|r| r.tasks == tasks).collect();
        let compared: Vec<&&PaddedRun> = of.iter().filter(|r| r.padded_q.is_some()).collect();
        let no_worse = compared
            .iter()
            .filter(|r| r.search_q <= r.padded_q.unwrap_or(f64::INFINITY) * (1.0 + 1e-3))
            .count();
        let ratios: Vec<f64> = compared
            .iter()
            .map(|r| r.search_q / r.padded_q.unwrap_or(f64::NAN))
            .collect();
        let min_search = of.iter().map(|r| r.search_all_met).fold(1.0, f64::min);
        let min_padded = of
            .iter()
            .filter_map(|r| r.padded_all_met)
            .fold(1.0, f64::min);
        let min_search_compared = compared
            .iter()
            .map(|r| r.search_all_met)
            .fold(1.0, f64::min);
        let search_robust = of.iter().filter(|r| r.search_robust).count();
        let padded_robust: Vec<&&PaddedRun> = of
            .iter()
            .filter(|r| r.padded_robust == Some(true))
            .collect();
        let both = padded_robust.iter().filter(|r| r.search_robust).count();
        let _ = writeln!(
            report,
            "| {tasks} | {n} | {c} | {no_worse}/{c} | {:.4} | {min_search:.4} | {min_search_compared:.4} | {min_padded:.4} | {search_robust}/{n} | {}/{c} | {both}/{} |",
            percentile(&ratios, 0.5),
            padded_robust.len(),
            padded_robust.len(),
            n = of.len(),
            c = compared.len(),
        );
    }
    Ok(())
}
