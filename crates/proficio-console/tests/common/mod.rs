//! What the console's API, page and browser tests and its load benchmark
//! share: the bundled cell, times for a round, the app served on a free
//! loopback port, a reader of the live stream's events, and a team that
//! plays a live round's events.
//!
//! Each test file is its own crate and uses only part of this module, so the
//! rest would be reported as unused there.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use proficio_console::store::{SqliteStore, Store};
use proficio_console::{Config, app};
use serde_json::{Value, json};

pub const LEGO: &str = include_str!("../../../../examples/lego-cell.json");

pub fn lego() -> Value {
    serde_json::from_str(LEGO).unwrap()
}

/// The task of each of the cell's jobs.
pub fn task_of_job() -> HashMap<String, String> {
    lego()["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| {
            (
                j["id"].as_str().unwrap().to_string(),
                j["task"].as_str().unwrap().to_string(),
            )
        })
        .collect()
}

/// One time per job of the view's open round, `seconds(i)` for the i-th, in
/// the schedule's order.
pub fn times_for(view: &Value, seconds: impl Fn(usize) -> Value) -> Value {
    let tasks = task_of_job();
    let mut observations = Vec::new();
    for (agent, jobs) in view["schedule"]["agents"].as_object().unwrap() {
        for job in jobs.as_array().unwrap() {
            let job = job.as_str().unwrap();
            let i = observations.len();
            observations.push(json!({"agent": agent, "task": tasks[job], "job": job,
                                     "duration": seconds(i)}));
        }
    }
    json!({"version": 1, "observations": observations})
}

/// Plausible times for every job of the view's open round.
pub fn good_times(view: &Value) -> Value {
    times_for(view, |i| json!(40.0 + 3.0 * i as f64))
}

pub fn id_of(view: &Value) -> i64 {
    view["id"].as_i64().unwrap()
}

/// A store in a new SQLite file (or the one already at `path`).
pub fn sqlite_store(path: &Path) -> Arc<dyn Store> {
    Arc::new(SqliteStore::open(path).expect("the store opens"))
}

/// Serves the app over `store` on a free loopback port: its base URL and
/// the serving task (abort it to stop).
pub async fn serve(store: Arc<dyn Store>, config: Config) -> (String, tokio::task::JoinHandle<()>) {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let app = app(store, config);
    let task = tokio::spawn(async move {
        axum::serve(listener, app).await.unwrap();
    });
    (base, task)
}

/// The JSON answer of `GET url`.
pub async fn get_json(http: &reqwest::Client, url: &str) -> Value {
    http.get(url).send().await.unwrap().json().await.unwrap()
}

/// Reads Server-Sent Events' `data:` lines from a streaming response, one
/// JSON value an event.
pub struct Events {
    response: reqwest::Response,
    buffer: String,
}

impl Events {
    pub fn new(response: reqwest::Response) -> Events {
        Events {
            response,
            buffer: String::new(),
        }
    }

    /// Opens the stream at `url`: it answers 200 with `text/event-stream`.
    pub async fn open(http: &reqwest::Client, url: &str) -> Events {
        let response = http.get(url).send().await.unwrap();
        assert_eq!(response.status(), reqwest::StatusCode::OK, "{url}");
        assert_eq!(response.headers()["content-type"], "text/event-stream");
        Events::new(response)
    }

    /// The next event's data (keep-alive comments skipped).
    pub async fn next(&mut self) -> Value {
        loop {
            if let Some(end) = self.buffer.find("\n\n") {
                let block: String = self.buffer.drain(..end + 2).collect();
                let data: String = block
                    .lines()
                    .filter_map(|l| l.strip_prefix("data:"))
                    .map(str::trim_start)
                    .collect();
                if !data.is_empty() {
                    return serde_json::from_str(&data).unwrap();
                }
                continue;
            }
            let chunk = self
                .response
                .chunk()
                .await
                .unwrap()
                .expect("the stream stays open");
            self.buffer.push_str(std::str::from_utf8(&chunk).unwrap());
        }
    }
}

/// The predecessors of each of the cell's jobs.
pub fn predecessors_of(job: &str) -> Vec<String> {
    lego()["precedence"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["after"] == job)
        .map(|p| p["before"].as_str().unwrap().to_string())
        .collect()
}

/// A team that follows the live state's plan in a time of its own (the
/// round's clock runs on the server, started a day ago, so that every time
/// the team gives has passed): each job takes `took` seconds where given,
/// otherwise its expected duration when it was last planned; of the running
/// jobs' finishes and the starts of the jobs whose agent is free and whose
/// predecessors have finished, the earliest event comes next, finishes first.
#[derive(Default)]
pub struct Team {
    expected: HashMap<String, f64>,
    took: Vec<(String, f64)>,
    /// The events given so far, in order.
    pub events: Vec<Value>,
}

impl Team {
    /// A team whose listed jobs take the seconds given.
    pub fn taking(took: &[(&str, f64)]) -> Team {
        Team {
            took: took.iter().map(|(j, d)| (j.to_string(), *d)).collect(),
            ..Team::default()
        }
    }

    /// When `job`'s `what` (`start` or `finish`) happened, if it has.
    pub fn at(&self, job: &str, what: &str) -> Option<f64> {
        self.events
            .iter()
            .find(|e| e["job"] == job && e["event"] == what)
            .map(|e| e["at"].as_f64().unwrap())
    }

    /// The next event, `None` when every job has finished.
    pub fn next(&mut self, state: &Value) -> Option<Value> {
        let jobs = state["jobs"].as_array().unwrap();
        for job in jobs.iter().filter(|j| j["state"] == "planned") {
            let d = job["finish"].as_f64().unwrap() - job["start"].as_f64().unwrap();
            self.expected.insert(job["job"].as_str().unwrap().into(), d);
        }
        let latest = self
            .events
            .last()
            .map_or(0.0, |e| e["at"].as_f64().unwrap());
        let mut best: Option<(f64, u8, String)> = None;
        for job in jobs {
            let name = job["job"].as_str().unwrap();
            let agent = &job["agent"];
            let candidate = match job["state"].as_str().unwrap() {
                "started" => {
                    let d = self
                        .took
                        .iter()
                        .find(|(j, _)| j == name)
                        .map_or(self.expected[name], |(_, d)| *d);
                    Some((self.at(name, "start").unwrap() + d, 0))
                }
                "planned" => {
                    let mine = jobs
                        .iter()
                        .filter(|j| j["agent"] == *agent && j["state"] != "planned");
                    let mut free = Some(latest);
                    for j in mine {
                        let f = self.at(j["job"].as_str().unwrap(), "finish");
                        free = free.zip(f).map(|(a, b)| a.max(b));
                    }
                    for p in predecessors_of(name) {
                        free = free.zip(self.at(&p, "finish")).map(|(a, b)| a.max(b));
                    }
                    free.map(|t| (t, 1))
                }
                _ => None,
            };
            if let Some((at, order)) = candidate
                && best.as_ref().is_none_or(|(t, o, _)| (at, order) < (*t, *o))
            {
                best = Some((at, order, name.to_string()));
            }
        }
        let (at, order, job) = best?;
        let event = if order == 0 { "finish" } else { "start" };
        let event = json!({"id": format!("{job}-{event}"), "job": job, "event": event, "at": at});
        self.events.push(event.clone());
        Some(event)
    }
}
