//! Tests of the grid evaluators: the quadrature reference against exact
//! distributions, and the grid bound against quadrature and Monte Carlo.
//!
//! Deterministic tolerances are derived from the grid step `h`; statistical
//! ones are three standard errors of the Monte Carlo estimator (binomial for
//! probabilities, `sqrt(p (1 - p) / n) / density` for quantiles, the density
//! estimated from the sample). Every seed is fixed; no tolerance is tuned to one.

use crate::common;

use common::{
    ann_and_bob, compile, generated_problem, max_of_two_normals, people_and_robot, quantile_at,
    weld_glue_chain,
};
use proficio::evaluation::Estimate;
use proficio::evaluators::grid::{GridConfig, estimate_grid_bound, estimate_quadrature, grid_step};
use proficio::montecarlo::{empirical_quantile, sample};
use proficio::normal::{cdf, clamped_mean, inverse_cdf, pdf, sf};
use proficio::{JobId, MonteCarlo, Plan, Problem, Schedule};

/// Tolerance in standard errors.
const Z: f64 = 3.0;

/// Floating-point slack of the bound's probabilities (rounding is not tracked).
const ULP_SLACK: f64 = 1e-12;

/// Monte Carlo samples of the statistical comparisons.
const SAMPLES: usize = 200_000;

const LEVELS: [f64; 4] = [0.5, 0.9, 0.95, 0.99];

/// The default grid with the step set to `step`.
fn with_step(step: f64) -> GridConfig {
    GridConfig {
        step: Some(step),
        ..GridConfig::default()
    }
}

fn default_step(plan: &Plan) -> f64 {
    grid_step(plan, &GridConfig::default())
}

// ---------------------------------------------------------------------------
// Exact cases.
// ---------------------------------------------------------------------------

/// The sd of the chain's relative window `d(g1) + d(w2) + d(g2)`: sqrt(114).
const WINDOW_SD: f64 = 10.677_078_252_031_311;

/// One agent: weld (60 + 60 e^{-p/2}, sd 8) and glue (100, sd 5) alternating,
/// w1 g1 w2 g2 w3. Every mean is 10 sds above the clamp at 0, so the makespan
/// is Normal(sum of means, sum of variances) up to 1e-23.
fn chain() -> (Problem, Plan, f64, f64, f64) {
    let weld = |p: f64| 60.0 + 60.0 * (-0.5 * p).exp();
    let mean = weld(0.0) + weld(1.0) + weld(2.0) + 200.0;
    let sd = (3.0 * 64.0f64 + 2.0 * 25.0).sqrt();
    let by = mean + sd;
    // finish(g2) - start(g1) = d(g1) + d(w2) + d(g2): missed with probability sf(0.5).
    let within = 200.0 + weld(1.0) + 0.5 * WINDOW_SD;
    let (problem, plan) = weld_glue_chain(
        "",
        "",
        &format!(
            r#"{{"job": "w3", "by": {by}}},
               {{"from": "g1", "to": "g2", "within": {within}}}"#
        ),
    );
    (problem, plan, mean, sd, by)
}

#[test]
fn quadrature_of_a_chain_is_the_sum_of_normals() {
    let (problem, plan, mean, sd, _) = chain();
    let h = default_step(&plan);
    assert!((h - 5.0 / 8.0).abs() < 1e-12, "step {h}");
    let q = estimate_quadrature(&problem, &plan, &GridConfig::default());
    let jobs = plan.len() as f64;
    // The midpoint discretisation of a normal keeps its mean up to
    // exponentially small terms, and adds h^2 / 12 to its variance (Sheppard).
    assert!(
        (q.makespan.mean - mean).abs() < 1e-6 * h,
        "mean {} vs {mean}",
        q.makespan.mean
    );
    let inflated = (sd * sd + jobs * h * h / 12.0).sqrt();
    assert!((q.makespan.sd - sd).abs() <= jobs * h * h / (12.0 * sd) * 1.01);
    assert!(
        (q.makespan.sd - inflated).abs() < 1e-6 * h,
        "sd {} vs {inflated}",
        q.makespan.sd
    );
    for p in LEVELS {
        let exact = mean + sd * inverse_cdf(p);
        let got = quantile_at(&q, p);
        assert!((got - exact).abs() < 1e-3 * exact, "{p}: {got} vs {exact}");
        // Within an eighth of a cell: the interpolation error is O(h^2 / sd).
        assert!((got - exact).abs() < h / 8.0, "{p}: {got} vs {exact}");
    }
    // The cdf is interpolated between cell centres: O(h^2) of the density's slope.
    let want = sf(1.0);
    assert!(
        (q.p_miss[0] - want).abs() < h * h / (sd * sd),
        "{} vs {want}",
        q.p_miss[0]
    );
    // The relative window, computed as if its ends were independent: the
    // difference's variance is overstated, so a window above its mean is
    // missed more often than the exact sf(0.5).
    assert!((WINDOW_SD * WINDOW_SD - (2.0 * 25.0 + 64.0)).abs() < 1e-12);
    assert!(q.p_miss[1] > sf(0.5), "{} vs {}", q.p_miss[1], sf(0.5));
    assert_eq!(q.p_all_met, None);
}

#[test]
fn the_grid_bound_of_a_chain_lies_within_a_cell_per_job_above_the_exact_sum() {
    let (problem, plan, mean, sd, by) = chain();
    let h = default_step(&plan);
    let b = estimate_grid_bound(&problem, &plan, &GridConfig::default());
    let jobs = plan.len() as f64;
    // Each duration is rounded up by less than h and the quantile to a grid point.
    for p in LEVELS {
        let exact = mean + sd * inverse_cdf(p);
        let got = quantile_at(&b, p);
        assert!(got >= exact, "{p}: {got} < {exact}");
        assert!(got <= exact + (jobs + 1.0) * h, "{p}: {got} vs {exact}");
    }
    let exact = sf((by - mean) / sd);
    let loosest = sf((by - jobs * h - mean) / sd);
    assert!(
        b.p_miss[0] >= exact && b.p_miss[0] <= loosest + 1e-12,
        "{}",
        b.p_miss[0]
    );
    // The relative window's union bound is valid, if loose.
    assert!(
        b.p_miss[1] >= sf(0.5) && b.p_miss[1] <= 1.0,
        "{}",
        b.p_miss[1]
    );
    let boole = (1.0 - b.p_miss[0] - b.p_miss[1]).max(0.0);
    assert!((b.p_all_met.unwrap() - boole).abs() < 1e-15);
}

/// ann does a (100, sd 10) and bob b (95, sd 15) in parallel: the makespan's
/// cdf is exactly Phi((t - 100) / 10) Phi((t - 95) / 15).
fn parallel_pair() -> (Problem, Plan) {
    ann_and_bob("human", (100.0, 10.0), (95.0, 15.0), "")
}

fn pair_cdf(t: f64) -> f64 {
    cdf((t - 100.0) / 10.0) * cdf((t - 95.0) / 15.0)
}

/// The `p` quantile of the pair's max, by bisection.
fn pair_quantile(p: f64) -> f64 {
    let (mut a, mut b) = (0.0, 300.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if pair_cdf(m) < p { a = m } else { b = m }
    }
    0.5 * (a + b)
}

/// The parallel pair estimated by `estimator` at the default step, that step,
/// and at each of [`LEVELS`] `(p, estimated quantile, exact quantile)`.
fn estimate_parallel_pair(
    estimator: fn(&Problem, &Plan, &GridConfig) -> Estimate,
) -> (Estimate, f64, Vec<(f64, f64, f64)>) {
    let (problem, plan) = parallel_pair();
    let estimate = estimator(&problem, &plan, &GridConfig::default());
    let quantiles = LEVELS
        .into_iter()
        .map(|p| (p, quantile_at(&estimate, p), pair_quantile(p)))
        .collect();
    (estimate, default_step(&plan), quantiles)
}

#[test]
fn quadrature_of_a_parallel_pair_is_the_product_of_the_cdfs() {
    let (q, h, quantiles) = estimate_parallel_pair(estimate_quadrature);
    for (p, got, exact) in quantiles {
        assert!((got - exact).abs() < 1e-3 * exact, "{p}: {got} vs {exact}");
        assert!((got - exact).abs() < h / 8.0, "{p}: {got} vs {exact}");
    }
    // Clark's moments are exact for the max of two independent normals.
    let (mean, sd) = max_of_two_normals(100.0, 10.0, 95.0, 15.0);
    assert!(
        (q.makespan.mean - mean).abs() < 1e-3 * h,
        "{} vs {mean}",
        q.makespan.mean
    );
    // Two rounded durations: at most 2 h^2 / 12 of extra variance.
    assert!(
        (q.makespan.sd - sd).abs() < 2.0 * h * h / (12.0 * sd),
        "{} vs {sd}",
        q.makespan.sd
    );
}

#[test]
fn the_grid_bound_of_a_parallel_pair_lies_within_two_cells_above_the_product() {
    let (_, h, quantiles) = estimate_parallel_pair(estimate_grid_bound);
    for (p, got, exact) in quantiles {
        assert!(
            got >= exact && got <= exact + 2.0 * h,
            "{p}: {got} vs {exact}"
        );
    }
}

#[test]
fn quadrature_of_clamped_durations_has_the_clamped_mean() {
    // c1: N(100, 10^2) clamped to [95.3, 107.9] (both clamps hold a third of
    // the mass or so), then c2: N(50, 10^2) clamped to [48.1, 200].
    let (problem, plan) = compile(
        r#"{
          "version": 1,
          "agents": [{"id": "ann", "kind": "human"}],
          "skills": [
            {"agent": "ann", "task": "a", "c": 100, "k": 0, "beta": 0, "sd": 10},
            {"agent": "ann", "task": "b", "c": 50, "k": 0, "beta": 0, "sd": 10}
          ],
          "jobs": [{"id": "c1", "task": "a", "min": 95.3, "max": 107.9},
                   {"id": "c2", "task": "b", "min": 48.1, "max": 200}]
        }"#,
        r#"{"version": 1, "agents": {"ann": ["c1", "c2"]}}"#,
    );
    let h = default_step(&plan);
    let want = clamped_mean(100.0, 10.0, 95.3, 107.9) + clamped_mean(50.0, 10.0, 48.1, 200.0);
    // The atoms keep their mean exactly; the normal mass between a clamp and
    // the edge of its cell (at most density * h) moves by at most h / 2.
    let density_at_clamps = [(95.3, 100.0), (107.9, 100.0), (48.1, 50.0)]
        .iter()
        .map(|&(x, m)| pdf((x - m) / 10.0) / 10.0)
        .sum::<f64>();
    let tolerance = density_at_clamps * h * h / 2.0;
    let q = estimate_quadrature(&problem, &plan, &GridConfig::default());
    assert!(
        (q.makespan.mean - want).abs() < tolerance,
        "{} vs {want} (tolerance {tolerance})",
        q.makespan.mean
    );
    // A finer grid shrinks the error at least as h^2.
    let fine = estimate_quadrature(&problem, &plan, &with_step(h / 4.0));
    assert!((fine.makespan.mean - want).abs() < tolerance / 16.0);
    let b = estimate_grid_bound(&problem, &plan, &GridConfig::default());
    assert!(b.makespan.mean >= want && b.makespan.mean <= want + 2.0 * h);
}

#[test]
fn a_deterministic_plan_is_exact_to_a_cell() {
    // sd 0 everywhere: durations 10.3 and 7.05, a wait of 2.2, no randomness.
    let (problem, plan) = ann_and_bob(
        "robot",
        (10.3, 0.0),
        (7.05, 0.0),
        r#",
          "precedence": [{"before": "a1", "after": "b1", "wait": 2.2}],
          "deadlines": [{"job": "b1", "by": 19.6}, {"job": "b1", "by": 19.5}]"#,
    );
    let exact = 10.3 + 2.2 + 7.05;
    let h = default_step(&plan);
    // No random duration: the step is the horizon over 2^22.
    assert!((h - exact / 4_194_304.0).abs() < 1e-12 * exact, "{h}");
    let q = estimate_quadrature(&problem, &plan, &GridConfig::default());
    let b = estimate_grid_bound(&problem, &plan, &GridConfig::default());
    assert!((q.makespan.mean - exact).abs() <= h, "{}", q.makespan.mean);
    for p in LEVELS {
        assert!((quantile_at(&q, p) - exact).abs() <= 2.0 * h);
        let bound = quantile_at(&b, p);
        assert!(bound >= exact && bound <= exact + 3.0 * h, "{bound}");
    }
    assert_eq!(b.p_miss, vec![0.0, 1.0]);
    assert_eq!(q.p_miss, vec![0.0, 1.0]);
}

// ---------------------------------------------------------------------------
// The grid bound against quadrature and Monte Carlo.
// ---------------------------------------------------------------------------

/// The skills shared by the small DAGs: two people and a robot.
const SKILLS: &str = r#"
  {"agent": "ann",  "task": "build", "c": 100, "k": 30, "beta": 0.5, "sd": 10},
  {"agent": "bob",  "task": "build", "c": 90,  "k": 40, "beta": 0.4, "sd": 12},
  {"agent": "ann",  "task": "glue",  "c": 60,  "k": 0,  "beta": 0,   "sd": 6},
  {"agent": "bob",  "task": "glue",  "c": 55,  "k": 10, "beta": 0.3, "sd": 8},
  {"agent": "robo", "task": "fetch", "c": 20,  "k": 0,  "beta": 0,   "sd": 1}"#;

fn dag_problem(jobs: &str, precedence: &str, deadlines: &str) -> String {
    people_and_robot(SKILLS, jobs, precedence, deadlines)
}

/// A few small DAGs: a diamond with a shared predecessor and a relative
/// deadline, a zigzag where each max's inputs share almost everything, and a
/// pipeline with binding clamps and waits that are not multiples of the step.
fn dags() -> Vec<(&'static str, Problem, Plan)> {
    let mut out = Vec::new();
    let diamond = dag_problem(
        r#"{"id": "f1", "task": "fetch"}, {"id": "f2", "task": "fetch"},
           {"id": "b1", "task": "build"}, {"id": "b2", "task": "build"},
           {"id": "g1", "task": "glue"}"#,
        r#"{"before": "f1", "after": "b1"}, {"before": "f1", "after": "b2", "wait": 5.3},
           {"before": "b2", "after": "g1"}, {"before": "f2", "after": "g1", "wait": 2.05}"#,
        r#"{"job": "g1", "by": 240}, {"from": "b1", "to": "g1", "within": 200},
           {"from": "f1", "to": "g1", "within": 230}"#,
    );
    let (p, s) = compile(
        &diamond,
        r#"{"version": 1, "agents": {"ann": ["b1", "g1"], "bob": ["b2"], "robo": ["f1", "f2"]}}"#,
    );
    out.push(("diamond", p, s));
    let zigzag = dag_problem(
        r#"{"id": "b1", "task": "build"}, {"id": "g1", "task": "glue"},
           {"id": "b2", "task": "build"}, {"id": "g2", "task": "glue"},
           {"id": "b3", "task": "build"}, {"id": "g3", "task": "glue"},
           {"id": "f1", "task": "fetch"}"#,
        r#"{"before": "b1", "after": "g1"}, {"before": "g1", "after": "b3", "wait": 1.3},
           {"before": "b2", "after": "g2"}, {"before": "g2", "after": "b3"},
           {"before": "b1", "after": "f1"}, {"before": "f1", "after": "g3", "wait": 30}"#,
        r#"{"job": "b3", "by": 420}, {"job": "g3", "by": 500},
           {"from": "g1", "to": "g3", "within": 380}"#,
    );
    let (p, s) = compile(
        &zigzag,
        r#"{"version": 1, "agents": {"ann": ["b1", "b2", "b3"], "bob": ["g1", "g2", "g3"],
                                     "robo": ["f1"]}}"#,
    );
    out.push(("zigzag", p, s));
    let clamped = dag_problem(
        r#"{"id": "b1", "task": "build", "min": 120, "max": 135},
           {"id": "b2", "task": "build", "min": 100, "max": 140},
           {"id": "g1", "task": "glue", "min": 58.3},
           {"id": "g2", "task": "glue", "max": 61.7},
           {"id": "f1", "task": "fetch", "min": 19.5, "max": 20.6}"#,
        r#"{"before": "b1", "after": "g2", "wait": 0.77}, {"before": "b2", "after": "g1", "wait": 3.1},
           {"before": "f1", "after": "g1", "wait": 0.33}"#,
        r#"{"job": "g2", "by": 250}, {"job": "g1", "by": 260}"#,
    );
    let (p, s) = compile(
        &clamped,
        r#"{"version": 1, "agents": {"ann": ["b1", "g1"], "bob": ["b2", "g2"], "robo": ["f1"]}}"#,
    );
    out.push(("clamped", p, s));
    out
}

/// Monte Carlo quantiles with their standard errors, and miss proportions.
struct Reference {
    quantiles: Vec<(f64, f64, f64)>,
    p_miss: Vec<f64>,
    n: usize,
}

fn reference(plan: &Plan, seed: u64) -> Reference {
    let mut s = sample(
        plan,
        MonteCarlo {
            samples: SAMPLES,
            seed,
        },
    );
    s.makespans.sort_unstable_by(f64::total_cmp);
    let n = s.makespans.len();
    let sorted = &s.makespans;
    let mean = sorted.iter().sum::<f64>() / n as f64;
    let sd = (sorted.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n as f64).sqrt();
    let quantiles = LEVELS
        .iter()
        .map(|&p| {
            let q = empirical_quantile(sorted, p);
            // Density at q from the empirical cdf over +- sd / 10.
            let delta = 0.1 * sd;
            let below = sorted.partition_point(|&x| x <= q - delta);
            let above = sorted.partition_point(|&x| x <= q + delta);
            let density = (above - below) as f64 / n as f64 / (2.0 * delta);
            let se = (p * (1.0 - p) / n as f64).sqrt() / density;
            (p, q, se)
        })
        .collect();
    Reference {
        quantiles,
        p_miss: s.misses.iter().map(|&m| m as f64 / n as f64).collect(),
        n,
    }
}

#[test]
fn the_grid_bound_is_never_below_quadrature_or_monte_carlo() {
    for (seed, (name, problem, plan)) in dags().into_iter().enumerate() {
        let config = GridConfig::default();
        let q = estimate_quadrature(&problem, &plan, &config);
        let b = estimate_grid_bound(&problem, &plan, &config);
        let mc = reference(&plan, 100 + seed as u64);
        for &(p, mc_q, se) in &mc.quantiles {
            let (bq, qq) = (quantile_at(&b, p), quantile_at(&q, p));
            assert!(bq >= qq, "{name} {p}: bound {bq} < quadrature {qq}");
            assert!(
                bq >= mc_q - Z * se,
                "{name} {p}: bound {bq} < MC {mc_q} (se {se})"
            );
            println!(
                "{name}: level {p}: bound {bq:.3}, quadrature {qq:.3}, MC {mc_q:.3} +- {se:.3}: \
                 bound {:+.3}%, quadrature {:+.3}% vs MC",
                100.0 * (bq / mc_q - 1.0),
                100.0 * (qq / mc_q - 1.0)
            );
        }
        assert!(b.makespan.quantile >= quantile_at(&b, 0.95) - 1e-12);
        for (d, (&pb, &pm)) in b.p_miss.iter().zip(&mc.p_miss).enumerate() {
            // Binomial standard error, floored at one sample at p = 0 or 1.
            let n = mc.n as f64;
            let se = ((pm * (1.0 - pm)).max(1.0 / n) / n).sqrt();
            println!(
                "{name}: deadline {d}: bound {pb:.5}, quadrature {:.5}, MC {pm:.5} +- {se:.5}",
                q.p_miss[d]
            );
            assert!(
                pb >= pm - Z * se - ULP_SLACK,
                "{name} deadline {d}: bound {pb} < MC {pm}"
            );
            assert!(pb >= q.p_miss[d] - 1e-9 || is_relative(&plan, d));
        }
        let boole = (1.0 - b.p_miss.iter().sum::<f64>()).max(0.0);
        assert_eq!(b.p_all_met, Some(boole));
    }
}

fn is_relative(plan: &Plan, d: usize) -> bool {
    matches!(
        plan.deadlines()[d],
        proficio::timing::SlotDeadline::Relative { .. }
    )
}

#[test]
fn the_grid_bound_is_close_to_monte_carlo_at_the_95_level() {
    // The diamond and the clamped pipeline have a shared predecessor only
    // through the robot; the bound's slack there is the rounding (well below
    // a cell per job) and the independence of the maxes.
    for (seed, (name, problem, plan)) in dags().into_iter().enumerate() {
        let b = estimate_grid_bound(&problem, &plan, &GridConfig::default());
        let mc = reference(&plan, 200 + seed as u64);
        let &(_, mc_q, se) = mc.quantiles.iter().find(|q| q.0 == 0.95).unwrap();
        let excess = quantile_at(&b, 0.95) / mc_q - 1.0;
        println!(
            "{name}: grid bound 0.95 quantile {:+.3}% above MC (MC se {:.3}%)",
            100.0 * excess,
            100.0 * se / mc_q
        );
        assert!(
            excess <= 0.005 + Z * se / mc_q,
            "{name}: {:.3}% above MC",
            100.0 * excess
        );
    }
}

// ---------------------------------------------------------------------------
// A generated 50-job problem.
// ---------------------------------------------------------------------------

/// A generated problem and a schedule that deals the jobs, in a topological
/// order of the precedences, round-robin to the agents skilled for them.
fn generated(jobs: usize, seed: u64) -> (Problem, Plan) {
    let problem = generated_problem(jobs, seed);
    let n = problem.jobs().len();
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let before = order.len();
        for j in 0..n {
            let job = JobId::from_index(j);
            if !placed[j]
                && problem
                    .predecessors(job)
                    .iter()
                    .all(|(p, _)| placed[p.index()])
            {
                placed[j] = true;
                order.push(job);
            }
        }
        assert!(order.len() > before, "the precedences are acyclic");
    }
    let mut lists = vec![Vec::new(); problem.agents().len()];
    for (i, &job) in order.iter().enumerate() {
        let skilled = problem.skilled_agents(problem.job(job).task);
        lists[skilled[i % skilled.len()].index()].push(job);
    }
    let schedule = Schedule::new(&problem, lists).expect("a topological deal is valid");
    let plan = Plan::new(&problem, &schedule);
    (problem, plan)
}

#[test]
fn halving_the_step_moves_quadrature_quantiles_by_less_than_a_thousandth() {
    let (problem, plan) = generated(50, 7);
    let h = default_step(&plan);
    let coarse = estimate_quadrature(&problem, &plan, &GridConfig::default());
    let fine = estimate_quadrature(&problem, &plan, &with_step(h / 2.0));
    for p in LEVELS {
        let (a, b) = (quantile_at(&coarse, p), quantile_at(&fine, p));
        println!(
            "level {p}: step {h:.4}: {a:.4}, step {:.4}: {b:.4}",
            h / 2.0
        );
        assert!((a - b).abs() < 1e-3 * b, "{p}: {a} vs {b}");
    }
    assert!(
        (coarse.makespan.quantile - fine.makespan.quantile).abs() < 1e-3 * fine.makespan.quantile
    );
    assert!((coarse.makespan.mean - fine.makespan.mean).abs() < 1e-3 * fine.makespan.mean);
    for (a, b) in coarse.p_miss.iter().zip(&fine.p_miss) {
        assert!((a - b).abs() < 1e-3, "p_miss {a} vs {b}");
    }
}

#[test]
fn the_grid_bound_of_a_generated_problem_covers_monte_carlo() {
    let (problem, plan) = generated(50, 7);
    let b = estimate_grid_bound(&problem, &plan, &GridConfig::default());
    let q = estimate_quadrature(&problem, &plan, &GridConfig::default());
    let mc = reference(&plan, 11);
    for &(p, mc_q, se) in &mc.quantiles {
        let bq = quantile_at(&b, p);
        println!(
            "generated: level {p}: bound {bq:.2} ({:+.3}%), quadrature {:.2} ({:+.3}%), MC {mc_q:.2} +- {se:.2}",
            100.0 * (bq / mc_q - 1.0),
            quantile_at(&q, p),
            100.0 * (quantile_at(&q, p) / mc_q - 1.0),
        );
        assert!(bq >= mc_q - Z * se, "{p}: {bq} < {mc_q}");
        assert!(bq >= quantile_at(&q, p));
    }
    for (d, (&pb, &pm)) in b.p_miss.iter().zip(&mc.p_miss).enumerate() {
        // Binomial standard error, floored at one sample at p = 0 or 1.
        let n = mc.n as f64;
        let se = ((pm * (1.0 - pm)).max(1.0 / n) / n).sqrt();
        assert!(
            pb >= pm - Z * se - ULP_SLACK,
            "deadline {d}: bound {pb} < MC {pm}"
        );
    }
}
