//! `proficio experiment bound`: the evaluation methods compared, as in the
//! paper's "computation time advantage" section, plus coverage and risk allocation.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use proficio::evaluation::{Estimate, EvaluateOptions, estimate, finish};
use proficio::generate::{GeneratorConfig, generate};
use proficio::montecarlo::{MonteCarlo, empirical_quantile, quantile_standard_error, sample};
use proficio::risk::RiskAllocation;
use proficio::search::greedy::earliest_deadline_first;
use proficio::{Method, Plan, Problem};
use serde::Deserialize;

use proficio::stats::{mean, percentile};

use crate::chart::{Series, line_chart};
use crate::report::{prepare_out, write_file};
use crate::{LabError, Progress};

/// The settings of the bound experiment (`proficio experiment bound`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoundExperiment {
    /// Directory for report.md, results.csv and the plots (created if missing).
    pub out: PathBuf,
    /// Problems per size.
    pub problems: usize,
    /// Job counts.
    pub sizes: Vec<usize>,
    /// Agents per problem.
    pub agents: usize,
    /// Monte Carlo samples of the reference.
    pub samples: usize,
    /// Base seed of the problems and the Monte Carlo streams.
    pub seed: u64,
    /// Minimum time spent timing each method on each schedule, in milliseconds
    /// (fast methods are repeated until it is reached).
    pub timing_ms: u64,
}

impl Default for BoundExperiment {
    /// The command line's defaults (`proficio experiment bound --help`), with no folder.
    fn default() -> Self {
        BoundExperiment {
            out: PathBuf::new(),
            problems: 30,
            sizes: vec![25, 50, 75, 100, 200],
            agents: 3,
            samples: 100_000,
            seed: 1,
            timing_ms: 20,
        }
    }
}

/// The methods compared, in report order; the last is the reference.
const METHODS: [Method; 6] = [
    Method::Bound,
    Method::BoundPaper,
    Method::GridBound,
    Method::Clark,
    Method::Quadrature,
    Method::MonteCarlo,
];

/// The paper's reported times of its numerical reference, seconds, by job count.
const PAPER_QUADRATURE_SECONDS: [(usize, f64); 3] = [(25, 5.6), (50, 52.0), (75, 201.0)];

/// One method on one problem.
struct Outcome {
    seconds: f64,
    estimate: Estimate,
}

/// One problem with every method's outcome and the Monte Carlo reference.
struct Case {
    jobs: usize,
    seed: u64,
    deadlines: usize,
    outcomes: Vec<Outcome>,
    mc_quantile: f64,
    mc_quantile_se: f64,
    mc_p_miss: Vec<f64>,
    samples: usize,
    /// Deadlines met by `bound` with uniform and with optimized risk shares.
    met_uniform: usize,
    met_optimized: usize,
    /// The same with tightened deadlines (see [`tightened`]).
    tight_met_uniform: usize,
    tight_met_optimized: usize,
}

/// The problem with each absolute deadline moved to `mean + z sd` of its job's
/// finish under the bound, `z` drawn uniformly in [1.5, 4] from the seed: a
/// mix of tight and slack deadlines, on which the split of the risk matters.
fn tightened(problem: &Problem, plan: &Plan, seed: u64) -> Problem {
    use proficio::evaluators::bound::{BoundConfig, BoundWorkspace};
    let mut workspace = BoundWorkspace::default();
    workspace.run(plan, problem.risk(), &BoundConfig::default());
    let mut file = problem.to_file();
    let mut state = seed ^ 0x9e37_79b9_7f4a_7c15;
    for (entry, deadline) in file.deadlines.iter_mut().zip(problem.deadlines()) {
        if let proficio::Deadline::Absolute { job, .. } = *deadline {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            let (g, _) = workspace.finish_of(plan.slot(job));
            entry.by = Some((g.mean + (1.5 + 2.5 * u) * g.sd()).max(0.0));
        }
    }
    Problem::from_file(file).expect("moving deadlines keeps a problem valid")
}

/// Deadlines met by `bound` under uniform and optimized shares.
fn met_counts(problem: &Problem, plan: &Plan, options: &EvaluateOptions) -> (usize, usize) {
    let e = estimate(problem, plan, Method::Bound, options);
    let met = |allocation| {
        finish(problem, Method::Bound, e.clone(), allocation)
            .deadlines
            .iter()
            .filter(|d| d.met)
            .count()
    };
    (met(RiskAllocation::Uniform), met(RiskAllocation::Optimized))
}

impl Case {
    fn outcome(&self, method: Method) -> Option<&Outcome> {
        METHODS
            .iter()
            .position(|&m| m == method)
            .map(|i| &self.outcomes[i])
    }

    /// `(q_method - q_ref) / q_ref` at the 95% level.
    fn conservatism(&self, method: Method, reference: Method) -> Option<f64> {
        let q = self.outcome(method)?.estimate.makespan.quantile;
        let r = if reference == Method::MonteCarlo {
            self.mc_quantile
        } else {
            self.outcome(reference)?.estimate.makespan.quantile
        };
        Some((q - r) / r)
    }

    /// How far the method's claims fall short of Monte Carlo beyond 3 standard
    /// errors: the relative quantile shortfall and the largest miss-probability
    /// shortfall (both 0 when covered).
    fn violation(&self, method: Method) -> Option<(f64, f64)> {
        let e = &self.outcome(method)?.estimate;
        let q_short = ((self.mc_quantile - 3.0 * self.mc_quantile_se) - e.makespan.quantile)
            .max(0.0)
            / self.mc_quantile;
        let n = self.samples as f64;
        let p_short = e
            .p_miss
            .iter()
            .zip(&self.mc_p_miss)
            .map(|(&p, &mc)| {
                let se = ((mc * (1.0 - mc)).max(1.0 / n) / n).sqrt();
                (mc - 3.0 * se - p).max(0.0)
            })
            .fold(0.0, f64::max);
        Some((q_short, p_short))
    }
}

fn time_method(
    problem: &Problem,
    plan: &Plan,
    method: Method,
    options: &EvaluateOptions,
    at_least: Duration,
) -> Outcome {
    let start = Instant::now();
    let mut runs = 0u32;
    loop {
        let estimate = estimate(problem, plan, method, options);
        runs += 1;
        if start.elapsed() >= at_least || runs >= 1_000_000 {
            return Outcome {
                seconds: start.elapsed().as_secs_f64() / f64::from(runs),
                estimate,
            };
        }
    }
}

fn run_case(settings: &BoundExperiment, jobs: usize, index: usize) -> Case {
    let seed = settings.seed * 1_000_003 + (jobs as u64) * 1_000 + index as u64;
    let config = GeneratorConfig {
        jobs,
        agents: settings.agents,
        ..GeneratorConfig::default()
    };
    let file = generate(&config, seed).expect("the experiment's configuration is valid");
    let problem = Problem::from_file(file).expect("generated problems are valid");
    let schedule = earliest_deadline_first(&problem);
    let plan = Plan::new(&problem, &schedule);
    let options = EvaluateOptions {
        montecarlo: MonteCarlo {
            samples: settings.samples,
            seed,
        },
        ..EvaluateOptions::default()
    };
    let at_least = Duration::from_millis(settings.timing_ms);
    let outcomes: Vec<Outcome> = METHODS
        .iter()
        .map(|&m| time_method(&problem, &plan, m, &options, at_least))
        .collect();
    let (met_uniform, met_optimized) = met_counts(&problem, &plan, &options);
    let tight = tightened(&problem, &plan, seed);
    let tight_plan = Plan::new(&tight, &schedule);
    let (tight_met_uniform, tight_met_optimized) = met_counts(&tight, &tight_plan, &options);
    // The reference quantile and its standard error from the order statistics.
    let mut samples = sample(&plan, options.montecarlo);
    samples.makespans.sort_unstable_by(f64::total_cmp);
    let p = 1.0 - problem.risk();
    let n = samples.makespans.len() as f64;
    let q = empirical_quantile(&samples.makespans, p);
    Case {
        jobs,
        seed,
        deadlines: problem.deadlines().len(),
        outcomes,
        mc_quantile: q,
        mc_quantile_se: quantile_standard_error(&samples.makespans, p, 0.005),
        mc_p_miss: samples.misses.iter().map(|&m| m as f64 / n).collect(),
        samples: settings.samples,
        met_uniform,
        met_optimized,
        tight_met_uniform,
        tight_met_optimized,
    }
}

fn fmt_time(seconds: f64) -> String {
    if seconds < 1e-3 {
        format!("{:.1} µs", seconds * 1e6)
    } else if seconds < 1.0 {
        format!("{:.2} ms", seconds * 1e3)
    } else {
        format!("{seconds:.2} s")
    }
}

fn pct(x: f64) -> String {
    format!("{:+.2}%", 100.0 * x)
}

/// Runs the experiment and writes the report.
pub fn run(settings: &BoundExperiment, progress: &dyn Progress) -> Result<(), LabError> {
    if settings.problems == 0 || settings.sizes.is_empty() || settings.sizes.contains(&0) {
        return Err(LabError::Usage(
            "--problems and every --sizes entry must be at least 1".into(),
        ));
    }
    proficio::online::limits::check_samples(settings.samples, false)
        .map_err(|e| LabError::Usage(e.message(&e.flag())))?;
    prepare_out(&settings.out)?;
    let total = (settings.problems * settings.sizes.len()) as u64;
    progress.begin(total, "problems");
    // Timings on one thread, so that every method is measured per core.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .map_err(|e| LabError::Output(std::io::Error::other(e)))?;
    let mut cases = Vec::new();
    for &jobs in &settings.sizes {
        for i in 0..settings.problems {
            progress.message(&format!("{jobs} jobs"));
            cases.push(pool.install(|| run_case(settings, jobs, i)));
            progress.advance();
        }
    }
    progress.finish();

    let mut csv = String::from(
        "jobs,seed,deadlines,method,seconds,quantile95,mc_quantile95,mc_quantile95_se,\
         conservatism_vs_mc,quantile_shortfall,p_miss_shortfall\n",
    );
    for c in &cases {
        for (&m, o) in METHODS.iter().zip(&c.outcomes) {
            let (qs, ps) = c.violation(m).unwrap_or((f64::NAN, f64::NAN));
            let _ = writeln!(
                csv,
                "{},{},{},{},{:.9},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
                c.jobs,
                c.seed,
                c.deadlines,
                m.as_str(),
                o.seconds,
                o.estimate.makespan.quantile,
                c.mc_quantile,
                c.mc_quantile_se,
                c.conservatism(m, Method::MonteCarlo).unwrap_or(f64::NAN),
                qs,
                ps
            );
        }
    }
    write_file(&settings.out, "results.csv", &csv)?;

    let report = report(settings, &cases)?;
    write_file(&settings.out, "report.md", &report)?;
    progress.note(&format!(
        "wrote {} (and results.csv, time.svg, speedup.svg, conservatism.svg)",
        settings.out.join("report.md").display()
    ));
    Ok(())
}

fn by_size(cases: &[Case], jobs: usize) -> impl Iterator<Item = &Case> {
    cases.iter().filter(move |c| c.jobs == jobs)
}

fn report(settings: &BoundExperiment, cases: &[Case]) -> Result<String, LabError> {
    let mut r = String::new();
    let _ = writeln!(r, "# Evaluation methods compared\n");
    let _ = writeln!(
        r,
        "Command: `proficio experiment bound --out {} --problems {} --sizes {} --agents {} \
         --samples {} --seed {}`\n",
        settings.out.display(),
        settings.problems,
        settings
            .sizes
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join(","),
        settings.agents,
        settings.samples,
        settings.seed
    );
    let _ = writeln!(
        r,
        "{} problems per size from `proficio generate` ({} agents), each scheduled by the \
         earliest-deadline-first list heuristic and evaluated by every method on one thread. \
         The reference is Monte Carlo with {} samples. Levels are 95% (`risk` 0.05).\n",
        settings.problems, settings.agents, settings.samples
    );

    // Time per evaluation.
    let _ = writeln!(r, "## Time per schedule evaluation (median, one thread)\n");
    let mut header = String::from("| jobs |");
    let mut rule = String::from("| ---: |");
    for m in METHODS {
        let _ = write!(header, " {} |", m.as_str());
        rule.push_str(" ---: |");
    }
    header.push_str(" paper's numerical reference |");
    rule.push_str(" ---: |");
    let _ = writeln!(r, "{header}\n{rule}");
    let mut time_series: Vec<Series> = METHODS
        .iter()
        .map(|m| Series {
            name: m.as_str().to_string(),
            points: Vec::new(),
        })
        .collect();
    for &jobs in &settings.sizes {
        let _ = write!(r, "| {jobs} |");
        for (i, series) in time_series.iter_mut().enumerate() {
            let t: Vec<f64> = by_size(cases, jobs)
                .map(|c| c.outcomes[i].seconds)
                .collect();
            let median = percentile(&t, 0.5);
            series.points.push((jobs as f64, median));
            let _ = write!(r, " {} |", fmt_time(median));
        }
        let paper = PAPER_QUADRATURE_SECONDS
            .iter()
            .find(|(j, _)| *j == jobs)
            .map_or("".to_string(), |(_, s)| format!("{s} s"));
        let _ = writeln!(r, " {paper} |");
    }
    let svg = line_chart(
        "Time per schedule evaluation (median, one thread)",
        "jobs",
        "seconds",
        &time_series,
        true,
    )
    .map_err(|e| LabError::Output(std::io::Error::other(e)))?;
    write_file(&settings.out, "time.svg", &svg)?;
    let _ = writeln!(r, "\n![time per evaluation](time.svg)\n");

    // Speed-up over the numerical reference, as in the paper's figure.
    let reference = METHODS.iter().position(|&m| m == Method::Quadrature);
    if let Some(q) = reference {
        let _ = writeln!(
            r,
            "Speed-up over `quadrature` (ratio of median times; the paper reports its bound \
             at least 2000 times faster than its reference at 25 to 75 tasks):\n"
        );
        let mut header = String::from("| jobs |");
        let mut rule = String::from("| ---: |");
        for m in METHODS.iter().filter(|&&m| m != Method::Quadrature) {
            let _ = write!(header, " {} |", m.as_str());
            rule.push_str(" ---: |");
        }
        let _ = writeln!(r, "{header}\n{rule}");
        let mut speedup: Vec<Series> = Vec::new();
        for (i, m) in METHODS.iter().enumerate() {
            if i == q {
                continue;
            }
            let points: Vec<(f64, f64)> = time_series[q]
                .points
                .iter()
                .zip(&time_series[i].points)
                .map(|(&(x, tq), &(_, tm))| (x, tq / tm))
                .collect();
            speedup.push(Series {
                name: m.as_str().to_string(),
                points,
            });
        }
        for (k, &jobs) in settings.sizes.iter().enumerate() {
            let _ = write!(r, "| {jobs} |");
            for series in &speedup {
                let _ = write!(r, " {:.1} |", series.points[k].1);
            }
            let _ = writeln!(r);
        }
        let svg = line_chart(
            "Speed-up over quadrature (median time ratio)",
            "jobs",
            "times faster than quadrature",
            &speedup,
            true,
        )
        .map_err(|e| LabError::Output(std::io::Error::other(e)))?;
        write_file(&settings.out, "speedup.svg", &svg)?;
        let _ = writeln!(r, "\n![speed-up](speedup.svg)\n");
    }

    // Conservatism.
    let _ = writeln!(
        r,
        "## Conservatism at the 95% level\n\n`(q_method - q_ref) / q_ref`: mean and 95% \
         interval (2.5th to 97.5th percentile) over the problems. The paper's bound measured \
         +8.44% ± 10.1% against its numerical reference.\n"
    );
    let _ = writeln!(r, "| method | reference | jobs | mean | 95% interval |");
    let _ = writeln!(r, "| --- | --- | ---: | ---: | --- |");
    let mut cons_series = Vec::new();
    for (m, reference) in METHODS
        .iter()
        .copied()
        .filter(|&m| m != Method::MonteCarlo)
        .map(|m| (m, Method::MonteCarlo))
        .chain(
            [
                Method::Bound,
                Method::BoundPaper,
                Method::GridBound,
                Method::Clark,
            ]
            .into_iter()
            .map(|m| (m, Method::Quadrature)),
        )
    {
        let mut points = Vec::new();
        for &jobs in settings.sizes.iter() {
            let v: Vec<f64> = by_size(cases, jobs)
                .filter_map(|c| c.conservatism(m, reference))
                .collect();
            points.push((jobs as f64, 100.0 * mean(&v)));
            let _ = writeln!(
                r,
                "| {} | {} | {jobs} | {} | [{}, {}] |",
                m.as_str(),
                reference.as_str(),
                pct(mean(&v)),
                pct(percentile(&v, 0.025)),
                pct(percentile(&v, 0.975))
            );
        }
        let all: Vec<f64> = cases
            .iter()
            .filter_map(|c| c.conservatism(m, reference))
            .collect();
        let _ = writeln!(
            r,
            "| {} | {} | all | **{}** | [{}, {}] |",
            m.as_str(),
            reference.as_str(),
            pct(mean(&all)),
            pct(percentile(&all, 0.025)),
            pct(percentile(&all, 0.975))
        );
        if reference == Method::MonteCarlo {
            cons_series.push(Series {
                name: m.as_str().to_string(),
                points,
            });
        }
    }
    let svg = line_chart(
        "Mean conservatism against Monte Carlo at 95% (%)",
        "jobs",
        "percent",
        &cons_series,
        false,
    )
    .map_err(|e| LabError::Output(std::io::Error::other(e)))?;
    write_file(&settings.out, "conservatism.svg", &svg)?;
    let _ = writeln!(r, "\n![conservatism](conservatism.svg)\n");

    // Coverage.
    let _ = writeln!(
        r,
        "## Coverage\n\nA problem is covered when the method's 95% makespan quantile is at \
         least Monte Carlo's less 3 standard errors, and every deadline's miss probability at \
         least Monte Carlo's less 3 binomial standard errors. Worst shortfalls are relative \
         for the quantile and absolute for miss probabilities.\n"
    );
    let _ = writeln!(
        r,
        "| method | covered | worst quantile shortfall | worst miss-probability shortfall | below quadrature (0.1%) |"
    );
    let _ = writeln!(r, "| --- | ---: | ---: | ---: | ---: |");
    for m in METHODS.iter().copied().filter(|&m| m != Method::MonteCarlo) {
        let v: Vec<(f64, f64)> = cases.iter().filter_map(|c| c.violation(m)).collect();
        let covered = v.iter().filter(|(q, p)| *q == 0.0 && *p == 0.0).count();
        let worst_q = v.iter().map(|x| x.0).fold(0.0, f64::max);
        let worst_p = v.iter().map(|x| x.1).fold(0.0, f64::max);
        // Quadrature is accurate to 0.1%, so only a larger gap counts.
        let below = cases
            .iter()
            .filter(|c| {
                c.conservatism(m, Method::Quadrature)
                    .is_some_and(|x| x < -1e-3)
            })
            .count();
        let _ = writeln!(
            r,
            "| {} | {covered}/{} | {} | {:.2e} | {below} |",
            m.as_str(),
            v.len(),
            pct(worst_q),
            worst_p
        );
    }

    // Risk allocation.
    let _ = writeln!(
        r,
        "\n## Risk allocation (bound)\n\nRobust schedules and deadlines met when the risk is \
         split equally over the deadlines and when it is moved to the tight ones.\n"
    );
    let _ = writeln!(
        r,
        "| deadlines | jobs | deadlines | robust (uniform) | robust (optimized) | met (uniform) | met (optimized) |"
    );
    let _ = writeln!(r, "| --- | ---: | ---: | ---: | ---: | ---: | ---: |");
    for tight in [false, true] {
        for &jobs in &settings.sizes {
            let (mut d, mut ru, mut ro, mut mu, mut mo) = (0, 0, 0, 0, 0);
            for c in by_size(cases, jobs) {
                let (u, o) = if tight {
                    (c.tight_met_uniform, c.tight_met_optimized)
                } else {
                    (c.met_uniform, c.met_optimized)
                };
                d += c.deadlines;
                mu += u;
                mo += o;
                ru += usize::from(u == c.deadlines);
                ro += usize::from(o == c.deadlines);
            }
            let kind = if tight { "tightened" } else { "generated" };
            let _ = writeln!(r, "| {kind} | {jobs} | {d} | {ru} | {ro} | {mu} | {mo} |");
        }
    }
    let _ = writeln!(
        r,
        "\nTightened: each absolute deadline moved to `mean + z sd` of its job's finish under \
         the bound, with `z` uniform in [1.5, 4]."
    );
    Ok(r)
}
