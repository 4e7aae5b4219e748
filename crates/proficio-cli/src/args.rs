//! Command-line arguments (raw flags; each command checks their values).

use clap::{Args, Parser, Subcommand, ValueEnum};

/// Schedules human-robot teams whose human members get faster with practice.
///
/// Files are the version-1 JSON formats (problem, schedule, observations); a
/// file argument `-` reads standard input. Exit status: 0 success, 2 invalid
/// input (the message names the file, the place in it and the reason), 1 any
/// other failure.
#[derive(Debug, Parser)]
#[command(name = "proficio", version, about, long_about, max_term_width = 100)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Generate a random problem by the paper's simulation recipe, to stdout.
    #[command(long_about = GENERATE_HELP)]
    Generate(GenerateArgs),
    /// Check problem, schedule and observations files (the kind is detected from content).
    ///
    /// Schedules and observations are checked against the first problem among
    /// the files, when there is one; alone, only their form is checked. Every
    /// file is reported; the exit status is 2 if any is invalid.
    Validate(ValidateArgs),
    /// Evaluate a schedule: makespan quantile and deadline miss probabilities, as JSON.
    ///
    /// `bound` (the default) is a Gaussian upper bound: its makespan quantile and
    /// miss probabilities are never below the truth, and it takes microseconds.
    /// `grid-bound` is a tighter rigorous bound on a time grid (milliseconds);
    /// `quadrature` the independence model's distribution on that grid (the
    /// paper's reference); `clark` a moment-matching estimate that tracks
    /// correlations; `bound-paper` the source paper's bound, for comparison.
    /// `mean` takes every duration at its expected value (the mean of the clamped
    /// normal) in one deterministic pass. `montecarlo` samples the exact model
    /// (clamping and correlations through shared predecessors included). Outputs
    /// add `p_all_met`, the probability that every deadline is met (a lower bound
    /// for `bound`), and makespan quantiles at several levels. The risk is split
    /// over the deadlines by `--risk-allocation`.
    Evaluate(EvaluateArgs),
    /// Find a schedule: minimise z = z1 + lambda * z2, robust to the deadlines.
    ///
    /// z1 is the makespan at confidence 1 - risk (the Gaussian bound's quantile;
    /// `--makespan mean` for the expected-duration makespan), z2 the paper's
    /// assignment-diversity term (lower spreads experience more evenly over the
    /// skilled agents; `--lambda` weighs it, 0 by default). The search starts
    /// from the earliest-deadline-first schedule (or `--start`) and evolves a
    /// population by moving and swapping jobs between and within agents,
    /// keeping schedules whose every deadline fits its share of the risk. The
    /// schedule goes to stdout, a summary to stderr. The same seed and
    /// `--generations` give the same schedule whatever the number of threads;
    /// a time limit stops earlier on a slower machine.
    Solve(SolveArgs),
    /// A readable summary of a problem, and of a schedule with a Gantt chart.
    ///
    /// Shows the agents, each agent's skill at each task as a table (the expected
    /// duration of the next repetition, its standard deviation and the practice
    /// so far) and, given a schedule, a Gantt chart of each agent's jobs with
    /// expected durations, the expected start and finish of every job, and a
    /// Monte Carlo estimate of the makespan and of the deadlines' miss probabilities.
    Show(ShowArgs),
    /// A new person's skills from a population file, as `{"skills": [...]}` on stdout.
    ///
    /// The CSV has the header `person,task,repetition,duration` (repetitions count
    /// from 0). For each task, a hierarchical model of how people differ is fitted
    /// (log-normal curve parameters across people, normal noise around each
    /// person's curve), with a bootstrap over people for the uncertainty of the
    /// mean. Each skill's curve is the population-average curve, its `sd` the
    /// predictive sd of a first repetition; the learning state (filter mean,
    /// covariance, noises, the population prior) is in extra fields (FORMAT.md).
    ///
    /// With the rows in the order people did them, `"transfer"` is the share of
    /// a person's practice at their other tasks that counts toward a task (with
    /// its standard error, or 0 and a note when the order does not identify it,
    /// as when everybody did the tasks in the same blocks); when identified,
    /// each skill carries it as `"transfer"`. A one-line summary goes to stderr.
    Prior(PriorArgs),
    /// Apply observed durations to a problem's skills; the updated problem on stdout.
    ///
    /// Observations are applied in order; each observed skill's `practice` grows
    /// by its number of observations and its `c`, `k`, `beta`, `sd` are
    /// re-estimated by `--estimator` (`posterior`, the default and the most
    /// accurate: the posterior predictive mean under the population prior;
    /// `map`: the maximum a posteriori refit; `kalman`: the paper's adaptive
    /// extended Kalman filter). Every estimator's state is kept in the skill, so
    /// the choice may change between updates. Skills without a learning state
    /// start from a default built from the skill itself (FORMAT.md). Robots, and
    /// skills with `k = 0`, learn only `c`.
    Update(UpdateArgs),
    /// Simulate a session: a team whose true learning curves the scheduler never
    /// sees works through the rounds of a template.
    #[command(long_about = SIMULATE_HELP)]
    Simulate(SimulateArgs),
    /// Run a session of real people round by round, without a server: `new`,
    /// `record`, `show`, `export`.
    #[command(subcommand, long_about = SESSION_HELP)]
    Session(SessionCommand),
    /// Rerun the paper's experiments (and ours); each writes a markdown report,
    /// CSV data and SVG plots into `--out`.
    #[command(subcommand)]
    Experiment(ExperimentCommand),
    /// Recorded study data: the paper's makespan-improvement analysis.
    #[command(subcommand)]
    Study(StudyCommand),
    /// The operator console: sessions of real people through a web page and a
    /// JSON API, kept in an SQLite file or a PostgreSQL database.
    Serve(ServeArgs),
}

/// `proficio serve`.
#[derive(Debug, Args)]
#[command(after_long_help = SERVE_HELP)]
pub struct ServeArgs {
    /// Where sessions are kept: a PostgreSQL URL (`postgres://USER:PASSWORD@HOST:PORT/DB`
    /// or `postgresql://...`, plain connections without TLS, for a database on this machine
    /// or the lab's network; several consoles may share it), or else the path of an SQLite
    /// file (created if missing). Give a URL with a password in `PROFICIO_DB` rather than
    /// here, where `ps` and the shell's history show it.
    #[arg(
        long,
        env = "PROFICIO_DB",
        hide_env_values = true,
        default_value = "proficio.db",
        value_name = "PATH|URL"
    )]
    pub db: String,
    /// The address to listen on; one beyond this machine needs `--token`.
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub addr: std::net::SocketAddr,
    /// Every API request then needs `Authorization: Bearer TOKEN`, and every page a
    /// sign-in with it (`/login`). Prefer `PROFICIO_TOKEN`: a flag shows in `ps`.
    #[arg(long, env = "PROFICIO_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Each round's search stops after this many seconds at the latest.
    #[arg(long, default_value_t = proficio_console::DEFAULT_TIME_LIMIT)]
    pub time_limit: f64,
    /// No line per request on stderr.
    #[arg(long)]
    pub quiet: bool,
}

const SERVE_HELP: &str = "\
Secrets: `PROFICIO_TOKEN` and `PROFICIO_DB` give the token and the store from the environment
(a flag given as well wins). Prefer them for a token or a database password: the command line
shows in `ps` and in the shell's history.

Each request is logged on stderr as one line (method, path without its query, status, milliseconds)
unless `--quiet`. SIGTERM or Ctrl-C stops the console gracefully: it stops accepting connections,
finishes the requests in flight and exits 0.";

/// What to do with recorded study data.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Analyse recorded sessions: makespan by round, improvement by strategy, tests.
    #[command(long_about = STUDY_ANALYZE_HELP)]
    Analyze(StudyAnalyzeArgs),
    /// How many sessions a study needs: the power of its tests by resampling
    /// pilot or earlier study data.
    #[command(long_about = STUDY_POWER_HELP)]
    Power(StudyPowerArgs),
}

const STUDY_POWER_HELP: &str = "\
How many sessions a study needs to find a difference between its strategies, estimated from pilot
or earlier study data (a study CSV, as `study analyze` reads).

Each session's improvement is the paper's (the percentage by which its last round's makespan is
shorter than its first's). At each number of sessions per strategy given by `--sessions`, each of
`--replicates` replicates draws that many sessions with replacement from each strategy's own
sessions and runs the study's tests: Kruskal-Wallis across the strategies and Dunn's pairwise tests,
Holm-adjusted. The power is the share of replicates that reject at `--alpha`, with its Monte Carlo
standard error; the smallest size reaching 80% power is reported overall and per pair, with the
minimum detectable difference of mean improvements at each size (normal approximation). Seeded and
reproducible whatever the number of threads; progress on standard error.

Tables go to stdout (`--json`: one object per size instead, with `sessions`, `power`, `se`,
`detectable`, `pairs` and the settings). `--out DIR` also writes report.md, power.csv and
power.svg (the power curve). Errors in the file name the line; exit status 2.";

const EXPERIMENT_POWER_HELP: &str = "\
How many sessions a study needs, from simulated sessions of a world instead of data.

`--teams` simulated teams (two people and the robot of the template) each run a session under every
strategy of `--strategies`, with the same people and noise (common random numbers). Each session's
improvement is the paper's percentage. The power is then estimated twice by resampling at each size
of `--sessions`: between subjects (each strategy's sessions drawn independently, Kruskal-Wallis and
Dunn-Holm, as the paper's study must be analysed) and paired (teams drawn, each with its improvement
under every strategy: Friedman and Wilcoxon signed-rank with Holm). The report gives both power
curves and each design's minimum detectable effect at 80% power; sessions.csv holds every simulated
job as a study CSV, for `study power` or `study analyze`. `--spread` and `--transfer` set how much
the people differ and how much practice carries across tasks (the model is told the transfer).";

const STUDY_ANALYZE_HELP: &str = "\
Analyse recorded sessions the way the paper analysed its study: makespan by round, the improvement
from the first round to the last by strategy, and tests of the difference.

The CSV has one row per job, with the header `session,strategy,round,agent,task,duration` (any
column order) and optionally `finish`: the job's finish in seconds from the start of its round (at
least its duration), on every row or on none. Rounds count from 1; durations are seconds, finite
and > 0; every row of a session has the same strategy. Blank lines are skipped and fields may be
quoted.

A round's makespan is its latest finish, or without `finish` the largest sum of one agent's
durations. A session's improvement is the paper's: the percentage by which its last round's
makespan is shorter than its first's, 100 (first - last) / first (positive means faster), with the
difference in seconds beside it. Per strategy: the mean (and sd) makespan by round, the
improvement's mean, median and sd, and the mean number of distinct (agent, task) pairs a session
tried. Tests: Shapiro-Wilk on the residuals of the one-way model improvement ~ strategy, then
Kruskal-Wallis across the strategies and Dunn's pairwise tests (Holm-adjusted p-values). A test
that cannot be computed (too few sessions, all improvements equal) is reported with the reason.

With `--survey SURVEY.csv` (the console's questionnaire export), also the paper's H2 to H4: per
scale (trust, fluency, difficulty) a linear mixed-effects model fitted by REML, score ~ strategy +
total + difference + (1 | session), where total is the person's total recorded time in the study
file and difference its absolute difference from the other participant's; the F test of strategy
(Satterthwaite's degrees of freedom), Shapiro-Wilk on the residuals, Levene's test (median) and
Tukey's HSD of the scores, with the paper's figures beside ours.

Tables go to stdout (`--json`: the analysis as JSON instead). `--out DIR` also writes report.md,
results.csv (one row per session: session, strategy, first, last, improvement in percent,
improvement_s in seconds, pairs),
makespan-by-round.svg and improvement.svg. Errors in the file name the line; exit status 2.";

/// Arguments of `study analyze`.
#[derive(Debug, Args)]
pub struct StudyAnalyzeArgs {
    /// The study CSV, one row per job (`-` for standard input).
    pub data: String,
    /// The questionnaires (the console's survey CSV:
    /// `session,strategy,person,fluency,trust,difficulty[,q1,...,q18]`): also
    /// test H2 to H4 (a mixed model per scale, Shapiro-Wilk, Levene, Tukey HSD).
    #[arg(long, value_name = "SURVEY.csv")]
    pub survey: Option<String>,
    /// Print the analysis as JSON instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Also write report.md, results.csv and the SVG plots into this directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
}

/// The experiments.
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// Evaluation methods compared: time per schedule, conservatism at the 95%
    /// level against quadrature and Monte Carlo, coverage of the true quantile
    /// and miss probabilities, and uniform against optimized risk allocation.
    ///
    /// Problems come from `proficio generate` (3 agents by default, the paper's
    /// sizes 25, 50, 75 and also 100 and 200 jobs), schedules from the
    /// earliest-deadline-first list heuristic. Timings run on one thread.
    Bound(BoundExperimentArgs),
    /// The paper's learning experiment: population model, adaptive Kalman filter
    /// (alpha sweep), MAP refit and posterior predictive mean compared.
    ///
    /// Each instance draws a task and people by the generator's recipe; a
    /// population performs the task to give the prior, then a new person
    /// performs it while every model predicts each repetition beforehand. Errors
    /// are summed against the person's true curve. Also run with noisier people
    /// and with 5 repetitions.
    Learning(LearningExperimentArgs),
    /// The search compared: objective over time, gap to the exact optimum on
    /// small deterministic problems, evaluations per second, robust schedules.
    Search(SearchExperimentArgs),
    /// The paper's human-subject study in simulation: the strategies compared on
    /// simulated teams of two people and a robot.
    ///
    /// Each condition runs `--sessions` sessions per strategy (exploit,
    /// explore-exploit, annealed, thompson), `--rounds` rounds each, on the
    /// template (the LEGO cell by default: three kits per person per round), and
    /// reports the average makespan by round, the improvement from the first
    /// round to the last (box plots), a Shapiro-Wilk test of the linear model's
    /// residuals, a Kruskal-Wallis test across strategies with Dunn's post-hoc
    /// tests (Holm), and the distinct person-task pairs tried. Conditions:
    /// people differing as the prior says, weakly (half), strongly (twice), and
    /// re-planning within rounds. Searches are bounded by generations, so the
    /// run is deterministic.
    Study(StudyExperimentArgs),
    /// How many sessions a study needs, from simulated sessions of a world:
    /// every simulated team runs under every strategy, and the improvements
    /// are resampled between subjects (the paper's design) and paired (the same
    /// teams under every strategy), with the power of the study's tests at
    /// each number of sessions per strategy and the minimum detectable effect
    /// of each design.
    #[command(long_about = EXPERIMENT_POWER_HELP)]
    Power(PowerExperimentArgs),
}

/// What `solve` minimises as its makespan term.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MakespanArg {
    /// The 1 - risk quantile of the Gaussian bound.
    Bound,
    /// The makespan with expected durations.
    Mean,
}

/// Arguments of `solve`.
#[derive(Debug, Args)]
pub struct SolveArgs {
    /// The problem file.
    pub problem: String,
    /// Weight of the diversity term z2 (exploration).
    #[arg(long, default_value_t = 0.0)]
    pub lambda: f64,
    /// Stop after this many seconds.
    #[arg(long, default_value_t = 10.0)]
    pub time_limit: f64,
    /// Stop after this many generations (with a seed, the result is then reproducible).
    #[arg(long)]
    pub generations: Option<usize>,
    /// Seed of the search.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Start from this schedule instead of the earliest-deadline-first one; its
    /// `pinned` jobs stay pinned.
    #[arg(long)]
    pub start: Option<String>,
    /// Jobs already started or done, kept on their agent at the head of its
    /// list (needs `--start`).
    #[arg(long, num_args = 1..)]
    pub pin: Vec<String>,
    /// The makespan term.
    #[arg(long, value_enum, default_value_t = MakespanArg::Bound)]
    pub makespan: MakespanArg,
    /// How the risk is split over the deadlines when judging robustness:
    /// optimized (the default: robust when some split meets every deadline,
    /// still a guarantee at the risk by Boole's inequality) or uniform (the
    /// paper's equal shares). The summary says which was used.
    #[arg(long, value_enum, default_value_t = AllocationArg::Optimized)]
    pub risk_allocation: AllocationArg,
    /// Candidates kept per generation.
    #[arg(long, default_value_t = 24)]
    pub population: usize,
    /// Problems with at most this many jobs are first solved by the CP engine
    /// on a deterministic surrogate (durations at their means; for noisy
    /// problems padded to mean + z sd at the risk), with up to half the time
    /// limit; its schedule becomes the search's start when it ranks better.
    /// 0 turns it off.
    #[arg(long, default_value_t = proficio::search::solve::CP_START_JOBS)]
    pub cp_start_jobs: usize,
    /// Deterministic problems (no spread in any duration) with at most this
    /// many jobs also get the CP engine's large-neighbourhood repair inside
    /// the search: now and then a dozen jobs of the best schedule are freed
    /// and re-optimised exactly. 0 turns it off.
    #[arg(long, default_value_t = proficio::search::solve::CP_REPAIR_JOBS)]
    pub cp_repair_jobs: usize,
    /// No progress line on stderr.
    #[arg(long)]
    pub quiet: bool,
}

/// Arguments of `experiment search`.
#[derive(Debug, Args)]
pub struct SearchExperimentArgs {
    /// Directory for report.md, results.csv and the plots (created if missing).
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// Problems per shape.
    #[arg(long, default_value_t = 5)]
    pub problems: usize,
    /// Seconds of search per problem.
    #[arg(long, default_value_t = 2.0)]
    pub time_limit: f64,
    /// Base seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Also compare with a peer solver on the same problems and time limits (run only when
    /// asked: it needs Python).
    #[arg(long, value_enum)]
    pub peer: Option<PeerArg>,
    /// Multiplies the peer comparison's time limits: the search 1 s against the proof of the
    /// optimum (up to 60 s), 5 s against 20 s at 20 tasks, 10 s against 10 s at 40 tasks, and
    /// 5 s against 5 s on noisy problems.
    #[arg(long, default_value_t = 1.0)]
    pub peer_time_scale: f64,
    /// Problems per size in the peer comparison (default: --problems).
    #[arg(long)]
    pub peer_problems: Option<usize>,
    /// CP-SAT's workers, and the search's threads, in the peer comparison (1: a per-core
    /// comparison).
    #[arg(long, default_value_t = 1)]
    pub peer_workers: usize,
    /// The Python interpreter that runs the peer (it must have `ortools`); default
    /// `$PROFICIO_PYTHON`, else `target/cp-sat-venv/bin/python`, created on first use with
    /// `python3 -m venv` and ortools from PyPI.
    #[arg(long)]
    pub python: Option<std::path::PathBuf>,
    /// Only the peer comparison: skip the shapes, MILP and padded tables.
    #[arg(long)]
    pub peer_only: bool,
}

/// A peer solver of `experiment search --peer`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PeerArg {
    /// Google OR-Tools' CP-SAT, from PyPI (`scripts/cp_sat_peer.py`).
    CpSat,
}

/// Arguments of `experiment study`.
#[derive(Debug, Args)]
pub struct StudyExperimentArgs {
    /// Directory for report.md, results.csv, sessions.csv and the plots (created if missing).
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// The round template.
    #[arg(long, default_value = "examples/lego-cell.json")]
    pub problem: String,
    /// Sessions per strategy and condition.
    #[arg(long, default_value_t = 15)]
    pub sessions: usize,
    /// Rounds per session.
    #[arg(long, default_value_t = 5)]
    pub rounds: u32,
    /// Generations of each round's search.
    #[arg(long, default_value_t = proficio::online::session::DEFAULT_GENERATIONS)]
    pub generations: usize,
    /// Share of a person's deviation common to all their tasks.
    #[arg(long, default_value_t = 0.7)]
    pub shared: f64,
    /// Cross-training in the simulated people of every condition, in [0, 1]
    /// (the share of practice at other tasks that counts toward a task); the
    /// scheduler's model is told it.
    #[arg(long, default_value_t = 0.0)]
    pub transfer: f64,
    /// Skip the re-planning condition (the slowest).
    #[arg(long)]
    pub no_replan: bool,
    /// Sessions per weight and world in "where exploring pays" (the sweep of
    /// explore-exploit's weight against four worlds, paired by seed).
    #[arg(long, default_value_t = 20)]
    pub sweep_sessions: usize,
    /// The sweep's weights, in the paper's units (the first is the reference
    /// of the paired differences).
    #[arg(long, value_delimiter = ',', default_value = "0,25,50,100,200")]
    pub lambdas: Vec<f64>,
    /// The strategy whose weight the sweep varies: annealed (the weight in the
    /// first half of the rounds, then exploiting) or explore-exploit (every round).
    #[arg(long, value_enum, default_value_t = StrategyArg::Annealed)]
    pub sweep_strategy: StrategyArg,
    /// Skip the sweep.
    #[arg(long)]
    pub no_sweep: bool,
    /// Only the sweep: skip the study's conditions.
    #[arg(long)]
    pub sweep_only: bool,
    /// A strategy's effect on the synthetic questionnaire answers, in points
    /// of the 1 to 7 scale: `STRATEGY:SCALE=POINTS` (scale fluency, trust or
    /// difficulty), e.g. `explore-exploit:fluency=0.5`; repeat for more.
    /// None by default.
    #[arg(long, value_name = "STRATEGY:SCALE=POINTS", value_parser = survey_effect)]
    pub survey_effect: Vec<(String, proficio::survey::Scale, f64)>,
    /// Base seed (session i of every strategy uses seed + i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// `--survey-effect STRATEGY:SCALE=POINTS`.
fn survey_effect(text: &str) -> Result<(String, proficio::survey::Scale, f64), String> {
    use proficio::survey::Scale;
    let form = "expected STRATEGY:SCALE=POINTS, such as explore-exploit:fluency=0.5";
    let (strategy, rest) = text.split_once(':').ok_or_else(|| form.to_string())?;
    let (scale, points) = rest.split_once('=').ok_or_else(|| form.to_string())?;
    if proficio::online::Strategy::from_name(strategy).is_none() {
        return Err(format!("unknown strategy `{strategy}`"));
    }
    let scale = Scale::ALL
        .into_iter()
        .find(|s| s.as_str() == scale)
        .ok_or_else(|| format!("unknown scale `{scale}` (fluency, trust or difficulty)"))?;
    let points: f64 = points
        .parse()
        .ok()
        .filter(|p: &f64| p.is_finite())
        .ok_or_else(|| format!("`{points}` is not a finite number of points"))?;
    Ok((strategy.to_string(), scale, points))
}

/// How a power analysis resamples (`study power`, `experiment power`).
#[derive(Debug, Args)]
pub struct PowerArgs {
    /// Numbers of sessions per strategy to try, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "10,20,40,80")]
    pub sessions: Vec<usize>,
    /// The tests' level.
    #[arg(long, default_value_t = 0.05)]
    pub alpha: f64,
    /// Bootstrap replicates per size (and design).
    #[arg(long, default_value_t = 2000)]
    pub replicates: usize,
    /// Seed of the resampling (and of `experiment power`'s teams: team i uses seed + i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

impl PowerArgs {
    /// The library's settings.
    pub fn settings(&self) -> proficio::study::power::PowerSettings {
        proficio::study::power::PowerSettings {
            sessions: self.sessions.clone(),
            alpha: self.alpha,
            replicates: self.replicates,
            seed: self.seed,
        }
    }
}

/// Arguments of `study power`.
#[derive(Debug, Args)]
pub struct StudyPowerArgs {
    /// The study CSV, one row per job (`-` for standard input).
    pub data: String,
    #[command(flatten)]
    pub power: PowerArgs,
    /// Print one JSON object per size instead of tables.
    #[arg(long)]
    pub json: bool,
    /// Also write report.md, power.csv and power.svg into this directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
}

/// Arguments of `experiment power`.
#[derive(Debug, Args)]
pub struct PowerExperimentArgs {
    /// The round template (a problem file).
    #[arg(default_value = "examples/lego-cell.json")]
    pub problem: String,
    /// Directory for report.md, power.csv, power.svg and sessions.csv (created if missing).
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// The strategies compared, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "exploit,explore-exploit,annealed"
    )]
    pub strategies: Vec<StrategyArg>,
    /// Simulated teams, each run under every strategy.
    #[arg(long, default_value_t = 30)]
    pub teams: usize,
    /// Rounds per session.
    #[arg(long, default_value_t = 5)]
    pub rounds: u32,
    /// Generations of each round's search.
    #[arg(long, default_value_t = proficio::online::session::DEFAULT_GENERATIONS)]
    pub generations: usize,
    /// How much the people differ, in multiples of the prior's spread.
    #[arg(long, default_value_t = 1.0)]
    pub spread: f64,
    /// Share of a person's deviation common to all their tasks.
    #[arg(long, default_value_t = 0.7)]
    pub shared: f64,
    /// Cross-training in the simulated people, in [0, 1]; the model is told it.
    #[arg(long, default_value_t = 0.0)]
    pub transfer: f64,
    #[command(flatten)]
    pub power: PowerArgs,
}

/// Arguments of `experiment bound`.
#[derive(Debug, Args)]
pub struct BoundExperimentArgs {
    /// Directory for report.md, results.csv and the plots (created if missing).
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// Problems per size.
    #[arg(long, default_value_t = 30)]
    pub problems: usize,
    /// Job counts, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "25,50,75,100,200")]
    pub sizes: Vec<usize>,
    /// Agents per problem.
    #[arg(long, default_value_t = 3)]
    pub agents: usize,
    /// Monte Carlo samples of the reference.
    #[arg(long, default_value_t = 100_000)]
    pub samples: usize,
    /// Base seed of the problems and the Monte Carlo streams.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Minimum time spent timing each method on each schedule, in milliseconds
    /// (fast methods are repeated until it is reached).
    #[arg(long, default_value_t = 20)]
    pub timing_ms: u64,
}

const GENERATE_HELP: &str = "\
Generate a random problem by the simulation recipe of Liu, Natarajan and Gombolay, to stdout.

Each curve parameter (c, k, beta) of an agent at a task is the sum of a task component, an agent
component and a joint agent-task component; the last two are proportional to the first:
  task component      c ~ U(30, 90) s, k ~ U(20, 80) s, beta ~ U(0.2, 0.8)
  agent component     task component x N(0, 0.15^2) for c, N(0, 0.20^2) for k and beta (humans)
  joint component     task component x N(0, 0.10^2) for each parameter (humans)
  floor               every parameter at least 0.2 x its task component
  hidden noise sd     (c + k) x U(0.05, 0.15) for each human and task
  robots              skilled for each task with probability 1/2 (at least one), c = task c x
                      U(0.6, 1.2), no learning (k = beta = 0), sd = 0.02 c
  preconditions       0, 1, 2 or 3 per job with weights 0.4, 0.3, 0.2, 0.1, on earlier jobs
  waits               none with probability 1/2, else U(0.05, 0.30) x the mean first duration
  deadlines           each job with probability 1/5, by = max(U(0.6, 1.0) x H, 1.5 x L), where
                      H = (mu + 3 sigma) / agents is the time allowed for the total expected work
                      mu (standard deviation sigma) and L the job's critical path
  duration clamp      min = 0.25 x the fastest c, max = 5 x the slowest c + k of the task
Humans are skilled for every task. Tasks are dealt to jobs in turn: --jobs 100 --repetitions 5
gives 20 tasks of 5 jobs each, named task-01#1 ... task-20#5. The same options and seed always
give the same file.";

/// Arguments of `generate`.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Number of jobs.
    #[arg(long, default_value_t = 20)]
    pub jobs: usize,
    /// Number of agents, humans and robots.
    #[arg(long, default_value_t = 3)]
    pub agents: usize,
    /// Number of humans among the agents [default: all but one in three].
    #[arg(long)]
    pub humans: Option<usize>,
    /// Jobs per task (repetitions of each task).
    #[arg(long, default_value_t = 4)]
    pub repetitions: usize,
    /// The overall risk written into the problem.
    #[arg(long, default_value_t = 0.05)]
    pub risk: f64,
    /// Seed of the random generator.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Arguments of `validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Files to check (`-` for standard input).
    #[arg(required = true)]
    pub files: Vec<String>,
}

/// An evaluation method on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MethodArg {
    /// Gaussian upper bound with a risk budget: microseconds, valid upper bounds.
    Bound,
    /// The source paper's Gaussian bound (12-point line search), for comparison.
    BoundPaper,
    /// Rigorous numerical upper bound on a grid (masses rounded up): slower, tighter.
    GridBound,
    /// Clark's moment matching with correlations: an estimate, not a bound.
    Clark,
    /// The independence model's distribution on a grid: the paper's numerical reference.
    Quadrature,
    /// Expected durations, one deterministic pass.
    Mean,
    /// Seeded Monte Carlo sampling of the exact model (the ground truth).
    Montecarlo,
}

/// How the overall risk is split over the deadlines.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AllocationArg {
    /// Equal shares.
    Uniform,
    /// Shares moved from deadlines with slack to tight ones, meeting as many as possible.
    Optimized,
}

/// How `bound` computes its upper bounds of the makespan's mean and sd.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum MomentsArg {
    /// From the evaluation's own pass (at risk 0.05): about one pass in all.
    Fast,
    /// From four passes on a finer grid: a few tenths of a per cent tighter, ten times the cost.
    Tight,
}

/// Arguments of `evaluate`.
#[derive(Debug, Args)]
pub struct EvaluateArgs {
    /// The problem file.
    pub problem: String,
    /// The schedule file.
    pub schedule: String,
    /// Evaluation method.
    #[arg(long, value_enum, default_value_t = MethodArg::Bound)]
    pub method: MethodArg,
    /// How the overall risk is split over the deadlines (Boole's inequality).
    #[arg(long, value_enum, default_value_t = AllocationArg::Uniform)]
    pub risk_allocation: AllocationArg,
    /// Monte Carlo samples.
    #[arg(long, default_value_t = proficio::montecarlo::DEFAULT_SAMPLES)]
    pub samples: usize,
    /// Seed of the Monte Carlo streams.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Grid step in seconds for `quadrature` and `grid-bound` [default: chosen
    /// so that the smallest duration sd spans 8 cells].
    #[arg(long)]
    pub grid_step: Option<f64>,
    /// The most memory that `quadrature` and `grid-bound` may take (bytes, or
    /// with a suffix K, M, G: binary units). The automatic grid step is
    /// coarsened to fit; a problem that fits no acceptable step is refused.
    #[arg(long, default_value = "2G", value_parser = parse_bytes)]
    pub memory_budget: u64,
    /// How `bound` computes its upper bounds of the makespan's mean and sd.
    #[arg(long, value_enum, default_value_t = MomentsArg::Fast)]
    pub moments: MomentsArg,
}

/// A size in bytes: a whole number, optionally with a suffix K, M or G (binary units).
fn parse_bytes(text: &str) -> Result<u64, String> {
    let trimmed = text.trim();
    let (digits, unit) = match trimmed.char_indices().last() {
        Some((i, c)) if c.is_ascii_alphabetic() => (&trimmed[..i], c.to_ascii_uppercase()),
        _ => (trimmed, 'B'),
    };
    let shift = match unit {
        'B' => 0,
        'K' => 10,
        'M' => 20,
        'G' => 30,
        _ => return Err(format!("unknown unit `{unit}` (use K, M or G)")),
    };
    let value: u64 = digits
        .trim()
        .parse()
        .map_err(|_| format!("`{text}` is not a whole number of bytes (with K, M or G)"))?;
    value
        .checked_mul(1u64 << shift)
        .filter(|&bytes| bytes > 0)
        .ok_or_else(|| format!("`{text}` must be positive and below 2^64 bytes"))
}

/// Arguments of `show`.
#[derive(Debug, Args)]
pub struct ShowArgs {
    /// The problem file.
    pub problem: String,
    /// A schedule file for the problem.
    pub schedule: Option<String>,
    /// Monte Carlo samples for the schedule's summary (0 to skip it).
    #[arg(long, default_value_t = proficio::montecarlo::DEFAULT_SAMPLES)]
    pub samples: usize,
    /// Seed of the Monte Carlo streams.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Width of the Gantt chart in columns [default: the terminal's, or 100].
    #[arg(long)]
    pub width: Option<usize>,
}

/// An estimator of a person's curve on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EstimatorArg {
    /// Posterior predictive mean under the population prior (importance sampling).
    Posterior,
    /// Maximum a posteriori refit of all the person's observations.
    Map,
    /// The paper's adaptive extended Kalman filter.
    Kalman,
}

/// Arguments of `prior`.
#[derive(Debug, Args)]
pub struct PriorArgs {
    /// The population CSV (`person,task,repetition,duration`; `-` for standard input).
    pub population: String,
    /// The new person's agent id, written into each skill.
    #[arg(long)]
    pub agent: String,
    /// Tasks to include, comma-separated [default: every task of the file].
    #[arg(long, value_delimiter = ',')]
    pub tasks: Option<Vec<String>>,
    /// Bootstrap replicates over people (uncertainty of the population mean).
    #[arg(long, default_value_t = 100)]
    pub bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Arguments of `update`.
#[derive(Debug, Args)]
pub struct UpdateArgs {
    /// The problem file.
    pub problem: String,
    /// The observations file (durations in the order performed).
    pub observations: String,
    /// The estimator that writes each observed skill's curve and sd.
    #[arg(long, value_enum, default_value_t = EstimatorArg::Posterior)]
    pub estimator: EstimatorArg,
    /// Forgetting factor of the Kalman filter's noise adaptation, in [0, 1].
    #[arg(long, default_value_t = proficio::learning::kalman::DEFAULT_ALPHA)]
    pub alpha: f64,
}

/// Arguments of `experiment learning`.
#[derive(Debug, Args)]
pub struct LearningExperimentArgs {
    /// Directory for report.md, results.csv and the plots (created if missing).
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// Instances per class.
    #[arg(long, default_value_t = 50)]
    pub instances: usize,
    /// People in each population.
    #[arg(long, default_value_t = 50)]
    pub population: usize,
    /// Repetitions of the standard and noisy classes.
    #[arg(long, default_value_t = 20)]
    pub iterations: usize,
    /// Noise multiplier of the noisy class.
    #[arg(long, default_value_t = 2.0)]
    pub noisy_scale: f64,
    /// Bootstrap replicates of each prior.
    #[arg(long, default_value_t = 100)]
    pub bootstrap: usize,
    /// Base seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// A strategy on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StrategyArg {
    /// lambda = 0: the fastest schedule by the current estimates.
    Exploit,
    /// The paper's lambda = 50 (scaled to the makespan) in every round.
    ExploreExploit,
    /// Explore in the first half of the rounds, exploit in the second.
    Annealed,
    /// Posterior sampling over the remaining rounds; the last round exploits.
    Thompson,
}

impl StrategyArg {
    /// The library's strategy.
    pub fn strategy(self) -> proficio::online::Strategy {
        use proficio::online::Strategy;
        match self {
            StrategyArg::Exploit => Strategy::Exploit,
            StrategyArg::ExploreExploit => Strategy::ExploreExploit,
            StrategyArg::Annealed => Strategy::Annealed,
            StrategyArg::Thompson => Strategy::Thompson,
        }
    }
}

/// How a session searches and learns (shared by `simulate` and `session new`).
#[derive(Debug, Args)]
pub struct SessionOptions {
    /// The exploration strategy.
    #[arg(long, value_enum, default_value_t = StrategyArg::Exploit)]
    pub strategy: StrategyArg,
    /// Number of rounds.
    #[arg(long, default_value_t = 5)]
    pub rounds: u32,
    /// Seed of every random choice (the search, Thompson draws; for `simulate`
    /// also the people and their noise).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Generations of each round's search (a bound on work, so that a seed
    /// gives the same schedules on any machine).
    #[arg(long, default_value_t = proficio::online::session::DEFAULT_GENERATIONS)]
    pub generations: usize,
    /// Population of each round's search.
    #[arg(long, default_value_t = proficio::online::session::DEFAULT_POPULATION)]
    pub population: usize,
    /// Also stop each round's search after this many seconds (schedules then
    /// depend on the machine's speed).
    #[arg(long)]
    pub time_limit: Option<f64>,
    /// The estimator that writes each person's curve after a round.
    #[arg(long, value_enum, default_value_t = EstimatorArg::Posterior)]
    pub estimator: EstimatorArg,
    /// Learning across tasks: the share of how people differ (in ln c, ln k,
    /// ln beta) common to all of a person's tasks, as `C,K,BETA` (what `prior`
    /// reports as `person_effect`), `generator` (the generator's 0.692,0.8,0.8)
    /// or `none` (each task learned on its own).
    #[arg(long, default_value = "generator")]
    pub person_effect: String,
    /// The diversity weight of the exploring rounds of explore-exploit and
    /// annealed, in the paper's units (scaled by the first round's makespan
    /// over 360 s); 0 exploits.
    #[arg(long, default_value_t = proficio::online::PAPER_LAMBDA)]
    pub lambda: f64,
}

const SIMULATE_HELP: &str = "\
Simulate a session: a team whose true learning curves the scheduler never sees works through the
rounds of a template (a problem whose jobs repeat every round).

Each round the session plans a schedule by its strategy, the simulated team performs it (each
duration drawn from the person's true curve at their repetition, plus noise), the session records
the times, updates every person's estimated curve and plans the next round. People are drawn
around each skill's population prior (its learning state, or a default built from the skill):
ln(c, k, beta) = mean + spread * L (sqrt(shared) w + sqrt(1 - shared) e), with w one draw per
person (fast or slow at everything) and e one per person and task; robots vary by 2% and keep
their sd. Prints each round's announcement, a Gantt chart of the times observed, the makespan,
and how each person's estimates moved; --json prints the trace instead. The same seed gives the
same session.";

const SESSION_HELP: &str = "\
Run a session of real people round by round, without a server.

  proficio session new PROBLEM --strategy S --rounds N > SESSION.json
  proficio session show SESSION.json                        the round to do, as a Gantt chart
  proficio session record SESSION.json TIMES.json --in-place  record it, plan the next round
  proficio session export SESSION.json > study.csv          one row per job, for study analyze

TIMES.json is a FORMAT.md observations file: one time per job of the round (an entry's optional
`job` names the job; without it, an agent's times at a task go to that agent's jobs of the task
in order). A bad file changes nothing.";

/// Arguments of `simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The round template (a problem file).
    pub problem: String,
    /// The session's settings.
    #[command(flatten)]
    pub session: SessionOptions,
    /// How different people are: a multiplier of the prior's between-person spread.
    #[arg(long, default_value_t = 1.0)]
    pub spread: f64,
    /// Share of a person's deviation common to all their tasks, in [0, 1].
    #[arg(long, default_value_t = 0.7)]
    pub shared: f64,
    /// Cross-training in the simulated people, in [0, 1]: the share of a
    /// person's practice at their other tasks that counts toward a task (the
    /// curve is taken at own + TRANSFER x elsewhere repetitions).
    #[arg(long, default_value_t = 0.0)]
    pub transfer: f64,
    /// The transfer the scheduler's model assumes, in [0, 1] [default: the
    /// world's --transfer, as a pilot study of the same people would estimate
    /// it]; `template` keeps the template's skills' own `transfer` fields.
    #[arg(long)]
    pub model_transfer: Option<String>,
    /// Re-plan within each round: when a job finishes more than one sd from its
    /// expected duration, the jobs not yet started are searched again from that
    /// moment, with started and finished ones pinned.
    #[arg(long)]
    pub replan: bool,
    /// Print the trace as JSON instead of the readable report.
    #[arg(long)]
    pub json: bool,
    /// Width of the Gantt charts in columns [default: the terminal's, or 100].
    #[arg(long)]
    pub width: Option<usize>,
}

/// The session subcommands.
#[derive(Debug, Subcommand)]
pub enum SessionCommand {
    /// Start a session: prints the session document, with round 1's schedule, to stdout.
    New(SessionNewArgs),
    /// Record the open round's times and plan the next: prints the updated session.
    Record(SessionRecordArgs),
    /// Show the open round (announcement and Gantt chart) and the rounds so far.
    Show(SessionShowArgs),
    /// Write the recorded rounds as the study CSV (one row per job) to stdout,
    /// for `proficio study analyze`.
    Export(SessionExportArgs),
}

/// Arguments of `session new`.
#[derive(Debug, Args)]
pub struct SessionNewArgs {
    /// The round template (a problem file).
    pub problem: String,
    /// The session's settings.
    #[command(flatten)]
    pub session: SessionOptions,
    /// A name for the session (in exports, the session column).
    #[arg(long)]
    pub name: Option<String>,
}

/// Arguments of `session record`.
#[derive(Debug, Args)]
pub struct SessionRecordArgs {
    /// The session file.
    pub session: String,
    /// The round's times (a FORMAT.md observations file).
    pub times: String,
    /// The round the times are for [default: the open round; a `round` in the file must match].
    #[arg(long)]
    pub round: Option<u32>,
    /// Rewrite the session file (atomically, and only on success) instead of printing it.
    #[arg(long, short = 'i')]
    pub in_place: bool,
}

/// Arguments of `session show`.
#[derive(Debug, Args)]
pub struct SessionShowArgs {
    /// The session file.
    pub session: String,
    /// Width of the Gantt chart in columns [default: the terminal's, or 100].
    #[arg(long)]
    pub width: Option<usize>,
}

/// Arguments of `session export`.
#[derive(Debug, Args)]
pub struct SessionExportArgs {
    /// The session file.
    pub session: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_memory_budget_is_the_librarys() {
        assert_eq!(
            parse_bytes("2G"),
            Ok(proficio::evaluators::grid::DEFAULT_MEMORY_BUDGET)
        );
        assert_eq!(parse_bytes("3k"), Ok(3 << 10));
        assert!(parse_bytes("2T").is_err());
    }
}
