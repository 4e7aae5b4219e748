//! The OpenAPI document as a client gets it (`GET /api/openapi.json` of the
//! real app): its shape checked here (every path item has an operation,
//! every operation its answers, every documented route reaches a handler),
//! then the whole of it by a real OpenAPI validator, PyPI's
//! `openapi-spec-validator`, with the API's real answers checked against the
//! document's schemas (`tests/openapi_check.py`).
//!
//! The validator runs in the Python named by `PROFICIO_OPENAPI_PYTHON`
//! (`.ci/openapi-validator` installs it and prints its path), else
//! `python3`. Without it the validator's part says it is skipped and passes,
//! unless `PROFICIO_REQUIRE_OPENAPI_VALIDATOR` is set (as `.ci/run` does),
//! when it fails.

mod common;

use std::path::Path;
use std::process::Command;

use proficio_console::Config;
use reqwest::StatusCode;
use serde_json::{Value, json};

use common::{Events, get_json, good_times, lego, serve, sqlite_store};

/// The operations an OpenAPI path item may hold.
const METHODS: [&str; 8] = [
    "get", "put", "post", "delete", "options", "head", "patch", "trace",
];

fn validator_required() -> bool {
    std::env::var_os("PROFICIO_REQUIRE_OPENAPI_VALIDATOR")
        .is_some_and(|v| !v.is_empty() && v != "0")
}

/// The Python that has the validator, or why there is none.
fn validator_python() -> Result<String, String> {
    let python = std::env::var("PROFICIO_OPENAPI_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = Command::new(&python)
        .args(["-c", "import openapi_spec_validator, jsonschema"])
        .output();
    match probe {
        Ok(output) if output.status.success() => Ok(python),
        Ok(output) => Err(format!(
            "`{python}` has no openapi_spec_validator: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        )),
        Err(e) => Err(format!("cannot run `{python}`: {e}")),
    }
}

/// The validator's Python; `None` (and a line saying the check is
/// skipped) without one, unless it is required, when the test fails.
fn validator_or_skip() -> Option<String> {
    match validator_python() {
        Ok(python) => Some(python),
        Err(why) => {
            assert!(
                !validator_required(),
                "PROFICIO_REQUIRE_OPENAPI_VALIDATOR is set but {why}: run .ci/openapi-validator"
            );
            eprintln!("skipped the validator: {why}; .ci/openapi-validator installs it");
            None
        }
    }
}

/// One answer to check against the document: the operation, the status and
/// the JSON.
struct Answer {
    method: &'static str,
    path: &'static str,
    status: StatusCode,
    body: Value,
}

struct Client {
    base: String,
    http: reqwest::Client,
    answers: Vec<Answer>,
}

impl Client {
    /// Sends a request and keeps its answer for the check, under the
    /// documented operation `path`.
    async fn send(
        &mut self,
        method: &'static str,
        path: &'static str,
        url: &str,
        body: Option<&Value>,
    ) -> Value {
        let mut request = match method {
            "GET" => self.http.get(format!("{}{url}", self.base)),
            _ => self.http.post(format!("{}{url}", self.base)),
        };
        if let Some(body) = body {
            request = request.json(body);
        }
        let response = request.send().await.unwrap();
        let status = response.status();
        let body: Value = response.json().await.unwrap();
        self.answers.push(Answer {
            method,
            path,
            status,
            body: body.clone(),
        });
        body
    }
}

/// The live routes' real answers, on a new session (2): its round 1's state
/// before the start, the start, a job's start and its late finish (which
/// re-plans), a malformed event, a conflicting one, a start of a round that
/// was not run live, and the state with its re-plan. The stream's states are
/// checked through these: its first is the state before the start, and each
/// next is the answer that produced it.
async fn live_answers(client: &mut Client) {
    let body = json!({"problem": lego(), "strategy": "exploit", "rounds": 2,
                      "name": "live", "generations": 3, "seed": 5});
    let view = client
        .send("POST", "/api/sessions", "/api/sessions", Some(&body))
        .await;
    assert_eq!(view["id"], 2);
    let url = format!("{}/api/sessions/2/live/stream", client.base);
    let mut stream = Events::open(&client.http, &url).await;
    let live = "/api/sessions/{id}/rounds/{n}/live";
    let events = "/api/sessions/{id}/rounds/{n}/events";
    let before = client
        .send("GET", live, "/api/sessions/2/rounds/1/live", None)
        .await;
    assert_eq!(before["started"], false);
    assert_eq!(stream.next().await, before, "the stream's first state");
    let started = client
        .send(
            "POST",
            "/api/sessions/{id}/rounds/{n}/start",
            "/api/sessions/2/rounds/1/start",
            Some(&json!({"ago": 3600})),
        )
        .await;
    assert_eq!(stream.next().await, started, "the stream's next state");
    // The robot's first fetch (no predecessor), ten times its 20 s.
    let fetch = view["schedule"]["agents"]["sawyer"][0].clone();
    let url = "/api/sessions/2/rounds/1/events";
    let start = json!({"id": "1", "job": fetch, "event": "start", "at": 10.0});
    client.send("POST", events, url, Some(&start)).await;
    let finish = json!({"id": "2", "job": fetch, "event": "finish", "at": 210.0});
    let finished = client.send("POST", events, url, Some(&finish)).await;
    assert!(
        !finished["replans"].as_array().unwrap().is_empty(),
        "a fetch ten times as long re-plans: {finished}"
    );
    let bad = json!({"id": "3", "job": fetch, "event": "finish", "when": 220.0});
    let refused = client.send("POST", events, url, Some(&bad)).await;
    assert!(
        refused["error"]
            .as_str()
            .unwrap()
            .contains("unknown field `when`"),
        "{refused}"
    );
    let early = json!({"id": "4", "job": "build-robot#1", "event": "finish"});
    client.send("POST", events, url, Some(&early)).await;
    // Session 1's round was recorded from its times, never run live.
    client
        .send(
            "POST",
            "/api/sessions/{id}/rounds/{n}/start",
            "/api/sessions/1/rounds/1/start",
            None,
        )
        .await;
    let after = client
        .send("GET", live, "/api/sessions/2/rounds/1/live", None)
        .await;
    assert_eq!(after["replans"], finished["replans"]);
}

/// Checks the document's shape; the operations as (method, path).
fn check_shape(doc: &Value) -> Vec<(String, String)> {
    assert!(
        doc["openapi"].as_str().unwrap().starts_with("3.1"),
        "{}",
        doc["openapi"]
    );
    let paths = doc["paths"].as_object().expect("paths");
    assert!(!paths.is_empty());
    let mut operations = Vec::new();
    for (path, item) in paths {
        let item = item.as_object().unwrap();
        let methods: Vec<&str> = METHODS
            .into_iter()
            .filter(|m| item.contains_key(*m))
            .collect();
        assert!(!methods.is_empty(), "{path} has no operation");
        for method in methods {
            let responses = item[method]["responses"].as_object();
            assert!(
                responses.is_some_and(|r| !r.is_empty()),
                "{method} {path} has no responses"
            );
            operations.push((method.to_string(), path.clone()));
        }
    }
    operations
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_openapi_document_is_valid_and_describes_the_real_answers() {
    let dir = tempfile::tempdir().unwrap();
    let store = sqlite_store(&dir.path().join("c.db"));
    let (base, task) = serve(store, Config::default()).await;
    let mut client = Client {
        base,
        http: reqwest::Client::new(),
        answers: Vec::new(),
    };
    let doc = get_json(&client.http, &format!("{}/api/openapi.json", client.base)).await;

    let operations = check_shape(&doc);
    // Every route of the API the issue named is there, and no operation is
    // documented that the server does not route: each reaches a handler (an
    // unrouted path answers the fallback's "no such page", an unrouted method 405).
    for path in [
        "/api/sessions",
        "/api/sessions/{id}",
        "/api/sessions/{id}/rounds/{n}/times",
        "/api/sessions/{id}/export.csv",
        "/api/export.csv",
        "/api/sessions/{id}/survey",
        "/api/sessions/{id}/survey.csv",
        "/api/survey.csv",
        "/api/openapi.json",
        "/api/health",
        "/api/sessions/{id}/rounds/{n}/start",
        "/api/sessions/{id}/rounds/{n}/events",
        "/api/sessions/{id}/rounds/{n}/live",
        "/api/sessions/{id}/live/stream",
    ] {
        assert!(doc["paths"][path].is_object(), "{path} is not described");
    }
    for (method, path) in &operations {
        let url = format!(
            "{}{}",
            client.base,
            path.replace("{id}", "999").replace("{n}", "1")
        );
        let request = match method.as_str() {
            "get" => client.http.get(&url),
            "post" => client.http.post(&url).json(&json!({})),
            other => panic!("{other} {path}: an operation the test does not send"),
        };
        let response = request.send().await.unwrap();
        let status = response.status();
        let text = response.text().await.unwrap();
        assert_ne!(status, StatusCode::METHOD_NOT_ALLOWED, "{method} {path}");
        assert!(
            !text.contains("no such page"),
            "{method} {path} is not routed"
        );
    }
    // The limits the document states are the library's and the console's.
    let create = &doc["components"]["schemas"]["CreateRequest"]["properties"];
    assert_eq!(
        create["rounds"]["maximum"],
        json!(proficio_console::MAX_ROUNDS)
    );
    assert_eq!(
        create["generations"]["maximum"],
        json!(proficio_console::MAX_GENERATIONS)
    );
    assert_eq!(
        create["name"]["maxLength"],
        json!(proficio_console::api::MAX_NAME)
    );
    let schemas = &doc["components"]["schemas"];
    assert_eq!(
        schemas["StartRequest"]["properties"]["ago"]["maximum"].as_f64(),
        Some(proficio_console::live::MAX_AGO)
    );
    let event = &schemas["EventRequest"];
    assert_eq!(
        event["properties"]["id"]["maxLength"],
        json!(proficio::online::live::MAX_EVENT_ID)
    );
    // The library refuses an event with a field it does not know, and so
    // does the document.
    assert_eq!(event["additionalProperties"], json!(false), "{event}");
    let stream = &doc["paths"]["/api/sessions/{id}/live/stream"]["get"]["responses"]["200"];
    assert!(
        stream["content"]["text/event-stream"].is_object(),
        "the stream's answer: {stream}"
    );

    // Real answers of every JSON operation, to check against their schemas.
    let body = json!({"problem": lego(), "strategy": "random", "rounds": 1,
                      "name": "openapi", "generations": 3, "seed": 4});
    let view = client
        .send("POST", "/api/sessions", "/api/sessions", Some(&body))
        .await;
    client
        .send("GET", "/api/sessions", "/api/sessions", None)
        .await;
    client
        .send("GET", "/api/sessions/{id}", "/api/sessions/1", None)
        .await;
    let finished = client
        .send(
            "POST",
            "/api/sessions/{id}/rounds/{n}/times",
            "/api/sessions/1/rounds/1/times",
            Some(&good_times(&view)),
        )
        .await;
    assert_eq!(finished["finished"], true);
    client
        .send(
            "POST",
            "/api/sessions/{id}/survey",
            "/api/sessions/1/survey",
            Some(&json!({"person": "alex", "answers": vec![5; 18]})),
        )
        .await;
    client
        .send(
            "GET",
            "/api/sessions/{id}/survey",
            "/api/sessions/1/survey",
            None,
        )
        .await;
    client.send("GET", "/api/health", "/api/health", None).await;
    client
        .send("GET", "/api/sessions/{id}", "/api/sessions/999", None)
        .await;
    client
        .send(
            "POST",
            "/api/sessions",
            "/api/sessions",
            Some(&json!({"problem": lego(), "strategy": "none"})),
        )
        .await;
    live_answers(&mut client).await;
    let statuses: Vec<u16> = client.answers.iter().map(|a| a.status.as_u16()).collect();
    assert_eq!(
        statuses,
        [
            201, 200, 200, 200, 201, 200, 200, 404, 422, // sessions
            201, 200, 200, 200, 200, 422, 409, 404, 200 // live
        ]
    );
    task.abort();

    let Some(python) = validator_or_skip() else {
        return;
    };
    let doc_file = dir.path().join("openapi.json");
    std::fs::write(&doc_file, serde_json::to_string(&doc).unwrap()).unwrap();
    let mut command = Command::new(&python);
    command.arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/openapi_check.py"));
    command.arg(&doc_file);
    for (i, answer) in client.answers.iter().enumerate() {
        let file = dir.path().join(format!("answer-{i}.json"));
        std::fs::write(&file, answer.body.to_string()).unwrap();
        command
            .arg(answer.method)
            .arg(answer.path)
            .arg(answer.status.as_u16().to_string())
            .arg(&file);
    }
    let output = command.output().unwrap();
    let said = format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(output.status.success(), "the validator refused it:\n{said}");
    assert!(said.contains("valid OpenAPI 3.1"), "{said}");
    assert_eq!(
        said.matches("the answer matches its schema").count(),
        client.answers.len(),
        "{said}"
    );
}

/// The checker itself: a document with the fault (a path item with
/// no operation, `summary` and `responses` at its level) is refused, and so
/// is an answer with a field the document does not describe.
#[test]
fn the_checker_refuses_the_old_fault_and_an_undescribed_field() {
    let Some(python) = validator_or_skip() else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let check = |doc: &Value, answers: &[(&str, &Value)]| {
        let doc_file = dir.path().join("doc.json");
        std::fs::write(&doc_file, doc.to_string()).unwrap();
        let mut command = Command::new(&python);
        command
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/openapi_check.py"))
            .arg(&doc_file);
        for (i, (path, body)) in answers.iter().enumerate() {
            let file = dir.path().join(format!("a{i}.json"));
            std::fs::write(&file, body.to_string()).unwrap();
            command.args(["GET", path, "200"]).arg(&file);
        }
        let output = command.output().unwrap();
        (
            output.status.success(),
            String::from_utf8_lossy(&output.stderr).into_owned(),
        )
    };
    let ok = json!({"description": "CSV", "content": {"text/csv": {"schema": {"type": "string"}}}});
    let broken = json!({"openapi": "3.1.0", "info": {"title": "t", "version": "1"},
        "paths": {"/api/survey.csv": {"summary": "CSV", "responses": {"200": ok}}}});
    let (passed, said) = check(&broken, &[]);
    assert!(!passed, "the old fault passed");
    assert!(said.contains("responses"), "{said}");

    let doc = json!({"openapi": "3.1.0", "info": {"title": "t", "version": "1"},
        "paths": {"/x": {"get": {"responses": {"200": {"description": "x", "content":
            {"application/json": {"schema": {"$ref": "#/components/schemas/X"}}}}}}}},
        "components": {"schemas": {"X": {"type": "object", "required": ["a"],
            "properties": {"a": {"type": "integer"}}}}}});
    assert!(check(&doc, &[("/x", &json!({"a": 1}))]).0);
    let (passed, said) = check(&doc, &[("/x", &json!({"a": 1, "b": 2}))]);
    assert!(!passed && said.contains("'b'"), "{said}");
    let (passed, said) = check(&doc, &[("/x", &json!({"a": "one"}))]);
    assert!(!passed && said.contains("at `a`"), "{said}");
}
