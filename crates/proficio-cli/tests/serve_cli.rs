//! `proficio serve` as a process: the address check, the store's start-up
//! errors, and a kill in the middle of a session (and of a live round)
//! followed by a restart on the same database, on SQLite and on PostgreSQL (a fresh database on the server
//! of `PROFICIO_TEST_POSTGRES`; skipped without it unless
//! `PROFICIO_REQUIRE_POSTGRES` is set).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};

mod common;

use common::scheduled_jobs;
use serde_json::{Value, json};

const LEGO: &str = include_str!("../../../examples/lego-cell.json");

/// Starts the console on a free loopback port; returns it and its address
/// (read from the line it prints when listening).
fn start(db: &str) -> (Child, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_proficio"))
        .args(["serve", "--addr", "127.0.0.1:0", "--db"])
        .arg(db)
        .stderr(Stdio::piped())
        .spawn()
        .expect("proficio runs");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    // Keep reading what it says, so that it never writes to a closed pipe.
    std::thread::spawn(move || std::io::copy(&mut stderr, &mut std::io::sink()));
    let addr = line
        .split("http://")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .unwrap_or_else(|| panic!("no address in `{line}`"))
        .to_string();
    (child, addr)
}

/// One HTTP/1.1 request; the status and the JSON body.
fn request(addr: &str, method: &str, path: &str, body: Option<&Value>) -> (u16, Value) {
    let mut stream = TcpStream::connect(addr).unwrap();
    let body = body.map(Value::to_string).unwrap_or_default();
    write!(
        stream,
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\
         Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut answer = String::new();
    stream.read_to_string(&mut answer).unwrap();
    let status = answer[9..12].parse().unwrap();
    let (_, body) = answer.split_once("\r\n\r\n").unwrap();
    (status, serde_json::from_str(body).unwrap())
}

fn times(view: &Value) -> Value {
    let problem: Value = serde_json::from_str(LEGO).unwrap();
    let observations: Vec<Value> = scheduled_jobs(&problem, &view["schedule"])
        .into_iter()
        .map(|(agent, task, job)| json!({"agent": agent, "task": task, "job": job, "duration": 55.0}))
        .collect();
    json!({"version": 1, "observations": observations})
}

#[test]
fn a_killed_console_restarts_with_everything_committed_sqlite() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("console.db");
    killed_and_restarted(db.to_str().expect("a UTF-8 temporary path"));
}

#[test]
fn a_killed_console_restarts_with_everything_committed_postgres() {
    let test = "a_killed_console_restarts_with_everything_committed_postgres";
    if let Some(db) = proficio_console::store::ScratchDatabase::for_test(test) {
        killed_and_restarted(db.url());
    }
}

fn killed_and_restarted(db: &str) {
    let (mut server, addr) = start(db);
    let problem: Value = serde_json::from_str(LEGO).unwrap();
    let create = json!({"problem": problem, "strategy": "exploit", "rounds": 3, "generations": 3});
    let (status, view) = request(&addr, "POST", "/api/sessions", Some(&create));
    assert_eq!(status, 201, "{view}");
    let path = "/api/sessions/1/rounds/1/times";
    let (status, second) = request(&addr, "POST", path, Some(&times(&view)));
    assert_eq!(status, 200, "{second}");
    server.kill().unwrap(); // SIGKILL: no shutdown, no flush beyond what was committed
    server.wait().unwrap();

    let (mut server, addr) = start(db);
    let (status, got) = request(&addr, "GET", "/api/sessions/1", None);
    assert_eq!(status, 200);
    assert_eq!(got, second);
    let path = "/api/sessions/1/rounds/2/times";
    let (status, third) = request(&addr, "POST", path, Some(&times(&got)));
    assert_eq!(status, 200, "{third}");
    assert_eq!(third["round"], 3);
    // Round 3 runs live: killed after its first event, restarted, resumed.
    let (status, started) = request(
        &addr,
        "POST",
        "/api/sessions/1/rounds/3/start",
        Some(&json!({"ago": 3600})),
    );
    assert_eq!(status, 200, "{started}");
    let fetch = third["schedule"]["agents"]["sawyer"][0].clone();
    let events = "/api/sessions/1/rounds/3/events";
    let first = json!({"id": "k1", "job": fetch, "event": "start", "at": 1.0});
    let (status, live) = request(&addr, "POST", events, Some(&first));
    assert_eq!(status, 200, "{live}");
    server.kill().unwrap();
    server.wait().unwrap();

    let (mut server, addr) = start(db);
    let (status, got) = request(&addr, "GET", "/api/sessions/1/rounds/3/live", None);
    assert_eq!(status, 200, "{got}");
    assert_eq!(got["plan"], live["plan"]);
    let job = got["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|j| j["job"] == fetch)
        .unwrap();
    assert_eq!(
        (&job["state"], &job["start"]),
        (&json!("started"), &json!(1.0))
    );
    let (status, again) = request(&addr, "POST", events, Some(&first));
    assert_eq!(status, 200, "a retried event is applied once: {again}");
    let finish = json!({"id": "k2", "job": fetch, "event": "finish", "at": 21.0});
    let (status, done) = request(&addr, "POST", events, Some(&finish));
    assert_eq!(status, 200, "{done}");
    server.kill().unwrap();
    server.wait().unwrap();
}

/// Runs `proficio serve --addr ADDR --db DB`, which must refuse to start with
/// exit status 2; returns what it printed on stderr.
fn serve_refused(addr: &str, db: &str) -> String {
    let output = Command::new(env!("CARGO_BIN_EXE_proficio"))
        .args(["serve", "--addr", addr, "--db", db])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn serve_refuses_an_open_address_without_a_token() {
    let stderr = serve_refused("0.0.0.0:0", "/nonexistent/never.db");
    assert!(stderr.contains("without --token"), "{stderr}");
}

#[test]
fn serve_names_an_unreachable_database_without_its_password() {
    // Nothing listens on port 1 of loopback: the connection is refused at once.
    let stderr = serve_refused(
        "127.0.0.1:0",
        "postgresql://ann:s3cret@127.0.0.1:1/proficio",
    );
    assert!(
        stderr.contains(
            "cannot connect to PostgreSQL at postgresql://ann:***@127.0.0.1:1/proficio: \
             error connecting to server"
        ),
        "{stderr}"
    );
    assert!(!stderr.contains("s3cret"), "{stderr}");
}
