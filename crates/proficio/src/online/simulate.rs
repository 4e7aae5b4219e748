//! One simulated session: a [`Session`] scheduling a [`Team`] whose true curves
//! it never sees, round after round.
//!
//! The session's seed drives its choices (search, Thompson draws) and the
//! team's seed the people and their noise, both derived from the one seed
//! given, so the same seed gives the same trace.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::session::{JobProgress, Session, SessionConfig};
use super::team::{Team, TeamConfig, observations_of};
use crate::error::InputError;
use crate::format::{ObservationEntry, ObservationsFile, ProblemFile, ScheduleFile, SkillEntry};
use crate::ids::{AgentId, JobId};
use crate::model::Problem;
use crate::timing::{Plan, Timing};

/// A simulated session's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SimulationConfig {
    /// The session (strategy, rounds, search); its seed is replaced by the simulation's.
    pub session: SessionConfig,
    /// How the simulated people differ.
    pub team: TeamConfig,
    /// Re-plan within each round when a job finishes more than one sd from its
    /// expected duration ([`Session::replan`]).
    pub replan: bool,
    /// The cross-training transfer the scheduler's model assumes
    /// ([`with_model_transfer`]): `None` keeps the template's skills as they
    /// are; `Some(tau)` gives every person's learnable skill `transfer: tau`
    /// (as a pilot study of the same people would estimate it; 0 removes it).
    pub model_transfer: Option<f64>,
}

/// The template with every person's learnable skill (a human agent's, `k > 0`)
/// given the skill field `transfer: tau`, or without it for `tau = 0`.
pub fn with_model_transfer(template: &ProblemFile, tau: f64) -> Result<ProblemFile, InputError> {
    if !(0.0..=1.0).contains(&tau) {
        return Err(InputError::OutOfRange {
            place: "model transfer".into(),
            value: tau,
            expected: "a share of practice elsewhere in [0, 1]".into(),
        });
    }
    let mut file = template.clone();
    let humans: Vec<String> = file
        .agents
        .iter()
        .filter(|a| a.kind == crate::format::AgentKind::Human)
        .map(|a| a.id.clone())
        .collect();
    for skill in &mut file.skills {
        if !humans.contains(&skill.agent) || skill.k <= 0.0 {
            continue;
        }
        if tau > 0.0 {
            skill.extra.insert(
                crate::model::TRANSFER_FIELD.into(),
                serde_json::Value::from(tau),
            );
        } else {
            skill.extra.remove(crate::model::TRANSFER_FIELD);
        }
    }
    Ok(file)
}

/// A person's first repetition of a task in the session, after other tasks:
/// how well the session predicted it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FirstTry {
    /// The person.
    pub agent: String,
    /// The task tried for the first time.
    pub task: String,
    /// The round.
    pub round: u32,
    /// How many jobs of other tasks the person had done in the session before.
    pub jobs_before: u32,
    /// The session's predicted mean duration.
    pub predicted: f64,
    /// The prediction of the task's own prior, without learning across tasks.
    pub predicted_alone: f64,
    /// The true mean duration.
    pub true_mean: f64,
}

/// One round of a simulated session, as `simulate --json` prints it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SimulatedRound {
    /// The round, from 1.
    pub round: u32,
    /// The diversity weight of its search.
    pub lambda: f64,
    /// Whether the round explored: whether `explored` is not empty.
    pub explore: bool,
    /// The jobs its schedule gives to another agent than the exploiting
    /// schedule for the same estimates would (empty when nothing moved).
    pub explored: Vec<String>,
    /// What the robot said.
    pub announcement: String,
    /// The round's schedule.
    pub schedule: ScheduleFile,
    /// The expected makespan of the schedule under the estimates it was planned with.
    pub expected_makespan: f64,
    /// The durations the team took, each agent's in order.
    pub observations: Vec<ObservationEntry>,
    /// The observed makespan, seconds.
    pub makespan: f64,
    /// The makespan of the schedule with every duration at its true mean
    /// (what the schedule is worth without one execution's noise; the
    /// schedule as planned, before any re-planning).
    pub true_makespan: f64,
    /// How many times the round was re-planned while it ran.
    #[serde(skip_serializing_if = "is_zero")]
    pub replans: u32,
    /// The people's estimated skills after the round's update.
    pub skills: Vec<SkillEntry>,
}

impl SimulatedRound {
    /// The round's times as they happened, on `plan` (the round's schedule on
    /// `problem`): each job's recorded finish (waits that re-planning caused
    /// included), or, for a round without finish times, the timing semantics
    /// on the recorded durations.
    pub fn observed_timing(&self, problem: &Problem, plan: &Plan) -> Timing {
        let mut duration = vec![0.0; problem.jobs().len()];
        let mut finish = vec![None; problem.jobs().len()];
        for o in &self.observations {
            if let Some(job) = o.job.as_deref().and_then(|j| problem.job_by_name(j)) {
                duration[job.index()] = o.duration;
                finish[job.index()] = o.finish;
            }
        }
        if finish.iter().all(Option::is_some) {
            let finish: Vec<f64> = finish.into_iter().flatten().collect();
            return Timing {
                start: finish.iter().zip(&duration).map(|(f, d)| f - d).collect(),
                makespan: finish.iter().copied().fold(0.0, f64::max),
                finish,
                deadline_slack: Vec::new(),
            };
        }
        let slots: Vec<f64> = (0..plan.len())
            .map(|s| duration[plan.job(s).index()])
            .collect();
        plan.timing_for(&slots)
    }
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

/// A simulated session's trace.
#[derive(Clone, Debug, Serialize)]
pub struct Trace {
    /// The strategy's name.
    pub strategy: String,
    /// The seed.
    pub seed: u64,
    /// Every round.
    pub rounds: Vec<SimulatedRound>,
    /// Every first try of a task after other tasks.
    #[serde(skip)]
    pub first_tries: Vec<FirstTry>,
    /// The finished session.
    #[serde(skip)]
    pub session: Session,
    /// The team, with its true skills after the session.
    #[serde(skip)]
    pub team: Team,
}

/// The simulated people of a session seeded `seed`, and the stream of their
/// noise, exactly as [`simulate`] draws them: every front end that lets a
/// team perform (the Python `SimulatedTeam`) draws it here, so that the same
/// seed gives the same people and the same durations.
pub fn draw_team(
    template: &ProblemFile,
    config: &TeamConfig,
    seed: u64,
) -> Result<(Team, ChaCha8Rng), InputError> {
    let team = Team::draw(template, config, seed ^ 0x7EA4_5EED_0000_0001)?;
    Ok((
        team,
        ChaCha8Rng::seed_from_u64(seed ^ 0x0B5E_55ED_0000_0002),
    ))
}

/// Simulates a whole session on a round template.
pub fn simulate(
    template: &ProblemFile,
    config: &SimulationConfig,
    seed: u64,
) -> Result<Trace, InputError> {
    let (mut team, mut noise) = draw_team(template, &config.team, seed)?;
    let template = match config.model_transfer {
        Some(tau) => with_model_transfer(template, tau)?,
        None => template.clone(),
    };
    let mut session = Session::new(
        template,
        SessionConfig {
            seed,
            ..config.session.clone()
        },
    )?;
    let n_agents = session.problem().agents().len();
    let n_tasks = session.problem().tasks().len();
    // Jobs of each task each agent has done in the session, and in total.
    let mut done = vec![0u32; n_agents * n_tasks];
    let mut rounds = Vec::new();
    let mut first_tries = Vec::new();
    while let Some(open) = session.current().cloned() {
        let problem = session.problem().clone();
        let schedule = session
            .schedule_of(open.round)
            .expect("the open round's schedule is valid");
        let true_makespan = team.true_makespan(&problem, &schedule);
        // What each person's skills predict without learning across tasks: the
        // estimate from the skill's own prior and history.
        let alone = predictions_alone(session.file(), &problem);
        // The team as it was before the round, for the true means of first tries.
        let team_before = team.clone();
        let observations = if config.replan {
            perform_replanning(&mut team, &mut session, &mut noise)?
        } else {
            team.perform(&problem, &schedule, &mut noise).observations
        };
        let schedule = session
            .schedule_of(open.round)
            .expect("the open round's schedule is valid");
        for (a, list) in schedule.lists().iter().enumerate() {
            let agent = AgentId::from_index(a);
            let others: u32 = done[a * n_tasks..(a + 1) * n_tasks].iter().sum();
            for (position, &job) in list.iter().enumerate() {
                let task = problem.job(job).task;
                let skill = problem.skill(agent, task).expect("a skilled agent");
                if done[a * n_tasks + task.index()] == 0
                    && others > 0
                    && skill.curve.k > 0.0
                    && !list
                        .iter()
                        .take_while(|&&j| j != job)
                        .any(|&j| problem.job(j).task == task)
                {
                    // Its first job of the task this round, after `position` of
                    // other tasks in the round (which count with transfer).
                    let position = position as u32;
                    let true_mean = team_before
                        .mean_after_jobs(
                            &problem.agent(agent).name,
                            &problem.task(task).name,
                            0,
                            position,
                        )
                        .expect("the team has every skill");
                    let predicted_alone = alone.get(&(a, task.index())).map_or(f64::NAN, |c| {
                        c.mean_after(crate::model::effective_practice(
                            f64::from(skill.practice),
                            f64::from(skill.elsewhere) + f64::from(position),
                            skill.transfer,
                        ))
                    });
                    first_tries.push(FirstTry {
                        agent: problem.agent(agent).name.clone(),
                        task: problem.task(task).name.clone(),
                        round: open.round,
                        jobs_before: others,
                        predicted: skill.mean_after_jobs(0, position),
                        predicted_alone,
                        true_mean,
                    });
                }
            }
        }
        for (a, list) in schedule.lists().iter().enumerate() {
            for &job in list {
                done[a * n_tasks + problem.job(job).task.index()] += 1;
            }
        }
        session.record(open.round, &observations)?;
        let recorded = &session.history()[open.round as usize - 1];
        rounds.push(SimulatedRound {
            round: open.round,
            lambda: open.lambda,
            explore: open.explore,
            explored: open.explored.clone(),
            announcement: open.announcement.clone(),
            schedule: recorded.schedule.clone(),
            expected_makespan: open.expected.makespan,
            observations: recorded.times.clone().unwrap_or_default(),
            makespan: recorded.makespan.unwrap_or(f64::NAN),
            true_makespan,
            replans: recorded.replans,
            skills: session.file().skills.clone(),
        });
    }
    Ok(Trace {
        strategy: session.strategy().as_str().into(),
        seed,
        rounds,
        first_tries,
        session,
        team,
    })
}

/// The team performs the open round job by job in time order; whenever a job
/// finishes more than one sd (the estimate's) from its expected duration while
/// jobs remain to start, the session re-plans from that moment, and the jobs
/// not yet started can start no earlier than it. Returns the times with their
/// finishes (so that waiting caused by a re-plan counts in the makespan).
fn perform_replanning(
    team: &mut Team,
    session: &mut Session,
    rng: &mut ChaCha8Rng,
) -> Result<ObservationsFile, InputError> {
    let round = session.round();
    let problem = session.problem().clone();
    let n = problem.jobs().len();
    // (start, duration) of each started job.
    let mut started: Vec<Option<(f64, f64)>> = vec![None; n];
    let mut finish_seen = vec![false; n];
    let mut release = vec![0.0f64; n];
    loop {
        let schedule = session.schedule_of(round).expect("a valid open round");
        let plan = Plan::new(&problem, &schedule);
        let expected = plan.expected_durations();
        let (mut start, mut finish) = (vec![0.0f64; plan.len()], vec![0.0f64; plan.len()]);
        // Times so far: started jobs as they ran, the others at their expected
        // durations, no earlier than their release.
        for s in 0..plan.len() {
            let job = plan.job(s).index();
            let mut t = plan.agent_previous(s).map_or(0.0, |p| finish[p]);
            let (inputs, waits) = plan.predecessors(s);
            for (&p, &w) in inputs.iter().zip(waits) {
                t = t.max(finish[p as usize] + w);
            }
            let (st, d) = match started[job] {
                Some((st, d)) => (st, d),
                None => (t.max(release[job]), expected[s]),
            };
            start[s] = st;
            finish[s] = st + d;
        }
        let next_start = (0..plan.len())
            .filter(|&s| started[plan.job(s).index()].is_none())
            .min_by(|&a, &b| start[a].total_cmp(&start[b]).then(a.cmp(&b)));
        let next_finish = (0..plan.len())
            .filter(|&s| {
                let j = plan.job(s).index();
                started[j].is_some() && !finish_seen[j]
            })
            .min_by(|&a, &b| finish[a].total_cmp(&finish[b]).then(a.cmp(&b)));
        match (next_start, next_finish) {
            (None, None) => {
                let mut durations = vec![0.0; n];
                let mut finishes = vec![0.0; n];
                for (j, run) in started.iter().enumerate() {
                    let (st, d) = run.expect("every job ran");
                    durations[j] = d;
                    finishes[j] = st + d;
                }
                return Ok(observations_of(&problem, &schedule, &durations, &finishes));
            }
            (s, Some(f)) if s.is_none_or(|s| finish[f] <= start[s]) => {
                let job = plan.job(f);
                finish_seen[job.index()] = true;
                let (_, d) = started[job.index()].expect("a started job");
                let late = (d - expected[f]).abs() > plan.sds()[f];
                if late && s.is_some() {
                    let now = finish[f];
                    let progress: Vec<JobProgress> = started
                        .iter()
                        .enumerate()
                        .filter_map(|(j, run)| {
                            run.map(|(st, d)| JobProgress {
                                job: problem.job(JobId::from_index(j)).name.clone(),
                                start: st,
                                duration: (st + d <= now).then_some(d),
                            })
                        })
                        .collect();
                    if session.replan(now, &progress)? {
                        for (j, run) in started.iter().enumerate() {
                            if run.is_none() {
                                release[j] = release[j].max(now);
                            }
                        }
                    }
                }
            }
            (Some(s), _) => {
                let job = plan.job(s);
                let agent = schedule.agent_of(job);
                let (d, _) = team.work(&problem, agent, job, rng);
                started[job.index()] = Some((start[s], d));
            }
            (None, Some(_)) => unreachable!("handled by the arm above"),
        }
    }
}

/// Each non-flat skill's curve estimated from its own state alone (no
/// learning across tasks), for its next repetition, keyed by agent and task index.
fn predictions_alone(
    file: &super::session::SessionFile,
    problem: &crate::model::Problem,
) -> std::collections::HashMap<(usize, usize), crate::model::LearningCurve> {
    let states = super::session::informed_states(
        &file.template,
        &file.skills,
        &crate::learning::PersonEffect::NONE,
    );
    let estimator =
        crate::learning::Estimator::from_name(&file.settings.estimator).unwrap_or_default();
    let config = crate::learning::PosteriorConfig::default();
    let mut out = std::collections::HashMap::new();
    for (i, (entry, state)) in file.skills.iter().zip(states).enumerate() {
        let (Some(state), Some(a), Some(t)) = (
            state,
            problem.agent_by_name(&entry.agent),
            problem.task_by_name(&entry.task),
        ) else {
            continue;
        };
        let p = crate::learning::effective_practice_of(&file.skills, i);
        let e = state.estimate(estimator, p, &config);
        out.insert(
            (a.index(), t.index()),
            crate::model::LearningCurve {
                c: e.theta[0],
                k: e.theta[1],
                beta: e.theta[2],
            },
        );
    }
    out
}
