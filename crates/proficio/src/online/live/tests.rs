use std::collections::HashMap;

use super::*;
use crate::format::ProblemFile;
use crate::online::session::{SessionConfig, Settings};
use crate::online::strategy::Strategy;

fn lego() -> ProblemFile {
    crate::parse::from_text(crate::bundled::LEGO_CELL).unwrap()
}

fn session_of(template: ProblemFile) -> Session {
    let config = SessionConfig {
        strategy: Strategy::Exploit,
        rounds: 2,
        seed: 4,
        name: None,
        settings: Settings {
            generations: 30,
            ..Settings::default()
        },
    };
    Session::new(template, config).unwrap()
}

/// A session of the LEGO cell and its first round, started at clock 1000.
fn started() -> (Session, LiveRound) {
    let session = session_of(lego());
    let mut live = LiveRound::new(1);
    assert!(live.start(&session, 1000.0).unwrap());
    (session, live)
}

fn event(id: &str, job: &str, kind: EventKind, at: f64) -> EventRequest {
    EventRequest {
        id: id.into(),
        job: job.into(),
        event: kind,
        at: Some(at),
        agent: None,
    }
}

/// Applies an event that must be accepted, and returns what it calls for.
fn ok(live: &mut LiveRound, session: &mut Session, request: EventRequest) -> Decision {
    let now = request.at.unwrap_or(0.0);
    match live.apply(session, &request, now) {
        Ok(Applied::New { decision, .. }) => decision,
        other => panic!("{request:?}: {other:?}"),
    }
}

/// The agent the session's open round gives `job`, and the job's place in its list.
fn placed(session: &Session, job: &str) -> (String, usize) {
    let schedule = session.schedule_of(session.round()).unwrap();
    let id = session.problem().job_by_name(job).unwrap();
    let agent = schedule.agent_of(id);
    (
        session.problem().agent(agent).name.clone(),
        schedule.position_of(id),
    )
}

/// The names of `agent`'s jobs in the open round's plan.
fn list_of(session: &Session, agent: &str) -> Vec<String> {
    let problem = session.problem();
    let schedule = session.schedule_of(session.round()).unwrap();
    schedule
        .jobs_of(problem.agent_by_name(agent).unwrap())
        .iter()
        .map(|&j| problem.job(j).name.clone())
        .collect()
}

/// The predecessors' names of `job`.
fn predecessors(session: &Session, job: &str) -> Vec<String> {
    let problem = session.problem();
    problem
        .predecessors(problem.job_by_name(job).unwrap())
        .iter()
        .map(|&(p, _)| problem.job(p).name.clone())
        .collect()
}

/// The next event of a team that follows the plan: of the running jobs'
/// finishes (each after `took` of it, or as expected) and the starts of the
/// jobs whose agent is free and whose predecessors have finished (at their
/// expected start), the earliest, finishes first.
fn next_event(
    live: &LiveRound,
    session: &Session,
    took: &HashMap<&str, f64>,
) -> Option<EventRequest> {
    let state = live.state(session, 0.0).unwrap();
    let finished = |job: &str| {
        state
            .jobs
            .iter()
            .any(|j| j.job == job && j.state == JobState::Finished)
    };
    let busy = |agent: &str| {
        state
            .jobs
            .iter()
            .any(|j| j.agent == agent && j.state == JobState::Started)
    };
    let mut best: Option<(f64, u8, &LiveJob)> = None;
    for job in &state.jobs {
        let candidate = match job.state {
            JobState::Started => {
                let finish = took
                    .get(job.job.as_str())
                    .map_or(job.finish, |d| job.start + d);
                Some((finish, 0))
            }
            JobState::Planned
                if !busy(&job.agent)
                    && predecessors(session, &job.job).iter().all(|p| finished(p)) =>
            {
                Some((job.start, 1))
            }
            _ => None,
        };
        if let Some((at, order)) = candidate
            && best.is_none_or(|(t, o, _)| (at, order) < (t, o))
        {
            best = Some((at, order, job));
        }
    }
    let (at, order, job) = best?;
    let kind = if order == 0 {
        EventKind::Finish
    } else {
        EventKind::Start
    };
    Some(event(
        &format!("{}-{}", job.job, kind.as_str()),
        &job.job,
        kind,
        at,
    ))
}

/// Runs the rest of the round as [`next_event`] plays it, re-planning when
/// told to; returns the reasons of the re-plans.
fn run_round(
    live: &mut LiveRound,
    session: &mut Session,
    took: &HashMap<&str, f64>,
) -> Vec<String> {
    let mut reasons = Vec::new();
    while let Some(request) = next_event(live, session, took) {
        let at = request.at.unwrap();
        match live.apply(session, &request, at).unwrap() {
            Applied::New {
                decision: Decision::Replan(reason),
                ..
            } => {
                live.replan(session, at, reason.clone()).unwrap();
                reasons.push(reason);
            }
            Applied::New { complete: true, .. } => break,
            other => assert!(matches!(other, Applied::New { .. }), "{other:?}"),
        }
    }
    reasons
}

#[test]
fn a_round_run_from_its_events_is_recorded_as_its_times_and_the_next_is_planned() {
    let (mut session, mut live) = started();
    let reasons = run_round(&mut live, &mut session, &HashMap::new());
    assert!(
        reasons.is_empty(),
        "a round as planned is not re-planned: {reasons:?}"
    );
    let state = live.state(&session, 0.0).unwrap();
    assert!(state.jobs.iter().all(|j| j.state == JobState::Finished));
    let times = live.observations(&session).unwrap();
    assert_eq!(times.observations.len(), session.problem().jobs().len());
    let mut recorded = session.clone();
    live.record(&mut recorded).unwrap();
    assert_eq!(recorded.round(), 2, "the next round is planned");
    // Recording the events is recording their times.
    let mut by_times = session.clone();
    by_times.record(1, &times).unwrap();
    assert_eq!(recorded.to_json(), by_times.to_json());
    let round = &recorded.history()[0];
    let latest = live.events().iter().map(|e| e.at).fold(0.0, f64::max);
    assert_eq!(round.makespan, Some(latest));
    for entry in round.times.as_ref().unwrap() {
        let job = entry.job.as_deref().unwrap();
        let at = |kind| {
            live.events()
                .iter()
                .find(|e| e.job == job && e.event == kind)
                .unwrap()
                .at
        };
        assert_eq!(entry.duration, at(EventKind::Finish) - at(EventKind::Start));
        assert_eq!(entry.finish, Some(at(EventKind::Finish)));
    }
    // The event that completed the round, retried after it was recorded, is
    // a duplicate; any other event is refused.
    let last = live.events().last().unwrap().clone();
    let retry = event(&last.id, &last.job, last.event, last.at);
    assert_eq!(
        live.clone().apply(&mut recorded, &retry, 0.0).unwrap(),
        Applied::Duplicate
    );
    // Once recorded, the live round is no longer open and is shown as it happened.
    let done = live.state(&recorded, 0.0).unwrap();
    assert!(done.recorded);
    assert_eq!(done.end.mean, latest);
    assert!(matches!(
        live.apply(
            &mut recorded,
            &event("x", "build-car#1", EventKind::Start, 1.0),
            1.0
        ),
        Err(LiveError::RoundNotOpen {
            round: 1,
            open: Some(2)
        })
    ));
    // The document reads back as written.
    assert_eq!(LiveRound::from_json(&live.to_json()).unwrap(), live);
}

#[test]
fn the_state_shows_what_happened_and_expects_nothing_before_now() {
    let (mut session, mut live) = started();
    let first = list_of(&session, "sawyer")[0].clone();
    ok(
        &mut live,
        &mut session,
        event("a", &first, EventKind::Start, 5.0),
    );
    ok(
        &mut live,
        &mut session,
        event("b", &first, EventKind::Finish, 30.0),
    );
    let state = live.state(&session, 50.0).unwrap();
    assert_eq!(state.now, 50.0);
    let job = |name: &str| state.jobs.iter().find(|j| j.job == name).unwrap();
    assert_eq!((job(&first).start, job(&first).finish), (5.0, 30.0));
    assert_eq!(job(&first).state, JobState::Finished);
    for j in state.jobs.iter().filter(|j| j.state == JobState::Planned) {
        assert!(
            j.start >= 50.0,
            "{} expected at {} before now",
            j.job,
            j.start
        );
    }
    assert_eq!(state.plan.pinned, std::slice::from_ref(&first));
    // A running job is expected to end after now, whatever its curve says.
    let second = list_of(&session, "sawyer")[1].clone();
    ok(
        &mut live,
        &mut session,
        event("c", &second, EventKind::Start, 50.0),
    );
    let later = live.state(&session, 400.0).unwrap();
    let running = later.jobs.iter().find(|j| j.job == second).unwrap();
    assert_eq!((running.state, running.start), (JobState::Started, 50.0));
    assert!(running.finish >= 400.0, "{running:?}");
    // The clock: elapsed time since the start, never before the latest event.
    assert_eq!(live.elapsed(1100.0), 100.0);
    assert_eq!(live.elapsed(1001.0), 50.0);
}

#[test]
fn a_repeated_id_is_applied_once_and_an_id_reused_for_another_event_is_refused() {
    let (mut session, mut live) = started();
    let first = list_of(&session, "sawyer")[0].clone();
    let start = event("tablet-1", &first, EventKind::Start, 2.0);
    ok(&mut live, &mut session, start.clone());
    let before = (live.to_json(), session.to_json());
    let retried = EventRequest { at: None, ..start };
    assert_eq!(
        live.apply(&mut session, &retried, 9.0).unwrap(),
        Applied::Duplicate
    );
    assert_eq!((live.to_json(), session.to_json()), before);
    let other = event("tablet-1", &first, EventKind::Finish, 9.0);
    let error = live.apply(&mut session, &other, 9.0).unwrap_err();
    assert!(matches!(error, LiveError::IdReused { .. }), "{error}");
    assert!(error.conflicts());
    assert_eq!(live.events().len(), 1);
}

/// Every class of bad event is refused with its own error, and changes nothing.
#[test]
fn every_bad_event_is_refused_and_changes_nothing() {
    let mut template = lego();
    // A wait, so that a start can come too early after its predecessor.
    let car = template
        .precedence
        .iter_mut()
        .find(|p| p.after == "build-car#1")
        .unwrap();
    car.wait = 30.0;
    let fetch_car = car.before.clone();
    let mut session = session_of(template);
    let mut live = LiveRound::new(1);
    let early = event("e0", &fetch_car, EventKind::Start, 0.0);
    assert!(matches!(
        live.apply(&mut session, &early, 0.0),
        Err(LiveError::NotStarted { round: 1 })
    ));
    live.start(&session, 0.0).unwrap();
    assert!(
        !live.start(&session, 99.0).unwrap(),
        "a second start changes nothing"
    );
    assert_eq!(live.origin(), Some(0.0));
    // The robot fetches the car's kit first (out of its planned order: the
    // plan follows), then alex starts the car at 100, sam starts whatever
    // sam was planned to start first, and the robot fetches another kit.
    ok(
        &mut live,
        &mut session,
        event("e1", &fetch_car, EventKind::Start, 10.0),
    );
    ok(
        &mut live,
        &mut session,
        event("e2", &fetch_car, EventKind::Finish, 30.0),
    );
    assert_eq!(
        list_of(&session, "sawyer")[0],
        fetch_car,
        "the plan follows"
    );
    let sams_first = list_of(&session, "sam")[0].clone();
    let sams_fetch = predecessors(&session, &sams_first)[0].clone();
    ok(
        &mut live,
        &mut session,
        event("e3", &sams_fetch, EventKind::Start, 40.0),
    );
    ok(
        &mut live,
        &mut session,
        event("e4", &sams_fetch, EventKind::Finish, 60.0),
    );
    let alex_car = EventRequest {
        agent: Some("alex".into()),
        ..event("e5", "build-car#1", EventKind::Start, 100.0)
    };
    ok(&mut live, &mut session, alex_car);
    assert_eq!(placed(&session, "build-car#1"), ("alex".into(), 0));
    ok(
        &mut live,
        &mut session,
        event("e6", &sams_first, EventKind::Start, 110.0),
    );
    let mut unstarted = list_of(&session, "sawyer")
        .into_iter()
        .filter(|j| live.events().iter().all(|e| &e.job != j));
    let (running, unfetched) = (unstarted.next().unwrap(), unstarted.next().unwrap());
    ok(
        &mut live,
        &mut session,
        event("e7", &running, EventKind::Start, 115.0),
    );
    let waiting_build = session
        .problem()
        .jobs()
        .iter()
        .map(|j| j.name.clone())
        .find(|j| predecessors(&session, j).contains(&running))
        .unwrap();

    let with_agent = |agent: &str, request: EventRequest| EventRequest {
        agent: Some(agent.into()),
        ..request
    };
    let cases: Vec<(EventRequest, &str)> = vec![
        (event("", &unfetched, EventKind::Start, 120.0), "BadId"),
        (event("x\n", &unfetched, EventKind::Start, 120.0), "BadId"),
        (
            event("x", "build-ship#1", EventKind::Start, 120.0),
            "UnknownJob",
        ),
        (
            with_agent("robin", event("x", &unfetched, EventKind::Start, 120.0)),
            "UnknownAgent",
        ),
        (
            with_agent("alex", event("x", &unfetched, EventKind::Start, 120.0)),
            "Unskilled",
        ),
        (
            event("x", &unfetched, EventKind::Start, f64::NAN),
            "NotFinite",
        ),
        (
            event("x", &unfetched, EventKind::Start, f64::INFINITY),
            "NotFinite",
        ),
        (
            event("x", &unfetched, EventKind::Start, -1.0),
            "BeforeRoundStart",
        ),
        (
            event("x", &unfetched, EventKind::Start, 105.0),
            "OutOfOrder",
        ),
        (event("x", &unfetched, EventKind::Start, 130.0), "InFuture"),
        (
            event("x", &fetch_car, EventKind::Start, 120.0),
            "AlreadyStarted",
        ),
        (event("x", &unfetched, EventKind::Start, 120.0), "AgentBusy"),
        (
            event("x", &unfetched, EventKind::Finish, 120.0),
            "FinishBeforeStart",
        ),
        (
            event("x", &fetch_car, EventKind::Finish, 120.0),
            "AlreadyFinished",
        ),
        (
            event("x", &running, EventKind::Finish, 115.0),
            "FinishNotAfterStart",
        ),
        (
            with_agent("sam", event("x", &waiting_build, EventKind::Start, 120.0)),
            "PredecessorRunning",
        ),
        (
            event("x", "build-car#1", EventKind::Start, 120.0),
            "AlreadyStarted",
        ),
        (
            with_agent("alex", event("x", &sams_first, EventKind::Start, 120.0)),
            "AlreadyStarted",
        ),
    ];
    let before = (live.to_json(), session.to_json());
    for (request, class) in cases {
        let error = live.apply(&mut session, &request, 120.0).unwrap_err();
        assert!(
            format!("{error:?}").starts_with(class),
            "{request:?}: {error:?}, expected {class}"
        );
        assert_eq!(
            (live.to_json(), session.to_json()),
            before,
            "{request:?} changed something"
        );
    }
    let fresh = session_of({
        let mut t = lego();
        t.precedence
            .iter_mut()
            .find(|p| p.after == "build-car#1")
            .unwrap()
            .wait = 30.0;
        t
    });
    let mut session = fresh;
    let mut live = LiveRound::new(1);
    live.start(&session, 0.0).unwrap();
    ok(
        &mut live,
        &mut session,
        event("f1", &fetch_car, EventKind::Start, 0.0),
    );
    ok(
        &mut live,
        &mut session,
        event("f2", &fetch_car, EventKind::Finish, 20.0),
    );
    let too_early = with_agent("alex", event("f3", "build-car#1", EventKind::Start, 40.0));
    let error = live.apply(&mut session, &too_early, 40.0).unwrap_err();
    assert!(
        matches!(error, LiveError::BeforeRelease { release, .. } if release == 50.0),
        "{error}"
    );
    assert!(
        !error.conflicts(),
        "a bad time is malformed, not a conflict"
    );
    let at_release = EventRequest {
        at: Some(50.0),
        ..too_early
    };
    ok(&mut live, &mut session, at_release);
    // A live round of another round than the open one.
    let mut other = LiveRound::new(2);
    assert!(matches!(
        other.start(&session, 0.0),
        Err(LiveError::RoundNotOpen {
            round: 2,
            open: Some(1)
        })
    ));
}

#[test]
fn far_is_beyond_a_standard_deviation_and_a_tenth_of_the_expectation() {
    assert!(!is_far(110.0, 100.0, 12.0), "within a standard deviation");
    assert!(is_far(113.0, 100.0, 12.0));
    assert!(is_far(87.0, 100.0, 12.0), "early counts too");
    assert!(
        !is_far(105.0, 100.0, 0.0),
        "a deterministic job within a tenth"
    );
    assert!(is_far(111.0, 100.0, 0.0));
}

#[test]
fn a_late_job_is_re_planned_and_its_agents_remaining_work_moves() {
    let (mut session, mut live) = started();
    let alex = list_of(&session, "alex");
    let (first, rest) = (alex[0].clone(), alex[1..].to_vec());
    assert!(!rest.is_empty());
    // alex's first build takes 1500 s where it was expected to take about 150.
    let took = HashMap::from([(first.as_str(), 1500.0)]);
    let reasons = run_round(&mut live, &mut session, &took);
    assert!(
        reasons
            .first()
            .is_some_and(|r| r.contains(&first) && r.contains("took 1500 s")),
        "{reasons:?}"
    );
    assert!(live.replans()[0].changed, "{:?}", live.replans());
    let moved: Vec<&String> = rest
        .iter()
        .filter(|j| placed(&session, j).0 != "alex")
        .collect();
    assert!(
        !moved.is_empty(),
        "alex's remaining jobs {rest:?} stayed with alex"
    );
    // The jobs that had happened kept their places, and the round records
    // with each job by the agent that did it.
    let round = session.current().unwrap();
    assert_eq!(round.replans as usize, session_changes(&live));
    assert!(round.planned.is_some());
    let mut recorded = session.clone();
    live.record(&mut recorded).unwrap();
    let times = recorded.history()[0].times.clone().unwrap();
    for job in moved {
        let entry = times
            .iter()
            .find(|t| t.job.as_deref() == Some(job.as_str()))
            .unwrap();
        assert_ne!(entry.agent, "alex");
    }
}

/// The schedule changes the live round made: its re-plans that changed
/// something, and the team's departures from the plan (none here).
fn session_changes(live: &LiveRound) -> usize {
    live.replans().iter().filter(|r| r.changed).count()
}

#[test]
fn a_start_that_puts_a_deadline_at_risk_calls_for_a_re_plan() {
    let (mut session, mut live) = started();
    // The robot's kit's fetch is planned first; started at 800 s, the
    // robot's build cannot finish by 900.
    let build = "build-robot#1";
    let fetch = predecessors(&session, build)[0].clone();
    let (fetcher, _) = placed(&session, &fetch);
    let decision = ok(
        &mut live,
        &mut session,
        EventRequest {
            agent: Some(fetcher),
            ..event("late", &fetch, EventKind::Start, 800.0)
        },
    );
    let Decision::Replan(reason) = decision else {
        panic!("no re-plan: {decision:?}");
    };
    assert!(reason.starts_with("deadline 0"), "{reason}");
    let state = live.state(&session, 800.0).unwrap();
    assert!(!state.deadlines[0].met, "{:?}", state.deadlines);
    // The page says which deadline it is.
    assert_eq!(state.deadlines[0].constraint, format!("{build} by 900"));
}

#[test]
fn a_job_started_by_another_agent_or_out_of_order_makes_the_plan_follow() {
    let (mut session, mut live) = started();
    let sawyer = list_of(&session, "sawyer");
    // The robot fetches its second kit first: out of order, the plan follows.
    let decision = ok(
        &mut live,
        &mut session,
        event("a", &sawyer[1], EventKind::Start, 1.0),
    );
    assert_eq!(list_of(&session, "sawyer")[0], sawyer[1]);
    assert_eq!(
        decision,
        Decision::Keep,
        "the same agent out of order needs no search"
    );
    ok(
        &mut live,
        &mut session,
        event("b", &sawyer[1], EventKind::Finish, 21.0),
    );
    // Its build, planned for one person, is started by the other.
    let build = session
        .problem()
        .jobs()
        .iter()
        .map(|j| j.name.clone())
        .find(|j| predecessors(&session, j) == [sawyer[1].clone()])
        .unwrap();
    let (planned, _) = placed(&session, &build);
    let other = if planned == "alex" { "sam" } else { "alex" };
    let decision = ok(
        &mut live,
        &mut session,
        EventRequest {
            agent: Some(other.into()),
            ..event("c", &build, EventKind::Start, 22.0)
        },
    );
    assert_eq!(placed(&session, &build), (other.to_string(), 0));
    let Decision::Replan(reason) = decision else {
        panic!("{decision:?}");
    };
    assert!(
        reason.contains(&format!("`{other}` started `{build}`")),
        "{reason}"
    );
    // The re-plan honours the agent who took it.
    live.replan(&mut session, 22.0, reason).unwrap();
    assert_eq!(placed(&session, &build), (other.to_string(), 0));
    let round = session.current().unwrap();
    assert!(
        round.replans >= 2,
        "both departures count: {}",
        round.replans
    );
}

#[test]
fn a_re_plan_made_for_a_round_that_changed_since_is_refused() {
    let (mut session, mut live) = started();
    let sawyer = list_of(&session, "sawyer");
    let conditioned = live.condition(&session, 0.0).unwrap();
    let best = conditioned.search();
    ok(
        &mut live,
        &mut session,
        event("a", &sawyer[1], EventKind::Start, 1.0),
    );
    let before = (live.to_json(), session.to_json());
    let error = live
        .adopt_replan(&mut session, &conditioned, &best, 1.0, "stale".into())
        .unwrap_err();
    assert!(error.to_string().contains("has changed since"), "{error}");
    assert_eq!((live.to_json(), session.to_json()), before);
}

#[test]
fn an_incomplete_round_cannot_be_recorded() {
    let (mut session, live) = started();
    let before = session.to_json();
    let error = live.record(&mut session).unwrap_err();
    assert!(
        matches!(error, LiveError::Incomplete { round: 1, .. }),
        "{error}"
    );
    assert_eq!(session.to_json(), before);
}

#[test]
fn an_event_reads_from_json_with_its_place_on_errors() {
    let request =
        EventRequest::from_json(r#"{"id": "7", "job": "build-car#1", "event": "finish"}"#).unwrap();
    assert_eq!((request.event, request.at), (EventKind::Finish, None));
    let error = EventRequest::from_json(r#"{"id": "7", "job": "j", "event": "stop"}"#).unwrap_err();
    assert!(
        error
            .to_string()
            .starts_with("event.event: unknown variant `stop`"),
        "{error}"
    );
    let error = EventRequest::from_json(r#"{"id": "7", "job": "j", "event": "start", "by": 1}"#)
        .unwrap_err();
    assert!(error.to_string().contains("unknown field `by`"), "{error}");
}
