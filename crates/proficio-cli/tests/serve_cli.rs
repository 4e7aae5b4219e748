//! `proficio serve` as a process: the address check (and an address in use),
//! the store's start-up errors, the token and the store from the environment,
//! a graceful stop on SIGTERM with a request in flight, the request log, and
//! a kill in the middle of a session (and of a live round) followed by a restart on the same
//! database, on SQLite and on PostgreSQL (a fresh database on the server
//! of `PROFICIO_TEST_POSTGRES`; skipped without it unless
//! `PROFICIO_REQUIRE_POSTGRES` is set).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::common;

use common::scheduled_jobs;
use serde_json::{Value, json};

const LEGO: &str = include_str!("../../../examples/lego-cell.json");

/// A running `proficio serve`: the child, its address and what it has
/// printed on stderr so far (a thread keeps reading it, so that the console
/// never writes to a full or closed pipe).
struct Console {
    child: Child,
    addr: String,
    stderr: Arc<Mutex<String>>,
}

impl Console {
    /// What it has printed on stderr so far.
    fn stderr(&self) -> String {
        self.stderr.lock().unwrap().clone()
    }

    /// Waits (at most 60 s) until stderr holds `text`.
    fn wait_for(&self, text: &str) {
        let deadline = Instant::now() + Duration::from_secs(60);
        while !self.stderr().contains(text) {
            assert!(
                Instant::now() < deadline,
                "no `{text}` on stderr:\n{}",
                self.stderr()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Sends SIGTERM, as systemd, Docker and Kubernetes stop a service.
    fn terminate(&self) {
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .expect("kill runs");
        assert!(status.success());
    }

    /// Waits (at most 60 s) for the process to exit; its status.
    fn wait(mut self) -> std::process::ExitStatus {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                panic!("the console did not exit:\n{}", self.stderr());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

/// The binary, with none of the console's variables from the caller's
/// environment.
fn serve_command() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_proficio"));
    command
        .env_remove("PROFICIO_TOKEN")
        .env_remove("PROFICIO_DB")
        .stdin(Stdio::null());
    command
}

/// Starts the console on a free loopback port with `--db DB`.
fn start(db: &str) -> Console {
    start_with(serve_command(), &["--db", db])
}

/// Starts `command serve --addr 127.0.0.1:0 ARGS...` (the command may carry
/// environment variables) and reads its address from the
/// line it prints when listening.
fn start_with(mut command: Command, args: &[&str]) -> Console {
    let mut child = command
        .args(["serve", "--addr", "127.0.0.1:0"])
        .args(args)
        .stderr(Stdio::piped())
        .spawn()
        .expect("proficio runs");
    let mut stderr = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    stderr.read_line(&mut line).unwrap();
    let addr = line
        .split("http://")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .unwrap_or_else(|| panic!("no address in `{line}`"))
        .to_string();
    let collected = Arc::new(Mutex::new(line));
    let sink = collected.clone();
    std::thread::spawn(move || {
        let mut line = String::new();
        while stderr.read_line(&mut line).is_ok_and(|n| n > 0) {
            sink.lock().unwrap().push_str(&line);
            line.clear();
        }
    });
    Console {
        child,
        addr,
        stderr: collected,
    }
}

/// One HTTP/1.1 request; the status and the JSON body.
fn request(addr: &str, method: &str, path: &str, body: Option<&Value>) -> (u16, Value) {
    let body = body.map(Value::to_string).unwrap_or_default();
    let (status, text) = raw_request(addr, method, path, &[], &body);
    (status, serde_json::from_str(&text).unwrap())
}

/// One HTTP/1.1 request with extra header lines; the status and the body.
fn raw_request(
    addr: &str,
    method: &str,
    path: &str,
    headers: &[&str],
    body: &str,
) -> (u16, String) {
    let mut stream = TcpStream::connect(addr).unwrap();
    let mut head = String::new();
    for header in headers {
        head.push_str(header);
        head.push_str("\r\n");
    }
    write!(
        stream,
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n{head}\
         Content-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .unwrap();
    let mut answer = String::new();
    stream.read_to_string(&mut answer).unwrap();
    let status = answer[9..12].parse().unwrap();
    let (_, body) = answer.split_once("\r\n\r\n").unwrap();
    (status, body.to_string())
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
    let mut server = start(db);
    let addr = server.addr.clone();
    let problem: Value = serde_json::from_str(LEGO).unwrap();
    let create = json!({"problem": problem, "strategy": "exploit", "rounds": 3, "generations": 3});
    let (status, view) = request(&addr, "POST", "/api/sessions", Some(&create));
    assert_eq!(status, 201, "{view}");
    let path = "/api/sessions/1/rounds/1/times";
    let (status, second) = request(&addr, "POST", path, Some(&times(&view)));
    assert_eq!(status, 200, "{second}");
    server.child.kill().unwrap(); // SIGKILL: no shutdown, no flush beyond what was committed
    server.child.wait().unwrap();

    let mut server = start(db);
    let addr = server.addr.clone();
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
    server.child.kill().unwrap();
    server.child.wait().unwrap();

    let mut server = start(db);
    let addr = server.addr.clone();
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
    server.child.kill().unwrap();
    server.child.wait().unwrap();
}

/// Runs `proficio serve --addr ADDR --db DB`, which must refuse to start with
/// exit status 2; returns what it printed on stderr.
fn serve_refused(addr: &str, db: &str) -> String {
    let output = serve_command()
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

#[test]
fn an_address_in_use_is_a_clear_refusal_before_the_store_is_touched() {
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("never.db");
    let stderr = serve_refused(&addr, db.to_str().unwrap());
    assert_eq!(
        stderr.trim_end(),
        format!(
            "proficio: error: cannot listen on {addr}: address already in use; is another \
             `proficio serve` running? choose another with --addr"
        )
    );
    assert!(!db.exists(), "the store was created before listening");
}

#[test]
fn the_token_and_the_store_come_from_the_environment_and_flags_win() {
    let dir = tempfile::tempdir().unwrap();
    let from_env = dir.path().join("from-env.db");
    let mut command = serve_command();
    command
        .env("PROFICIO_TOKEN", "env-s3cret")
        .env("PROFICIO_DB", &from_env);
    let console = start_with(command, &[]);
    let problem: Value = serde_json::from_str(LEGO).unwrap();
    let create = json!({"problem": problem, "strategy": "exploit", "rounds": 1, "generations": 3})
        .to_string();
    let (status, _) = raw_request(&console.addr, "POST", "/api/sessions", &[], &create);
    assert_eq!(status, 401, "the environment's token is needed");
    let bearer = ["Authorization: Bearer env-s3cret"];
    let (status, body) = raw_request(&console.addr, "POST", "/api/sessions", &bearer, &create);
    assert_eq!(status, 201, "{body}");
    assert!(from_env.exists(), "the sessions are in PROFICIO_DB");
    assert!(!console.stderr().contains("env-s3cret"));
    console.terminate();
    assert!(console.wait().success());

    // A flag wins over its variable.
    let from_flag = dir.path().join("from-flag.db");
    let mut command = serve_command();
    command
        .env("PROFICIO_TOKEN", "env-s3cret")
        .env("PROFICIO_DB", &from_env);
    let console = start_with(
        command,
        &[
            "--token",
            "flag-s3cret",
            "--db",
            from_flag.to_str().unwrap(),
        ],
    );
    let (status, _) = raw_request(&console.addr, "POST", "/api/sessions", &bearer, &create);
    assert_eq!(status, 401, "the variable's token no longer counts");
    let flag = ["Authorization: Bearer flag-s3cret"];
    let (status, body) = raw_request(&console.addr, "POST", "/api/sessions", &flag, &create);
    assert_eq!(status, 201, "{body}");
    assert!(
        console
            .stderr()
            .contains(&format!("sessions in {}", from_flag.display()))
    );
    console.terminate();
    assert!(console.wait().success());

    // The help says where the secrets may come from, without showing them.
    let help = serve_command()
        .env("PROFICIO_TOKEN", "env-s3cret")
        .args(["serve", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8(help.stdout).unwrap();
    assert!(
        help.contains("PROFICIO_TOKEN") && help.contains("PROFICIO_DB"),
        "{help}"
    );
    assert!(!help.contains("env-s3cret"), "{help}");
}

#[test]
fn sigterm_lets_the_request_in_flight_finish_and_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("console.db");
    let db = db.to_str().unwrap();
    let console = start_with(serve_command(), &["--db", db, "--time-limit", "2"]);
    let addr = console.addr.clone();
    // A create whose round-1 search runs until the two-second limit.
    let problem: Value = serde_json::from_str(LEGO).unwrap();
    let create = json!({"problem": problem, "strategy": "exploit", "rounds": 2,
                        "generations": 10000, "seed": 3});
    let in_flight = std::thread::spawn(move || {
        let started = Instant::now();
        let answer = request(&addr, "POST", "/api/sessions", Some(&create));
        (answer, started.elapsed())
    });
    // The request has reached the server (its search is running) when the
    // signal comes: a connection is accepted at once, and the search takes
    // seconds.
    std::thread::sleep(Duration::from_millis(500));
    console.terminate();
    console.wait_for("SIGTERM: finishing the requests in flight");
    let ((status, view), took) = in_flight.join().unwrap();
    assert_eq!(status, 201, "{view}");
    assert!(
        took > Duration::from_millis(600),
        "the request was not in flight when the signal came ({took:?})"
    );
    assert_eq!(view["round"], 1);
    console.wait_for("POST /api/sessions 201");
    let stderr = console.stderr();
    let status = console.wait();
    assert!(status.success(), "{status}: {stderr}");
    // Nothing is lost: a new console on the same store has the session.
    let console = start(db);
    let (status, got) = request(&console.addr, "GET", "/api/sessions/1", None);
    assert_eq!(status, 200);
    assert_eq!(got, view);
    console.terminate();
    assert!(console.wait().success());
}

#[test]
fn each_request_is_one_line_on_stderr_without_its_query_or_token_and_quiet_silences_them() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("console.db");
    let db = db.to_str().unwrap();
    let console = start_with(serve_command(), &["--db", db, "--token", "s3cret"]);
    let bearer = ["Authorization: Bearer s3cret"];
    let (status, _) = raw_request(&console.addr, "GET", "/api/sessions?key=hush", &bearer, "");
    assert_eq!(status, 200);
    let (status, _) = raw_request(&console.addr, "GET", "/api/sessions/9", &bearer, "");
    assert_eq!(status, 404);
    console.wait_for("GET /api/sessions/9 404");
    let stderr = console.stderr();
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("proficio: GET"))
        .collect();
    assert_eq!(lines.len(), 2, "{stderr}");
    // Method, path, status, milliseconds.
    let words: Vec<&str> = lines[0].split(' ').collect();
    assert_eq!(
        &words[..4],
        ["proficio:", "GET", "/api/sessions", "200"],
        "{stderr}"
    );
    assert!(words[4].parse::<f64>().is_ok_and(|ms| ms >= 0.0) && words[5] == "ms");
    assert!(
        !stderr.contains("hush") && !stderr.contains("s3cret"),
        "{stderr}"
    );
    console.terminate();
    assert!(console.wait().success());

    let console = start_with(serve_command(), &["--db", db, "--quiet"]);
    let (status, _) = raw_request(&console.addr, "GET", "/api/sessions", &[], "");
    assert_eq!(status, 200);
    console.terminate();
    let stderr = console.stderr();
    assert!(console.wait().success());
    assert!(!stderr.contains("GET /api/sessions"), "{stderr}");
}
