//! The version-1 file formats as plain serde data (see `FORMAT.md`).
//!
//! These types mirror the JSON exactly: names are strings, optional fields are
//! `Option`s, and nothing is validated beyond JSON shape and field names. The
//! validated, index-based forms are [`crate::Problem`], [`crate::Schedule`] and
//! [`crate::observations::Observation`]s; converting to them is where the real checks happen.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::InputError;

/// The only file-format version this build reads and writes.
pub const FORMAT_VERSION: u32 = 1;

/// The default overall risk when a problem file does not give one.
pub const DEFAULT_RISK: f64 = 0.05;

fn default_risk() -> f64 {
    DEFAULT_RISK
}

/// Whether an agent is a person (who learns) or a robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AgentKind {
    /// A person: durations follow a learning curve and are uncertain.
    Human,
    /// A robot: typically a flat curve (`k = 0`) and little noise.
    Robot,
}

impl AgentKind {
    /// The word used for this kind in files.
    pub fn as_str(self) -> &'static str {
        match self {
            AgentKind::Human => "human",
            AgentKind::Robot => "robot",
        }
    }
}

/// A problem file: agents, their skills, the jobs and the temporal constraints.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProblemFile {
    /// Format version; must be [`FORMAT_VERSION`].
    pub version: u32,
    /// The largest acceptable probability that any deadline is missed.
    #[serde(default = "default_risk")]
    pub risk: f64,
    /// The team.
    pub agents: Vec<AgentEntry>,
    /// Who can do which task, and how fast.
    pub skills: Vec<SkillEntry>,
    /// The repetitions of tasks to be scheduled.
    pub jobs: Vec<JobEntry>,
    /// Precedences between jobs, with minimum waits.
    #[serde(default)]
    pub precedence: Vec<PrecedenceEntry>,
    /// Absolute and relative deadlines.
    #[serde(default)]
    pub deadlines: Vec<DeadlineEntry>,
}

/// The longest agent id [`ProblemFile::rename_agents`] gives, characters.
pub const MAX_AGENT_NAME: usize = 60;

/// Why `name` cannot be an agent's new id: empty, blank at either end, longer
/// than [`MAX_AGENT_NAME`] characters, or holding a control character.
pub fn check_agent_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("a name must not be empty".into());
    }
    if name.trim() != name {
        return Err(format!("`{name}` starts or ends with a space"));
    }
    if name.chars().count() > MAX_AGENT_NAME {
        return Err(format!("a name has at most {MAX_AGENT_NAME} characters"));
    }
    if name.chars().any(char::is_control) {
        return Err("a name must not hold control characters (line breaks, tabs)".into());
    }
    Ok(())
}

impl ProblemFile {
    /// The ids of the people (human agents), in file order.
    pub fn people(&self) -> Vec<&str> {
        self.agents
            .iter()
            .filter(|a| a.kind == AgentKind::Human)
            .map(|a| a.id.as_str())
            .collect()
    }

    /// The problem with agents renamed: each `(old, new)` pair gives agent
    /// `old` the id `new`, in the agent list and in every skill (the only
    /// places a problem names an agent; jobs, precedences and deadlines name
    /// jobs). The renames apply at once, so two agents can swap names. Each
    /// new name must pass [`check_agent_name`] and the agents' ids must stay
    /// unique; errors name the rename (`renames[i]`).
    pub fn rename_agents(&self, renames: &[(String, String)]) -> Result<ProblemFile, InputError> {
        let invalid = |i: usize, message: String| InputError::Invalid {
            place: format!("renames[{i}]"),
            message,
        };
        for (i, (old, new)) in renames.iter().enumerate() {
            if !self.agents.iter().any(|a| a.id == *old) {
                return Err(InputError::unknown_reference(
                    format!("renames[{i}]"),
                    "agent",
                    old.clone(),
                ));
            }
            if let Some(first) = renames[..i].iter().position(|(o, _)| o == old) {
                return Err(invalid(
                    i,
                    format!("agent `{old}` is renamed twice (also at renames[{first}])"),
                ));
            }
            check_agent_name(new).map_err(|message| invalid(i, message))?;
        }
        let rename = |id: &str| -> String {
            renames
                .iter()
                .find(|(old, _)| old == id)
                .map_or_else(|| id.to_string(), |(_, new)| new.clone())
        };
        let mut file = self.clone();
        for agent in &mut file.agents {
            agent.id = rename(&agent.id);
        }
        for skill in &mut file.skills {
            skill.agent = rename(&skill.agent);
        }
        for (i, agent) in file.agents.iter().enumerate() {
            if let Some(first) = file.agents[..i].iter().position(|a| a.id == agent.id) {
                let place = renames
                    .iter()
                    .rposition(|(_, new)| *new == agent.id)
                    .unwrap_or(i);
                return Err(invalid(
                    place,
                    format!(
                        "two agents would be called `{}` (agents {first} and {i})",
                        agent.id
                    ),
                ));
            }
        }
        Ok(file)
    }

    /// The problem with its people renamed, in order: `names[i]` becomes the
    /// id of the `i`-th person of [`ProblemFile::people`]. There must be one
    /// name per person; errors name the name (`people[i]`).
    pub fn rename_people(&self, names: &[String]) -> Result<ProblemFile, InputError> {
        let people = self.people();
        if names.len() != people.len() {
            return Err(InputError::Invalid {
                place: "people".into(),
                message: format!(
                    "{} name(s) for the problem's {} people ({})",
                    names.len(),
                    people.len(),
                    people.join(", ")
                ),
            });
        }
        let renames: Vec<(String, String)> = people
            .iter()
            .map(|p| p.to_string())
            .zip(names.iter().cloned())
            .collect();
        self.rename_agents(&renames).map_err(|e| match e {
            InputError::Invalid { place, message } => InputError::Invalid {
                place: place.replace("renames", "people"),
                message,
            },
            other => other,
        })
    }
}

/// One agent of the team.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AgentEntry {
    /// Unique name.
    pub id: String,
    /// Person or robot.
    pub kind: AgentKind,
}

/// An agent's skill at a task: the learning curve and the noise around it.
///
/// Extensible: fields this build does not know are kept in `extra` and written
/// back unchanged, so a learning model can store its state beside the curve.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SkillEntry {
    /// The agent's id.
    pub agent: String,
    /// The task's name.
    pub task: String,
    /// Asymptotic duration, seconds.
    pub c: f64,
    /// Extra duration of a novice, seconds.
    pub k: f64,
    /// Learning rate per repetition.
    pub beta: f64,
    /// Standard deviation of a duration around the curve, seconds.
    pub sd: f64,
    /// Repetitions completed before this schedule starts.
    #[serde(default)]
    pub practice: u32,
    /// Fields defined by learning models (for example a parameter covariance).
    #[serde(flatten)]
    pub extra: BTreeMap<String, serde_json::Value>,
}

/// One repetition of a task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobEntry {
    /// Unique name.
    pub id: String,
    /// The task this job repeats.
    pub task: String,
    /// Lower clamp of the duration (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// Upper clamp of the duration (default none).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

/// `after` starts no earlier than `before` finishes plus `wait`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PrecedenceEntry {
    /// The job that must finish first.
    pub before: String,
    /// The job that waits for it.
    pub after: String,
    /// Minimum time between the two, seconds.
    #[serde(default)]
    pub wait: f64,
}

/// A deadline as written: either `{job, by}` or `{from, to, within}`.
///
/// All fields are optional at this level so that a malformed combination gets a
/// precise message from validation rather than serde's "did not match any variant".
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeadlineEntry {
    /// Absolute deadline: the job that must finish...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub job: Option<String>,
    /// ...by this time, seconds from the start of the schedule.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub by: Option<f64>,
    /// Relative deadline: from the start of this job...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<String>,
    /// ...to the finish of this job...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<String>,
    /// ...at most this long, seconds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within: Option<f64>,
}

/// A schedule file: each agent's jobs in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScheduleFile {
    /// Format version; must be [`FORMAT_VERSION`].
    pub version: u32,
    /// Each agent's list, in the order written (agents may be missing).
    pub agents: AgentLists,
    /// Jobs already started or done: re-planning keeps each on its agent, at
    /// its place at the head of the agent's list (an extension of version 1).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pinned: Vec<String>,
}

/// The `agents` object of a schedule file, in file order, duplicate keys rejected.
///
/// A plain map would silently keep only the last of two lists for one agent and
/// lose jobs; this type reports the duplicate instead.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AgentLists(pub Vec<(String, Vec<String>)>);

impl Serialize for AgentLists {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (agent, jobs) in &self.0 {
            map.serialize_entry(agent, jobs)?;
        }
        map.end()
    }
}

impl<'de> Deserialize<'de> for AgentLists {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ListsVisitor;
        impl<'de> Visitor<'de> for ListsVisitor {
            type Value = AgentLists;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object mapping agent ids to lists of job ids")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<AgentLists, A::Error> {
                let mut lists: Vec<(String, Vec<String>)> = Vec::new();
                while let Some(agent) = map.next_key::<String>()? {
                    if lists.iter().any(|(a, _)| *a == agent) {
                        return Err(serde::de::Error::custom(format!(
                            "agent `{agent}` is listed twice"
                        )));
                    }
                    let jobs = map.next_value::<Vec<String>>()?;
                    lists.push((agent, jobs));
                }
                Ok(AgentLists(lists))
            }
        }
        deserializer.deserialize_map(ListsVisitor)
    }
}

/// An observations file: durations observed, in the order performed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationsFile {
    /// Format version; must be [`FORMAT_VERSION`].
    pub version: u32,
    /// The session round these times belong to, from 1 (an extension of
    /// version 1: a session refuses times of another round).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub round: Option<u32>,
    /// The observed durations.
    pub observations: Vec<ObservationEntry>,
}

/// One observed duration of an agent at a task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObservationEntry {
    /// The agent's id.
    pub agent: String,
    /// The task's name.
    pub task: String,
    /// The observed duration, seconds.
    pub duration: f64,
    /// The job performed (an extension of version 1: a session matches the
    /// time to this job of its round's schedule; without it, the n-th time of an
    /// agent at a task goes to the n-th job of that task in the agent's list).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub job: Option<String>,
    /// When the job finished, seconds from the round's start (an extension of
    /// version 1: when every time of a round has one, the round's makespan is
    /// the latest; otherwise it follows from the durations by the timing semantics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub finish: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    const LEGO: &str = include_str!("../../../examples/lego-cell.json");

    fn lego() -> ProblemFile {
        crate::parse::from_text(LEGO).unwrap()
    }

    fn pairs(list: &[(&str, &str)]) -> Vec<(String, String)> {
        list.iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    }

    #[test]
    fn renaming_rewrites_every_reference_and_the_problem_stays_valid() {
        let file = lego();
        let renamed = file
            .rename_agents(&pairs(&[("alex", "Ana María"), ("sawyer", "arm")]))
            .unwrap();
        let ids: Vec<&str> = renamed.agents.iter().map(|a| a.id.as_str()).collect();
        assert_eq!(ids, ["Ana María", "sam", "arm"]);
        assert!(
            renamed
                .skills
                .iter()
                .all(|s| s.agent != "alex" && s.agent != "sawyer")
        );
        let ana = renamed
            .skills
            .iter()
            .filter(|s| s.agent == "Ana María")
            .count();
        let alex = file.skills.iter().filter(|s| s.agent == "alex").count();
        assert_eq!(ana, alex);
        // Apart from the names, nothing changed.
        assert_eq!(renamed.jobs, file.jobs);
        assert_eq!(renamed.precedence, file.precedence);
        assert_eq!(renamed.deadlines, file.deadlines);
        crate::Problem::from_file(renamed).unwrap();
    }

    #[test]
    fn people_are_renamed_in_order_and_may_swap_names() {
        let file = lego();
        assert_eq!(file.people(), ["alex", "sam"]);
        let swapped = file
            .rename_people(&["sam".to_string(), "alex".to_string()])
            .unwrap();
        let original = file.skills.iter().find(|s| s.agent == "alex").unwrap();
        let moved = swapped.skills.iter().find(|s| s.agent == "sam").unwrap();
        assert_eq!(
            (moved.task.as_str(), moved.c),
            (original.task.as_str(), original.c)
        );
        assert_eq!(swapped.people(), ["sam", "alex"]);
    }

    #[test]
    fn bad_names_are_refused_with_their_place() {
        let file = lego();
        let check = |names: &[&str], says: &str| {
            let names: Vec<String> = names.iter().map(|n| n.to_string()).collect();
            let error = file.rename_people(&names).unwrap_err().to_string();
            assert!(error.contains(says), "expected `{says}` in: {error}");
        };
        check(&["ana"], "1 name(s) for the problem's 2 people (alex, sam)");
        check(&["ana", ""], "people[1]: a name must not be empty");
        check(&[" ana", "bo"], "people[0]: ` ana` starts or ends");
        check(
            &["ana", "ana"],
            "people[1]: two agents would be called `ana`",
        );
        check(
            &["sawyer", "bo"],
            "people[0]: two agents would be called `sawyer`",
        );
        check(&["ana", "b\no"], "people[1]: a name must not hold control");
        let long = "x".repeat(MAX_AGENT_NAME + 1);
        check(&["ana", &long], "at most 60 characters");
        let error = file
            .rename_agents(&pairs(&[("zoe", "ana")]))
            .unwrap_err()
            .to_string();
        assert!(error.contains("renames[0]: unknown agent `zoe`"), "{error}");
        let error = file
            .rename_agents(&pairs(&[("alex", "ana"), ("alex", "bo")]))
            .unwrap_err()
            .to_string();
        assert!(error.contains("renamed twice"), "{error}");
    }
}
