//! The console as a client sees it: the real app on a free loopback port,
//! a temporary database, requests over HTTP.

mod common;

use std::sync::Arc;

use proficio_console::store::{self, ScratchDatabase, Store};
use proficio_console::{Config, MAX_BODY};
use reqwest::StatusCode;
use serde_json::{Value, json};

use common::{Events, LEGO, Team, good_times, id_of, lego, predecessors_of, serve, times_for};

/// Every test below runs twice, on each store: `sqlite::NAME` on a
/// temporary SQLite file, `postgres::NAME` on a fresh database of the
/// PostgreSQL server whose admin URL is in `PROFICIO_TEST_POSTGRES` (skipped
/// without it, failed without it when `PROFICIO_REQUIRE_POSTGRES` is set).
macro_rules! on_both_stores {
    ($($test:ident),* $(,)?) => {
        mod sqlite {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn $test() {
                    super::$test(super::Db::sqlite()).await;
                }
            )*
        }
        mod postgres {
            $(
                #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
                async fn $test() {
                    if let Some(db) = super::Db::postgres(stringify!($test)) {
                        super::$test(db).await;
                    }
                }
            )*
        }
    };
}

on_both_stores!(
    a_five_round_session_runs_to_the_end_and_exports,
    random_strategy_is_drawn_seeded_and_recorded,
    stale_and_repeated_submissions_are_refused_and_change_nothing,
    bad_bodies_are_clear_errors_and_store_nothing,
    a_restart_on_the_same_database_loses_nothing_committed,
    fifty_concurrent_clients_each_run_a_session,
    with_a_token_every_write_needs_it,
    pages_escape_a_hostile_name_and_record_a_round_from_the_form,
    the_create_form_takes_the_bundled_cell_or_an_upload,
    every_session_carries_the_servers_search_time_limit,
    the_questionnaire_is_taken_once_per_person_after_the_last_round,
    an_exploring_round_says_which_jobs_moved_and_the_page_shows_them,
    a_live_round_runs_through_the_api_with_a_re_plan_and_is_recorded,
    every_bad_event_is_refused_and_a_repeated_one_applied_once,
    the_stream_delivers_each_new_state_within_a_second,
    a_restart_mid_round_resumes_the_live_round,
);

/// Where a test's sessions are kept; dropped (file or database) with it.
enum Db {
    Sqlite(tempfile::TempDir),
    Postgres(ScratchDatabase),
}

impl Db {
    fn sqlite() -> Db {
        Db::Sqlite(tempfile::tempdir().unwrap())
    }

    fn postgres(test: &str) -> Option<Db> {
        ScratchDatabase::for_test(test).map(Db::Postgres)
    }

    /// What `proficio serve --db` would be given.
    fn spec(&self) -> String {
        match self {
            Db::Sqlite(dir) => dir.path().join("c.db").to_string_lossy().into_owned(),
            Db::Postgres(db) => db.url().to_string(),
        }
    }
}

/// Runs `work` with a store of its own on `db`, off the async threads (the
/// PostgreSQL client blocks), and drops the store there too.
async fn with_store<T: Send + 'static>(
    db: &Db,
    work: impl FnOnce(&dyn Store) -> T + Send + 'static,
) -> T {
    let spec = db.spec();
    tokio::task::spawn_blocking(move || work(&*store::open(&spec).expect("the store opens")))
        .await
        .unwrap()
}

/// The store under test, opened as `proficio serve` opens it.
async fn open_store(db: &Db) -> Arc<dyn Store> {
    let spec = db.spec();
    tokio::task::spawn_blocking(move || store::open(&spec).expect("the store opens"))
        .await
        .unwrap()
}

struct Server {
    base: String,
    client: reqwest::Client,
    task: tokio::task::JoinHandle<()>,
}

impl Server {
    async fn start(db: &Db, config: Config) -> Server {
        let (base, task) = serve(open_store(db).await, config).await;
        Server {
            base,
            client: reqwest::Client::new(),
            task,
        }
    }

    /// Stops serving and drops the app (and with it the store's connection).
    async fn stop(self) {
        self.task.abort();
        let _ = self.task.await;
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    async fn get(&self, path: &str) -> (StatusCode, Value) {
        let response = self.client.get(self.url(path)).send().await.unwrap();
        let status = response.status();
        (status, response.json().await.unwrap())
    }

    async fn post_text(&self, path: &str, body: String) -> (StatusCode, Value) {
        let response = self
            .client
            .post(self.url(path))
            .header("content-type", "application/json")
            .body(body)
            .send()
            .await
            .unwrap();
        let status = response.status();
        (status, response.json().await.unwrap())
    }

    async fn post(&self, path: &str, body: &Value) -> (StatusCode, Value) {
        self.post_text(path, body.to_string()).await
    }

    async fn create(&self, name: &str, strategy: &str, rounds: u32) -> Value {
        self.create_searching(name, strategy, rounds, 3).await
    }

    /// A session whose rounds are searched with `generations` generations.
    async fn create_searching(
        &self,
        name: &str,
        strategy: &str,
        rounds: u32,
        generations: usize,
    ) -> Value {
        let (status, view) = self
            .post(
                "/api/sessions",
                &json!({"problem": lego(), "strategy": strategy, "rounds": rounds,
                        "name": name, "generations": generations, "seed": 7}),
            )
            .await;
        assert_eq!(status, StatusCode::CREATED, "{view}");
        view
    }
}

async fn record(server: &Server, view: &Value) -> (StatusCode, Value) {
    let path = format!(
        "/api/sessions/{}/rounds/{}/times",
        id_of(view),
        view["round"]
    );
    server.post(&path, &good_times(view)).await
}

async fn a_five_round_session_runs_to_the_end_and_exports(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let mut view = server.create("pilot <1>", "explore-exploit", 5).await;
    assert_eq!(view["round"], 1);
    assert_eq!(view["strategy"], "explore-exploit");
    assert_eq!(view["name"], "pilot <1>");
    assert!(view["announcement"].as_str().unwrap().starts_with("Hi."));
    assert_eq!(view["history"].as_array().unwrap().len(), 0);
    for round in 1..=5 {
        let (status, next) = record(&server, &view).await;
        assert_eq!(status, StatusCode::OK, "round {round}: {next}");
        let history = next["history"].as_array().unwrap();
        assert_eq!(history.len(), round);
        let last = &history[round - 1];
        assert_eq!(last["round"], round);
        assert_eq!(last["schedule"], view["schedule"]);
        assert_eq!(last["times"].as_array().unwrap().len(), 12);
        assert!(last["makespan"].as_f64().unwrap() > 0.0);
        if round < 5 {
            assert_eq!(next["round"], round + 1);
            assert!(next["schedule"].is_object());
            assert_eq!(next["finished"], false);
        } else {
            assert_eq!(next["finished"], true);
            assert!(next["schedule"].is_null());
        }
        view = next;
    }
    let (status, got) = server.get(&format!("/api/sessions/{}", id_of(&view))).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(got, view);
    let (status, list) = server.get("/api/sessions").await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(list[0]["finished"], true);

    let csv = server
        .client
        .get(server.url(&format!("/api/sessions/{}/export.csv", id_of(&view))))
        .send()
        .await
        .unwrap();
    assert_eq!(csv.status(), StatusCode::OK);
    let text = csv.text().await.unwrap();
    // The library reads back what the console exports: 5 rounds of 12 jobs.
    let rows = proficio::study::parse_study_csv(&text).expect("a study CSV");
    assert_eq!(rows.len(), 60);
    assert!(rows.iter().all(|r| r.session == "1 pilot <1>"));
    let all = server
        .client
        .get(server.url("/api/export.csv"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert_eq!(all, text);

    server.stop().await;
}

async fn random_strategy_is_drawn_seeded_and_recorded(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let a = server.create("a", "random", 2).await;
    let b = server.create("b", "random", 2).await;
    assert_eq!(a["drawn"], true);
    // The same seed draws the same strategy, and the draw is one of the four.
    assert_eq!(a["strategy"], b["strategy"]);
    let drawn = a["strategy"].as_str().unwrap();
    assert!(proficio::online::Strategy::from_name(drawn).is_some());
    let (_, got) = server.get(&format!("/api/sessions/{}", id_of(&a))).await;
    assert_eq!(
        (got["strategy"].as_str(), got["drawn"].as_bool()),
        (Some(drawn), Some(true))
    );
    let not = server.create("c", "exploit", 2).await;
    assert_eq!(not["drawn"], false);
    server.stop().await;
}

async fn stale_and_repeated_submissions_are_refused_and_change_nothing(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let first = server.create("s", "exploit", 5).await;
    let id = id_of(&first);
    let (status, second) = record(&server, &first).await;
    assert_eq!(status, StatusCode::OK);
    let (_, before) = server.get(&format!("/api/sessions/{id}")).await;

    // The same round again (a repeat), and a round that is not open yet.
    let path = format!("/api/sessions/{id}/rounds/1/times");
    let (status, error) = server.post(&path, &good_times(&first)).await;
    assert_eq!(status, StatusCode::CONFLICT);
    assert!(
        error["error"]
            .as_str()
            .unwrap()
            .contains("round 1 is not open: the open round is 2"),
        "{error}"
    );
    let path = format!("/api/sessions/{id}/rounds/3/times");
    let (status, _) = server.post(&path, &good_times(&second)).await;
    assert_eq!(status, StatusCode::CONFLICT);
    let (_, after) = server.get(&format!("/api/sessions/{id}")).await;
    assert_eq!(after, before);

    // Two clients submitting the open round at once: exactly one wins.
    let path = format!("/api/sessions/{id}/rounds/2/times");
    let body = good_times(&second);
    let (a, b) = tokio::join!(server.post(&path, &body), server.post(&path, &body));
    let mut statuses = [a.0, b.0];
    statuses.sort();
    assert_eq!(
        statuses,
        [StatusCode::OK, StatusCode::CONFLICT],
        "{a:?} {b:?}"
    );
    let (_, now) = server.get(&format!("/api/sessions/{id}")).await;
    assert_eq!(now["round"], 3);
    assert_eq!(now["history"].as_array().unwrap().len(), 2);

    let (status, error) = server
        .post("/api/sessions/99/rounds/1/times", &good_times(&second))
        .await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    assert_eq!(error["error"], "no session `99`");
    let (status, _) = server.get("/api/sessions/abc").await;
    assert_eq!(status, StatusCode::NOT_FOUND);
    server.stop().await;
}

async fn bad_bodies_are_clear_errors_and_store_nothing(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let view = server.create("b", "exploit", 3).await;
    let id = id_of(&view);
    let path = format!("/api/sessions/{id}/rounds/1/times");
    let (_, before) = server.get(&format!("/api/sessions/{id}")).await;

    let expect = |status: StatusCode, body: &Value, want: StatusCode, needle: &str| {
        assert_eq!(status, want, "{needle}: {body}");
        let message = body["error"].as_str().expect("an error message");
        assert!(
            message.contains(needle),
            "`{message}` should contain `{needle}`"
        );
    };

    let (s, b) = server
        .post_text(&path, "{\"version\": 1, \"observ".into())
        .await;
    expect(s, &b, StatusCode::BAD_REQUEST, "invalid JSON");

    let mut missing = good_times(&view);
    let dropped = missing["observations"]
        .as_array_mut()
        .unwrap()
        .pop()
        .unwrap();
    let (s, b) = server.post(&path, &missing).await;
    expect(s, &b, StatusCode::UNPROCESSABLE_ENTITY, "missing:");
    assert!(
        b["error"]
            .as_str()
            .unwrap()
            .contains(dropped["job"].as_str().unwrap())
    );

    let negative = times_for(&view, |i| json!(if i == 4 { -3.0 } else { 50.0 }));
    let text = times_for(&view, |i| if i == 2 { json!("fast") } else { json!(50.0) });
    let mut unknown = good_times(&view);
    unknown["observations"][0]["agent"] = json!("robin");
    for (times, needle) in [
        (negative, "observations[4].duration"),
        (text, "observations[2].duration"),
        (unknown, "unknown agent `robin`"),
    ] {
        let (s, b) = server.post(&path, &times).await;
        expect(s, &b, StatusCode::UNPROCESSABLE_ENTITY, needle);
    }

    let big = format!(
        "{{\"version\": 1, \"pad\": \"{}\"}}",
        "x".repeat(MAX_BODY + 10)
    );
    let (s, b) = server.post_text(&path, big.clone()).await;
    expect(s, &b, StatusCode::PAYLOAD_TOO_LARGE, "larger than");

    let (_, after) = server.get(&format!("/api/sessions/{id}")).await;
    assert_eq!(after, before);

    // Bad creations store no session.
    let (s, b) = server.post_text("/api/sessions", "not json".into()).await;
    expect(s, &b, StatusCode::BAD_REQUEST, "invalid JSON");
    let (s, b) = server.post_text("/api/sessions", big).await;
    expect(s, &b, StatusCode::PAYLOAD_TOO_LARGE, "larger than");
    let mut broken = lego();
    broken["skills"][0]["sd"] = json!(-1.0);
    // A NUL character (which PostgreSQL's text cannot hold) is refused on
    // every store with its place, and so is any control character in a name.
    let mut with_nul = lego();
    with_nul["jobs"][2]["id"] = json!("build\u{0}car#9");
    for (body, needle) in [
        (
            json!({"problem": lego(), "strategy": "greedy"}),
            "unknown strategy `greedy`",
        ),
        (
            json!({"problem": broken, "strategy": "exploit"}),
            "problem: skills[0].sd",
        ),
        (
            json!({"problem": lego(), "strategy": "exploit", "rounds": 0}),
            "rounds",
        ),
        (
            json!({"problem": lego(), "strategy": "exploit", "colour": 1}),
            "colour",
        ),
        (
            json!({"problem": with_nul, "strategy": "exploit"}),
            "problem.jobs[2].id: a NUL",
        ),
        (
            json!({"problem": lego(), "strategy": "exploit", "name": "a\u{0}b"}),
            "name: control characters",
        ),
    ] {
        let (s, b) = server.post("/api/sessions", &body).await;
        expect(s, &b, StatusCode::UNPROCESSABLE_ENTITY, needle);
    }
    let (_, list) = server.get("/api/sessions").await;
    assert_eq!(list.as_array().unwrap().len(), 1);
    server.stop().await;
}

async fn a_restart_on_the_same_database_loses_nothing_committed(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let view = server.create("r", "annealed", 4).await;
    let (status, second) = record(&server, &view).await;
    assert_eq!(status, StatusCode::OK);
    let (status, third) = record(&server, &second).await;
    assert_eq!(status, StatusCode::OK);
    server.stop().await;

    let server = Server::start(&db, Config::default()).await;
    let (status, got) = server.get(&format!("/api/sessions/{}", id_of(&view))).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(got, third);
    // And it continues where it stopped.
    let (status, fourth) = record(&server, &got).await;
    assert_eq!(status, StatusCode::OK, "{fourth}");
    assert_eq!(fourth["round"], 4);
    let new = server.create("after", "exploit", 1).await;
    assert_eq!(id_of(&new), id_of(&view) + 1);
    server.stop().await;
}

/// The issue's bar: this many clients at once, each creating a session and
/// recording its three rounds (one generation a round keeps it quick: the
/// test is of the store and the server under concurrency, not of the search).
const CLIENTS: usize = 50;

async fn fifty_concurrent_clients_each_run_a_session(db: Db) {
    let server = Arc::new(Server::start(&db, Config::default()).await);
    let strategies = ["exploit", "explore-exploit", "annealed", "thompson"];
    let mut clients = Vec::new();
    for c in 0..CLIENTS {
        let server = server.clone();
        clients.push(tokio::spawn(async move {
            let mut view = server
                .create_searching(&format!("client {c}"), strategies[c % 4], 3, 1)
                .await;
            for _ in 0..3 {
                let (status, next) = record(&server, &view).await;
                assert_eq!(status, StatusCode::OK, "client {c}: {next}");
                view = next;
            }
            assert_eq!(view["finished"], true);
            id_of(&view)
        }));
    }
    let mut ids = Vec::new();
    for client in clients {
        ids.push(client.await.expect("a client ran without an error"));
    }
    ids.sort_unstable();
    assert_eq!(ids, (1..=CLIENTS as i64).collect::<Vec<_>>());
    let (_, list) = server.get("/api/sessions").await;
    let list = list.as_array().unwrap();
    assert_eq!(list.len(), CLIENTS);
    assert!(list.iter().all(|s| s["finished"] == true));
    let Ok(server) = Arc::try_unwrap(server) else {
        panic!("every client has finished with the server");
    };
    server.stop().await;
}

async fn with_a_token_every_write_needs_it(db: Db) {
    let config = Config {
        token: Some("s3cret".into()),
        ..Config::default()
    };
    let server = Server::start(&db, config).await;
    let body = json!({"problem": lego(), "strategy": "exploit", "rounds": 2, "generations": 3});
    let send = |token: Option<&str>, path: String, body: Value| {
        let mut request = server.client.post(server.url(&path)).json(&body);
        if let Some(token) = token {
            request = request.bearer_auth(token);
        }
        request.send()
    };
    let refused = send(None, "/api/sessions".into(), body.clone())
        .await
        .unwrap();
    assert_eq!(refused.status(), StatusCode::UNAUTHORIZED);
    let wrong = send(Some("guess"), "/api/sessions".into(), body.clone())
        .await
        .unwrap();
    assert_eq!(wrong.status(), StatusCode::UNAUTHORIZED);
    // Reads need the token too.
    let read = |path: String| {
        server
            .client
            .get(server.url(&path))
            .bearer_auth("s3cret")
            .send()
    };
    let listed = read("/api/sessions".into()).await.unwrap();
    assert_eq!(listed.json::<Value>().await.unwrap(), json!([]));
    let created = send(Some("s3cret"), "/api/sessions".into(), body)
        .await
        .unwrap();
    assert_eq!(created.status(), StatusCode::CREATED);
    let view: Value = created.json().await.unwrap();
    let path = format!("/api/sessions/{}/rounds/1/times", id_of(&view));
    let refused = send(None, path.clone(), good_times(&view)).await.unwrap();
    assert_eq!(refused.status(), StatusCode::UNAUTHORIZED);
    assert!(refused.text().await.unwrap().contains("Bearer"));
    let still = read(format!("/api/sessions/{}", id_of(&view)))
        .await
        .unwrap();
    assert_eq!(still.json::<Value>().await.unwrap()["round"], 1);
    let done = send(Some("s3cret"), path, good_times(&view)).await.unwrap();
    assert_eq!(done.status(), StatusCode::OK);
    // Without it a read is refused, and a page leads to the sign-in (`tests/pages.rs`).
    let anonymous = server
        .client
        .get(server.url("/api/sessions"))
        .send()
        .await
        .unwrap();
    assert_eq!(anonymous.status(), StatusCode::UNAUTHORIZED);
    let page = no_redirect_client()
        .get(server.url("/"))
        .send()
        .await
        .unwrap();
    assert_eq!(page.status(), StatusCode::SEE_OTHER);
    server.stop().await;
}

fn no_redirect_client() -> reqwest::Client {
    reqwest::Client::builder()
        .redirect(reqwest::redirect::Policy::none())
        .build()
        .unwrap()
}

async fn pages_escape_a_hostile_name_and_record_a_round_from_the_form(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let hostile = "<script>alert(\"x\")</script>&'";
    let view = server.create(hostile, "exploit", 2).await;
    let id = id_of(&view);
    let escaped = "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;&amp;'";
    for path in ["/".to_string(), format!("/sessions/{id}")] {
        let html = server
            .client
            .get(server.url(&path))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap();
        assert!(
            !html.contains("<script>"),
            "{path} shows the name unescaped"
        );
        assert!(html.contains(escaped), "{path} does not show the name");
    }
    let html = server
        .client
        .get(server.url(&format!("/sessions/{id}")))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(html.contains("<svg"));
    assert_eq!(html.matches("<rect").count(), 12, "one bar per job");
    assert!(html.contains(view["announcement"].as_str().unwrap()));

    // A bad field comes back with its message beside it, and nothing is stored.
    let no_redirect = reqwest::Client::builder()
        .redirect(reqwest::redirect::Policy::none())
        .build()
        .unwrap();
    let mut fields: Vec<(String, String)> =
        (0..12).map(|i| (format!("t{i}"), "45".into())).collect();
    fields[3].1 = "soon".into();
    let form = format!("/sessions/{id}/rounds/1");
    let response = no_redirect
        .post(server.url(&form))
        .form(&fields)
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::UNPROCESSABLE_ENTITY);
    let html = response.text().await.unwrap();
    assert!(html.contains("id=\"t3\" name=\"t3\" inputmode=\"decimal\" required value=\"soon\"><span class=\"error\">`soon` is not a number of seconds</span>"), "{html}");
    assert!(html.contains("1 time needs fixing"), "{html}");
    fields[3].1 = "-2".into();
    let response = no_redirect
        .post(server.url(&form))
        .form(&fields)
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::UNPROCESSABLE_ENTITY);
    let html = response.text().await.unwrap();
    // The library's message, without its place (the field is the place),
    // and a line at the top that points at the field.
    assert!(
        html.contains("value=\"-2\"><span class=\"error\">-2 is out of range: "),
        "{html}"
    );
    assert!(
        html.contains("Nothing was recorded: 1 time needs fixing. <a href=\"#t3\">"),
        "{html}"
    );
    let (_, still) = server.get(&format!("/api/sessions/{id}")).await;
    assert_eq!(still["round"], 1);

    fields[3].1 = "61.5".into();
    let response = no_redirect
        .post(server.url(&form))
        .form(&fields)
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::SEE_OTHER);
    let (_, next) = server.get(&format!("/api/sessions/{id}")).await;
    assert_eq!(next["round"], 2);
    assert_eq!(next["history"][0]["times"][3]["duration"], 61.5);
    server.stop().await;
}

async fn the_create_form_takes_the_bundled_cell_or_an_upload(db: Db) {
    let server = Server::start(
        &db,
        Config {
            time_limit: 0.5,
            ..Config::default()
        },
    )
    .await;
    let no_redirect = reqwest::Client::builder()
        .redirect(reqwest::redirect::Policy::none())
        .build()
        .unwrap();
    let form = |source: &str, upload: &str| {
        reqwest::multipart::Form::new()
            .text("name", "from the form")
            .text("source", source.to_string())
            .text("strategy", "exploit")
            .text("rounds", "1")
            .part(
                "problem",
                reqwest::multipart::Part::text(upload.to_string()).file_name("p.json"),
            )
    };
    let bad = no_redirect
        .post(server.url("/sessions"))
        .multipart(form("upload", "{\"version\": 1}"))
        .send()
        .await
        .unwrap();
    assert_eq!(bad.status(), StatusCode::UNPROCESSABLE_ENTITY);
    assert!(
        bad.text()
            .await
            .unwrap()
            .contains("class=\"error\">problem:")
    );
    let (_, list) = server.get("/api/sessions").await;
    assert_eq!(list, json!([]));
    // The form's sessions use the default generations: the time limit keeps it short.
    let made = no_redirect
        .post(server.url("/sessions"))
        .multipart(form("upload", LEGO))
        .send()
        .await
        .unwrap();
    assert_eq!(made.status(), StatusCode::SEE_OTHER);
    assert_eq!(made.headers()["location"], "/sessions/1");
    let (_, list) = server.get("/api/sessions").await;
    assert_eq!(list[0]["name"], "from the form");
    server.stop().await;
}

async fn every_session_carries_the_servers_search_time_limit(db: Db) {
    let config = Config {
        time_limit: 0.25,
        ..Config::default()
    };
    let server = Server::start(&db, config).await;
    let view = server.create("limited", "thompson", 2).await;
    // The stored document is the library's session, with the limit in its settings.
    let id = id_of(&view);
    let stored = with_store(&db, move |store| store.get(id).unwrap().unwrap()).await;
    let session = proficio::online::Session::from_json(&stored.document).unwrap();
    assert_eq!(session.file().settings.time_limit, Some(0.25));
    assert_eq!(session.file().settings.generations, 3);
    assert_eq!(session.file().name.as_deref(), Some("limited"));
    server.stop().await;
}

async fn the_questionnaire_is_taken_once_per_person_after_the_last_round(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let view = server.create("q", "exploit", 1).await;
    let id = id_of(&view);
    let path = format!("/api/sessions/{id}/survey");
    let answers: Vec<i64> = (0..18).map(|i| i % 7 + 1).collect();

    // Before the last round is recorded the questionnaire is refused.
    let (status, body) = server
        .post(&path, &json!({"person": "alex", "answers": answers}))
        .await;
    assert_eq!(status, StatusCode::CONFLICT, "{body}");
    assert!(body["error"].as_str().unwrap().contains("round 1 of 1"));
    let (status, finished) = record(&server, &view).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(finished["finished"], true);

    // Bad bodies: each a clear 4xx that names the place, nothing stored.
    let mut too_high = answers.clone();
    too_high[12] = 8;
    let cases = [
        (
            json!({"person": "robot", "answers": answers}),
            "not a person",
        ),
        (json!({"person": "alex", "answers": [4, 4]}), "expected 18"),
        (
            json!({"person": "alex", "answers": too_high}),
            "answers[12] (item 13)",
        ),
        (
            json!({"person": "alex", "answers": vec!["4"; 18]}),
            "answers[0] (item 1)",
        ),
        (
            json!({"person": "alex", "answers": answers, "extra": 1}),
            "unknown field",
        ),
    ];
    for (body, expected) in cases {
        let (status, answer) = server.post(&path, &body).await;
        assert_eq!(
            status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{body} -> {answer}"
        );
        let message = answer["error"].as_str().unwrap();
        assert!(message.contains(expected), "{message}");
    }
    let (status, _) = server.post_text(&path, "{\"person\":".into()).await;
    assert_eq!(status, StatusCode::BAD_REQUEST);
    let (_, stored) = server.get(&path).await;
    assert_eq!(stored, json!([]));

    // Answered: 201 with the scale scores; a second answer is refused.
    let (status, saved) = server
        .post(&path, &json!({"person": "alex", "answers": answers}))
        .await;
    assert_eq!(status, StatusCode::CREATED, "{saved}");
    let expected =
        proficio::survey::score(&proficio::survey::Answers::new(answers.clone()).unwrap());
    assert_eq!(saved["scores"]["trust"].as_f64().unwrap(), expected.trust);
    assert_eq!(saved["answers"], json!(answers));
    let (status, again) = server
        .post(&path, &json!({"person": "alex", "answers": vec![7; 18]}))
        .await;
    assert_eq!(status, StatusCode::CONFLICT, "{again}");
    let (_, stored) = server.get(&path).await;
    assert_eq!(stored, json!([saved]));
    let (status, _) = server.get("/api/sessions/99/survey").await;
    assert_eq!(status, StatusCode::NOT_FOUND);

    // The exports: one row per person, scores then raw answers.
    for url in [
        format!("/api/sessions/{id}/survey.csv"),
        "/api/survey.csv".into(),
    ] {
        let response = server.client.get(server.url(&url)).send().await.unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        let text = response.text().await.unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(lines[0].starts_with("session,strategy,person,fluency,trust,difficulty,q1"));
        let row: Vec<&str> = lines[1].split(',').collect();
        assert_eq!(&row[..3], ["1 q", "exploit", "alex"]);
        let trust: f64 = row[4].parse().unwrap();
        assert!((trust - expected.trust).abs() < 1e-4);
    }
    server.stop().await;
}

/// An explore-exploit session moves kits by round 3, says "mix it up" exactly
/// in the rounds whose `explored` is not empty, and its page names the jobs
/// moved and the person each went to.
async fn an_exploring_round_says_which_jobs_moved_and_the_page_shows_them(db: Db) {
    const EXPLORING: &str = proficio::online::strategy::EXPLORING;
    let server = Server::start(&db, Config::default()).await;
    let mut view = server
        .create_searching("explorers", "explore-exploit", 4, 60)
        .await;
    assert_eq!(view["explored"], json!([]));
    let mut moved_by_round_three = false;
    for round in 1..=2 {
        let (status, next) = record(&server, &view).await;
        assert_eq!(status, StatusCode::OK, "{next}");
        view = next;
        let explored: Vec<String> = view["explored"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_str().unwrap().to_string())
            .collect();
        let said = view["announcement"].as_str().unwrap();
        assert_eq!(
            said == EXPLORING,
            !explored.is_empty(),
            "round {}",
            round + 1
        );
        let page = server
            .client
            .get(server.url(&format!("/sessions/{}", id_of(&view))))
            .send()
            .await
            .unwrap()
            .text()
            .await
            .unwrap();
        assert_eq!(
            page.contains("Moved by exploring"),
            !explored.is_empty(),
            "{page}"
        );
        for job in &explored {
            // Each moved job is named, with the person whose lane it is on now.
            let agent = view["schedule"]["agents"]
                .as_object()
                .unwrap()
                .iter()
                .find(|(_, jobs)| jobs.as_array().unwrap().iter().any(|j| j == job))
                .map(|(agent, _)| agent.clone())
                .unwrap();
            assert!(page.contains(&format!("<b>{job}</b> to {agent}")), "{page}");
        }
        moved_by_round_three |= !explored.is_empty();
        // The recorded round keeps what its exploring moved.
        let recorded = &view["history"][round - 1];
        assert!(recorded["explored"].is_array());
    }
    assert!(
        moved_by_round_three,
        "explore-exploit moved nothing by round 3"
    );
    server.stop().await;
}

/// What has happened in a live state: each job's agent and state, and its
/// times where they happened (expected times move with the clock).
fn happened(state: &Value) -> Vec<Value> {
    state["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| match j["state"].as_str().unwrap() {
            "planned" => json!([j["job"], j["agent"], "planned"]),
            "started" => json!([j["job"], j["agent"], "started", j["start"]]),
            _ => json!([j["job"], j["agent"], "finished", j["start"], j["finish"]]),
        })
        .collect()
}

/// Posts the team's events to round 1 of session `id` until the round is
/// recorded or `limit` events are posted; returns the last state.
async fn play(server: &Server, id: i64, team: &mut Team, mut state: Value, limit: usize) -> Value {
    for _ in 0..limit {
        let Some(event) = team.next(&state) else {
            break;
        };
        let (status, next) = server
            .post(&format!("/api/sessions/{id}/rounds/1/events"), &event)
            .await;
        assert_eq!(status, StatusCode::OK, "{event}: {next}");
        state = next;
        if state["recorded"] == true {
            break;
        }
    }
    state
}

/// A session of the cell searched with 30 generations a round, and its
/// first round's clock started a day ago (so that every event's time, in
/// seconds from the round's start, has passed).
async fn live_session(server: &Server) -> (i64, Value) {
    let view = server.create_searching("live", "exploit", 2, 30).await;
    let id = id_of(&view);
    let (status, state) = server
        .post(
            &format!("/api/sessions/{id}/rounds/1/start"),
            &json!({"ago": 86400}),
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{state}");
    (id, state)
}

async fn a_live_round_runs_through_the_api_with_a_re_plan_and_is_recorded(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let view = server.create_searching("live", "exploit", 2, 30).await;
    let id = id_of(&view);
    let (status, state) = server
        .get(&format!("/api/sessions/{id}/rounds/1/live"))
        .await;
    assert_eq!(status, StatusCode::OK, "{state}");
    assert_eq!(
        (state["session"].as_i64(), &state["started"]),
        (Some(id), &json!(false))
    );
    assert_eq!(state["plan"]["agents"], view["schedule"]["agents"]);
    let (_, state) = live_session_started(&server, id).await;
    assert_eq!(state["started"], true);
    // The answer is the state on the clock just started, a day ago: now, and
    // every job after it.
    let now = state["now"].as_f64().unwrap();
    assert!(now >= 86400.0, "{state}");
    for job in state["jobs"].as_array().unwrap() {
        assert!(job["start"].as_f64().unwrap() >= now, "{job}");
    }
    // alex's first job takes 1500 s, ten times its expectation.
    let alex: Vec<String> = view["schedule"]["agents"]["alex"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j.as_str().unwrap().to_string())
        .collect();
    let mut team = Team::taking(&[(alex[0].as_str(), 1500.0)]);
    let state = play(&server, id, &mut team, state, 100).await;
    assert_eq!(state["recorded"], true, "{state}");
    let posted = team.events;
    assert_eq!(posted.len(), 2 * state["jobs"].as_array().unwrap().len());
    let replans = state["replans"].as_array().unwrap();
    assert!(
        replans.iter().any(|r| r["changed"] == true
            && r["reason"]
                .as_str()
                .unwrap()
                .contains(&format!("`{}` took 1500 s", alex[0]))),
        "{replans:?}"
    );
    let moved: Vec<&String> = alex[1..]
        .iter()
        .filter(|j| {
            !state["plan"]["agents"]["alex"]
                .as_array()
                .unwrap()
                .contains(&json!(j))
        })
        .collect();
    assert!(
        !moved.is_empty(),
        "alex kept {:?}: {}",
        &alex[1..],
        state["plan"]
    );
    // The round was recorded from the events, and the next one planned.
    let (_, session) = server.get(&format!("/api/sessions/{id}")).await;
    assert_eq!(session["round"], 2);
    let times = session["history"][0]["times"].as_array().unwrap();
    for time in times {
        let job = time["job"].as_str().unwrap();
        let at = |what: &str| {
            posted
                .iter()
                .find(|e| e["job"] == job && e["event"] == what)
                .unwrap()["at"]
                .as_f64()
                .unwrap()
        };
        assert_eq!(
            time["duration"].as_f64().unwrap(),
            at("finish") - at("start"),
            "{job}"
        );
        assert_eq!(time["finish"].as_f64().unwrap(), at("finish"));
        let planned = state["plan"]["agents"][time["agent"].as_str().unwrap()]
            .as_array()
            .unwrap();
        assert!(
            planned.contains(&json!(job)),
            "{job} recorded by the agent who did it"
        );
    }
    let (status, next) = server
        .get(&format!("/api/sessions/{id}/rounds/2/live"))
        .await;
    assert_eq!(status, StatusCode::OK, "{next}");
    assert_eq!(
        (&next["started"], &next["round"]),
        (&json!(false), &json!(2))
    );
    assert_eq!(next["plan"]["agents"], session["schedule"]["agents"]);
    // Round 1 stays readable as it happened.
    let (status, done) = server
        .get(&format!("/api/sessions/{id}/rounds/1/live"))
        .await;
    assert_eq!((status, &done["recorded"]), (StatusCode::OK, &json!(true)));
    server.stop().await;
}

/// Starts round 1 of session `id` a day ago.
async fn live_session_started(server: &Server, id: i64) -> (StatusCode, Value) {
    server
        .post(
            &format!("/api/sessions/{id}/rounds/1/start"),
            &json!({"ago": 86400}),
        )
        .await
}

async fn every_bad_event_is_refused_and_a_repeated_one_applied_once(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let view = server.create_searching("bad", "exploit", 2, 30).await;
    let id = id_of(&view);
    let events = format!("/api/sessions/{id}/rounds/1/events");
    let live = format!("/api/sessions/{id}/rounds/1/live");
    let fetch = view["schedule"]["agents"]["sawyer"][0]
        .as_str()
        .unwrap()
        .to_string();
    let start = json!({"id": "s1", "job": fetch, "event": "start", "at": 10.0});
    let (status, body) = server.post(&events, &start).await;
    assert_eq!(status, StatusCode::CONFLICT, "not started: {body}");
    assert!(
        body["error"].as_str().unwrap().contains("has not started"),
        "{body}"
    );
    let (status, body) = server
        .post(
            &format!("/api/sessions/{id}/rounds/1/start"),
            &json!({"ago": -1}),
        )
        .await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY, "{body}");
    let (status, _) = live_session_started(&server, id).await;
    assert_eq!(status, StatusCode::OK);
    let (status, first) = server.post(&events, &start).await;
    assert_eq!(status, StatusCode::OK, "{first}");
    // The same id again is the same event: the state, unchanged.
    let (status, again) = server.post(&events, &start).await;
    assert_eq!(
        (status, happened(&again)),
        (StatusCode::OK, happened(&first))
    );
    let (_, before) = server.get(&live).await;
    let build = predecessors_of("build-car#1")[0].clone();
    let cases = [
        (
            json!({"id": "s1", "job": fetch, "event": "finish", "at": 20.0}),
            StatusCode::CONFLICT,
            "already the start",
        ),
        (
            json!({"id": "x", "job": "build-ship#1", "event": "start", "at": 20.0}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "no job `build-ship#1`",
        ),
        (
            json!({"id": "x", "job": fetch, "event": "start", "at": 20.0}),
            StatusCode::CONFLICT,
            "already started",
        ),
        (
            json!({"id": "x", "job": "build-car#1", "event": "finish", "at": 20.0}),
            StatusCode::CONFLICT,
            "has not started",
        ),
        (
            json!({"id": "x", "job": fetch, "event": "finish", "at": 5.0}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "events come in order",
        ),
        (
            json!({"id": "x", "job": fetch, "event": "finish", "at": 1e9}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "in the future",
        ),
        (
            json!({"id": "x", "job": fetch, "event": "finish", "at": -3}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "before the round started",
        ),
        (
            json!({"id": "x", "job": "build-car#1", "event": "start", "at": 20.0, "agent": "sam"}),
            StatusCode::CONFLICT,
            &format!("`{build}` must finish first"),
        ),
        (
            json!({"id": "x", "job": "build-car#1", "event": "start", "at": 20.0, "agent": "robin"}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "no agent `robin`",
        ),
        (
            json!({"id": "", "job": fetch, "event": "finish", "at": 20.0}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "must not be empty",
        ),
        (
            json!({"id": "x", "job": fetch, "event": "stop"}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "event.event: unknown variant",
        ),
        (
            json!({"id": "x", "job": fetch, "event": "finish", "when": 3}),
            StatusCode::UNPROCESSABLE_ENTITY,
            "unknown field `when`",
        ),
    ];
    for (event, expected, message) in cases {
        let (status, body) = server.post(&events, &event).await;
        assert_eq!(status, expected, "{event}: {body}");
        assert!(
            body["error"].as_str().unwrap().contains(message),
            "{event}: {body}"
        );
    }
    let (status, body) = server.post_text(&events, "{\"id\": ".into()).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "{body}");
    let (status, body) = server
        .post(&format!("/api/sessions/{id}/rounds/2/events"), &start)
        .await;
    assert_eq!(status, StatusCode::NOT_FOUND, "{body}");
    let (_, after) = server.get(&live).await;
    assert_eq!(
        happened(&after),
        happened(&before),
        "bad events changed nothing"
    );
    assert_eq!(after["plan"], before["plan"]);
    server.stop().await;
}

async fn the_stream_delivers_each_new_state_within_a_second(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let view = server.create_searching("stream", "exploit", 2, 30).await;
    let id = id_of(&view);
    let url = server.url(&format!("/api/sessions/{id}/live/stream"));
    let mut stream = Events::open(&server.client, &url).await;
    let current = stream.next().await;
    assert_eq!(
        (&current["started"], &current["round"]),
        (&json!(false), &json!(1))
    );
    let second = std::time::Duration::from_secs(1);
    let (_, started) = live_session_started(&server, id).await;
    let streamed = tokio::time::timeout(second, stream.next())
        .await
        .expect("within a second");
    assert_eq!(streamed, started);
    let fetch = view["schedule"]["agents"]["sawyer"][0].clone();
    let (_, after) = server
        .post(
            &format!("/api/sessions/{id}/rounds/1/events"),
            &json!({"id": "1", "job": fetch, "event": "start", "at": 1.0}),
        )
        .await;
    let streamed = tokio::time::timeout(second, stream.next())
        .await
        .expect("within a second");
    assert_eq!(streamed["jobs"], after["jobs"]);
    server.stop().await;
}

async fn a_restart_mid_round_resumes_the_live_round(db: Db) {
    let server = Server::start(&db, Config::default()).await;
    let (id, state) = live_session(&server).await;
    let mut team = Team::default();
    let state = play(&server, id, &mut team, state, 5).await;
    server.stop().await;

    let server = Server::start(&db, Config::default()).await;
    let (status, got) = server
        .get(&format!("/api/sessions/{id}/rounds/1/live"))
        .await;
    assert_eq!(status, StatusCode::OK, "{got}");
    assert_eq!(happened(&got), happened(&state));
    assert_eq!(got["plan"], state["plan"]);
    // It goes on where it stopped, to the end.
    let state = play(&server, id, &mut team, got, 100).await;
    assert_eq!(state["recorded"], true);
    let (_, session) = server.get(&format!("/api/sessions/{id}")).await;
    assert_eq!(session["round"], 2);
    server.stop().await;
}
