//! Each person's learning so far, as the front ends plot it: the session's
//! current estimate of a curve against the times recorded for it
//! ([`SkillProgress`], [`Session::skill_progress`], [`Session::people_progress`]).

use super::Session;
use crate::format::AgentKind;
use crate::model::LearningCurve;

/// One recorded time of a person at a task, as a point of their learning curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservedRepetition {
    /// Which repetition of the task it was for the agent, from 1, counting the
    /// practice they had before the session.
    pub repetition: u32,
    /// The round it was recorded in, from 1.
    pub round: u32,
    /// The recorded duration, seconds.
    pub duration: f64,
}

/// An agent's learning at one task so far: the session's current estimate of
/// their curve and every time recorded for them at the task.
#[derive(Clone, Debug, PartialEq)]
pub struct SkillProgress {
    /// The agent's id.
    pub agent: String,
    /// The task's name.
    pub task: String,
    /// The current estimate of the curve (what the next round is planned with).
    pub curve: LearningCurve,
    /// The current estimate of the sd of a duration around the curve, seconds.
    pub sd: f64,
    /// Repetitions the agent had completed before the session (the template's
    /// `practice`).
    pub practice_before: u32,
    /// The recorded times, in the order performed (rounds in order, and within
    /// a round the agent's order).
    pub observed: Vec<ObservedRepetition>,
}

impl SkillProgress {
    /// The expected duration of repetition `repetition` (from 1) under the
    /// current estimate: the curve after `repetition - 1` completed ones.
    pub fn expected(&self, repetition: f64) -> f64 {
        self.curve.mean_after((repetition - 1.0).max(0.0))
    }

    /// The last repetition recorded, or the practice before the session when
    /// none is.
    pub fn last_repetition(&self) -> u32 {
        self.observed
            .last()
            .map_or(self.practice_before, |o| o.repetition)
    }
}

impl Session {
    /// The learning of `agent` at `task` so far (`None` when the agent has no
    /// skill at the task): the curve every front end shows comes from here.
    pub fn skill_progress(&self, agent: &str, task: &str) -> Option<SkillProgress> {
        let agent_id = self.problem.agent_by_name(agent)?;
        let task_id = self.problem.task_by_name(task)?;
        let skill = self.problem.skill(agent_id, task_id)?;
        let practice_before = self
            .file
            .template
            .skills
            .iter()
            .find(|s| s.agent == agent && s.task == task)
            .map_or(0, |s| s.practice);
        let mut observed = Vec::new();
        for round in &self.file.history {
            for time in round.times.iter().flatten() {
                if time.agent == agent && time.task == task {
                    // The times of a round are kept in each agent's order, the
                    // order they were performed in, so counting them in order
                    // gives each one's repetition.
                    observed.push(ObservedRepetition {
                        repetition: practice_before
                            .saturating_add(observed.len() as u32)
                            .saturating_add(1),
                        round: round.round,
                        duration: time.duration,
                    });
                }
            }
        }
        Some(SkillProgress {
            agent: agent.to_string(),
            task: task.to_string(),
            curve: skill.curve,
            sd: skill.sd,
            practice_before,
            observed,
        })
    }

    /// The learning of every person (human agent) at every task they have a
    /// skill for, in the template's order of skills.
    pub fn people_progress(&self) -> Vec<SkillProgress> {
        let humans: Vec<&str> = self
            .file
            .template
            .agents
            .iter()
            .filter(|a| a.kind == AgentKind::Human)
            .map(|a| a.id.as_str())
            .collect();
        self.file
            .template
            .skills
            .iter()
            .filter(|s| humans.contains(&s.agent.as_str()))
            .filter_map(|s| self.skill_progress(&s.agent, &s.task))
            .collect()
    }
}
