//! The pages as a browser sees them: the real app on a free loopback port, a
//! temporary database, HTML over HTTP. The summary page (plots and the
//! questionnaire), the questionnaire's form route and the people's names of
//! the create form, and the live page's order on a tablet.

mod common;

use std::path::Path;

use proficio_console::Config;
use proficio_console::store::{SqliteStore, Store};
use reqwest::StatusCode;
use serde_json::{Value, json};

use common::{LEGO, good_times, id_of, lego, serve, sqlite_store};

struct Server {
    base: String,
    /// A client that does not follow redirects, to see where a form leads.
    client: reqwest::Client,
    task: tokio::task::JoinHandle<()>,
}

impl Server {
    async fn start(db: &Path, config: Config) -> Server {
        let (base, task) = serve(sqlite_store(db), config).await;
        let client = reqwest::Client::builder()
            .redirect(reqwest::redirect::Policy::none())
            .build()
            .unwrap();
        Server { base, client, task }
    }

    async fn stop(self) {
        self.task.abort();
        let _ = self.task.await;
    }

    fn url(&self, path: &str) -> String {
        format!("{}{path}", self.base)
    }

    async fn get(&self, path: &str) -> Value {
        let response = self.client.get(self.url(path)).send().await.unwrap();
        assert_eq!(response.status(), StatusCode::OK, "GET {path}");
        response.json().await.unwrap()
    }

    async fn html(&self, path: &str) -> String {
        let response = self.client.get(self.url(path)).send().await.unwrap();
        assert_eq!(response.status(), StatusCode::OK, "GET {path}");
        response.text().await.unwrap()
    }

    async fn post(&self, path: &str, body: &Value) -> (StatusCode, Value) {
        let response = self
            .client
            .post(self.url(path))
            .json(body)
            .send()
            .await
            .unwrap();
        let status = response.status();
        (status, response.json().await.unwrap())
    }

    /// A form post: the status, where it leads (if it redirects) and the page.
    async fn form(&self, path: &str, fields: &[(String, String)]) -> (StatusCode, String, String) {
        let response = self
            .client
            .post(self.url(path))
            .form(fields)
            .send()
            .await
            .unwrap();
        answer(response).await
    }

    async fn create(&self, rounds: u32, extra: Value) -> Value {
        let mut body = json!({"problem": lego(), "strategy": "exploit", "rounds": rounds,
                              "name": "summary", "generations": 3, "seed": 7});
        for (k, v) in extra.as_object().unwrap() {
            body[k] = v.clone();
        }
        let (status, view) = self.post("/api/sessions", &body).await;
        assert_eq!(status, StatusCode::CREATED, "{view}");
        view
    }

    /// Records the view's open round with good times and answers the session after it.
    async fn record(&self, view: &Value) -> Value {
        let path = format!(
            "/api/sessions/{}/rounds/{}/times",
            view["id"], view["round"]
        );
        let (status, next) = self.post(&path, &good_times(view)).await;
        assert_eq!(status, StatusCode::OK, "{next}");
        next
    }
}

/// A response's status, where it leads (if it redirects) and its text.
async fn answer(response: reqwest::Response) -> (StatusCode, String, String) {
    let status = response.status();
    let location = response
        .headers()
        .get("location")
        .map(|l| l.to_str().unwrap().to_string())
        .unwrap_or_default();
    (status, location, response.text().await.unwrap())
}

/// The distinct tasks `person` has done in the recorded rounds of `view`.
fn tasks_done(view: &Value, person: &str) -> Vec<String> {
    let mut tasks: Vec<String> = view["history"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|r| r["times"].as_array().unwrap().clone())
        .filter(|t| t["agent"] == person)
        .map(|t| t["task"].as_str().unwrap().to_string())
        .collect();
    tasks.sort();
    tasks.dedup();
    tasks
}

/// The agent ids of stored session `id`'s round template, in file order.
fn template_agents(db: &Path, id: i64) -> Vec<String> {
    let stored = SqliteStore::open(db).unwrap().get(id).unwrap().unwrap();
    let session = proficio::online::Session::from_json(&stored.document).unwrap();
    session
        .file()
        .template
        .agents
        .iter()
        .map(|a| a.id.clone())
        .collect()
}

/// A questionnaire's fields: `person`, then `q1` to `q18` from `answers`
/// (`None` leaves an item out).
fn survey_fields(person: &str, answers: &[Option<&str>]) -> Vec<(String, String)> {
    let mut fields = vec![("person".to_string(), person.to_string())];
    for (i, a) in answers.iter().enumerate() {
        if let Some(a) = a {
            fields.push((format!("q{}", i + 1), a.to_string()));
        }
    }
    fields
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_summary_shows_the_plots_before_and_after_the_last_round() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(&dir.path().join("c.db"), Config::default()).await;
    let view = server.create(2, json!({})).await;
    let id = view["id"].as_i64().unwrap();
    let summary = format!("/sessions/{id}/summary");

    // Linked from the list and from the round page.
    assert!(
        server
            .html("/")
            .await
            .contains(&format!("href=\"{summary}\""))
    );
    assert!(
        server
            .html(&format!("/sessions/{id}"))
            .await
            .contains(&format!("href=\"{summary}\""))
    );

    // Before any time: the makespan plot (round 1's expected makespan), no curves yet.
    let html = server.html(&summary).await;
    assert!(html.contains("aria-label=\"Observed and expected makespan\""));
    assert!(html.contains(">makespan (seconds)</text>") && html.contains(">round</text>"));
    assert!(html.contains("No times recorded yet"));
    assert!(html.contains("The questionnaire comes after the last round (round 1 of 2 is open)"));
    assert!(!html.contains("type=\"radio\""));

    let view = server.record(&view).await;
    let html = server.html(&summary).await;
    assert!(!html.contains("No times recorded yet"));
    // One curve plot per person and task done, each with its axis labels.
    let mut plots = 0;
    for person in ["alex", "sam"] {
        let done = tasks_done(&view, person);
        assert!(!done.is_empty(), "{person} did something in round 1");
        for task in &done {
            assert!(
                html.contains(&format!("aria-label=\"{person} at {task}\"")),
                "no plot of {person} at {task}"
            );
        }
        plots += done.len();
        assert!(html.contains(&format!("<h3>{person}</h3>")));
    }
    assert_eq!(
        html.matches("aria-label=\"alex at ").count()
            + html.matches("aria-label=\"sam at ").count(),
        plots
    );
    assert_eq!(html.matches(">repetition</text>").count(), plots);
    assert_eq!(html.matches(">duration (seconds)</text>").count(), plots);
    assert_eq!(html.matches("<svg").count(), plots + 1);
    // A dot per recorded human time, a dot per round's observed makespan and
    // per round's expected one (round 2's expected is planned already).
    let human_times = view["history"][0]["times"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|t| t["agent"] != "sawyer")
        .count();
    assert_eq!(html.matches("<circle").count(), human_times + 1 + 2);
    let makespan = view["history"][0]["makespan"].as_f64().unwrap();
    assert!(html.contains(&format!("round 1: observed {makespan:.1} s")));
    assert!(html.contains("Not tried yet") || plots == 12);

    // The last round recorded through the round page's form leads to the summary.
    let jobs: usize = view["schedule"]["agents"]
        .as_object()
        .unwrap()
        .values()
        .map(|l| l.as_array().unwrap().len())
        .sum();
    let fields: Vec<(String, String)> = (0..jobs).map(|i| (format!("t{i}"), "50".into())).collect();
    let (status, location, _) = server
        .form(&format!("/sessions/{id}/rounds/2"), &fields)
        .await;
    assert_eq!(status, StatusCode::SEE_OTHER);
    assert_eq!(location, summary);
    let round_page = server.html(&format!("/sessions/{id}")).await;
    assert!(round_page.contains(&format!(
        "<a href=\"{summary}\">The summary and the questionnaire</a>"
    )));

    // Finished: two rounds of makespan, and a questionnaire form per person.
    let html = server.html(&summary).await;
    assert!(html.contains("round 2: observed "));
    assert!(!html.contains("comes after the last round"));
    assert_eq!(
        html.matches("<form method=\"post\" action=\"/sessions/")
            .count(),
        2
    );
    assert!(html.contains("name=\"person\" value=\"alex\""));
    assert!(html.contains("name=\"person\" value=\"sam\""));
    assert_eq!(html.matches("type=\"radio\"").count(), 2 * 18 * 7);
    assert!(html.contains("1. The robot and I worked together fluently."));
    assert!(
        html.contains("<small>strongly disagree</small>")
            && html.contains("<small>strongly agree</small>")
    );
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_questionnaire_form_stores_and_a_bad_one_says_why_beside_the_item() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(&dir.path().join("c.db"), Config::default()).await;
    let view = server.create(1, json!({})).await;
    let id = view["id"].as_i64().unwrap();
    let form = format!("/sessions/{id}/survey");
    let api = format!("/api/sessions/{id}/survey");
    let good: Vec<Option<&str>> = [
        "6", "5", "4", "2", "7", "6", "5", "4", "3", "2", "1", "7", "6", "5", "4", "3", "2", "1",
    ]
    .into_iter()
    .map(Some)
    .collect();

    // Before the last round: refused as the API refuses it, nothing stored.
    let (status, _, html) = server.form(&form, &survey_fields("alex", &good)).await;
    assert_eq!(status, StatusCode::CONFLICT);
    assert!(
        html.contains("the questionnaire comes after the last round"),
        "{html}"
    );
    server.record(&view).await;

    // An item left out: its message beside it, the other answers kept, nothing stored.
    let mut missing = good.clone();
    missing[4] = None;
    let (status, _, html) = server.form(&form, &survey_fields("alex", &missing)).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(
        html.contains("id=\"s0-q5\">5. The schedule let each of us work at our own pace.<span class=\"error\">an answer is needed</span>"),
        "{html}"
    );
    assert!(html.contains("id=\"s0-q1-6\" name=\"q1\" value=\"6\" aria-label=\"item 1: 6 agree\" aria-describedby=\"s0-q1\" checked>"));
    assert!(html.contains("1 of the 18 statements have no valid answer"));
    assert_eq!(server.get(&api).await, json!([]));

    // An answer out of range: the API's message, beside item 13.
    let mut high = good.clone();
    high[12] = Some("9");
    let (status, _, html) = server.form(&form, &survey_fields("alex", &high)).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(
        html.contains(
            "<span class=\"error\">answers[12] (item 13): 9 is out of range: 1 to 7</span></td>"
        ),
        "{html}"
    );
    let mut word = good.clone();
    word[0] = Some("lots");
    let (status, _, html) = server.form(&form, &survey_fields("alex", &word)).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(html.contains("`lots` is not a whole number from 1 to 7</span>"));
    // Someone who is not a person of the session.
    let (status, _, html) = server.form(&form, &survey_fields("sawyer", &good)).await;
    assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
    assert!(html.contains("class=\"error\">person: `sawyer` is not a person of this session"));
    assert_eq!(server.get(&api).await, json!([]));

    // A good form: stored (as the API shows it), back to the summary with the scores.
    let (status, location, _) = server.form(&form, &survey_fields("alex", &good)).await;
    assert_eq!(status, StatusCode::SEE_OTHER);
    assert_eq!(location, format!("/sessions/{id}/summary#survey"));
    let stored = server.get(&api).await;
    let answers: Vec<i64> = good.iter().map(|a| a.unwrap().parse().unwrap()).collect();
    assert_eq!(stored[0]["person"], "alex");
    assert_eq!(stored[0]["answers"], json!(answers));
    let scores = proficio::survey::score(&proficio::survey::Answers::new(answers).unwrap());
    let html = server.html(&format!("/sessions/{id}/summary")).await;
    assert!(
        html.contains(&format!(
            "<tr><td>alex</td><td>{:.2}</td><td>{:.2}</td><td>{:.2}</td></tr>",
            scores.fluency, scores.trust, scores.difficulty
        )),
        "{html}"
    );
    // Only sam's form is left.
    assert!(!html.contains("name=\"person\" value=\"alex\""));
    assert!(html.contains("name=\"person\" value=\"sam\""));
    // A second questionnaire of alex is refused, and the first stays.
    let (status, _, html) = server
        .form(&form, &survey_fields("alex", &[Some("7"); 18]))
        .await;
    assert_eq!(status, StatusCode::CONFLICT);
    assert!(html.contains("has already answered"));
    assert_eq!(server.get(&api).await, stored);
    server.stop().await;
}

/// The value of `name` in a response's `Set-Cookie`, and the whole header.
fn set_cookie(response: &reqwest::Response, name: &str) -> Option<(String, String)> {
    response
        .headers()
        .get_all("set-cookie")
        .iter()
        .filter_map(|v| v.to_str().ok())
        .find_map(|header| {
            let value = header.strip_prefix(&format!("{name}="))?;
            let value = value.split(';').next().unwrap_or_default();
            Some((value.to_string(), header.to_string()))
        })
}

/// The forms' `csrf` value on a page (the first; every form has the same).
fn csrf_of(html: &str) -> String {
    let rest = html
        .split("name=\"csrf\" value=\"")
        .nth(1)
        .unwrap_or_else(|| panic!("no csrf field in {html}"));
    rest[..rest.find('"').unwrap()].to_string()
}

impl Server {
    /// Signs in with `token` through the sign-in form: the cookie's value.
    async fn sign_in(&self, token: &str) -> String {
        let response = self.login(token, "/").await;
        assert_eq!(response.status(), StatusCode::SEE_OTHER);
        set_cookie(&response, "proficio_session")
            .expect("a sign-in cookie")
            .0
    }

    /// A request with the sign-in cookie `cookie`.
    fn with_cookie(
        &self,
        request: reqwest::RequestBuilder,
        cookie: &str,
    ) -> reqwest::RequestBuilder {
        request.header("cookie", format!("proficio_session={cookie}"))
    }

    /// A page's status, where it leads and its text, with or without a cookie.
    async fn page(&self, path: &str, cookie: Option<&str>) -> (StatusCode, String, String) {
        let mut request = self.client.get(self.url(path));
        if let Some(cookie) = cookie {
            request = self.with_cookie(request, cookie);
        }
        let response = request.send().await.unwrap();
        answer(response).await
    }

    /// Sends the create form (`POST /sessions`, multipart).
    async fn create_form(&self, form: reqwest::multipart::Form) -> reqwest::Response {
        self.client
            .post(self.url("/sessions"))
            .multipart(form)
            .send()
            .await
            .unwrap()
    }

    /// A JSON read through the API with the token.
    async fn read(&self, path: &str, token: &str) -> Value {
        let response = self
            .client
            .get(self.url(path))
            .bearer_auth(token)
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK, "GET {path}");
        response.json().await.unwrap()
    }

    /// Posts the sign-in form.
    async fn login(&self, token: &str, next: &str) -> reqwest::Response {
        self.client
            .post(self.url("/login"))
            .form(&[("token", token), ("next", next)])
            .send()
            .await
            .unwrap()
    }

    /// A form post with the sign-in cookie.
    async fn signed_form(
        &self,
        path: &str,
        cookie: &str,
        fields: &[(String, String)],
    ) -> (StatusCode, String) {
        let request = self.with_cookie(self.client.post(self.url(path)), cookie);
        let response = request.form(fields).send().await.unwrap();
        let status = response.status();
        (status, response.text().await.unwrap())
    }
}

/// A console with a token and one finished one-round session, created and
/// recorded through the API with the token.
async fn guarded_server(dir: &Path) -> Server {
    let config = Config {
        token: Some("s3cret".into()),
        ..Config::default()
    };
    let server = Server::start(&dir.join("c.db"), config).await;
    let body = json!({"problem": lego(), "strategy": "exploit", "rounds": 1,
                      "generations": 3, "seed": 1, "name": "guarded"});
    let response = server
        .client
        .post(server.url("/api/sessions"))
        .bearer_auth("s3cret")
        .json(&body)
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::CREATED);
    let view: Value = response.json().await.unwrap();
    let response = server
        .client
        .post(server.url("/api/sessions/1/rounds/1/times"))
        .bearer_auth("s3cret")
        .json(&good_times(&view))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::OK);
    server
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_a_token_every_api_read_needs_it_too_but_the_description_and_health() {
    let dir = tempfile::tempdir().unwrap();
    let server = guarded_server(dir.path()).await;
    // Every read of the study's data: the sessions, the exports, the answers.
    for path in [
        "/api/sessions",
        "/api/sessions/1",
        "/api/sessions/1/export.csv",
        "/api/export.csv",
        "/api/sessions/1/survey",
        "/api/sessions/1/survey.csv",
        "/api/survey.csv",
        "/api/no-such-route",
    ] {
        for token in [None, Some("guess"), Some("s3cre")] {
            let mut request = server.client.get(server.url(path));
            if let Some(token) = token {
                request = request.bearer_auth(token);
            }
            let response = request.send().await.unwrap();
            assert_eq!(
                response.status(),
                StatusCode::UNAUTHORIZED,
                "{path} {token:?}"
            );
            assert_eq!(response.headers()["www-authenticate"], "Bearer");
            let body: Value = response.json().await.unwrap();
            assert!(body["error"].as_str().unwrap().contains("Bearer"), "{body}");
        }
        let response = server
            .client
            .get(server.url(path))
            .bearer_auth("s3cret")
            .send()
            .await
            .unwrap();
        let expected = if path == "/api/no-such-route" {
            StatusCode::NOT_FOUND
        } else {
            StatusCode::OK
        };
        assert_eq!(response.status(), expected, "{path} with the token");
    }
    // Open to all: the API's description and the health route.
    let description = server
        .client
        .get(server.url("/api/openapi.json"))
        .send()
        .await
        .unwrap();
    assert_eq!(description.status(), StatusCode::OK);
    assert_eq!(server.get("/api/health").await, json!({"status": "ok"}));
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn with_a_token_pages_need_a_sign_in_and_their_forms_a_csrf_value() {
    let dir = tempfile::tempdir().unwrap();
    let server = guarded_server(dir.path()).await;

    // Without a sign-in every page leads to the sign-in form, which says
    // where it will go back to.
    for path in ["/", "/sessions/1", "/sessions/1/summary"] {
        let (status, location, _) = server.page(path, None).await;
        assert_eq!(status, StatusCode::SEE_OTHER, "{path}");
        assert_eq!(location, format!("/login?next={path}"));
    }
    let (status, _, html) = server.page("/login?next=/sessions/1", None).await;
    assert_eq!(status, StatusCode::OK);
    assert!(
        html.contains("<form method=\"post\" action=\"/login\">"),
        "{html}"
    );
    assert!(html.contains("name=\"next\" value=\"/sessions/1\""));
    assert!(html.contains("type=\"password\" name=\"token\""));
    // Another site's address is not followed.
    let (_, _, html) = server.page("/login?next=//evil.example/", None).await;
    assert!(html.contains("name=\"next\" value=\"/\""), "{html}");

    // A wrong token: the form again, no cookie.
    let response = server.login("guess", "/").await;
    assert_eq!(response.status(), StatusCode::UNAUTHORIZED);
    assert!(set_cookie(&response, "proficio_session").is_none());
    assert!(
        response
            .text()
            .await
            .unwrap()
            .contains("not this console's token")
    );

    // The right one: a cookie that is not the token, HttpOnly, SameSite=Strict, Path=/.
    let response = server.login("s3cret", "/sessions/1/summary").await;
    assert_eq!(response.status(), StatusCode::SEE_OTHER);
    assert_eq!(response.headers()["location"], "/sessions/1/summary");
    let (cookie, header) = set_cookie(&response, "proficio_session").expect("a cookie");
    assert!(!cookie.contains("s3cret") && cookie.len() >= 64, "{header}");
    for attribute in ["HttpOnly", "SameSite=Strict", "Path=/"] {
        assert!(header.contains(attribute), "{header} lacks {attribute}");
    }

    // Signed in: the pages, and the pages' links to the exports.
    for path in ["/", "/sessions/1", "/sessions/1/summary"] {
        let (status, _, html) = server.page(path, Some(&cookie)).await;
        assert_eq!(status, StatusCode::OK, "{path}");
        assert!(
            !html.contains("name=\"token\""),
            "{path} asks for the token"
        );
    }
    let (status, _, csv) = server
        .page("/api/sessions/1/export.csv", Some(&cookie))
        .await;
    assert_eq!(status, StatusCode::OK);
    assert!(csv.starts_with("session,"), "{csv}");
    // A cookie this console did not issue counts for nothing.
    let forged = format!("{}0", &cookie[..cookie.len() - 1]);
    let forged = if forged == cookie {
        format!("{}1", &cookie[..cookie.len() - 1])
    } else {
        forged
    };
    let (status, _, _) = server.page("/", Some(&forged)).await;
    assert_eq!(status, StatusCode::SEE_OTHER);
    // A write through the API needs the header even when signed in.
    let response = server
        .with_cookie(
            server.client.post(server.url("/api/sessions/1/survey")),
            &cookie,
        )
        .json(&json!({"person": "alex", "answers": vec![4; 18]}))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::UNAUTHORIZED);

    // Every form carries the csrf value, the same in each.
    let (_, _, html) = server.page("/sessions/1/summary", Some(&cookie)).await;
    let csrf = csrf_of(&html);
    assert_eq!(
        html.matches(&format!("name=\"csrf\" value=\"{csrf}\""))
            .count(),
        2,
        "one per form"
    );
    let (_, _, list) = server.page("/", Some(&cookie)).await;
    assert_eq!(csrf_of(&list), csrf);
    // Without it, or with another's, a form is refused and stores nothing.
    let mut fields = survey_fields("alex", &[Some("4"); 18]);
    let (status, _) = server
        .signed_form("/sessions/1/survey", &cookie, &fields)
        .await;
    assert_eq!(status, StatusCode::FORBIDDEN);
    let other = server.sign_in("s3cret").await;
    let (_, _, html) = server.page("/sessions/1/summary", Some(&other)).await;
    let others = csrf_of(&html);
    assert_ne!(others, csrf, "each sign-in has its own value");
    fields.push(("csrf".into(), others));
    let (status, _) = server
        .signed_form("/sessions/1/survey", &cookie, &fields)
        .await;
    assert_eq!(status, StatusCode::FORBIDDEN);
    // A form sent with no sign-in at all leads to the sign-in form.
    let (status, location, _) = server.form("/sessions/1/survey", &fields).await;
    assert_eq!(status, StatusCode::SEE_OTHER);
    assert_eq!(location, "/login?next=/");
    assert_eq!(
        server.read("/api/sessions/1/survey", "s3cret").await,
        json!([])
    );
    // With its own value it is stored.
    fields.pop();
    fields.push(("csrf".into(), csrf.clone()));
    let (status, _) = server
        .signed_form("/sessions/1/survey", &cookie, &fields)
        .await;
    assert_eq!(status, StatusCode::SEE_OTHER);
    assert_eq!(
        server.read("/api/sessions/1/survey", "s3cret").await[0]["person"],
        "alex"
    );

    // The create form (multipart) checks it too.
    let create = |csrf: Option<&str>| {
        let mut form = reqwest::multipart::Form::new()
            .text("source", "lego")
            .text("strategy", "exploit")
            .text("rounds", "1");
        if let Some(csrf) = csrf {
            form = form.text("csrf", csrf.to_string());
        }
        server
            .with_cookie(server.client.post(server.url("/sessions")), &cookie)
            .multipart(form)
    };
    let refused = create(None).send().await.unwrap();
    assert_eq!(refused.status(), StatusCode::FORBIDDEN);
    let created = create(Some(&csrf)).send().await.unwrap();
    assert_eq!(created.status(), StatusCode::SEE_OTHER);
    assert_eq!(created.headers()["location"], "/sessions/2");

    // Signing out ends the cookie in the browser.
    let (status, _) = server
        .signed_form("/logout", &cookie, &[("csrf".into(), csrf.clone())])
        .await;
    assert_eq!(status, StatusCode::SEE_OTHER);
    let response = server
        .with_cookie(server.client.post(server.url("/logout")), &cookie)
        .form(&[("csrf", csrf.as_str())])
        .send()
        .await
        .unwrap();
    let (value, header) = set_cookie(&response, "proficio_session").expect("a cleared cookie");
    assert!(value.is_empty() && header.contains("Max-Age=0"), "{header}");
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn without_a_token_pages_and_reads_are_open_and_sign_in_leads_home() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(&dir.path().join("c.db"), Config::default()).await;
    let html = server.html("/").await;
    assert!(!html.contains("name=\"csrf\"") && !html.contains("Sign out"));
    assert_eq!(server.get("/api/sessions").await, json!([]));
    let (status, location, _) = server.page("/login", None).await;
    assert_eq!((status, location.as_str()), (StatusCode::SEE_OTHER, "/"));
    server.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn renamed_people_appear_escaped_in_the_schedule_the_pages_and_the_questionnaire() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("c.db");
    let server = Server::start(
        &db,
        Config {
            time_limit: 0.5,
            ..Config::default()
        },
    )
    .await;
    let hostile = "<script>alert(\"x\")</script>&'";
    // The pages' templates escape what HTML needs (their attributes are
    // double-quoted, so `'` stays); the charts' SVG escapes `'` too.
    let escaped = "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;&amp;'";
    let in_chart = "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;&amp;&#39;";
    let form = |people: &str| {
        reqwest::multipart::Form::new()
            .text("name", "named")
            .text("source", "lego")
            .text("people", people.to_string())
            .text("strategy", "exploit")
            .text("rounds", "1")
    };
    // Bad names: the library's message on the form, nothing created.
    for (people, says) in [
        (
            "ana",
            "people: 1 name(s) for the problem's 2 people (alex, sam)",
        ),
        ("ana, ana", "people[1]: two agents would be called `ana`"),
        ("ana, ", "people[1]: a name must not be empty"),
        (
            "ana, sawyer",
            "people[1]: two agents would be called `sawyer`",
        ),
    ] {
        let response = server.create_form(form(people)).await;
        assert_eq!(
            response.status(),
            StatusCode::UNPROCESSABLE_ENTITY,
            "{people}"
        );
        let html = response.text().await.unwrap();
        assert!(
            html.contains(says),
            "`{people}`: expected `{says}` in {html}"
        );
    }
    assert_eq!(server.get("/api/sessions").await, json!([]));

    // The form's names, the hostile one first: every reference is renamed.
    let response = server
        .client
        .post(server.url("/sessions"))
        .multipart(form(&format!(" {hostile} , Bo")))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), StatusCode::SEE_OTHER);
    assert_eq!(template_agents(&db, 1), [hostile, "Bo", "sawyer"]);
    let view = server.get("/api/sessions/1").await;
    // The schedule names only the new ids (an agent without jobs is left out of it).
    let agents: Vec<&String> = view["schedule"]["agents"]
        .as_object()
        .unwrap()
        .keys()
        .collect();
    assert!(
        agents
            .iter()
            .all(|a| [hostile, "Bo", "sawyer"].contains(&a.as_str())),
        "{agents:?}"
    );
    let html = server.html("/sessions/1").await;
    assert!(
        !html.contains("<script>"),
        "the round page shows a name unescaped"
    );
    assert!(
        html.contains(escaped),
        "the round page does not show the name"
    );
    let view = server.record(&view).await;
    let html = server.html("/sessions/1/summary").await;
    assert!(!html.contains("<script>"));
    assert!(html.contains(&format!("<h3>{escaped}</h3>")));
    assert!(html.contains(&format!("aria-label=\"{in_chart} at ")));
    assert!(html.contains(&format!("name=\"person\" value=\"{escaped}\"")));
    assert!(html.contains("name=\"person\" value=\"Bo\""));
    // The questionnaire takes the new name (the form sends it back unescaped).
    let (status, _, _) = server
        .form(
            "/sessions/1/survey",
            &survey_fields(hostile, &[Some("3"); 18]),
        )
        .await;
    assert_eq!(status, StatusCode::SEE_OTHER);
    let stored = server.get("/api/sessions/1/survey").await;
    assert_eq!(stored[0]["person"], hostile);
    let html = server.html("/sessions/1/summary").await;
    assert!(!html.contains("<script>"));
    assert!(html.contains(&format!("<tr><td>{escaped}</td>")));
    assert!(tasks_done(&view, "Bo").len() + tasks_done(&view, hostile).len() >= 2);

    // An uploaded problem's people are renamed in the same way.
    let upload = reqwest::multipart::Form::new()
        .text("source", "upload")
        .text("people", "Cy, Di")
        .text("strategy", "exploit")
        .text("rounds", "1")
        .part(
            "problem",
            reqwest::multipart::Part::text(LEGO).file_name("p.json"),
        );
    let response = server.create_form(upload).await;
    assert_eq!(response.status(), StatusCode::SEE_OTHER);
    assert_eq!(template_agents(&db, 2), ["Cy", "Di", "sawyer"]);

    // The JSON API takes the names too.
    let (status, named) = server
        .post(
            "/api/sessions",
            &json!({"problem": lego(), "strategy": "exploit", "rounds": 1,
                    "people": ["Ana", "Bo"], "generations": 3, "seed": 2}),
        )
        .await;
    assert_eq!(status, StatusCode::CREATED, "{named}");
    assert_eq!(template_agents(&db, id_of(&named)), ["Ana", "Bo", "sawyer"]);
    server.stop().await;
}

/// Every page that shows a session's name, and a message that repeats what
/// a form was given, shows it as text: the templates escape it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_session_name_with_a_script_and_quotes_comes_out_escaped_on_every_page() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(&dir.path().join("c.db"), Config::default()).await;
    let hostile = "\"><script>alert('x')</script><b title=\"";
    let escaped = "&quot;&gt;&lt;script&gt;alert('x')&lt;/script&gt;&lt;b title=&quot;";
    let view = server
        .create(1, json!({"name": hostile, "strategy": "exploit"}))
        .await;
    let id = id_of(&view);
    let pages = [
        "/".to_string(),
        format!("/sessions/{id}"),
        format!("/sessions/{id}/summary"),
    ];
    let check = |path: &str, html: &str| {
        assert!(!html.contains("<script"), "{path}: a script got through");
        assert!(!html.contains("<b title"), "{path}: an element got through");
        assert!(html.contains(escaped), "{path} does not show the name");
    };
    for path in &pages {
        check(path, &server.html(path).await);
    }
    // The title too (the round page's and the summary's).
    let round = server.html(&format!("/sessions/{id}")).await;
    assert!(round.contains(&format!("<title>Session {id}: {escaped}</title>")));
    // Finished, with the questionnaire's forms on the summary.
    server.record(&view).await;
    for path in &pages {
        check(path, &server.html(path).await);
    }
    // A message that repeats the form's input: the strategy is named in it.
    let form = reqwest::multipart::Form::new()
        .text("source", "lego")
        .text("strategy", hostile)
        .text("rounds", "1");
    let response = server.create_form(form).await;
    assert_eq!(response.status(), StatusCode::UNPROCESSABLE_ENTITY);
    let html = response.text().await.unwrap();
    assert!(
        html.contains(&format!(
            "<p class=\"error\">strategy: unknown strategy `{escaped}`"
        )),
        "{html}"
    );
    check("the create form's answer", &html);
    server.stop().await;
}

/// Where `needle` first appears in `html` (the test fails without it).
fn place(html: &str, needle: &str) -> usize {
    html.find(needle)
        .unwrap_or_else(|| panic!("no `{needle}` on the page"))
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_live_page_shows_a_deadline_at_risk_and_the_re_plans_above_the_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(&dir.path().join("c.db"), Config::default()).await;
    let view = server.create(2, json!({})).await;
    let id = id_of(&view);
    // Started an hour ago with nothing done: the robot's build cannot
    // finish by 900 s.
    let (status, state) = server
        .post(
            &format!("/api/sessions/{id}/rounds/1/start"),
            &json!({"ago": 3600}),
        )
        .await;
    assert_eq!(status, StatusCode::OK, "{state}");
    assert_eq!(state["deadlines"][0]["met"], false, "{state}");
    let html = server.html(&format!("/sessions/{id}/live")).await;
    let banner = place(&html, "<li class=\"at-risk\" role=\"alert\">");
    let text = &html[banner..banner + html[banner..].find("</li>").unwrap()];
    assert!(
        text.contains("AT RISK") && text.contains("build-robot#1 by 900"),
        "{text}"
    );
    assert!(
        banner < place(&html, "<svg"),
        "the deadline at risk comes before the chart"
    );
    assert!(html.contains("class=\"now\""), "the chart has its now line");

    // A fetch ten times its 20 s re-plans, and the re-plan is listed before
    // the jobs.
    let fetch = view["schedule"]["agents"]["sawyer"][0].clone();
    let events = format!("/api/sessions/{id}/rounds/1/events");
    for event in [
        json!({"id": "1", "job": fetch, "event": "start", "at": 0.0}),
        json!({"id": "2", "job": fetch, "event": "finish", "at": 200.0}),
    ] {
        let (status, state) = server.post(&events, &event).await;
        assert_eq!(status, StatusCode::OK, "{state}");
    }
    let html = server.html(&format!("/sessions/{id}/live")).await;
    let replans = place(&html, "<ul class=\"replans\">");
    assert!(html[replans..].contains(&format!("`{}` took 200 s", fetch.as_str().unwrap())));
    assert!(replans < place(&html, "<table class=\"jobs\">"));
    server.stop().await;
}
