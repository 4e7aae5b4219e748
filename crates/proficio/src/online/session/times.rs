//! A round's recorded times matched to its jobs: [`match_times`] checks them
//! against the round's schedule (every job exactly once, on the agent the
//! schedule gave it) and gives each job its [`RecordedTime`].

use super::invalid;
use crate::error::InputError;
use crate::format::ObservationsFile;
use crate::ids::JobId;
use crate::model::Problem;
use crate::observations::validate_observations;
use crate::schedule::Schedule;

/// Each job's recorded time, indexed by job.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordedTime {
    /// The duration, seconds.
    pub duration: f64,
    /// When the job finished, if the time says.
    pub finish: Option<f64>,
}

/// Each job's recorded time (indexed by job), checked against the round's
/// schedule: known agents and tasks, finite positive durations, finish times
/// (where given) finite and no earlier than the duration, every job exactly
/// once, on the agent the schedule gave it.
pub fn match_times(
    problem: &Problem,
    schedule: &Schedule,
    times: &ObservationsFile,
) -> Result<Vec<RecordedTime>, InputError> {
    let observed = validate_observations(problem, times)?;
    for (i, entry) in times.observations.iter().enumerate() {
        if let Some(finish) = entry.finish
            && !(finish.is_finite() && finish >= entry.duration)
        {
            return Err(InputError::OutOfRange {
                place: format!("observations[{i}].finish"),
                value: finish,
                expected: format!(
                    "a finish time, seconds from the round's start, no earlier than the duration ({})",
                    entry.duration
                ),
            });
        }
    }
    let n = problem.jobs().len();
    let mut durations: Vec<Option<f64>> = vec![None; n];
    let mut source: Vec<usize> = vec![usize::MAX; n];
    let mut implicit = Vec::new();
    for (i, (entry, o)) in times.observations.iter().zip(&observed).enumerate() {
        let Some(name) = &entry.job else {
            implicit.push(i);
            continue;
        };
        let job = problem
            .job_by_name(name)
            .ok_or_else(|| InputError::UnknownReference {
                place: format!("observations[{i}].job"),
                what: "job",
                name: name.clone(),
            })?;
        let on = schedule.agent_of(job);
        if on != o.agent {
            return Err(invalid(
                format!("observations[{i}]"),
                format!(
                    "job `{name}` is on `{}` in this round's schedule, not on `{}`",
                    problem.agent(on).name,
                    entry.agent
                ),
            ));
        }
        if problem.job(job).task != o.task {
            return Err(invalid(
                format!("observations[{i}]"),
                format!(
                    "job `{name}` is of task `{}`, not `{}`",
                    problem.task(problem.job(job).task).name,
                    entry.task
                ),
            ));
        }
        if durations[job.index()].is_some() {
            return Err(invalid(
                format!("observations[{i}]"),
                format!(
                    "job `{name}` already has a time (observations[{}])",
                    source[job.index()]
                ),
            ));
        }
        durations[job.index()] = Some(o.duration);
        source[job.index()] = i;
    }
    for i in implicit {
        let o = observed[i];
        let slot = schedule
            .jobs_of(o.agent)
            .iter()
            .find(|&&j| problem.job(j).task == o.task && durations[j.index()].is_none());
        let Some(&job) = slot else {
            let scheduled = schedule
                .jobs_of(o.agent)
                .iter()
                .filter(|&&j| problem.job(j).task == o.task)
                .count();
            return Err(invalid(
                format!("observations[{i}]"),
                format!(
                    "one time too many: this round's schedule gives `{}` {scheduled} job(s) of task \
                     `{}`, and each already has a time",
                    problem.agent(o.agent).name,
                    problem.task(o.task).name
                ),
            ));
        };
        durations[job.index()] = Some(o.duration);
        source[job.index()] = i;
    }
    let missing: Vec<String> = (0..n)
        .filter(|&j| durations[j].is_none())
        .map(|j| {
            let job = JobId::from_index(j);
            format!(
                "`{}` ({})",
                problem.job(job).name,
                problem.agent(schedule.agent_of(job)).name
            )
        })
        .collect();
    if !missing.is_empty() {
        return Err(invalid(
            "observations",
            format!(
                "every job of the round needs one time; missing: {}",
                missing.join(", ")
            ),
        ));
    }
    Ok(durations
        .into_iter()
        .zip(source)
        .map(|(d, i)| RecordedTime {
            duration: d.unwrap_or(0.0),
            finish: times.observations.get(i).and_then(|o| o.finish),
        })
        .collect())
}
