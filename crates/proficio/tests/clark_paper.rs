//! The `clark` estimate and the paper's `bound-paper` against closed forms and
//! Monte Carlo.
//!
//! Closed forms are checked to rounding. Against Monte Carlo every seed is
//! fixed and every statistical allowance is `Z` standard errors of the Monte
//! Carlo estimator (of the mean: `sd / sqrt(n)`; of a quantile: the
//! distribution-free order-statistic interval), added to the approximation
//! tolerance that the claim under test states (Clark's mean "within a few
//! percent"). Quantile errors and the paper bound's conservatism are printed
//! (`cargo test --test clark_paper -- --nocapture`).

use crate::common;

use common::{compile, generated_problem, quantile_at};
use proficio::evaluation::Estimate;
use proficio::evaluators::{bound_paper, clark};
use proficio::montecarlo::{estimate_montecarlo, sample};
use proficio::normal::{cdf, clamped_moments, pdf, sf};
use proficio::{AgentId, JobId, MonteCarlo, Plan, Problem, Schedule};

/// Allowance in standard errors.
const Z: f64 = 3.0;

/// The claim under test: Clark's makespan mean is within this fraction of the truth.
const CLARK_MEAN_TOLERANCE: f64 = 0.03;

/// Rounding tolerance of closed forms, relative.
const EXACT: f64 = 1e-9;

const SAMPLES: usize = 100_000;

fn assert_close(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= EXACT * want.abs().max(1.0),
        "{what}: got {got}, want {want}"
    );
}

/// Jobs dealt in a topological order of the precedences, round-robin over the
/// agents skilled for each.
fn dealt_schedule(problem: &Problem) -> Schedule {
    let n = problem.jobs().len();
    let mut successors = vec![Vec::new(); n];
    let mut in_degree = vec![0usize; n];
    for p in problem.precedences() {
        successors[p.before.index()].push(p.after.index());
        in_degree[p.after.index()] += 1;
    }
    let mut ready: std::collections::VecDeque<usize> =
        (0..n).filter(|&j| in_degree[j] == 0).collect();
    let n_agents = problem.agents().len();
    let mut lists = vec![Vec::new(); n_agents];
    let mut next = 0;
    while let Some(j) = ready.pop_front() {
        let job = JobId::from_index(j);
        let task = problem.job(job).task;
        let agent = (0..n_agents)
            .map(|i| (next + i) % n_agents)
            .find(|&a| problem.skill(AgentId::from_index(a), task).is_some())
            .expect("every task has a skilled agent");
        lists[agent].push(job);
        next = agent + 1;
        for &s in &successors[j] {
            in_degree[s] -= 1;
            if in_degree[s] == 0 {
                ready.push_back(s);
            }
        }
    }
    Schedule::new(problem, lists).expect("a dealt schedule is valid")
}

fn generated(jobs: usize, seed: u64) -> (Problem, Plan) {
    let problem = generated_problem(jobs, seed);
    let schedule = dealt_schedule(&problem);
    let plan = Plan::new(&problem, &schedule);
    (problem, plan)
}

// ---------------------------------------------------------------------------
// Small DAGs.
// ---------------------------------------------------------------------------

/// x does A then B; y does C, which waits 5 s after A. finish(B) and finish(C)
/// share finish(A). B is clamped to [30, 45].
const FORK: &str = r#"{
  "version": 1,
  "risk": 0.05,
  "agents": [{"id": "x", "kind": "human"}, {"id": "y", "kind": "human"}],
  "skills": [
    {"agent": "x", "task": "a", "c": 50, "k": 20, "beta": 0.5, "sd": 10},
    {"agent": "x", "task": "b", "c": 40, "k": 0, "beta": 0, "sd": 8},
    {"agent": "y", "task": "c", "c": 45, "k": 0, "beta": 0, "sd": 12}
  ],
  "jobs": [
    {"id": "A", "task": "a"},
    {"id": "B", "task": "b", "min": 30, "max": 45},
    {"id": "C", "task": "c"}
  ],
  "precedence": [{"before": "A", "after": "C", "wait": 5}],
  "deadlines": [
    {"job": "C", "by": 130},
    {"from": "B", "to": "C", "within": 60},
    {"from": "A", "to": "B", "within": 110},
    {"from": "C", "to": "B", "within": 38}
  ]
}"#;
const FORK_SCHEDULE: &str = r#"{"version": 1, "agents": {"x": ["A", "B"], "y": ["C"]}}"#;

/// A on x fans out to B (y) and C (z); D on x needs A (its agent's previous
/// job), B and C: a max of three correlated inputs.
const DIAMOND: &str = r#"{
  "version": 1,
  "agents": [{"id": "x", "kind": "human"}, {"id": "y", "kind": "human"},
             {"id": "z", "kind": "robot"}],
  "skills": [
    {"agent": "x", "task": "a", "c": 30, "k": 10, "beta": 0.4, "sd": 6},
    {"agent": "y", "task": "b", "c": 60, "k": 30, "beta": 0.5, "sd": 15},
    {"agent": "z", "task": "b", "c": 80, "k": 0, "beta": 0, "sd": 2},
    {"agent": "x", "task": "d", "c": 20, "k": 0, "beta": 0, "sd": 4}
  ],
  "jobs": [
    {"id": "A", "task": "a"}, {"id": "B", "task": "b"}, {"id": "C", "task": "b"},
    {"id": "D", "task": "d"}
  ],
  "precedence": [
    {"before": "A", "after": "B"}, {"before": "A", "after": "C", "wait": 3},
    {"before": "B", "after": "D"}, {"before": "C", "after": "D"}
  ]
}"#;
const DIAMOND_SCHEDULE: &str =
    r#"{"version": 1, "agents": {"x": ["A", "D"], "y": ["B"], "z": ["C"]}}"#;

/// Two humans with three jobs each, handing work across at every step.
const LADDER: &str = r#"{
  "version": 1,
  "agents": [{"id": "x", "kind": "human"}, {"id": "y", "kind": "human"}],
  "skills": [
    {"agent": "x", "task": "t", "c": 40, "k": 30, "beta": 0.6, "sd": 9},
    {"agent": "y", "task": "t", "c": 45, "k": 20, "beta": 0.3, "sd": 7}
  ],
  "jobs": [
    {"id": "x1", "task": "t"}, {"id": "x2", "task": "t"}, {"id": "x3", "task": "t"},
    {"id": "y1", "task": "t"}, {"id": "y2", "task": "t"}, {"id": "y3", "task": "t"}
  ],
  "precedence": [
    {"before": "x1", "after": "y2"}, {"before": "y1", "after": "x2", "wait": 4},
    {"before": "x2", "after": "y3"}, {"before": "y2", "after": "x3"}
  ]
}"#;
const LADDER_SCHEDULE: &str =
    r#"{"version": 1, "agents": {"x": ["x1", "x2", "x3"], "y": ["y1", "y2", "y3"]}}"#;

/// Six equal parallel jobs feeding one: a max of six independent near-equal
/// inputs, where one Gaussian fits worst.
fn fan_in() -> (Problem, Plan) {
    let agents: Vec<String> = (0..6)
        .map(|i| format!(r#"{{"id": "h{i}", "kind": "human"}}"#))
        .collect();
    let skills: Vec<String> = (0..6)
        .map(|i| {
            format!(r#"{{"agent": "h{i}", "task": "p", "c": 50, "k": 0, "beta": 0, "sd": 10}}"#)
        })
        .chain(std::iter::once(
            r#"{"agent": "h0", "task": "q", "c": 30, "k": 0, "beta": 0, "sd": 3}"#.to_string(),
        ))
        .collect();
    let jobs: Vec<String> = (0..6)
        .map(|i| format!(r#"{{"id": "p{i}", "task": "p"}}"#))
        .chain(std::iter::once(r#"{"id": "q", "task": "q"}"#.to_string()))
        .collect();
    let precedence: Vec<String> = (1..6)
        .map(|i| format!(r#"{{"before": "p{i}", "after": "q"}}"#))
        .collect();
    let problem = format!(
        r#"{{"version": 1, "agents": [{}], "skills": [{}], "jobs": [{}], "precedence": [{}]}}"#,
        agents.join(","),
        skills.join(","),
        jobs.join(","),
        precedence.join(",")
    );
    let lists: Vec<String> = (0..6)
        .map(|i| {
            if i == 0 {
                r#""h0": ["p0", "q"]"#.to_string()
            } else {
                format!(r#""h{i}": ["p{i}"]"#)
            }
        })
        .collect();
    let schedule = format!(r#"{{"version": 1, "agents": {{{}}}}}"#, lists.join(","));
    compile(&problem, &schedule)
}

/// Every small DAG of the Monte Carlo comparisons, by name.
fn small_dags() -> Vec<(String, Problem, Plan)> {
    let mut cases = Vec::new();
    for (name, p, s) in [
        ("fork", FORK, FORK_SCHEDULE),
        ("diamond", DIAMOND, DIAMOND_SCHEDULE),
        ("ladder", LADDER, LADDER_SCHEDULE),
    ] {
        let (problem, plan) = compile(p, s);
        cases.push((name.to_string(), problem, plan));
    }
    let (problem, plan) = fan_in();
    cases.push(("fan-in 6".to_string(), problem, plan));
    for (jobs, seed) in [(8, 1), (12, 2), (16, 3), (20, 4)] {
        let (problem, plan) = generated(jobs, seed);
        cases.push((format!("generated {jobs} jobs, seed {seed}"), problem, plan));
    }
    cases
}

/// Sorted Monte Carlo makespans.
fn sorted_makespans(plan: &Plan, seed: u64) -> Vec<f64> {
    let mut makespans = sample(
        plan,
        MonteCarlo {
            samples: SAMPLES,
            seed,
        },
    )
    .makespans;
    makespans.sort_unstable_by(f64::total_cmp);
    makespans
}

/// A distribution-free `Z`-standard-error interval of the `p` quantile from
/// sorted samples: the order statistics at ranks `n p -+ Z sqrt(n p (1 - p))`
/// (the number of samples below the true quantile is Binomial(n, p)).
fn quantile_interval(sorted: &[f64], p: f64) -> (f64, f64, f64) {
    let n = sorted.len() as f64;
    let half = Z * (n * p * (1.0 - p)).sqrt();
    let rank = |r: f64| sorted[(r.round() as usize).clamp(1, sorted.len()) - 1];
    (rank(n * p - half), rank((n * p).ceil()), rank(n * p + half))
}

// ---------------------------------------------------------------------------
// Closed forms.
// ---------------------------------------------------------------------------

#[test]
fn clark_matches_clarks_closed_form_for_a_shared_predecessor() {
    let (problem, plan) = compile(FORK, FORK_SCHEDULE);
    let (m_a, v_a) = clamped_moments(70.0, 10.0, 0.0, f64::INFINITY); // 50 + 20 e^0
    let (m_b, v_b) = clamped_moments(40.0, 8.0, 30.0, 45.0);
    let (m_c, v_c) = clamped_moments(45.0, 12.0, 0.0, f64::INFINITY);
    // finish(B) = F_A + D_B, finish(C) = F_A + 5 + D_C: cov = var(A).
    let (m1, v1) = (m_a + m_b, v_a + v_b);
    let (m2, v2) = (m_a + 5.0 + m_c, v_a + v_c);
    let (s1, s2) = (v1.sqrt(), v2.sqrt());
    let rho = v_a / (s1 * s2);
    let theta = (v1 + v2 - 2.0 * rho * s1 * s2).sqrt();
    let alpha = (m1 - m2) / theta;
    let e = m1 * cdf(alpha) + m2 * cdf(-alpha) + theta * pdf(alpha);
    let e2 =
        (m1 * m1 + v1) * cdf(alpha) + (m2 * m2 + v2) * cdf(-alpha) + (m1 + m2) * theta * pdf(alpha);

    let estimate = clark::estimate(&problem, &plan);
    assert_close("makespan mean", estimate.makespan.mean, e);
    assert_close(
        "makespan variance",
        estimate.makespan.sd * estimate.makespan.sd,
        e2 - e * e,
    );
    // The correlation matters: as if independent, the variance would differ.
    let theta_indep = (v1 + v2).sqrt();
    let a_i = (m1 - m2) / theta_indep;
    let e_i = m1 * cdf(a_i) + m2 * cdf(-a_i) + theta_indep * pdf(a_i);
    let e2_i =
        (m1 * m1 + v1) * cdf(a_i) + (m2 * m2 + v2) * cdf(-a_i) + (m1 + m2) * theta_indep * pdf(a_i);
    assert!(((e2_i - e_i * e_i) - (e2 - e * e)).abs() > 1.0);

    // Deadline 0: finish(C) by 130, one Gaussian.
    assert_close("p_miss 0", estimate.p_miss[0], sf((130.0 - m2) / v2.sqrt()));
    // Deadline 1: finish(C) - start(B) = F_A + 5 + D_C - F_A = 5 + D_C: the
    // shared F_A cancels through the covariance.
    assert_close(
        "p_miss 1",
        estimate.p_miss[1],
        sf((60.0 - 5.0 - m_c) / v_c.sqrt()),
    );
    // Deadline 2: finish(B) - start(A) = D_A + D_B (A starts at 0).
    assert_close(
        "p_miss 2",
        estimate.p_miss[2],
        sf((110.0 - m_a - m_b) / (v_a + v_b).sqrt()),
    );
    // Deadline 3: finish(B) - start(C) = F_A + D_B - (F_A + 5) = D_B - 5. C
    // comes before B in slot order, so deadline 1 closes its window (C) before
    // opening it (B) and deadline 3 the other way round: both orders are covered.
    let slot = |name: &str| plan.slot(problem.job_by_name(name).unwrap());
    assert!(slot("C") < slot("B"));
    assert_close(
        "p_miss 3",
        estimate.p_miss[3],
        sf((38.0 + 5.0 - m_b) / v_b.sqrt()),
    );
    assert_eq!(estimate.p_all_met, None);
    let z95 = 1.644_853_626_951_472_2;
    assert_close(
        "0.95 quantile",
        quantile_at(&estimate, 0.95),
        e + (e2 - e * e).sqrt() * z95,
    );
    assert_close(
        "1 - risk quantile",
        estimate.makespan.quantile,
        e + (e2 - e * e).sqrt() * z95,
    );
}

/// ann does four jobs, then bob one after a 7 s wait: every start has one
/// input, so there is no max and both methods are exact sums.
const CHAIN: &str = r#"{
  "version": 1,
  "agents": [{"id": "ann", "kind": "human"}, {"id": "bob", "kind": "human"}],
  "skills": [
    {"agent": "ann", "task": "weld", "c": 60, "k": 60, "beta": 0.5, "sd": 8},
    {"agent": "ann", "task": "glue", "c": 100, "k": 0, "beta": 0, "sd": 5},
    {"agent": "bob", "task": "glue", "c": 90, "k": 10, "beta": 1, "sd": 6, "practice": 2}
  ],
  "jobs": [
    {"id": "w1", "task": "weld"}, {"id": "g1", "task": "glue", "min": 95, "max": 110},
    {"id": "w2", "task": "weld"}, {"id": "g2", "task": "glue"}, {"id": "g3", "task": "glue"}
  ],
  "precedence": [{"before": "g2", "after": "g3", "wait": 7}],
  "deadlines": [{"job": "g3", "by": 500}, {"from": "g1", "to": "g3", "within": 350}]
}"#;

/// Checks that `method`'s estimate of [`CHAIN`] is the Normal(`mean`, `var`)
/// makespan: its moments, and the miss probability of the absolute deadline
/// (by 500) under that normal.
fn assert_normal_makespan(method: &str, estimate: &Estimate, mean: f64, var: f64) {
    let makespan = &estimate.makespan;
    assert_close(&format!("{method} mean"), makespan.mean, mean);
    assert_close(&format!("{method} variance"), makespan.sd.powi(2), var);
    let p_miss = sf((500.0 - mean) / var.sqrt());
    assert_close(&format!("{method} p_miss 0"), estimate.p_miss[0], p_miss);
}

#[test]
fn a_chain_is_exact_for_clark_and_for_the_paper() {
    let (problem, plan) = compile(
        CHAIN,
        r#"{"version": 1, "agents": {"ann": ["w1", "g1", "w2", "g2"], "bob": ["g3"]}}"#,
    );
    let weld = |p: f64| 60.0 + 60.0 * (-0.5 * p).exp();
    let bob = 90.0 + 10.0 * (-2.0f64).exp();
    // (curve mean, sd, min, max) of w1 g1 w2 g2 g3.
    let jobs = [
        (weld(0.0), 8.0, 0.0, f64::INFINITY),
        (100.0, 5.0, 95.0, 110.0),
        (weld(1.0), 8.0, 0.0, f64::INFINITY),
        (100.0, 5.0, 0.0, f64::INFINITY),
        (bob, 6.0, 0.0, f64::INFINITY),
    ];
    let wait = 7.0;

    let clamped: Vec<(f64, f64)> = jobs
        .iter()
        .map(|&(m, s, lo, hi)| clamped_moments(m, s, lo, hi))
        .collect();
    let mean: f64 = clamped.iter().map(|c| c.0).sum::<f64>() + wait;
    let var: f64 = clamped.iter().map(|c| c.1).sum();
    let clark = clark::estimate(&problem, &plan);
    assert_normal_makespan("clark", &clark, mean, var);
    // finish(g3) - start(g1) = everything but w1.
    let (m_w, v_w) = clamped[0];
    assert_close(
        "clark p_miss 1",
        clark.p_miss[1],
        sf((350.0 - (mean - m_w)) / (var - v_w).sqrt()),
    );

    let mean: f64 = jobs.iter().map(|j| j.0).sum::<f64>() + wait;
    let var: f64 = jobs.iter().map(|j| j.1 * j.1).sum();
    let paper = bound_paper::estimate(&problem, &plan);
    assert_normal_makespan("paper", &paper, mean, var);
    // The paper's relative deadline: finish(g3)'s Gaussian against start(g1)'s mean.
    assert_close(
        "paper p_miss 1",
        paper.p_miss[1],
        sf((350.0 + jobs[0].0 - mean) / var.sqrt()),
    );
    assert_eq!(paper.p_all_met, None);
}

#[test]
fn clark_keeps_only_the_live_frontier() {
    // One agent, 300 jobs: at most one finish is alive at any slot.
    let jobs: Vec<String> = (0..300)
        .map(|i| format!(r#"{{"id": "j{i}", "task": "t"}}"#))
        .collect();
    let problem = format!(
        r#"{{"version": 1, "agents": [{{"id": "a", "kind": "human"}}],
            "skills": [{{"agent": "a", "task": "t", "c": 10, "k": 5, "beta": 0.1, "sd": 1}}],
            "jobs": [{}]}}"#,
        jobs.join(",")
    );
    let names: Vec<String> = (0..300).map(|i| format!(r#""j{i}""#)).collect();
    let schedule = format!(
        r#"{{"version": 1, "agents": {{"a": [{}]}}}}"#,
        names.join(",")
    );
    let (_, plan) = compile(&problem, &schedule);
    let summary = clark::run_truncated(&plan, usize::MAX);
    assert_eq!(summary.peak_live_forms, 1);
    assert_eq!(summary.sources, 300);
    assert_eq!(summary.longest_form, 300);
    // Truncated, no form outgrows the limit, and on a chain (sums only, no
    // max to see correlations) the makespan's moments are unchanged.
    let truncated = clark::run_truncated(&plan, 16);
    assert!(truncated.longest_form <= 16, "{}", truncated.longest_form);
    assert_eq!(truncated.makespan.mean, summary.makespan.mean);
    let (a, b) = (truncated.makespan.sd(), summary.makespan.sd());
    assert!((a - b).abs() < 1e-9 * b, "{a} vs {b}");
    // A generated plan: the frontier stays below the plan.
    let (_, plan) = generated(60, 7);
    let summary = clark::run(&plan);
    assert!(
        summary.peak_live_forms < plan.len() / 2,
        "{} live of {}",
        summary.peak_live_forms,
        plan.len()
    );
}

// ---------------------------------------------------------------------------
// Against Monte Carlo.
// ---------------------------------------------------------------------------

#[test]
fn clark_is_close_to_monte_carlo_on_small_dags() {
    println!(
        "{:<30} {:>9} {:>9} {:>7} {:>8} {:>8} {:>9} {:>9} {:>16}",
        "case",
        "MC mean",
        "clark",
        "err %",
        "MC sd",
        "clark sd",
        "MC q95",
        "clark q95",
        "q95 err (in CI)"
    );
    for (seed, (name, problem, plan)) in small_dags().into_iter().enumerate() {
        let truth = estimate_montecarlo(
            &problem,
            &plan,
            MonteCarlo {
                samples: SAMPLES,
                seed: seed as u64,
            },
        );
        let clark = clark::estimate(&problem, &plan);
        let sorted = sorted_makespans(&plan, seed as u64);
        let (lo, q95, hi) = quantile_interval(&sorted, 0.95);
        let c95 = quantile_at(&clark, 0.95);
        let in_ci = if c95 < lo {
            "below"
        } else if c95 > hi {
            "above"
        } else {
            "in CI"
        };
        println!(
            "{:<30} {:>9.2} {:>9.2} {:>+7.2} {:>8.2} {:>8.2} {:>9.2} {:>9.2} {:>+9.2}% {:>6}",
            name,
            truth.makespan.mean,
            clark.makespan.mean,
            100.0 * (clark.makespan.mean / truth.makespan.mean - 1.0),
            truth.makespan.sd,
            clark.makespan.sd,
            q95,
            c95,
            100.0 * (c95 / q95 - 1.0),
            in_ci
        );
        let se = truth.makespan.sd / (SAMPLES as f64).sqrt();
        let allowed = CLARK_MEAN_TOLERANCE * truth.makespan.mean + Z * se;
        assert!(
            (clark.makespan.mean - truth.makespan.mean).abs() <= allowed,
            "{name}: clark mean {} vs Monte Carlo {} (se {se})",
            clark.makespan.mean,
            truth.makespan.mean
        );
        for (d, (&c, &t)) in clark.p_miss.iter().zip(&truth.p_miss).enumerate() {
            println!("    deadline {d}: p_miss clark {c:.4}, MC {t:.4}");
        }
    }
}

#[test]
fn the_paper_bound_is_above_monte_carlos_095_quantile_on_small_dags() {
    println!(
        "{:<30} {:>9} {:>9} {:>9} {:>10} {:>12}",
        "case", "MC q95", "MC hi", "paper q95", "over %", "over (MC sd)"
    );
    let mut below = Vec::new();
    for (seed, (name, problem, plan)) in small_dags().into_iter().enumerate() {
        let paper = bound_paper::estimate(&problem, &plan);
        let sorted = sorted_makespans(&plan, 100 + seed as u64);
        let (lo, q95, hi) = quantile_interval(&sorted, 0.95);
        let n = sorted.len() as f64;
        let mean = sorted.iter().sum::<f64>() / n;
        let sd = (sorted.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt();
        let p95 = quantile_at(&paper, 0.95);
        println!(
            "{:<30} {:>9.2} {:>9.2} {:>9.2} {:>+10.2} {:>+12.2}",
            name,
            q95,
            hi,
            p95,
            100.0 * (p95 / q95 - 1.0),
            (p95 - q95) / sd
        );
        if p95 < lo {
            below.push(format!(
                "{name}: paper {p95} < Monte Carlo {q95} (CI low {lo})"
            ));
        }
        // Deadlines are reported, not asserted: the paper's relative deadline
        // ignores start(from)'s spread, which understates a miss probability
        // above 1/2 (and the paper claims nothing about them beyond its check).
        let truth = estimate_montecarlo(
            &problem,
            &plan,
            MonteCarlo {
                samples: SAMPLES,
                seed: 200 + seed as u64,
            },
        );
        for (d, (&p, &t)) in paper.p_miss.iter().zip(&truth.p_miss).enumerate() {
            // (A proportion of 0 or 1 still has an error of about 1 / n.)
            let se = ((t * (1.0 - t)).max(1.0 / SAMPLES as f64) / SAMPLES as f64).sqrt();
            let flag = if p < t - Z * se {
                "  BELOW the truth"
            } else {
                ""
            };
            println!("    deadline {d}: p_miss paper {p:.4}, MC {t:.4}{flag}");
        }
    }
    assert!(
        below.is_empty(),
        "the paper bound is below the truth: {below:?}"
    );
}

#[test]
fn truncated_sensitivities_barely_move_the_quantile() {
    // The default limit against no limit on generated plans; measured
    // differences are below 2e-5 of the quantile at this size (BENCHMARKS.md),
    // so 1e-3 fails only if truncation loses variance or correlation wholesale.
    for seed in 0..5 {
        let (problem, plan) = generated(100, seed);
        let exact = clark::run_truncated(&plan, usize::MAX);
        let truncated = clark::run(&plan);
        assert!(truncated.longest_form <= clark::DEFAULT_SENSITIVITIES);
        let z = proficio::normal::inverse_cdf(1.0 - problem.risk());
        let q0 = exact.makespan.mean + z * exact.makespan.sd();
        let q = truncated.makespan.mean + z * truncated.makespan.sd();
        assert!((q - q0).abs() < 1e-3 * q0, "seed {seed}: {q} vs {q0}");
    }
}
