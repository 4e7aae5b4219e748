//! Load benchmark of the console: the real app on a free loopback port with a
//! fresh database of each store (a temporary SQLite file, and a scratch
//! database on the PostgreSQL server whose admin URL is in
//! `PROFICIO_TEST_POSTGRES`, when it is set), driven over HTTP by concurrent
//! clients. `-- --store sqlite` or `-- --store postgres` runs one store only
//! (PostgreSQL then needs the variable).
//!
//! For each store and concurrency (1, 8, 32 clients) a fresh server and database get
//! [`SESSIONS`] sessions of the bundled LEGO cell (searched with
//! [`GENERATIONS`] generations per round). Then each client, on the sessions
//! it owns (session `i` belongs to client `i mod C`, taken in turn), records
//! rounds (`POST /api/sessions/{id}/rounds/{n}/times`, each with every job's
//! time, so every record is valid and answers 200), then reads sessions
//! (`GET /api/sessions/{id}`). Each phase is bounded by a request count and a
//! time cap; the report gives requests per second (requests done over the
//! phase's wall time) and p50/p99 latency (from sending the request to the
//! whole body received, on the client, over loopback).
//!
//! Then, on a fresh server and database of each store, [`LIVE_ROUNDS`] live
//! rounds run at once: each session's round is started a day ago (`ago`), so
//! that its team's times have passed, and a team (`common::Team`: every job
//! in plan order at its expected duration, each agent's jobs in turn after
//! their predecessors) posts one event a second to it
//! (`POST /api/sessions/{id}/rounds/{n}/events` with its `at`), starting the
//! next round when one is recorded. The sessions begin one after another
//! over the time of one round (24 s), then all run together. The report gives the event posts' p50
//! and p99: `event` for those that only apply an event (with the live state
//! they answer), `last` for those that finish a round (which records it and
//! plans the next round, a search).
//!
//! `cargo bench -p proficio-console --bench load` runs it in full (two to
//! three minutes a store in release on 2 cores); without `--bench` (as `cargo
//! test --benches` runs it) a tiny smoke pass checks it works.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use proficio_console::store::{self, ScratchDatabase, Store};
use proficio_console::{Config, app};
use serde_json::{Value, json};

// The tests' helpers: the bundled cell and its job-to-task map.
#[path = "../tests/common/mod.rs"]
mod common;

use common::{LEGO, Team};

/// Sessions per concurrency level.
const SESSIONS: usize = 32;
/// Generations of each round's search (the library's default is 300).
const GENERATIONS: usize = 20;
/// Rounds of each session (more than any session is recorded in the loop).
const ROUNDS: u32 = 20;

/// Live rounds running at once.
const LIVE_ROUNDS: usize = 50;

/// How much one run does.
#[derive(Clone, Copy)]
struct Bounds {
    concurrency: &'static [usize],
    sessions: usize,
    records: usize,
    reads: usize,
    cap: Duration,
    /// Live rounds at once, events each session posts (every round of the
    /// cell has 24: a start and a finish per job), and the time between two
    /// posts of one session.
    live_rounds: usize,
    live_events: usize,
    pace: Duration,
}

const FULL: Bounds = Bounds {
    concurrency: &[1, 8, 32],
    sessions: SESSIONS,
    records: 320,
    reads: 10_000,
    cap: Duration::from_secs(20),
    live_rounds: LIVE_ROUNDS,
    live_events: 72,
    pace: Duration::from_secs(1),
};

const SMOKE: Bounds = Bounds {
    concurrency: &[2],
    sessions: 2,
    records: 2,
    reads: 10,
    cap: Duration::from_secs(5),
    live_rounds: 2,
    live_events: 26,
    pace: Duration::from_millis(10),
};

/// One time per job of the view's open round.
fn times_for(view: &Value, tasks: &HashMap<String, String>) -> String {
    let mut observations = Vec::new();
    for (agent, jobs) in view["schedule"]["agents"].as_object().unwrap() {
        for job in jobs.as_array().unwrap() {
            let job = job.as_str().unwrap();
            let seconds = 40.0 + 3.0 * observations.len() as f64;
            observations
                .push(json!({"agent": agent, "task": tasks[job], "job": job, "duration": seconds}));
        }
    }
    json!({"version": 1, "observations": observations}).to_string()
}

/// Latencies of one operation at one concurrency.
struct Figures {
    latencies: Vec<Duration>,
    wall: Duration,
}

impl Figures {
    fn print(&mut self, store: &str, operation: &str, clients: usize) {
        self.latencies.sort_unstable();
        let n = self.latencies.len();
        if n == 0 {
            println!("{store:<8} {operation:<6} {clients:>7} {n:>8} (none within the cap)");
            return;
        }
        let quantile = |q: f64| {
            let rank = ((q * n as f64).ceil() as usize).clamp(1, n);
            self.latencies[rank - 1]
        };
        let mean = self.latencies.iter().sum::<Duration>() / n as u32;
        println!(
            "{store:<8} {operation:<6} {clients:>7} {n:>8} {:>8.2} s {:>10.0} {:>10} {:>10} {:>10}",
            self.wall.as_secs_f64(),
            n as f64 / self.wall.as_secs_f64(),
            show(quantile(0.50)),
            show(quantile(0.99)),
            show(mean),
        );
    }
}

fn show(d: Duration) -> String {
    let us = d.as_secs_f64() * 1e6;
    if us < 1000.0 {
        format!("{us:.0} µs")
    } else {
        format!("{:.2} ms", us / 1000.0)
    }
}

/// A session a client owns: its id and its latest view.
struct Owned {
    id: i64,
    view: Value,
}

/// The stores the benchmark can run on.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Backend {
    Sqlite,
    Postgres,
}

impl Backend {
    fn name(self) -> &'static str {
        match self {
            Backend::Sqlite => "SQLite",
            Backend::Postgres => "Postgres",
        }
    }
}

/// A fresh database of one store, removed when dropped.
enum Database {
    Sqlite(tempfile::TempDir),
    Postgres(ScratchDatabase),
}

impl Database {
    fn new(backend: Backend, postgres: Option<&str>) -> Database {
        match backend {
            Backend::Sqlite => Database::Sqlite(tempfile::tempdir().unwrap()),
            Backend::Postgres => Database::Postgres(
                ScratchDatabase::create(postgres.expect("an admin URL")).unwrap(),
            ),
        }
    }

    fn spec(&self) -> String {
        match self {
            Database::Sqlite(dir) => dir.path().join("load.db").to_string_lossy().into_owned(),
            Database::Postgres(db) => db.url().to_string(),
        }
    }
}

/// A fresh server on a fresh database, on its own runtime (both cores), as
/// `proficio serve` runs it (the store opened by `store::open` before the
/// runtime starts).
struct Server {
    runtime: tokio::runtime::Runtime,
    base: String,
    _db: Database,
}

impl Server {
    fn start(db: Database) -> Server {
        let store: Arc<dyn Store> = store::open(&db.spec()).unwrap();
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .enable_all()
            .build()
            .unwrap();
        let listener = runtime
            .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
            .unwrap();
        let base = format!("http://{}", listener.local_addr().unwrap());
        runtime.spawn(async move {
            axum::serve(listener, app(store, Config::default()))
                .await
                .unwrap();
        });
        Server {
            runtime,
            base,
            _db: db,
        }
    }

    fn stop(self) {
        // The runtime first: it holds the store, whose connections must close
        // before the scratch database is dropped.
        self.runtime.shutdown_timeout(Duration::from_secs(1));
    }
}

/// Creates `n` sessions of the cell (`explore-exploit`, [`ROUNDS`] rounds,
/// [`GENERATIONS`] generations, session `i` named `{label} {i}` and seeded
/// `i`), in turn: their views.
async fn create_sessions(
    client: &reqwest::Client,
    base: &str,
    n: usize,
    label: &str,
) -> Vec<Value> {
    let lego: Value = serde_json::from_str(LEGO).unwrap();
    let mut views = Vec::with_capacity(n);
    for i in 0..n {
        let body = json!({"problem": lego, "strategy": "explore-exploit", "rounds": ROUNDS,
                          "name": format!("{label} {i}"), "generations": GENERATIONS, "seed": i});
        let response = client
            .post(format!("{base}/api/sessions"))
            .json(&body)
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), 201);
        views.push(response.json().await.unwrap());
    }
    views
}

async fn run_level(base: String, bounds: Bounds, clients: usize) -> (Figures, Figures) {
    let client = reqwest::Client::new();
    let mut owned: Vec<Vec<Owned>> = (0..clients).map(|_| Vec::new()).collect();
    let views = create_sessions(&client, &base, bounds.sessions, "load").await;
    for (i, view) in views.into_iter().enumerate() {
        owned[i % clients].push(Owned {
            id: view["id"].as_i64().unwrap(),
            view,
        });
    }
    // The job-to-task map of the template, to write observations.
    let tasks = Arc::new(common::task_of_job());

    // Records: each client records the open round of its sessions in turn.
    let started = Instant::now();
    let deadline = started + bounds.cap;
    let mut handles = Vec::new();
    for (c, mut mine) in owned.into_iter().enumerate() {
        let (client, base, tasks) = (client.clone(), base.clone(), tasks.clone());
        let quota = bounds.records / clients + usize::from(c < bounds.records % clients);
        handles.push(tokio::spawn(async move {
            let mut latencies = Vec::with_capacity(quota);
            for k in 0..quota {
                if Instant::now() >= deadline {
                    break;
                }
                let n = mine.len();
                let session = &mut mine[k % n];
                let path = format!(
                    "{base}/api/sessions/{}/rounds/{}/times",
                    session.id, session.view["round"]
                );
                let body = times_for(&session.view, &tasks);
                let sent = Instant::now();
                let response = client
                    .post(path)
                    .header("content-type", "application/json")
                    .body(body)
                    .send()
                    .await
                    .unwrap();
                let status = response.status();
                let bytes = response.bytes().await.unwrap();
                latencies.push(sent.elapsed());
                assert_eq!(status, 200, "{}", String::from_utf8_lossy(&bytes));
                session.view = serde_json::from_slice(&bytes).unwrap();
            }
            (latencies, mine)
        }));
    }
    let mut records = Vec::new();
    let mut owned = Vec::new();
    for handle in handles {
        let (latencies, mine) = handle.await.unwrap();
        records.extend(latencies);
        owned.push(mine);
    }
    let records = Figures {
        latencies: records,
        wall: started.elapsed(),
    };

    // Reads: each client reads its sessions in turn.
    let started = Instant::now();
    let deadline = started + bounds.cap;
    let mut handles = Vec::new();
    for (c, mine) in owned.into_iter().enumerate() {
        let (client, base) = (client.clone(), base.clone());
        let quota = bounds.reads / clients + usize::from(c < bounds.reads % clients);
        handles.push(tokio::spawn(async move {
            let paths: Vec<String> = mine
                .iter()
                .map(|s| format!("{base}/api/sessions/{}", s.id))
                .collect();
            let mut latencies = Vec::with_capacity(quota);
            for k in 0..quota {
                if Instant::now() >= deadline {
                    break;
                }
                let sent = Instant::now();
                let response = client.get(&paths[k % paths.len()]).send().await.unwrap();
                let status = response.status();
                let bytes = response.bytes().await.unwrap();
                latencies.push(sent.elapsed());
                assert_eq!(status, 200, "{}", String::from_utf8_lossy(&bytes));
            }
            latencies
        }));
    }
    let mut reads = Vec::new();
    for handle in handles {
        reads.extend(handle.await.unwrap());
    }
    let reads = Figures {
        latencies: reads,
        wall: started.elapsed(),
    };

    (records, reads)
}

/// Posts `body` to `url`: the latency and the answer (which must be 200).
async fn post_timed(client: &reqwest::Client, url: &str, body: &Value) -> (Duration, Value) {
    let sent = Instant::now();
    let response = client.post(url).json(body).send().await.unwrap();
    let status = response.status();
    let bytes = response.bytes().await.unwrap();
    let took = sent.elapsed();
    assert_eq!(status, 200, "{url}: {}", String::from_utf8_lossy(&bytes));
    (took, serde_json::from_slice(&bytes).unwrap())
}

/// What one session's live rounds measured.
#[derive(Default)]
struct LiveFigures {
    /// The posts that only applied an event.
    applied: Vec<Duration>,
    /// The posts that finished a round.
    last: Vec<Duration>,
    /// The re-plans the events made.
    replans: usize,
}

/// One session's live rounds: a day-old start, then its team's events one
/// per `pace` until `events` are posted or `deadline` passes, the next round
/// started whenever one is recorded.
async fn live_session(
    client: reqwest::Client,
    base: String,
    id: i64,
    bounds: Bounds,
    delay: Duration,
    deadline: Instant,
) -> LiveFigures {
    let start = |round: u64| format!("{base}/api/sessions/{id}/rounds/{round}/start");
    let ago = json!({"ago": 86_400});
    let (_, mut state) = post_timed(&client, &start(1), &ago).await;
    let mut team = Team::default();
    let mut figures = LiveFigures::default();
    tokio::time::sleep(delay).await;
    let mut ticks = tokio::time::interval(bounds.pace);
    // The first tick is at once; the rest one pace apart, later ones
    // delayed (not bunched) when a post took longer than the pace.
    ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    for _ in 0..bounds.live_events {
        ticks.tick().await;
        if Instant::now() >= deadline {
            break;
        }
        let round = state["round"].as_u64().unwrap();
        let Some(event) = team.next(&state) else {
            panic!("session {id}: round {round} has no next event: {state}");
        };
        let url = format!("{base}/api/sessions/{id}/rounds/{round}/events");
        let (took, answer) = post_timed(&client, &url, &event).await;
        let replans = |state: &Value| state["replans"].as_array().map_or(0, Vec::len);
        figures.replans += replans(&answer) - replans(&state);
        if answer["recorded"] == true {
            figures.last.push(took);
            // The next round, started a day ago too, with a fresh team.
            (_, state) = post_timed(&client, &start(round + 1), &ago).await;
            team = Team::default();
        } else {
            figures.applied.push(took);
            state = answer;
        }
    }
    figures
}

/// The live phase on a fresh server: [`Bounds::live_rounds`] sessions, each
/// running its rounds live at once. The event posts that only applied an
/// event, those that finished a round, and the re-plans made.
async fn run_live(base: String, bounds: Bounds) -> (Figures, Figures, usize) {
    let client = reqwest::Client::new();
    let ids: Vec<i64> = create_sessions(&client, &base, bounds.live_rounds, "live")
        .await
        .iter()
        .map(|view| view["id"].as_i64().unwrap())
        .collect();
    // The sessions start one after another over the time of one round (a
    // start and a finish per job), as a lab's teams would: started together,
    // every round would end in the same second, each end with its search.
    let round = bounds.pace * 2 * common::task_of_job().len() as u32;
    let started = Instant::now();
    // Long enough for every event at its pace, and a margin for queueing.
    let deadline = started + round + bounds.pace * bounds.live_events as u32 * 2 + bounds.cap;
    let handles: Vec<_> = ids
        .iter()
        .enumerate()
        .map(|(i, &id)| {
            let delay = round * i as u32 / bounds.live_rounds as u32;
            tokio::spawn(live_session(
                client.clone(),
                base.clone(),
                id,
                bounds,
                delay,
                deadline,
            ))
        })
        .collect();
    let mut all = LiveFigures::default();
    for handle in handles {
        let figures = handle.await.unwrap();
        all.applied.extend(figures.applied);
        all.last.extend(figures.last);
        all.replans += figures.replans;
    }
    let wall = started.elapsed();
    (
        Figures {
            latencies: all.applied,
            wall,
        },
        Figures {
            latencies: all.last,
            wall,
        },
        all.replans,
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let bounds = if args.iter().any(|a| a == "--bench") {
        FULL
    } else {
        SMOKE
    };
    let only = args
        .iter()
        .position(|a| a == "--store")
        .map(|i| args.get(i + 1).map(String::as_str));
    let postgres = std::env::var("PROFICIO_TEST_POSTGRES")
        .ok()
        .filter(|url| !url.is_empty());
    let backends = match only {
        None if postgres.is_some() => vec![Backend::Sqlite, Backend::Postgres],
        None => {
            eprintln!("load: PostgreSQL skipped: set PROFICIO_TEST_POSTGRES (see .ci/postgres)");
            vec![Backend::Sqlite]
        }
        Some(Some("sqlite")) => vec![Backend::Sqlite],
        Some(Some("postgres")) if postgres.is_some() => vec![Backend::Postgres],
        Some(Some("postgres")) => {
            eprintln!("load: --store postgres needs PROFICIO_TEST_POSTGRES (see .ci/postgres)");
            std::process::exit(2);
        }
        Some(other) => {
            eprintln!("load: --store takes `sqlite` or `postgres`, found {other:?}");
            std::process::exit(2);
        }
    };
    // The clients on a runtime of their own, sharing the machine with the server.
    let clients = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .unwrap();
    println!(
        "console load, LEGO cell, {} sessions, {GENERATIONS} generations per round",
        bounds.sessions
    );
    println!(
        "{:<8} {:<6} {:>7} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "store", "op", "clients", "requests", "wall", "req/s", "p50", "p99", "mean"
    );
    for &backend in &backends {
        for &c in bounds.concurrency {
            let server = Server::start(Database::new(backend, postgres.as_deref()));
            let (mut records, mut reads) =
                clients.block_on(run_level(server.base.clone(), bounds, c));
            server.stop();
            records.print(backend.name(), "record", c);
            reads.print(backend.name(), "read", c);
        }
    }
    println!(
        "live rounds: {} at once, one event every {:?} each ({} per session at most)",
        bounds.live_rounds, bounds.pace, bounds.live_events
    );
    for &backend in &backends {
        let server = Server::start(Database::new(backend, postgres.as_deref()));
        let (mut applied, mut last, replans) =
            clients.block_on(run_live(server.base.clone(), bounds));
        server.stop();
        applied.print(backend.name(), "event", bounds.live_rounds);
        last.print(backend.name(), "last", bounds.live_rounds);
        println!(
            "{:<8} re-plans made by the events: {replans}",
            backend.name()
        );
    }
}
