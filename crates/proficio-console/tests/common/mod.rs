//! What the console's API and page tests share: the bundled cell, times for
//! a round, the app served on a free loopback port, and a reader of the live
//! stream's events.
//!
//! Each test file is its own crate and uses only part of this module, so the
//! rest would be reported as unused there.
#![allow(dead_code)]

use std::collections::HashMap;
use std::sync::Arc;

use proficio_console::store::Store;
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
