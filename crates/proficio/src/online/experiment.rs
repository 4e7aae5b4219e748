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

/// A simulated world of the sweep ([`run_sweep`]): how the people differ,
/// how much their practice carries across tasks, and what the scheduler's
/// model assumes of that.
#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// Short name, for tables and files.
    pub name: String,
    /// The simulated people (spread, sharing, transfer).
    pub team: TeamConfig,
    /// The transfer the scheduler's model assumes: the people's own when a
    /// pilot study done in varied orders estimated it, 0 when the pilot was
    /// done in blocks (as the bundled one was) and left it unidentified.
    pub model_transfer: f64,
}

/// The paper's weights of the sweep, in its units: exploiting, half the
/// paper's weight, the paper's, twice and four times.
pub const SWEEP_LAMBDAS: [f64; 5] = [0.0, 25.0, 50.0, 100.0, 200.0];

/// The sweep's worlds: people who differ as the prior says and twice as much,
/// `shared` of a person's deviation common to their tasks, without transfer,
/// and with transfer 0.5 twice: once known to the scheduler's model, once not.
pub fn sweep_worlds(shared: f64) -> Vec<World> {
    let mut worlds = Vec::new();
    for (transfer, model_transfer, knowledge) in [
        (0.0, 0.0, ""),
        (0.5, 0.5, " (known)"),
        (0.5, 0.0, " (unknown)"),
    ] {
        for spread in [1.0, 2.0] {
            worlds.push(World {
                name: format!("transfer {transfer}{knowledge}, spread {spread}x"),
                team: TeamConfig {
                    spread,
                    shared,
                    transfer,
                },
                model_transfer,
            });
        }
    }
    worlds
}

/// Where exploring pays: a strategy that weighs diversity (`annealed` by
/// default: the weight in the first half of the rounds, then exploiting, so
/// that the last round measures what exploring taught) at each weight in each world.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepDesign {
    /// The strategy whose weight is swept (`annealed` or `explore-exploit`).
    pub strategy: Strategy,
    /// The diversity weights, in the paper's units (0 exploits; it is the
    /// reference of the paired differences and should come first).
    pub lambdas: Vec<f64>,
    /// The worlds.
    pub worlds: Vec<World>,
    /// Sessions per weight and world: session `i` of every weight and world
    /// schedules the team of seed `seed + i` (paired by seed).
    pub sessions: usize,
    /// Rounds per session.
    pub rounds: u32,
    /// Each session's search and learning settings (the weight and the person
    /// effect are set per cell).
    pub settings: Settings,
    /// Base seed.
    pub seed: u64,
}

/// One simulated session of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSession {
    /// The world's index in the design.
    pub world: usize,
    /// The weight's index in the design.
    pub lambda: usize,
    /// The session's index (its team).
    pub index: usize,
    /// The last round's makespan with every duration at its true mean.
    pub final_true: f64,
    /// The sum over the rounds of the true-mean makespans: the whole
    /// session's time without one execution's noise.
    pub session_true: f64,
    /// The sum of the observed makespans.
    pub session_observed: f64,
    /// The person-task pairs tried in the session ([`pairs_tried`]).
    pub pairs_tried: usize,
    /// The jobs that exploring moved, over all rounds.
    pub moved: usize,
}

/// Runs the sweep: every world's person effect from a simulated pilot (as
/// [`pilot_person_effect`]), then every session, in parallel, in a fixed
/// order; `progress` is called once per finished session.
pub fn run_sweep(
    template: &ProblemFile,
    design: &SweepDesign,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<SweepSession>, InputError> {
    let effects: Vec<PersonEffect> = design
        .worlds
        .iter()
        .map(|w| pilot_person_effect(template, &w.team, design.seed))
        .collect::<Result<_, _>>()?;
    let jobs: Vec<(usize, usize, usize)> = (0..design.worlds.len())
        .flat_map(|w| {
            (0..design.lambdas.len())
                .flat_map(move |l| (0..design.sessions).map(move |i| (w, l, i)))
        })
        .collect();
    jobs.par_iter()
        .map(|&(w, l, index)| {
            let world = &design.worlds[w];
            let config = SimulationConfig {
                session: SessionConfig {
                    strategy: design.strategy,
                    rounds: design.rounds,
                    seed: 0,
                    name: None,
                    settings: Settings {
                        lambda: design.lambdas[l],
                        person_effect: effects[w],
                        ..design.settings.clone()
                    },
                },
                team: world.team,
                replan: false,
                model_transfer: Some(world.model_transfer),
            };
            let trace = simulate(template, &config, design.seed.wrapping_add(index as u64))?;
            progress();
            Ok(SweepSession {
                world: w,
                lambda: l,
                index,
                final_true: trace.rounds.last().map_or(f64::NAN, |r| r.true_makespan),
                session_true: trace.rounds.iter().map(|r| r.true_makespan).sum(),
                session_observed: trace.rounds.iter().map(|r| r.makespan).sum(),
                pairs_tried: pairs_tried(&trace),
                moved: trace.rounds.iter().map(|r| r.explored.len()).sum(),
            })
        })
        .collect()
}

/// A mean and its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanSe {
    /// The mean.
    pub mean: f64,
    /// Its standard error (`sd / sqrt(n)`; NaN below two values).
    pub se: f64,
}

impl MeanSe {
    /// Of a sample.
    pub fn of(values: &[f64]) -> MeanSe {
        let mean = crate::stats::mean(values);
        let se = crate::stats::sample_sd(values)
            .map_or(f64::NAN, |sd| sd / (values.len() as f64).sqrt());
        MeanSe { mean, se }
    }
}

/// One weight in one world, over its sessions.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepCell {
    /// The world's index.
    pub world: usize,
    /// The weight, in the paper's units.
    pub lambda: f64,
    /// The last round's true-mean makespan.
    pub final_true: MeanSe,
    /// The whole session's true-mean time.
    pub session_true: MeanSe,
    /// The person-task pairs tried.
    pub pairs_tried: MeanSe,
    /// The jobs moved by exploring.
    pub moved: MeanSe,
    /// The last round's true-mean makespan minus that of the first weight
    /// (exploiting) on the same teams: negative when exploring made the team faster.
    pub final_difference: MeanSe,
    /// The same for the whole session's time.
    pub session_difference: MeanSe,
}

/// Each weight in each world ([`SweepCell`]), worlds then weights in the
/// design's order; the paired differences are against the design's first weight.
pub fn summarize_sweep(design: &SweepDesign, sessions: &[SweepSession]) -> Vec<SweepCell> {
    let of = |w: usize, l: usize| -> Vec<&SweepSession> {
        let mut v: Vec<&SweepSession> = sessions
            .iter()
            .filter(|s| s.world == w && s.lambda == l)
            .collect();
        v.sort_by_key(|s| s.index);
        v
    };
    let mut cells = Vec::new();
    for w in 0..design.worlds.len() {
        let reference = of(w, 0);
        for (l, &lambda) in design.lambdas.iter().enumerate() {
            let cell = of(w, l);
            let pick =
                |f: fn(&SweepSession) -> f64| -> Vec<f64> { cell.iter().map(|s| f(s)).collect() };
            let paired = |f: fn(&SweepSession) -> f64| -> Vec<f64> {
                cell.iter()
                    .zip(&reference)
                    .map(|(a, b)| f(a) - f(b))
                    .collect()
            };
            cells.push(SweepCell {
                world: w,
                lambda,
                final_true: MeanSe::of(&pick(|s| s.final_true)),
                session_true: MeanSe::of(&pick(|s| s.session_true)),
                pairs_tried: MeanSe::of(&pick(|s| s.pairs_tried as f64)),
                moved: MeanSe::of(&pick(|s| s.moved as f64)),
                final_difference: MeanSe::of(&paired(|s| s.final_true)),
                session_difference: MeanSe::of(&paired(|s| s.session_true)),
            });
        }
    }
    cells
}

/// Whether exploring paid in one world, by the sweep's own numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// The world's index.
    pub world: usize,
    /// Whether some positive weight ended the session with a team faster
    /// than exploiting by more than two standard errors of the paired difference.
    pub pays: bool,
    /// The positive weight with the lowest mean last-round difference.
    pub best: Option<SweepCell>,
    /// One sentence that says so, with the figures.
    pub sentence: String,
}

/// The verdict of each world: exploring pays where some positive weight makes
/// the last round's true-mean makespan lower than exploiting's on the same
/// teams by more than two standard errors (about a 2.5% one-sided chance for
/// each weight where it does not). The sentence gives the best weight's
/// difference in the last round and over the whole session.
pub fn sweep_verdicts(design: &SweepDesign, cells: &[SweepCell]) -> Vec<Verdict> {
    (0..design.worlds.len())
        .map(|w| {
            let name = &design.worlds[w].name;
            let best = cells
                .iter()
                .filter(|c| c.world == w && c.lambda > 0.0 && c.final_difference.mean.is_finite())
                .min_by(|a, b| a.final_difference.mean.total_cmp(&b.final_difference.mean))
                .cloned();
            let Some(cell) = best.clone() else {
                return Verdict {
                    world: w,
                    pays: false,
                    best,
                    sentence: format!("In the world `{name}` no weight above 0 was run."),
                };
            };
            let d = cell.final_difference;
            let s = cell.session_difference;
            let pays = d.se.is_finite() && d.mean < -2.0 * d.se;
            let session = if s.mean <= 0.0 {
                format!(
                    "and the whole session takes {:.1} ± {:.1} s less",
                    -s.mean, s.se
                )
            } else {
                format!(
                    "while the whole session takes {:.1} ± {:.1} s more",
                    s.mean, s.se
                )
            };
            let sentence = if pays {
                format!(
                    "In the world `{name}` exploring pays: at lambda {} the last round is {:.1} ± \
                     {:.1} s faster than exploiting on the same teams, {session}.",
                    cell.lambda, -d.mean, d.se
                )
            } else {
                format!(
                    "In the world `{name}` exploring does not pay: no weight makes the last round \
                     faster than exploiting by more than two standard errors (the best, lambda {}, \
                     differs by {:+.1} ± {:.1} s), {session}.",
                    cell.lambda, d.mean, d.se
                )
            };
            Verdict {
                world: w,
                pays,
                best,
                sentence,
            }
        })
        .collect()
}
