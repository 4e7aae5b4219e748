//! Validated observations: durations seen, in the order they were performed.

use crate::error::InputError;
use crate::format::ObservationsFile;
use crate::ids::{AgentId, TaskId};
use crate::model::Problem;

/// One observed duration of an agent at a task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observation {
    /// Who worked.
    pub agent: AgentId,
    /// At what.
    pub task: TaskId,
    /// How long it took, seconds (finite, > 0).
    pub duration: f64,
}

/// Checks what can be checked of an observations file without its problem:
/// every duration is a finite positive number.
pub fn check_observations_file(file: &ObservationsFile) -> Result<(), InputError> {
    for (i, o) in file.observations.iter().enumerate() {
        check_duration(i, o.duration)?;
    }
    Ok(())
}

fn check_duration(i: usize, duration: f64) -> Result<(), InputError> {
    if duration.is_finite() && duration > 0.0 {
        Ok(())
    } else {
        Err(InputError::OutOfRange {
            place: format!("observations[{i}].duration"),
            value: duration,
            expected: "a duration must be a finite number > 0".into(),
        })
    }
}

/// Validates observations against a problem: known agents and tasks, an
/// existing skill for each pair, positive durations.
pub fn validate_observations(
    problem: &Problem,
    file: &ObservationsFile,
) -> Result<Vec<Observation>, InputError> {
    file.observations
        .iter()
        .enumerate()
        .map(|(i, o)| {
            let place = format!("observations[{i}]");
            let agent = problem.agent_by_name(&o.agent).ok_or_else(|| {
                InputError::unknown_reference(format!("{place}.agent"), "agent", o.agent.clone())
            })?;
            let task = problem.task_by_name(&o.task).ok_or_else(|| {
                InputError::unknown_reference(format!("{place}.task"), "task", o.task.clone())
            })?;
            if problem.skill(agent, task).is_none() {
                return Err(InputError::Invalid {
                    place,
                    message: format!("agent `{}` has no skill for task `{}`", o.agent, o.task),
                });
            }
            check_duration(i, o.duration)?;
            Ok(Observation {
                agent,
                task,
                duration: o.duration,
            })
        })
        .collect()
}
