//! The paper's between-subjects study in simulation, as pure computation
//! (`proficio experiment study` runs it and writes the report).
//!
//! Each condition runs `sessions` simulated sessions per strategy, `rounds`
//! rounds each, on one round template (the LEGO cell: two people and a robot,
//! three kits per person per round). Session `i` of every strategy schedules
//! the same simulated team (common random numbers): the strategies are
//! compared on the same people, so a difference between them is not a
//! difference between teams. The statistical tests of the report still treat
//! the groups as independent, as the paper's between-subjects analysis did,
//! which only makes them more conservative. Each round's search is bounded by
//! generations, so the whole study is deterministic.

use std::fmt::Write as _;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use super::session::SessionConfig;
use super::simulate::{FirstTry, SimulationConfig, simulate};
use super::strategy::Strategy;
use super::team::{Team, TeamConfig};
use crate::error::InputError;
use crate::format::{AgentEntry, AgentKind, ProblemFile, SkillEntry};
use crate::learning::{self, PersonEffect, PriorConfig};
use crate::online::session::Settings;
use crate::study::StudyRow;

/// People in the simulated pilot study that the person effect is estimated from.
pub const PILOT_PEOPLE: usize = 20;

/// Repetitions of each task per person in the pilot (the bundled pilot's five).
pub const PILOT_REPETITIONS: u32 = 5;

/// The person effect as a lab would estimate it: from a pilot study of
/// [`PILOT_PEOPLE`] people drawn from the same world as the teams (around the
/// template's first person's skills, `team`'s spread and sharing), each doing
/// every task [`PILOT_REPETITIONS`] times, fitted by `learning::person_effect`.
/// [`PersonEffect::NONE`] when the template has fewer than two learnable tasks.
pub fn pilot_person_effect(
    template: &ProblemFile,
    team: &TeamConfig,
    seed: u64,
) -> Result<PersonEffect, InputError> {
    let Some(first) = template.agents.iter().find(|a| a.kind == AgentKind::Human) else {
        return Ok(PersonEffect::NONE);
    };
    let skills: Vec<&SkillEntry> = template
        .skills
        .iter()
        .filter(|s| s.agent == first.id && s.k > 0.0)
        .collect();
    let mut pilot = template.clone();
    pilot.agents = (1..=PILOT_PEOPLE)
        .map(|i| AgentEntry {
            id: format!("pilot{i:02}"),
            kind: AgentKind::Human,
        })
        .collect();
    pilot.skills = pilot
        .agents
        .iter()
        .flat_map(|a| {
            skills.iter().map(|s| SkillEntry {
                agent: a.id.clone(),
                ..(*s).clone()
            })
        })
        .collect();
    let people = Team::draw(&pilot, team, seed)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9170_7000_0000_0003);
    let mut csv = String::from("person,task,repetition,duration\n");
    for a in &pilot.agents {
        for (done, s) in skills.iter().enumerate() {
            let truth = people
                .skill(&a.id, &s.task)
                .expect("drawn for every pilot skill");
            // Each pilot person does the tasks one after another, so with
            // transfer the later tasks start from practice elsewhere.
            let elsewhere = f64::from(PILOT_REPETITIONS) * done as f64;
            for r in 0..PILOT_REPETITIONS {
                let z: f64 = StandardNormal.sample(&mut rng);
                let mean = truth.mean_after(crate::model::effective_practice(
                    f64::from(r),
                    elsewhere,
                    team.transfer,
                ));
                let d = (mean + truth.sd * z).max(0.01 * mean);
                let _ = writeln!(csv, "{},{},{r},{d}", a.id, s.task);
            }
        }
    }
    let config = PriorConfig {
        bootstrap: 0,
        ..PriorConfig::default()
    };
    Ok(learning::person_effect(&csv, &config)?.unwrap_or(PersonEffect::NONE))
}

/// One condition of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyDesign {
    /// Sessions per strategy.
    pub sessions: usize,
    /// Rounds per session.
    pub rounds: u32,
    /// The strategies compared.
    pub strategies: Vec<Strategy>,
    /// How the simulated people differ.
    pub team: TeamConfig,
    /// Each session's search and learning settings.
    pub settings: Settings,
    /// Whether rounds are re-planned while they run.
    pub replan: bool,
    /// The cross-training transfer the scheduler's model assumes
    /// ([`SimulationConfig::model_transfer`]).
    pub model_transfer: Option<f64>,
    /// Base seed: session `i` uses team and session seed `seed + i`.
    pub seed: u64,
}

/// One simulated session of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct StudySession {
    /// The strategy.
    pub strategy: Strategy,
    /// The session's index within its strategy (its team).
    pub index: usize,
    /// The observed makespan of each round.
    pub makespans: Vec<f64>,
    /// Each round's makespan with every duration at its true mean.
    pub true_makespans: Vec<f64>,
    /// Re-plans in each round.
    pub replans: Vec<u32>,
    /// Every first try of a task after other tasks.
    pub first_tries: Vec<FirstTry>,
    /// The jobs that exploring moved in each round (the length of its `explored`).
    pub moved: Vec<usize>,
    /// The person-task pairs (human agents only) with at least one job in the session.
    pub pairs_tried: usize,
    /// One row per job, in the study CSV's shape.
    pub rows: Vec<StudyRow>,
}

impl StudySession {
    /// The session's name in the study CSV: `strategy-index`.
    pub fn name(&self) -> String {
        format!("{}-{:02}", self.strategy.as_str(), self.index + 1)
    }
}

/// Runs one condition: every strategy's sessions, in parallel, in a fixed order.
/// `progress` is called once per finished session.
pub fn run_study(
    template: &ProblemFile,
    design: &StudyDesign,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<StudySession>, InputError> {
    let jobs: Vec<(Strategy, usize)> = design
        .strategies
        .iter()
        .flat_map(|&s| (0..design.sessions).map(move |i| (s, i)))
        .collect();
    jobs.par_iter()
        .map(|&(strategy, index)| {
            let config = SimulationConfig {
                session: SessionConfig {
                    strategy,
                    rounds: design.rounds,
                    seed: 0,
                    name: None,
                    settings: design.settings.clone(),
                },
                team: design.team,
                replan: design.replan,
                model_transfer: design.model_transfer,
            };
            let trace = simulate(template, &config, design.seed.wrapping_add(index as u64))?;
            let mut session = StudySession {
                strategy,
                index,
                makespans: trace.rounds.iter().map(|r| r.makespan).collect(),
                true_makespans: trace.rounds.iter().map(|r| r.true_makespan).collect(),
                replans: trace.rounds.iter().map(|r| r.replans).collect(),
                moved: trace.rounds.iter().map(|r| r.explored.len()).collect(),
                pairs_tried: pairs_tried(&trace),
                first_tries: trace.first_tries,
                rows: Vec::new(),
            };
            let name = session.name();
            session.rows = trace
                .rounds
                .iter()
                .flat_map(|r| {
                    let name = name.clone();
                    r.observations.iter().map(move |o| StudyRow {
                        session: name.clone(),
                        strategy: strategy.as_str().into(),
                        round: r.round,
                        agent: o.agent.clone(),
                        task: o.task.clone(),
                        duration: o.duration,
                        finish: o.finish,
                    })
                })
                .collect();
            progress();
            Ok(session)
        })
        .collect()
}

/// The person-task pairs (human agents only) that did at least one job in a
/// simulated session.
pub fn pairs_tried(trace: &super::simulate::Trace) -> usize {
    let problem = trace.session.problem();
    let mut pairs: Vec<(&str, &str)> = trace
        .rounds
        .iter()
        .flat_map(|r| r.observations.iter())
        .filter(|o| {
            problem
                .agent_by_name(&o.agent)
                .is_some_and(|a| problem.agent(a).kind == AgentKind::Human)
        })
        .map(|o| (o.agent.as_str(), o.task.as_str()))
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    pairs.len()
}
