//! The rounds that remain, as one problem: what a schedule's practice is worth later.
//!
//! A round's schedule decides who practises what, and practice pays in every
//! later round. [`unroll`] chains `copies` copies of a round template into one
//! problem: copy `k + 1`'s jobs start only after every job of copy `k` has
//! finished (an edge from each job of copy `k` without successors in its copy
//! to each job of copy `k + 1` without predecessors in its copy, which orders
//! every pair of jobs of consecutive copies by transitivity). Its makespan is
//! the sum of the rounds' makespans, and an agent's repetitions count on
//! through the copies, so a search on it weighs a trial now against the
//! practice it gives later. Deadlines are kept for the first copy only (the
//! round being planned); copy 1's jobs keep the template's ids and indices,
//! later copies' ids get `@k`.

use crate::format::{JobEntry, PrecedenceEntry, ProblemFile};

/// `copies` (at least 1) copies of a round template in sequence (module documentation).
pub fn unroll(template: &ProblemFile, copies: u32) -> ProblemFile {
    let copies = copies.max(1);
    let name = |id: &str, k: u32| {
        if k == 1 {
            id.to_string()
        } else {
            format!("{id}@{k}")
        }
    };
    // The jobs that no precedence has on the given side.
    let unconstrained = |side: fn(&PrecedenceEntry) -> &str| -> Vec<&str> {
        template
            .jobs
            .iter()
            .map(|j| j.id.as_str())
            .filter(|id| !template.precedence.iter().any(|p| side(p) == *id))
            .collect()
    };
    let sinks = unconstrained(|p| &p.before);
    let sources = unconstrained(|p| &p.after);
    let mut file = template.clone();
    file.jobs = Vec::with_capacity(template.jobs.len() * copies as usize);
    file.precedence = Vec::new();
    for k in 1..=copies {
        file.jobs.extend(template.jobs.iter().map(|j| JobEntry {
            id: name(&j.id, k),
            ..j.clone()
        }));
        file.precedence
            .extend(template.precedence.iter().map(|p| PrecedenceEntry {
                before: name(&p.before, k),
                after: name(&p.after, k),
                wait: p.wait,
            }));
        if k > 1 {
            for before in &sinks {
                for after in &sources {
                    file.precedence.push(PrecedenceEntry {
                        before: name(before, k - 1),
                        after: name(after, k),
                        wait: 0.0,
                    });
                }
            }
        }
    }
    file
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Problem;
    use crate::schedule::Schedule;
    use crate::timing::Plan;

    const ROUND: &str = r#"{"version": 1,
        "agents": [{"id": "ann", "kind": "human"}, {"id": "bot", "kind": "robot"}],
        "skills": [{"agent": "ann", "task": "build", "c": 50, "k": 40, "beta": 0.5, "sd": 0},
                   {"agent": "bot", "task": "fetch", "c": 10, "k": 0, "beta": 0, "sd": 0}],
        "jobs": [{"id": "f", "task": "fetch"}, {"id": "b", "task": "build"}],
        "precedence": [{"before": "f", "after": "b"}],
        "deadlines": [{"job": "b", "by": 200}]}"#;

    #[test]
    fn copies_run_in_sequence_and_practice_carries_on() {
        let template: ProblemFile = crate::parse::from_text(ROUND).unwrap();
        let file = unroll(&template, 3);
        let problem = Problem::from_file(file).unwrap();
        assert_eq!(problem.jobs().len(), 6);
        assert_eq!(problem.job(crate::JobId(1)).name, "b");
        assert_eq!(problem.deadlines().len(), 1);
        // ann builds b, b@2, b@3; bot fetches f, f@2, f@3.
        let ann: Vec<_> = [1, 3, 5].map(crate::JobId).to_vec();
        let bot: Vec<_> = [0, 2, 4].map(crate::JobId).to_vec();
        let schedule = Schedule::new(&problem, vec![ann, bot]).unwrap();
        let timing = Plan::new(&problem, &schedule).expected_timing();
        // Each round: fetch 10 s, then the build at repetitions 0, 1, 2.
        let builds: f64 = (0..3)
            .map(|p| 50.0 + 40.0 * (-0.5 * f64::from(p)).exp())
            .sum();
        assert!((timing.makespan - (30.0 + builds)).abs() < 1e-9);
        // Copy 2's fetch waits for copy 1's build: the rounds do not overlap.
        assert!((timing.start[2] - (10.0 + 90.0)).abs() < 1e-9);
        // An order that puts a later copy first contradicts the chain.
        let swapped = Schedule::new(
            &problem,
            vec![
                [3, 1, 5].map(crate::JobId).to_vec(),
                [0, 2, 4].map(crate::JobId).to_vec(),
            ],
        );
        assert!(swapped.is_err());
    }

    #[test]
    fn one_copy_is_the_template() {
        let template: ProblemFile = crate::parse::from_text(ROUND).unwrap();
        assert_eq!(unroll(&template, 1), template);
    }
}
