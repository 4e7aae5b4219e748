//! `proficio experiment search --peer cp-sat`: OR-Tools CP-SAT as a peer of the
//! search on the same problems and time limits.
//!
//! The peer is `peer/cp_sat_peer.py` (in this crate), a small Python script kept with the
//! experiment. The binary carries its text and writes it into the output
//! directory, so the report's numbers come with the exact script that made
//! them, and the experiment runs from any working directory. Every problem is
//! written to `OUT/problems/`, the script's schedule and status to `OUT/peer/`;
//! the schedule is read back with the library's reader, checked against the
//! problem, and re-timed by proficio's own timing and Monte Carlo, so both
//! solvers are judged by the same rules.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use proficio::benchmarks::hri_benchmark;
use proficio::format::ProblemFile;
use proficio::search::objective::{Objective, Scorer};
use proficio::search::solve::{SolveConfig, solve, start_from};
use proficio::{Plan, Problem, Schedule};
use serde::Deserialize;

use proficio::benchmarks::noisy_benchmark;
use proficio::stats::{geometric_mean, percentile};

use crate::{LabError, Progress};

/// What the peer comparison runs: the search experiment's settings that concern it.
#[derive(Clone, Debug)]
pub struct PeerSettings {
    /// The report's folder: the script, the problems (`problems/`) and the peer's answers (`peer/`) go there.
    pub out: PathBuf,
    /// Problems per size.
    pub problems: usize,
    /// Multiplies every time limit of the comparison.
    pub time_scale: f64,
    /// CP-SAT's workers, and the search's threads.
    pub workers: usize,
    /// The Python interpreter that runs the peer (`None`: `$PROFICIO_PYTHON`, else a
    /// virtual environment created on first use).
    pub python: Option<PathBuf>,
    /// Base seed of the problems.
    pub seed: u64,
}
use crate::report::write_file;

/// The script, as kept in the repository.
const SCRIPT: &str = include_str!("../peer/cp_sat_peer.py");

/// The ortools releases the script is known to work with (installed on first use).
const ORTOOLS: &str = "ortools>=9.15,<9.16";

/// Where the interpreter is created when none is given (relative to the
/// working directory, the workspace's root when run as the README says).
const VENV: &str = "target/cp-sat-venv";

/// Task counts of the deterministic problems whose optimum CP-SAT proves.
const OPTIMUM_TASKS: [usize; 6] = [10, 12, 14, 16, 18, 20];

/// Seconds at a time scale of 1: the search, and CP-SAT's limit for the
/// proof (it stops as soon as it has one).
const OPTIMUM_LIMITS: (f64, f64) = (1.0, 60.0);

/// Benchmark-shaped problems against CP-SAT's best: tasks, the search's
/// seconds, CP-SAT's seconds (at a time scale of 1).
const BENCHMARK_RUNS: [(usize, f64, f64); 2] = [(20, 5.0, 20.0), (40, 10.0, 10.0)];

/// Noisy problems: tasks, and the seconds each solver gets (at a time scale of 1).
const NOISY_RUN: (usize, f64) = (40, 5.0);

/// Monte Carlo samples that judge every schedule of the noisy comparison.
const SAMPLES: usize = 20_000;

/// What the script's status file says.
#[derive(Clone, Debug, Deserialize, PartialEq)]
pub struct PeerStatus {
    /// `optimal`, `feasible`, `infeasible`, `invalid` or `unknown`.
    pub status: String,
    /// The makespan of the model's best schedule, in seconds.
    pub objective: Option<f64>,
    /// CP-SAT's lower bound of the model's makespan, in seconds.
    pub bound: Option<f64>,
    /// Seconds CP-SAT ran.
    pub wall_time: f64,
    /// CP-SAT's workers.
    #[serde(default)]
    pub workers: Option<usize>,
}

impl PeerStatus {
    /// Whether the status promises a schedule file.
    fn found(&self) -> bool {
        matches!(self.status.as_str(), "optimal" | "feasible")
    }
}

/// The peer's answer on one problem, read back.
#[derive(Debug)]
pub struct PeerAnswer {
    /// The status file.
    pub status: PeerStatus,
    /// The schedule, when the status promised one and it is valid for the
    /// problem; otherwise why there is none (`None` when none was promised).
    pub schedule: Result<Option<Schedule>, String>,
}

/// Reads the peer's outputs: the status file's text and the schedule file's
/// text, if the file exists. A status that cannot be read is an error (the
/// script is broken); a schedule that fails validation is part of the answer,
/// to be reported.
pub fn read_peer(
    problem: &Problem,
    status_text: &str,
    schedule_text: Option<&str>,
) -> Result<PeerAnswer, String> {
    let status: PeerStatus =
        serde_json::from_str(status_text).map_err(|e| format!("unreadable status file: {e}"))?;
    let schedule = match (status.found(), schedule_text) {
        (false, _) => Ok(None),
        (true, None) => Err(format!(
            "status `{}` but no schedule file was written",
            status.status
        )),
        (true, Some(text)) => Schedule::from_json(problem, text)
            .map(Some)
            .map_err(|e| format!("invalid schedule: {e}")),
    };
    Ok(PeerAnswer { status, schedule })
}

/// The interpreter and script that run the peer.
pub struct Peer {
    python: PathBuf,
    script: PathBuf,
    workers: usize,
    /// The output directory: problems and answers go below it.
    out: PathBuf,
    /// The ortools version the interpreter imports.
    pub version: String,
}

/// A command line as a user would type it, for messages.
fn command_line(program: &Path, args: &[String]) -> String {
    let mut line = program.display().to_string();
    for a in args {
        line.push(' ');
        line.push_str(a);
    }
    line
}

/// Runs a program and returns its standard output, or a [`LabError::External`]
/// that names the command and carries its standard error.
fn run_program(program: &Path, args: &[String]) -> Result<String, LabError> {
    let command = command_line(program, args);
    let output = Command::new(program)
        .args(args)
        .output()
        .map_err(|e| LabError::External {
            command: command.clone(),
            detail: format!("cannot start `{}`: {e}", program.display()),
        })?;
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        return Err(LabError::External {
            command,
            detail: format!(
                "{} ({})",
                if stderr.trim().is_empty() {
                    "no message on stderr"
                } else {
                    stderr.trim()
                },
                output.status
            ),
        });
    }
    Ok(String::from_utf8_lossy(&output.stdout).into_owned())
}

impl Peer {
    /// Finds (or creates) the interpreter, checks that it imports CP-SAT, and
    /// writes the script into `out`. This runs before any table, so that a
    /// missing Python fails at once.
    pub fn prepare(settings: &PeerSettings, progress: &dyn Progress) -> Result<Peer, LabError> {
        if settings.workers == 0 {
            return Err(LabError::Usage("--peer-workers must be at least 1".into()));
        }
        let from_env = std::env::var_os("PROFICIO_PYTHON").filter(|v| !v.is_empty());
        let python = match settings
            .python
            .clone()
            .or_else(|| from_env.map(PathBuf::from))
        {
            Some(python) => python,
            None => {
                let venv = PathBuf::from(VENV);
                let python = venv.join("bin").join("python");
                if !python.exists() {
                    progress.note(&format!(
                        "creating {VENV} and installing {ORTOOLS} from PyPI"
                    ));
                    run_program(
                        Path::new("python3"),
                        &["-m".into(), "venv".into(), venv.display().to_string()],
                    )?;
                    run_program(
                        &python,
                        &[
                            "-m".into(),
                            "pip".into(),
                            "install".into(),
                            "--quiet".into(),
                            ORTOOLS.into(),
                        ],
                    )?;
                }
                python
            }
        };
        let version = run_program(
            &python,
            &[
                "-c".into(),
                "import ortools, ortools.sat.python.cp_model; print(ortools.__version__)".into(),
            ],
        )?
        .trim()
        .to_string();
        let script = settings.out.join("cp_sat_peer.py");
        write_file(&settings.out, "cp_sat_peer.py", SCRIPT)?;
        for dir in ["problems", "peer"] {
            std::fs::create_dir_all(settings.out.join(dir)).map_err(LabError::Output)?;
        }
        Ok(Peer {
            python,
            script,
            workers: settings.workers,
            out: settings.out.clone(),
            version,
        })
    }

    /// Runs the script on a problem file and reads its answer back.
    fn run(
        &self,
        problem: &Problem,
        problem_path: &Path,
        name: &str,
        limit: f64,
        pad_z: f64,
        seed: u64,
    ) -> Result<PeerAnswer, LabError> {
        let schedule_path = self.out.join("peer").join(format!("{name}.schedule.json"));
        let status_path = self.out.join("peer").join(format!("{name}.status.json"));
        let args: Vec<String> = vec![
            self.script.display().to_string(),
            problem_path.display().to_string(),
            "--schedule".into(),
            schedule_path.display().to_string(),
            "--status".into(),
            status_path.display().to_string(),
            "--time-limit".into(),
            format!("{limit}"),
            "--workers".into(),
            self.workers.to_string(),
            // CP-SAT's seed is a 32-bit integer.
            "--seed".into(),
            (seed % 1_000_000_007).to_string(),
            "--pad-z".into(),
            format!("{pad_z}"),
        ];
        run_program(&self.python, &args)?;
        let failure = |detail: String| LabError::External {
            command: command_line(&self.python, &args),
            detail,
        };
        let status_text = std::fs::read_to_string(&status_path)
            .map_err(|e| failure(format!("{}: {e}", status_path.display())))?;
        let schedule_text = std::fs::read_to_string(&schedule_path).ok();
        read_peer(problem, &status_text, schedule_text.as_deref()).map_err(failure)
    }
}

/// One problem of the peer comparison.
#[derive(Debug)]
struct Row {
    /// `optimum`, `benchmark` or `noisy`.
    table: &'static str,
    tasks: usize,
    seed: u64,
    search_limit: f64,
    peer_limit: f64,
    /// The search's makespan (deterministic) or Monte Carlo 95% quantile (noisy).
    search_value: f64,
    /// The search's P(all deadlines met): 0 or 1 when deterministic.
    search_met: f64,
    /// Whether the bound certifies the search's schedule robust.
    search_robust: bool,
    peer: PeerStatus,
    /// The peer's schedule re-timed by proficio, as `search_value`.
    peer_value: Option<f64>,
    peer_met: Option<f64>,
    peer_robust: Option<bool>,
    /// Why the peer's schedule could not be used.
    error: Option<String>,
}

impl Row {
    /// Whether the search's deadlines are met (at the required confidence on
    /// noisy problems, judged by Monte Carlo).
    fn search_meets(&self, risk: f64) -> bool {
        self.search_met >= 1.0 - risk - 1e-12
    }

    fn peer_meets(&self, risk: f64) -> Option<bool> {
        self.peer_met.map(|m| m >= 1.0 - risk - 1e-12)
    }

    /// `search / peer` where the peer has a schedule.
    fn ratio(&self) -> Option<f64> {
        self.peer_value.map(|p| self.search_value / p)
    }
}

/// The measured comparison.
pub struct Comparison {
    rows: Vec<Row>,
    scale: f64,
    workers: usize,
    version: String,
}

/// How many problems the comparison runs (for the progress bar).
pub fn count(settings: &PeerSettings) -> usize {
    (OPTIMUM_TASKS.len() + BENCHMARK_RUNS.len() + 1) * problems(settings)
}

fn problems(settings: &PeerSettings) -> usize {
    settings.problems
}

/// The search on one problem, as `proficio solve` runs it (lambda 0, the
/// bound's quantile as the makespan term), on `workers` threads.
fn search(
    pool: &rayon::ThreadPool,
    problem: &Problem,
    limit: f64,
    seed: u64,
) -> Result<(Schedule, bool), LabError> {
    let config = SolveConfig {
        time_limit: limit,
        seed,
        ..SolveConfig::default()
    };
    let usage = |e: proficio::search::solve::SolveError| LabError::Usage(e.to_string());
    let start = start_from(problem, None, &[]).map_err(usage)?;
    let found = pool
        .install(|| solve(problem, &config, start, &mut |_| {}))
        .map_err(usage)?;
    Ok((found.result.best.schedule, found.result.best.score.robust))
}

/// Writes a problem for the peer and returns its path.
/// Writes a problem of the comparison to `DIR/problems/NAME.json` (where the
/// peer reads it) and validates it, with the file named in the error.
fn write_problem(
    dir: &Path,
    name: &str,
    file: ProblemFile,
) -> Result<(PathBuf, Problem), LabError> {
    let text = serde_json::to_string_pretty(&file).map_err(|e| LabError::Output(e.into()))?;
    let path = dir.join("problems").join(format!("{name}.json"));
    std::fs::write(&path, text + "\n").map_err(LabError::Output)?;
    let problem = Problem::from_file(file).map_err(|error| LabError::Input {
        file: path.display().to_string(),
        error,
    })?;
    Ok((path, problem))
}

fn robust(problem: &Problem, schedule: &Schedule) -> bool {
    Scorer::default()
        .score(problem, schedule, &Objective::default())
        .robust
}

/// The makespan of expected durations, or infinity when a deadline is missed:
/// on a deterministic problem a schedule that misses one is no answer.
fn deterministic_value(problem: &Problem, schedule: &Schedule, meets: bool) -> f64 {
    if meets {
        Plan::new(problem, schedule).expected_timing().makespan
    } else {
        f64::INFINITY
    }
}

/// A deterministic problem: the search against CP-SAT.
fn deterministic(
    peer: &Peer,
    pool: &rayon::ThreadPool,
    table: &'static str,
    tasks: usize,
    seed: u64,
    limits: (f64, f64),
) -> Result<Row, LabError> {
    let file = hri_benchmark(tasks, seed);
    let name = format!("{table}-{tasks}-{seed}");
    let (path, problem) = write_problem(&peer.out, &name, file)?;
    let (found, _) = search(pool, &problem, limits.0, seed)?;
    let search_meets = robust(&problem, &found);
    let answer = peer.run(&problem, &path, &name, limits.1, 0.0, seed)?;
    let (mut peer_value, mut peer_met, mut peer_robust, mut error) = (None, None, None, None);
    match answer.schedule {
        Ok(Some(schedule)) => {
            let meets = robust(&problem, &schedule);
            peer_value = Some(deterministic_value(&problem, &schedule, meets));
            peer_met = Some(if meets { 1.0 } else { 0.0 });
            peer_robust = Some(meets);
        }
        Ok(None) => {}
        Err(e) => error = Some(e),
    }
    Ok(Row {
        table,
        tasks,
        seed,
        search_limit: limits.0,
        peer_limit: limits.1,
        search_value: deterministic_value(&problem, &found, search_meets),
        search_met: if search_meets { 1.0 } else { 0.0 },
        search_robust: search_meets,
        peer: answer.status,
        peer_value,
        peer_met,
        peer_robust,
        error,
    })
}

/// The 95% quantile and P(all deadlines met) of a schedule by Monte Carlo.
fn judge(problem: &Problem, schedule: &Schedule, seed: u64) -> (f64, f64) {
    proficio::montecarlo::judge(problem, schedule, SAMPLES, seed)
}

/// A noisy problem: the search against CP-SAT on padded durations.
fn noisy(
    peer: &Peer,
    pool: &rayon::ThreadPool,
    tasks: usize,
    seed: u64,
    limit: f64,
) -> Result<Row, LabError> {
    let file = noisy_benchmark(tasks, seed);
    let z = proficio::normal::inverse_sf(file.risk);
    let name = format!("noisy-{tasks}-{seed}");
    let (path, problem) = write_problem(&peer.out, &name, file)?;
    let (found, search_robust) = search(pool, &problem, limit, seed)?;
    let (search_value, search_met) = judge(&problem, &found, seed);
    let answer = peer.run(&problem, &path, &name, limit, z, seed)?;
    let (mut peer_value, mut peer_met, mut peer_robust, mut error) = (None, None, None, None);
    match answer.schedule {
        Ok(Some(schedule)) => {
            let (q, met) = judge(&problem, &schedule, seed);
            peer_value = Some(q);
            peer_met = Some(met);
            peer_robust = Some(robust(&problem, &schedule));
        }
        Ok(None) => {}
        Err(e) => error = Some(e),
    }
    Ok(Row {
        table: "noisy",
        tasks,
        seed,
        search_limit: limit,
        peer_limit: limit,
        search_value,
        search_met,
        search_robust,
        peer: answer.status,
        peer_value,
        peer_met,
        peer_robust,
        error,
    })
}

/// Runs every problem of the comparison.
pub fn run(
    peer: &Peer,
    settings: &PeerSettings,
    progress: &dyn Progress,
) -> Result<Comparison, LabError> {
    let scale = settings.time_scale;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(peer.workers)
        .build()
        .map_err(|e| LabError::Output(std::io::Error::other(e)))?;
    let n = problems(settings);
    let mut rows = Vec::new();
    for &tasks in &OPTIMUM_TASKS {
        for i in 0..n {
            progress.message(&format!("{tasks} tasks, CP-SAT proving the optimum"));
            let seed = settings.seed * 1_000_003 + (tasks as u64) * 37 + i as u64;
            let limits = (OPTIMUM_LIMITS.0 * scale, OPTIMUM_LIMITS.1 * scale);
            rows.push(deterministic(peer, &pool, "optimum", tasks, seed, limits)?);
            progress.advance();
        }
    }
    for &(tasks, search_limit, peer_limit) in &BENCHMARK_RUNS {
        for i in 0..n {
            progress.message(&format!("{tasks} tasks against CP-SAT"));
            let seed = settings.seed * 2_000_003 + (tasks as u64) * 41 + i as u64;
            let limits = (search_limit * scale, peer_limit * scale);
            rows.push(deterministic(
                peer,
                &pool,
                "benchmark",
                tasks,
                seed,
                limits,
            )?);
            progress.advance();
        }
    }
    let (tasks, limit) = NOISY_RUN;
    for i in 0..n {
        progress.message(&format!("noisy, {tasks} tasks against padded CP-SAT"));
        let seed = settings.seed * 3_000_017 + (tasks as u64) * 43 + i as u64;
        rows.push(noisy(peer, &pool, tasks, seed, limit * scale)?);
        progress.advance();
    }
    Ok(Comparison {
        rows,
        scale,
        workers: peer.workers,
        version: peer.version.clone(),
    })
}

fn percent(x: f64) -> String {
    if x.is_finite() {
        format!("{:+.2}%", 100.0 * x)
    } else if x.is_nan() {
        "n/a".into()
    } else {
        "no answer".into()
    }
}

fn verdict(met: bool) -> &'static str {
    if met { "**MET**" } else { "**NOT MET**" }
}

/// The risk of the benchmark problems (the generator's default).
const RISK: f64 = 0.05;

impl Comparison {
    /// The rows as CSV.
    pub fn csv(&self) -> String {
        let mut csv = String::from(
            "table,tasks,seed,search_limit_s,peer_limit_s,search_value,search_p_all_met,search_robust_bound,peer_status,peer_objective,peer_bound,peer_seconds,peer_value,peer_p_all_met,peer_robust_bound,error\n",
        );
        let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.3}"));
        for r in &self.rows {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{:.3},{:.4},{},{},{},{},{:.3},{},{},{},{}",
                r.table,
                r.tasks,
                r.seed,
                r.search_limit,
                r.peer_limit,
                r.search_value,
                r.search_met,
                r.search_robust,
                r.peer.status,
                opt(r.peer.objective),
                opt(r.peer.bound),
                r.peer.wall_time,
                opt(r.peer_value),
                r.peer_met.map_or(String::new(), |v| format!("{v:.4}")),
                r.peer_robust.map_or(String::new(), |v| v.to_string()),
                r.error
                    .as_deref()
                    .map_or(String::new(), |e| format!("\"{}\"", e.replace('"', "'")))
            );
        }
        csv
    }

    /// The report's section: the three tables and the targets, `shapes_1000`
    /// being (robust, runs, seconds) of the shapes table's 1,000 × 20 runs.
    pub fn report(&self, report: &mut String, shapes_1000: Option<(usize, usize, f64)>) {
        let s = self.scale;
        let _ = writeln!(
            report,
            "\n## Against OR-Tools CP-SAT (`--peer cp-sat`)\n\nCP-SAT {} (`cp_sat_peer.py` in this \
             directory: one optional interval per job and skilled agent, no overlap per agent, \
             exactly one agent per job, precedences with their waits, absolute and relative \
             deadlines, makespan minimised; integer seconds, durations rounded up and deadlines \
             down) with {w} worker{ws} and a fixed seed; the search is `proficio solve`'s \
             (lambda 0, the bound's 95% quantile) on {w} thread{ws}. Every CP-SAT schedule is \
             read back, validated and re-timed by proficio. Problems are in `problems/`, \
             CP-SAT's answers in `peer/`, every row in `peer.csv`. Time scale {s} \
             (`--peer-time-scale`).\n",
            self.version,
            w = self.workers,
            ws = if self.workers == 1 { "" } else { "s" },
        );
        let invalid: Vec<&Row> = self.rows.iter().filter(|r| r.error.is_some()).collect();
        if !invalid.is_empty() {
            let _ = writeln!(
                report,
                "CP-SAT schedules that proficio rejected ({}):\n",
                invalid.len()
            );
            for r in &invalid {
                let _ = writeln!(
                    report,
                    "- {} {} tasks, seed {}: {}",
                    r.table,
                    r.tasks,
                    r.seed,
                    r.error.as_deref().unwrap_or("")
                );
            }
            let _ = writeln!(report);
        }

        // (a) The proven optimum.
        let _ = writeln!(
            report,
            "### Deterministic benchmark-shaped problems: the proven optimum\n\nThe search {} s, \
             CP-SAT up to {} s (it stops when it proves the optimum). Gap is \
             `(search - optimum) / optimum`, over the problems whose optimum CP-SAT proved.\n",
            OPTIMUM_LIMITS.0 * s,
            OPTIMUM_LIMITS.1 * s
        );
        let _ = writeln!(
            report,
            "| tasks | problems | CP-SAT proved optimal | CP-SAT time (median, max) | search within 1% | median gap | worst gap |"
        );
        let _ = writeln!(report, "| ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
        let (mut within_all, mut proved_all) = (0, 0);
        for &tasks in &OPTIMUM_TASKS {
            let of: Vec<&Row> = self
                .rows
                .iter()
                .filter(|r| r.table == "optimum" && r.tasks == tasks)
                .collect();
            let proved: Vec<&&Row> = of
                .iter()
                .filter(|r| r.peer.status == "optimal" && r.peer_value.is_some())
                .collect();
            let gaps: Vec<f64> = proved
                .iter()
                .filter_map(|r| r.ratio())
                .map(|x| x - 1.0)
                .collect();
            let within = gaps.iter().filter(|&&g| g <= 0.01).count();
            within_all += within;
            proved_all += proved.len();
            let times: Vec<f64> = of.iter().map(|r| r.peer.wall_time).collect();
            let _ = writeln!(
                report,
                "| {tasks} | {} | {} | {:.2} s, {:.2} s | {within}/{} | {} | {} |",
                of.len(),
                proved.len(),
                percentile(&times, 0.5),
                times.iter().copied().fold(0.0, f64::max),
                proved.len(),
                percent(percentile(&gaps, 0.5)),
                percent(gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
            );
        }
        let _ = writeln!(
            report,
            "\nThe search is within 1% of the proven optimum on **{within_all} of {proved_all}**.\n"
        );

        // (b) Against CP-SAT's best.
        let _ = writeln!(
            report,
            "### Benchmark-shaped problems against CP-SAT's best\n\nGap is `(search - CP-SAT) / \
             CP-SAT` on the makespan (a schedule that misses a deadline has none); the mean is \
             geometric over the problems where CP-SAT found a schedule.\n"
        );
        let _ = writeln!(
            report,
            "| tasks | search | CP-SAT | problems | CP-SAT optimal | CP-SAT feasible | search robust | search robust where CP-SAT feasible | mean gap | median gap | worst gap | search better |"
        );
        let _ = writeln!(
            report,
            "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
        );
        let mut benchmark = Vec::new();
        for &(tasks, search_limit, peer_limit) in &BENCHMARK_RUNS {
            let of: Vec<&Row> = self
                .rows
                .iter()
                .filter(|r| r.table == "benchmark" && r.tasks == tasks)
                .collect();
            let feasible: Vec<&&Row> = of.iter().filter(|r| r.peer_robust == Some(true)).collect();
            let ratios: Vec<f64> = feasible.iter().filter_map(|r| r.ratio()).collect();
            let gaps: Vec<f64> = ratios.iter().map(|x| x - 1.0).collect();
            let mean_gap = geometric_mean(&ratios) - 1.0;
            let robust_where = feasible.iter().filter(|r| r.search_meets(RISK)).count();
            let _ = writeln!(
                report,
                "| {tasks} | {} s | {} s | {} | {} | {} | {}/{} | {robust_where}/{} | {} | {} | {} | {} |",
                search_limit * s,
                peer_limit * s,
                of.len(),
                of.iter().filter(|r| r.peer.status == "optimal").count(),
                feasible.len(),
                of.iter().filter(|r| r.search_meets(RISK)).count(),
                of.len(),
                feasible.len(),
                percent(mean_gap),
                percent(percentile(&gaps, 0.5)),
                percent(gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
                gaps.iter().filter(|&&g| g < -1e-9).count(),
            );
            benchmark.push((
                tasks,
                search_limit * s,
                peer_limit * s,
                mean_gap,
                robust_where,
                feasible.len(),
            ));
        }

        // (c) Noisy problems.
        let (tasks, limit) = NOISY_RUN;
        let of: Vec<&Row> = self.rows.iter().filter(|r| r.table == "noisy").collect();
        let found: Vec<&&Row> = of.iter().filter(|r| r.peer_value.is_some()).collect();
        let ratios: Vec<f64> = found.iter().filter_map(|r| r.ratio()).collect();
        let noisy_mean = geometric_mean(&ratios);
        // A schedule that meets every deadline at the required confidence
        // exists where either solver found one.
        let exists: Vec<&&Row> = of
            .iter()
            .filter(|r| r.search_meets(RISK) || r.peer_meets(RISK) == Some(true))
            .collect();
        let search_meets = exists.iter().filter(|r| r.search_meets(RISK)).count();
        let peer_meets = of
            .iter()
            .filter(|r| r.peer_meets(RISK) == Some(true))
            .count();
        let _ = writeln!(
            report,
            "\n### Noisy problems against CP-SAT's padded schedule\n\n`hri_benchmark` problems of \
             {tasks} tasks with sd 15% of each duration (as in the padded table above). CP-SAT \
             schedules the durations padded to `mean + z sd` (`z` the normal quantile at 1 - \
             risk); both solvers get {} s. Both schedules are judged by Monte Carlo ({SAMPLES} \
             samples): the 95% makespan quantile and P(all deadlines met); the ratio's mean is \
             geometric.\n",
            limit * s
        );
        let _ = writeln!(
            report,
            "| problems | CP-SAT padded found | search q95 / CP-SAT q95 (mean) | median | search at least 3% better | P(all met) >= 0.95: search | CP-SAT | search where a schedule meeting it exists | P(all met) min: search | CP-SAT | robust by the bound: search | CP-SAT |"
        );
        let _ = writeln!(
            report,
            "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
        );
        let _ = writeln!(
            report,
            "| {} | {} | {:.4} | {:.4} | {} | {}/{} | {peer_meets}/{} | {search_meets}/{} | {:.4} | {:.4} | {}/{} | {}/{} |",
            of.len(),
            found.len(),
            noisy_mean,
            percentile(&ratios, 0.5),
            ratios.iter().filter(|&&x| x <= 0.97).count(),
            of.iter().filter(|r| r.search_meets(RISK)).count(),
            of.len(),
            found.len(),
            exists.len(),
            of.iter().map(|r| r.search_met).fold(1.0, f64::min),
            found.iter().filter_map(|r| r.peer_met).fold(1.0, f64::min),
            of.iter().filter(|r| r.search_robust).count(),
            of.len(),
            found.iter().filter(|r| r.peer_robust == Some(true)).count(),
            found.len(),
        );

        // The targets.
        let _ = writeln!(report, "\n### Targets\n");
        let share = if proved_all == 0 {
            0.0
        } else {
            within_all as f64 / proved_all as f64
        };
        let _ = writeln!(
            report,
            "- Deterministic 10 to 20 jobs, the search within 1% of the proven optimum in {} s on \
             at least 95% of problems: {} (within 1% on {within_all} of {proved_all} proven, \
             {:.1}%).",
            OPTIMUM_LIMITS.0 * s,
            verdict(proved_all > 0 && share >= 0.95),
            100.0 * share
        );
        for &(tasks, search_limit, peer_limit, mean_gap, robust_where, feasible) in &benchmark {
            if search_limit < peer_limit {
                let _ = writeln!(
                    report,
                    "- About {tasks} tasks, the search ({search_limit} s) within 1% of CP-SAT \
                     ({peer_limit} s): {} (mean gap {}, over {feasible} problems).",
                    verdict(feasible > 0 && mean_gap <= 0.01),
                    percent(mean_gap)
                );
            } else {
                let _ = writeln!(
                    report,
                    "- About {tasks} tasks, the search ({search_limit} s) at least 2% better than \
                     CP-SAT ({peer_limit} s) and robust wherever CP-SAT finds a feasible schedule: \
                     {} (mean gap {}; robust on {robust_where} of the {feasible} where CP-SAT found \
                     one).",
                    verdict(feasible > 0 && mean_gap <= -0.02 && robust_where == feasible),
                    percent(mean_gap)
                );
            }
        }
        let noisy_met = !ratios.is_empty() && noisy_mean <= 0.97 && search_meets == exists.len();
        let _ = writeln!(
            report,
            "- Noisy problems, the search's Monte Carlo 95% makespan at least 3% better than \
             CP-SAT's padded schedule ({} s each), every deadline met at the required confidence \
             wherever such a schedule exists: {} (ratio {:.4}, {}; P(all met) >= 0.95 on \
             {search_meets} of the {} problems where a schedule meeting it was found).",
            limit * s,
            verdict(noisy_met),
            noisy_mean,
            if noisy_mean.is_finite() {
                format!("{:+.1}%", 100.0 * (noisy_mean - 1.0))
            } else {
                "n/a".into()
            },
            exists.len()
        );
        match shapes_1000 {
            Some((robust, runs, seconds)) => {
                let _ = writeln!(
                    report,
                    "- 1,000 jobs × 20 agents, a robust schedule within 10 s: {} ({robust} of \
                     {runs} robust after {seconds} s of search, the shapes table).",
                    verdict(runs > 0 && robust == runs && seconds <= 10.0)
                );
            }
            None => {
                let _ = writeln!(
                    report,
                    "- 1,000 jobs × 20 agents, a robust schedule within 10 s: not measured in this \
                     run (`--peer-only` skips the shapes table)."
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problem() -> Problem {
        Problem::from_file(hri_benchmark(4, 1)).unwrap()
    }

    /// Every job on `human-1`, in the problem's order: valid whatever the
    /// precedences, since they go from earlier to later jobs.
    fn one_agent_schedule(problem: &Problem) -> String {
        let jobs: Vec<String> = problem
            .jobs()
            .iter()
            .map(|j| format!("\"{}\"", j.name))
            .collect();
        format!(
            "{{\"version\": 1, \"agents\": {{\"human-1\": [{}]}}}}",
            jobs.join(", ")
        )
    }

    const STATUS: &str = r#"{"status": "optimal", "objective": 120.0, "bound": 120.0,
        "wall_time": 0.5, "workers": 1, "seed": 0, "resolution": 1.0, "pad_z": 0.0,
        "learning": "first", "ortools": "9.15"}"#;

    #[test]
    fn a_valid_answer_is_read_back_as_a_schedule() {
        let problem = problem();
        let answer = read_peer(&problem, STATUS, Some(&one_agent_schedule(&problem))).unwrap();
        assert_eq!(answer.status.status, "optimal");
        assert_eq!(answer.status.objective, Some(120.0));
        let schedule = answer.schedule.unwrap().unwrap();
        assert_eq!(schedule.lists().iter().map(Vec::len).sum::<usize>(), 4);
    }

    #[test]
    fn an_invalid_schedule_is_reported_not_fatal() {
        let problem = problem();
        // A job missing, and an unknown agent.
        let missing = r#"{"version": 1, "agents": {"human-1": ["task-1#1"]}}"#;
        let answer = read_peer(&problem, STATUS, Some(missing)).unwrap();
        assert!(answer.schedule.unwrap_err().starts_with("invalid schedule"));
        let unknown = r#"{"version": 1, "agents": {"nobody": ["task-1#1"]}}"#;
        let answer = read_peer(&problem, STATUS, Some(unknown)).unwrap();
        assert!(answer.schedule.unwrap_err().contains("nobody"));
        let answer = read_peer(&problem, STATUS, Some("not json")).unwrap();
        assert!(answer.schedule.is_err());
        // A promised schedule that is not there.
        let answer = read_peer(&problem, STATUS, None).unwrap();
        assert!(answer.schedule.unwrap_err().contains("no schedule file"));
    }

    #[test]
    fn no_schedule_is_expected_without_a_solution_and_a_bad_status_is_an_error() {
        let problem = problem();
        let status =
            r#"{"status": "infeasible", "objective": null, "bound": null, "wall_time": 0.1}"#;
        let answer = read_peer(&problem, status, None).unwrap();
        assert!(answer.schedule.unwrap().is_none());
        assert!(read_peer(&problem, "{}", None).is_err());
        assert!(read_peer(&problem, "[1, 2", None).is_err());
    }
}
