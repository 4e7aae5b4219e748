//! Writes a long chain on two agents, for the evaluation benchmark at the edges
//! (`BENCHMARKS.md`): `N` jobs of one task, each after the previous one,
//! alternating between a person and a robot, with a deadline on the last job.
//!
//! ```sh
//! cargo run --release -p proficio --example long_chain -- 200000 DIR
//! ```
//!
//! writes `DIR/chain.json` (the problem) and `DIR/chain.schedule.json`.

use std::fmt::Write as _;

fn main() {
    let mut args = std::env::args().skip(1);
    let usage = "usage: long_chain JOBS DIR";
    let jobs: usize = args
        .next()
        .and_then(|n| n.parse().ok())
        .filter(|&n| n >= 2)
        .expect(usage);
    let dir = std::path::PathBuf::from(args.next().expect(usage));
    let (problem, schedule) = chain(jobs);
    std::fs::create_dir_all(&dir).expect("the folder can be made");
    std::fs::write(dir.join("chain.json"), problem).expect("the problem is written");
    std::fs::write(dir.join("chain.schedule.json"), schedule).expect("the schedule is written");
}

/// The problem and schedule texts of a chain of `jobs` jobs.
fn chain(jobs: usize) -> (String, String) {
    let mut job_list = String::new();
    let mut precedence = String::new();
    let (mut person, mut robot) = (String::new(), String::new());
    for j in 0..jobs {
        let sep = if j == 0 { "" } else { "," };
        let task = if j.is_multiple_of(2) {
            "assemble"
        } else {
            "fetch"
        };
        write!(job_list, r#"{sep}{{"id":"j{j}","task":"{task}"}}"#).unwrap();
        if j > 0 {
            let sep = if j == 1 { "" } else { "," };
            write!(
                precedence,
                r#"{sep}{{"before":"j{}","after":"j{j}"}}"#,
                j - 1
            )
            .unwrap();
        }
        let list = if j.is_multiple_of(2) {
            &mut person
        } else {
            &mut robot
        };
        let sep = if list.is_empty() { "" } else { "," };
        write!(list, r#"{sep}"j{j}""#).unwrap();
    }
    // The person takes 25 to 35 s a job, the robot 12 s: about 18.5 s a job.
    let by = 21.0 * jobs as f64;
    let problem = format!(
        r#"{{"version":1,"risk":0.05,
"agents":[{{"id":"ann","kind":"human"}},{{"id":"bot","kind":"robot"}}],
"skills":[{{"agent":"ann","task":"assemble","c":25,"k":10,"beta":0.01,"sd":4}},
{{"agent":"bot","task":"fetch","c":12,"k":0,"beta":0,"sd":1}}],
"jobs":[{job_list}],
"precedence":[{precedence}],
"deadlines":[{{"job":"j{}","by":{by}}}]}}"#,
        jobs - 1
    );
    let schedule = format!(r#"{{"version":1,"agents":{{"ann":[{person}],"bot":[{robot}]}}}}"#);
    (problem, schedule)
}
