//! The online loop: sessions, strategies and the simulated team.

use proficio::format::{ObservationEntry, ObservationsFile, ProblemFile};
use proficio::online::session::Settings;
use proficio::online::simulate::SimulationConfig;
use proficio::online::strategy::{EXPLOITING, OPENING};
use proficio::online::{Session, SessionConfig, Strategy, Team, TeamConfig, simulate};
use proficio::search::greedy::earliest_deadline_first;
use proficio::search::objective::{Objective, Scorer};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const LEGO: &str = include_str!("../../../examples/lego-cell.json");

fn lego() -> ProblemFile {
    proficio::parse::from_text(LEGO).unwrap()
}

/// A quick search: enough for the LEGO cell's 12 jobs.
fn config(strategy: Strategy, rounds: u32, seed: u64) -> SessionConfig {
    SessionConfig {
        strategy,
        rounds,
        seed,
        name: None,
        settings: Settings {
            generations: 60,
            ..Settings::default()
        },
    }
}

fn simulation(strategy: Strategy, team: TeamConfig) -> SimulationConfig {
    SimulationConfig {
        session: config(strategy, 5, 0),
        team,
        replan: false,
        model_transfer: None,
    }
}

#[test]
fn a_session_is_reproducible_from_its_seed() {
    for strategy in Strategy::ALL {
        let config = simulation(strategy, TeamConfig::default());
        let a = simulate(&lego(), &config, 7).unwrap();
        let b = simulate(&lego(), &config, 7).unwrap();
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap(),
            "{strategy:?}"
        );
        let c = simulate(&lego(), &config, 8).unwrap();
        assert_ne!(a.rounds[0].makespan, c.rounds[0].makespan);
    }
}

/// Asserts two documents are equal, showing where they first differ.
fn same(a: &str, b: &str, what: &str) {
    if a != b {
        let at = a.bytes().zip(b.bytes()).take_while(|(x, y)| x == y).count();
        let from = at.saturating_sub(200);
        panic!(
            "{what}: the documents differ at byte {at}:\n{}\n---\n{}",
            &a[from..(at + 100).min(a.len())],
            &b[from..(at + 100).min(b.len())]
        );
    }
}

#[test]
fn a_session_read_back_continues_exactly_as_the_one_in_memory() {
    for strategy in Strategy::ALL {
        let template = lego();
        let mut team = Team::draw(&template, &TeamConfig::default(), 3).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut live = Session::new(template, config(strategy, 4, 5)).unwrap();
        let mut restored: Option<Session> = None;
        for round in 1..=4 {
            let schedule = live.schedule_of(round).unwrap();
            let times = team
                .perform(live.problem(), &schedule, &mut rng)
                .observations;
            live.record(round, &times).unwrap();
            if let Some(r) = restored.as_mut() {
                r.record(round, &times).unwrap();
                same(
                    &r.to_json(),
                    &live.to_json(),
                    &format!("{strategy:?}, round {round}"),
                );
            }
            if round == 2 {
                let text = live.to_json();
                let read = Session::from_json(&text).unwrap();
                same(&read.to_json(), &text, "read back");
                restored = Some(read);
            }
        }
        assert!(live.is_finished());
        assert_eq!(live.history().len(), 4);
    }
}

#[test]
fn announcements_follow_the_study() {
    let trace = simulate(
        &lego(),
        &simulation(Strategy::Annealed, TeamConfig::default()),
        1,
    )
    .unwrap();
    assert_eq!(trace.rounds[0].announcement, OPENING);
    // Annealed weighs diversity in the first half only; the second half exploits.
    let lambdas: Vec<bool> = trace.rounds.iter().map(|r| r.lambda > 0.0).collect();
    assert_eq!(lambdas, [false, true, true, false, false]);
    for r in &trace.rounds[3..] {
        assert!(r.explored.is_empty() && r.announcement == EXPLOITING);
    }
    let exploit = simulate(
        &lego(),
        &simulation(Strategy::Exploit, TeamConfig::default()),
        1,
    )
    .unwrap();
    assert!(
        exploit.rounds[1..]
            .iter()
            .all(|r| r.announcement == EXPLOITING)
    );
    assert!(exploit.rounds.iter().all(|r| r.lambda == 0.0));
}

#[test]
fn the_first_round_splits_the_kits_between_the_people() {
    let session = Session::new(lego(), config(Strategy::ExploreExploit, 5, 0)).unwrap();
    let schedule = &session.current().unwrap().schedule;
    for person in ["alex", "sam"] {
        let kits = schedule
            .agents
            .0
            .iter()
            .find(|(a, _)| a == person)
            .map_or(0, |(_, jobs)| jobs.len());
        assert_eq!(kits, 3, "{person}: {schedule:?}");
    }
    assert_eq!(session.current().unwrap().lambda, 0.0);
}

#[test]
fn exploit_never_picks_a_schedule_worse_by_its_objective_than_the_greedy_start() {
    for seed in 0..4 {
        let template = lego();
        let mut team = Team::draw(&template, &TeamConfig::default(), seed).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut session = Session::new(template, config(Strategy::Exploit, 5, seed)).unwrap();
        let mut scorer = Scorer::default();
        let objective = Objective::default();
        while let Some(open) = session.current().cloned() {
            let problem = session.problem().clone();
            let chosen = session.schedule_of(open.round).unwrap();
            let greedy = earliest_deadline_first(&problem);
            let a = scorer.score(&problem, &chosen, &objective);
            let b = scorer.score(&problem, &greedy, &objective);
            assert!(
                a.rank(&b).is_le(),
                "seed {seed} round {}: {a:?} against the greedy {b:?}",
                open.round
            );
            let times = team.perform(&problem, &chosen, &mut rng).observations;
            session.record(open.round, &times).unwrap();
        }
    }
}

/// Mean absolute error of the sessions' estimated next-repetition means against
/// the hidden truth, over the people's practised skills, before and after.
#[test]
fn the_estimates_approach_the_hidden_truth_over_rounds() {
    let template = lego();
    let mut before = Vec::new();
    let mut after = Vec::new();
    for seed in 0..12 {
        let trace = simulate(
            &template,
            &simulation(Strategy::Exploit, TeamConfig::default()),
            seed,
        )
        .unwrap();
        let last = trace.rounds.last().unwrap();
        for skill in &last.skills {
            if skill.k == 0.0 || skill.practice == 0 {
                continue;
            }
            let truth = trace.team.skill(&skill.agent, &skill.task).unwrap();
            let p = f64::from(skill.practice);
            let estimate = skill.c + skill.k * (-skill.beta * p).exp();
            after.push((estimate - truth.mean_after(p)).abs());
            let prior = template
                .skills
                .iter()
                .find(|s| s.agent == skill.agent && s.task == skill.task)
                .unwrap();
            let guess = prior.c + prior.k * (-prior.beta * p).exp();
            before.push((guess - truth.mean_after(p)).abs());
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let sd = |v: &[f64]| {
        let m = mean(v);
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
    };
    let diffs: Vec<f64> = before.iter().zip(&after).map(|(b, a)| b - a).collect();
    let se = sd(&diffs) / (diffs.len() as f64).sqrt();
    // The prior's error less the estimate's, more than three standard errors above 0.
    assert!(
        mean(&diffs) > 3.0 * se,
        "prior error {:.2} s, estimate error {:.2} s, se of the difference {se:.2}",
        mean(&before),
        mean(&after)
    );
}

fn entry(agent: &str, task: &str, duration: f64, job: Option<&str>) -> ObservationEntry {
    ObservationEntry {
        agent: agent.into(),
        task: task.into(),
        duration,
        job: job.map(Into::into),
        finish: None,
    }
}

/// Round 1's times in the schedule's order (with job names).
fn good_times(session: &Session) -> ObservationsFile {
    let schedule = &session.current().unwrap().schedule;
    let problem = session.problem();
    let mut observations = Vec::new();
    for (agent, jobs) in &schedule.agents.0 {
        for job in jobs {
            let id = problem.job_by_name(job).unwrap();
            let task = &problem.task(problem.job(id).task).name;
            observations.push(entry(agent, task, 60.0, Some(job)));
        }
    }
    ObservationsFile {
        version: 1,
        round: None,
        observations,
    }
}

#[test]
fn bad_times_are_refused_and_leave_the_session_unchanged() {
    let mut session = Session::new(lego(), config(Strategy::Exploit, 3, 0)).unwrap();
    let before = session.to_json();
    let good = good_times(&session);
    let check = |session: &mut Session, round: u32, times: &ObservationsFile, says: &str| {
        let error = session.record(round, times).unwrap_err().to_string();
        assert!(error.contains(says), "expected `{says}` in: {error}");
        assert_eq!(session.to_json(), before);
    };
    let mut missing = good.clone();
    let dropped = missing.observations.pop().unwrap();
    check(
        &mut session,
        1,
        &missing,
        &format!("missing: `{}`", dropped.job.unwrap()),
    );
    let mut negative = good.clone();
    negative.observations[0].duration = -3.0;
    check(&mut session, 1, &negative, "observations[0].duration");
    let mut unknown = good.clone();
    unknown.observations[1].agent = "zoe".into();
    check(&mut session, 1, &unknown, "unknown agent `zoe`");
    let mut twice = good.clone();
    let first = twice.observations[0].clone();
    twice.observations.push(first);
    check(&mut session, 1, &twice, "already has a time");
    let mut elsewhere = good.clone();
    let sam = elsewhere
        .observations
        .iter()
        .position(|o| o.agent == "sam")
        .unwrap();
    elsewhere.observations[sam].agent = "alex".into();
    check(&mut session, 1, &elsewhere, "is on `sam`");
    check(&mut session, 2, &good, "the open round is 1");
    let stated = ObservationsFile {
        round: Some(3),
        ..good.clone()
    };
    check(&mut session, 1, &stated, "for round 3");
    // Without job names, times go to the agent's jobs of the task in order.
    let mut anonymous = good.clone();
    for o in &mut anonymous.observations {
        o.job = None;
    }
    session.record(1, &anonymous).unwrap();
    assert_eq!(session.round(), 2);
    assert!(session.history()[0].makespan.is_some());
}

#[test]
fn a_finished_session_takes_no_more_times() {
    let mut session = Session::new(lego(), config(Strategy::Exploit, 1, 0)).unwrap();
    let times = good_times(&session);
    session.record(1, &times).unwrap();
    assert!(session.is_finished() && session.current().is_none());
    let error = session.record(1, &times).unwrap_err().to_string();
    assert!(error.contains("finished"), "{error}");
}

#[test]
fn the_observed_makespan_follows_the_timing_semantics() {
    let mut session = Session::new(lego(), config(Strategy::Exploit, 2, 0)).unwrap();
    let times = good_times(&session);
    session.record(1, &times).unwrap();
    // Every job took 60 s: the robot fetches six kits back to back (360 s) and
    // each person builds three, the last one starting once the last kit is
    // fetched, unless a person's own chain is longer.
    let schedule = &session.history()[0].schedule;
    let last_fetch = schedule
        .agents
        .0
        .iter()
        .find(|(a, _)| a == "sawyer")
        .unwrap()
        .1
        .len() as f64
        * 60.0;
    assert_eq!(session.history()[0].makespan, Some(last_fetch + 60.0));
}

#[test]
fn a_damaged_session_document_is_refused_with_its_place() {
    let session = Session::new(lego(), config(Strategy::Exploit, 3, 0)).unwrap();
    let text = session.to_json();
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    value["strategy"] = "boldly".into();
    let error = Session::from_json(&value.to_string())
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("strategy") && error.contains("boldly"),
        "{error}"
    );
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    value["history"][0]["schedule"]["agents"]["alex"][0] = "nothing#9".into();
    let error = Session::from_json(&value.to_string())
        .unwrap_err()
        .to_string();
    assert!(error.contains("history[0].schedule"), "{error}");
    let mut value: serde_json::Value = serde_json::from_str(&text).unwrap();
    value["skills"].as_array_mut().unwrap().pop();
    let error = Session::from_json(&value.to_string())
        .unwrap_err()
        .to_string();
    assert!(error.starts_with("skills"), "{error}");
}

/// The LEGO cell with two identical people: sam's skills are alex's.
fn identical_people() -> ProblemFile {
    let mut template = lego();
    let alex: Vec<_> = template
        .skills
        .iter()
        .filter(|s| s.agent == "alex")
        .cloned()
        .collect();
    for skill in template.skills.iter_mut().filter(|s| s.agent == "sam") {
        let twin = alex.iter().find(|a| a.task == skill.task).unwrap();
        (skill.c, skill.k, skill.beta, skill.sd) = (twin.c, twin.k, twin.beta, twin.sd);
    }
    template
}

/// With identical people (no spread around identical priors) there is nothing
/// to find out, and our exploring strategy must not pay for looking: its mean
/// makespan over the rounds (at true mean durations, so that only the
/// schedules differ) exceeds exploit's, paired on the same teams, by no more
/// than three standard errors of the difference.
#[test]
fn with_identical_people_exploring_costs_no_more_than_noise() {
    let template = identical_people();
    let team = TeamConfig {
        spread: 0.0,
        shared: 0.7,
        transfer: 0.0,
    };
    let mean_makespan = |strategy: Strategy, seed: u64| {
        let trace = simulate(&template, &simulation(strategy, team), seed).unwrap();
        trace.rounds.iter().map(|r| r.true_makespan).sum::<f64>() / trace.rounds.len() as f64
    };
    let diffs: Vec<f64> = (0..8)
        .map(|seed| {
            mean_makespan(Strategy::Thompson, seed) - mean_makespan(Strategy::Exploit, seed)
        })
        .collect();
    let n = diffs.len() as f64;
    let mean = diffs.iter().sum::<f64>() / n;
    let sd = (diffs.iter().map(|d| (d - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(
        mean <= 3.0 * sd / n.sqrt(),
        "thompson minus exploit: {mean:.2} s, se {:.2} s ({diffs:?})",
        sd / n.sqrt()
    );
}

/// A deadline no schedule can meet: the round still gets the best schedule,
/// and says which deadline is at risk and by how much.
#[test]
fn a_round_says_which_deadline_is_at_risk_and_by_how_much() {
    let mut template = lego();
    template.deadlines[0].by = Some(150.0);
    let session = Session::new(template, config(Strategy::Exploit, 2, 0)).unwrap();
    let expected = &session.current().unwrap().expected;
    assert!(!expected.robust);
    assert_eq!(expected.at_risk.len(), 1);
    let risk = &expected.at_risk[0];
    assert_eq!(risk.index, 0);
    assert_eq!(risk.constraint, "build-robot#1 by 150");
    assert!(risk.p_miss > risk.share);
    // The robot's kit takes about 20 s and the build about 160 s: far past 150 s.
    let late = risk.late.unwrap();
    assert!(late > 20.0, "late by {late}");
    // A feasible deadline is not at risk.
    let fine = Session::new(lego(), config(Strategy::Exploit, 2, 0)).unwrap();
    assert!(fine.current().unwrap().expected.at_risk.is_empty());
}

/// The study in simulation gives the same sessions whatever the number of threads.
#[test]
fn the_study_is_the_same_on_one_thread_and_on_two() {
    use proficio::online::experiment::{StudyDesign, run_study};
    let design = StudyDesign {
        sessions: 2,
        rounds: 2,
        strategies: Strategy::ALL.to_vec(),
        team: TeamConfig::default(),
        settings: Settings {
            generations: 10,
            ..Settings::default()
        },
        replan: true,
        model_transfer: None,
        seed: 3,
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| run_study(&lego(), &design, &|| {}).unwrap())
    };
    let (one, two) = (run(1), run(2));
    assert_eq!(one.len(), 8);
    assert_eq!(one, two);
}

/// Re-planning a round whose first build ran far over: the jobs that started
/// keep their agent and place, the rest may move, the first plan is kept, and
/// the times are then checked against the re-planned schedule.
#[test]
fn replanning_keeps_what_started_and_moves_the_rest() {
    use proficio::online::session::JobProgress;
    let mut session = Session::new(lego(), config(Strategy::Exploit, 2, 0)).unwrap();
    let before = session.current().unwrap().schedule.clone();
    let lists: Vec<(String, Vec<String>)> = before.agents.0.clone();
    let alex = &lists.iter().find(|(a, _)| a == "alex").unwrap().1;
    let sawyer = &lists.iter().find(|(a, _)| a == "sawyer").unwrap().1;
    // The robot has fetched every kit (20 s each); alex's first build took 600 s.
    let mut progress: Vec<JobProgress> = sawyer
        .iter()
        .enumerate()
        .map(|(i, job)| JobProgress {
            job: job.clone(),
            start: 20.0 * i as f64,
            duration: Some(20.0),
        })
        .collect();
    progress.push(JobProgress {
        job: alex[0].clone(),
        start: 40.0,
        duration: Some(600.0),
    });
    let changed = session.replan(640.0, &progress).unwrap();
    assert!(changed, "a 600 s overrun should move work away from alex");
    let open = session.current().unwrap();
    assert_eq!(open.replans, 1);
    assert_eq!(open.planned.as_ref(), Some(&before));
    let after = &open.schedule.agents.0;
    let list = |agent: &str| &after.iter().find(|(a, _)| a == agent).unwrap().1;
    assert_eq!(list("sawyer"), sawyer, "the fetched kits stay as they ran");
    assert_eq!(list("alex")[0], alex[0], "alex's started build stays first");
    assert!(
        list("alex").len() < alex.len(),
        "alex gives work away: {after:?}"
    );
    // Errors name the place and change nothing.
    let text = session.to_json();
    let unknown = [JobProgress {
        job: "nothing#1".into(),
        start: 0.0,
        duration: None,
    }];
    let error = session.replan(10.0, &unknown).unwrap_err().to_string();
    assert!(error.contains("progress[0].job"), "{error}");
    let future = [JobProgress {
        job: alex[0].clone(),
        start: 50.0,
        duration: None,
    }];
    let error = session.replan(10.0, &future).unwrap_err().to_string();
    assert!(error.contains("progress[0].start"), "{error}");
    assert_eq!(session.to_json(), text);
    // The round's times go to the re-planned schedule.
    let times = good_times(&session);
    session.record(1, &times).unwrap();
    assert_eq!(session.round(), 2);
}

#[test]
fn a_custom_strategy_choosing_the_papers_weight_plans_as_explore_exploit() {
    use proficio::online::RoundChoice;
    let template = lego();
    let mut team = Team::draw(&template, &TeamConfig::default(), 4).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let mut paper = Session::new(template.clone(), config(Strategy::ExploreExploit, 3, 9)).unwrap();
    let mut custom = Session::new(template, config(Strategy::Custom, 3, 9)).unwrap();
    // Round 1 of every strategy exploits; a custom session plans it so too.
    assert_eq!(paper.history()[0], custom.history()[0]);
    for round in 1..=3 {
        if round > 1 {
            custom.choose(RoundChoice::Lambda(50.0)).unwrap();
            assert_eq!(
                custom.current().unwrap(),
                paper.current().unwrap(),
                "round {round}"
            );
        }
        let schedule = paper.schedule_of(round).unwrap();
        let times = team
            .perform(paper.problem(), &schedule, &mut rng)
            .observations;
        paper.record(round, &times).unwrap();
        custom.record(round, &times).unwrap();
    }
    assert!(custom.choose(RoundChoice::Lambda(0.0)).is_err());
    let text = custom.to_json();
    assert!(text.contains("\"strategy\": \"custom\""));
    same(
        &Session::from_json(&text).unwrap().to_json(),
        &text,
        "custom read back",
    );
}

#[test]
fn a_chosen_schedule_is_checked_and_a_bad_one_changes_nothing() {
    use proficio::online::RoundChoice;
    let mut session = Session::new(lego(), config(Strategy::Custom, 2, 1)).unwrap();
    let before = session.to_json();
    // A schedule that leaves a job out is refused with its place.
    let mut bad = session.current().unwrap().schedule.clone();
    let (_, jobs) = bad
        .agents
        .0
        .iter_mut()
        .find(|(_, jobs)| !jobs.is_empty())
        .unwrap();
    let dropped = jobs.pop().unwrap();
    let error = session.choose(RoundChoice::Schedule(bad)).unwrap_err();
    assert!(error.to_string().starts_with("schedule"), "{error}");
    assert!(error.to_string().contains(&dropped), "{error}");
    assert!(session.choose(RoundChoice::Lambda(-1.0)).is_err());
    assert!(session.choose(RoundChoice::Lambda(f64::NAN)).is_err());
    assert_eq!(session.to_json(), before);
    // The earliest-deadline-first schedule is valid; it is run and announced
    // as exploring exactly when it moves a job to another agent.
    let problem = session.problem().clone();
    let start = earliest_deadline_first(&problem);
    let planned = session.schedule_of(1).unwrap();
    let moves = (0..problem.jobs().len())
        .map(proficio::JobId::from_index)
        .any(|j| start.agent_of(j) != planned.agent_of(j));
    session
        .choose(RoundChoice::Schedule(start.to_file(&problem)))
        .unwrap();
    let open = session.current().unwrap();
    assert_eq!(open.schedule, start.to_file(&problem));
    assert_eq!(open.explore, moves);
    assert_eq!(open.round, 1);
}

#[test]
fn skill_progress_is_the_current_estimate_against_the_times_in_order() {
    let mut template = lego();
    // Practice before the session shifts every repetition number.
    let before = template
        .skills
        .iter_mut()
        .find(|s| s.agent == "alex" && s.task == "build-car")
        .unwrap();
    before.practice = 2;
    let mut session = Session::new(template, config(Strategy::Exploit, 2, 0)).unwrap();
    let fresh = session.skill_progress("alex", "build-car").unwrap();
    assert_eq!((fresh.practice_before, fresh.last_repetition()), (2, 2));
    assert!(fresh.observed.is_empty());
    for round in 1..=2 {
        let mut times = good_times(&session);
        for (i, o) in times.observations.iter_mut().enumerate() {
            o.duration = 50.0 + 10.0 * f64::from(round) + i as f64;
        }
        session.record(round, &times).unwrap();
    }
    let people = session.people_progress();
    assert!(people.iter().all(|p| p.agent != "sawyer"), "no robot");
    assert_eq!(people.len(), 12, "two people, six tasks each");
    let mut seen = 0;
    for progress in &people {
        // Every recorded time of the pair, rounds in order, each agent's order within.
        let expected: Vec<(u32, f64)> = session
            .history()
            .iter()
            .flat_map(|r| {
                r.times
                    .iter()
                    .flatten()
                    .filter(|t| t.agent == progress.agent && t.task == progress.task)
                    .map(move |t| (r.round, t.duration))
            })
            .collect();
        let got: Vec<(u32, f64)> = progress
            .observed
            .iter()
            .map(|o| (o.round, o.duration))
            .collect();
        assert_eq!(got, expected, "{} at {}", progress.agent, progress.task);
        for (i, o) in progress.observed.iter().enumerate() {
            assert_eq!(o.repetition, progress.practice_before + i as u32 + 1);
        }
        seen += progress.observed.len();
        // The curve is the session's current skill, whose practice counts every time.
        let problem = session.problem();
        let skill = problem
            .skill(
                problem.agent_by_name(&progress.agent).unwrap(),
                problem.task_by_name(&progress.task).unwrap(),
            )
            .unwrap();
        assert_eq!(
            skill.practice,
            progress.practice_before + progress.observed.len() as u32
        );
        let next = f64::from(progress.last_repetition() + 1);
        assert_eq!(progress.expected(next), skill.mean_of_repetition(0));
        assert_eq!(progress.sd, skill.sd);
    }
    let human_jobs: usize = session
        .history()
        .iter()
        .flat_map(|r| r.times.iter().flatten())
        .filter(|t| t.agent != "sawyer")
        .count();
    assert_eq!(seen, human_jobs);
    let car = session.skill_progress("alex", "build-car").unwrap();
    assert_eq!(car.practice_before, 2);
    assert!(session.skill_progress("zoe", "build-car").is_none());
    assert!(session.skill_progress("alex", "build-rocket").is_none());
}

#[test]
fn a_rounds_observed_timing_is_its_recorded_times() {
    let config = simulation(Strategy::ExploreExploit, TeamConfig::default());
    let trace = simulate(&lego(), &config, 3).unwrap();
    let problem = proficio::Problem::from_file(lego()).unwrap();
    for round in &trace.rounds {
        let schedule = proficio::Schedule::from_file(&problem, &round.schedule).unwrap();
        let plan = proficio::Plan::new(&problem, &schedule);
        let timing = round.observed_timing(&problem, &plan);
        assert!(
            (timing.makespan - round.makespan).abs() < 1e-9,
            "round {}: {} against {}",
            round.round,
            timing.makespan,
            round.makespan
        );
        for o in &round.observations {
            let job = problem.job_by_name(o.job.as_deref().unwrap()).unwrap();
            let finish = o.finish.expect("a simulated round records finishes");
            assert_eq!(timing.finish[job.index()], finish);
            assert!((timing.start[job.index()] - (finish - o.duration)).abs() < 1e-9);
        }
        // Without the finishes, the timing semantics on the durations give the
        // same makespan: nothing re-planned, so nobody waited for anything else.
        let mut bare = round.clone();
        for o in &mut bare.observations {
            o.finish = None;
        }
        let semantics = bare.observed_timing(&problem, &plan).makespan;
        assert!((semantics - round.makespan).abs() < 1e-6, "{semantics}");
    }
}
