//! The console's pages in a real browser: the app on a free loopback port
//! with a temporary database, Debian's headless Chromium driven over
//! WebDriver (chromedriver, with fantoccini), an operator's round typed in,
//! a sign-in to a console with a token, then a live round run with the live
//! page's buttons on a tablet's screen (one job late, so that the console
//! re-plans), with the page following the live stream.
//!
//! It needs `/usr/bin/chromium` and `/usr/bin/chromedriver` (`.ci/browser-deps`
//! installs them; `PROFICIO_CHROMIUM` and `PROFICIO_CHROMEDRIVER` name other
//! binaries). Without them the test says it is skipped and passes, unless
//! `PROFICIO_REQUIRE_BROWSER` is set (as `.ci/run` does), when it fails. The
//! last page is saved as `target/test-artifacts/console-round-2.png`, and the
//! page with the refused time as `console-round-1-refused.png` beside it; the
//! live page as `console-live-at-risk.png` (a deadline at risk),
//! `console-live-replanned.png` (after the re-plan) and
//! `console-live-round-2.png` (the next round started).

use std::collections::HashMap;
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use fantoccini::elements::Element;
use fantoccini::wd::TimeoutConfiguration;
use fantoccini::{Client, ClientBuilder, Locator};
use hyper_util::client::legacy::connect::HttpConnector;
use proficio_console::Config;
use proficio_console::store::Store;
use serde_json::{Value, json};

// The tests' helpers: the bundled cell, the app on a free port, and a team
// that plays a live round.
mod common;

use common::{Team, get_json, serve, sqlite_store};

/// The longest any one wait may take: a page load (which may include a
/// round's search, at most `Config::default().time_limit` seconds), the
/// driver's start or an element's appearance. Nothing waits without a limit,
/// so a hung browser fails the test instead of holding CI.
const WAIT: Duration = Duration::from_secs(60);

/// The whole test's limit, on top of the waits' own.
const WHOLE: Duration = Duration::from_secs(420);

/// How soon the live page must show a state posted elsewhere (through the
/// API), by the live stream and without a reload.
const FOLLOWS: Duration = Duration::from_secs(5);

/// The smallest touch target a tablet's buttons should have, CSS pixels
/// (the 44 points of Apple's and 48 dp of Android's guidelines).
const TOUCH: f64 = 44.0;

/// A tablet's screen, landscape: the page's viewport, CSS pixels.
const VIEWPORT: (u32, u32) = (1024, 768);

/// The binary named by `variable`, or the Debian package's.
fn binary(variable: &str, debian: &str) -> PathBuf {
    std::env::var_os(variable).map_or_else(|| PathBuf::from(debian), PathBuf::from)
}

/// Whether the environment insists that the browser test runs.
fn browser_required() -> bool {
    std::env::var_os("PROFICIO_REQUIRE_BROWSER").is_some_and(|v| !v.is_empty() && v != "0")
}

/// A chromedriver child process, killed with everything it started when
/// dropped, so that neither it nor a browser outlives a failed test.
struct Driver {
    child: Child,
    url: String,
    log: PathBuf,
}

impl Driver {
    fn start(chromedriver: &Path, dir: &Path) -> Driver {
        let port = free_port();
        let log = dir.join("chromedriver.log");
        let mut command = Command::new(chromedriver);
        command
            .arg(format!("--port={port}"))
            .arg(format!("--log-path={}", log.display()))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        // Its own process group, so that dropping the driver can end the
        // browser processes it started as well (they would otherwise be left
        // running if the test fails before closing its session).
        std::os::unix::process::CommandExt::process_group(&mut command, 0);
        let child = command
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", chromedriver.display()));
        let mut driver = Driver {
            child,
            url: format!("http://127.0.0.1:{port}"),
            log,
        };
        driver.wait_until_listening(port);
        driver
    }

    fn wait_until_listening(&mut self, port: u16) {
        let address = SocketAddr::from(([127, 0, 0, 1], port));
        let deadline = Instant::now() + WAIT;
        loop {
            if TcpStream::connect_timeout(&address, Duration::from_millis(200)).is_ok() {
                return;
            }
            if let Ok(Some(status)) = self.child.try_wait() {
                panic!(
                    "chromedriver exited ({status}) before listening:\n{}",
                    self.log_text()
                );
            }
            assert!(
                Instant::now() < deadline,
                "chromedriver did not listen on port {port} within {WAIT:?}:\n{}",
                self.log_text()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// The last lines of the driver's log, for a failure's message.
    fn log_text(&self) -> String {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        let lines: Vec<&str> = text.lines().collect();
        lines[lines.len().saturating_sub(30)..].join("\n")
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        // The group's id is the driver's pid (`process_group(0)`); the
        // standard library can signal only the child itself, so the group is
        // ended by kill(1).
        let group = format!("-{}", self.child.id());
        let _ = Command::new("kill")
            .args(["-KILL", "--", &group])
            .stderr(Stdio::null())
            .status();
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A loopback port that was free a moment ago.
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free loopback port")
        .port()
}

/// Headless Chromium as this kind of machine needs it: no sandbox (tests run
/// as root in CI), no GPU, and none of the browser's own network traffic
/// (updates, sync, QUIC), which a closed network would refuse or stall; a new
/// empty profile, so that nothing of an earlier run leaks in.
fn capabilities(chromium: &Path, profile: &Path) -> serde_json::Map<String, serde_json::Value> {
    let args = [
        "--headless".to_string(),
        "--no-sandbox".to_string(),
        "--disable-gpu".to_string(),
        // A container's /dev/shm is often too small for Chromium's shared
        // memory; a temporary directory does instead.
        "--disable-dev-shm-usage".to_string(),
        "--disable-quic".to_string(),
        "--no-first-run".to_string(),
        "--disable-background-networking".to_string(),
        "--disable-component-update".to_string(),
        "--disable-sync".to_string(),
        format!("--window-size={},{}", VIEWPORT.0, VIEWPORT.1),
        format!("--user-data-dir={}", profile.display()),
    ];
    let capabilities = json!({
        "browserName": "chrome",
        "goog:chromeOptions": {"binary": chromium, "args": args},
    });
    match capabilities {
        serde_json::Value::Object(map) => map,
        _ => unreachable!("a JSON object"),
    }
}

/// Sizes the window so that the page itself (without the browser's frame,
/// which headless Chromium still counts in the window) is [`VIEWPORT`].
async fn set_viewport(client: &Client) {
    let frame = client
        .execute(
            "return [window.outerWidth - window.innerWidth, window.outerHeight - window.innerHeight]",
            vec![],
        )
        .await
        .expect("the window's frame");
    let extra = |i: usize| {
        frame[i]
            .as_u64()
            .and_then(|v| u32::try_from(v).ok())
            .unwrap_or(0)
    };
    client
        .set_window_size(VIEWPORT.0 + extra(0), VIEWPORT.1 + extra(1))
        .await
        .unwrap();
}

/// Saves a screenshot of the viewport as `name` in the artifacts folder.
async fn screenshot(client: &Client, artifacts: &Path, name: &str) {
    let png = client.screenshot().await.expect("a screenshot");
    assert!(png.starts_with(b"\x89PNG"), "a PNG screenshot");
    std::fs::create_dir_all(artifacts).unwrap();
    let path = artifacts.join(name);
    std::fs::write(&path, png).unwrap();
    eprintln!("browser test: screenshot at {}", path.display());
}

/// Polls `check` until it gives a value, failing after [`WAIT`] with `what`.
async fn until<T, F, Fut>(what: &str, mut check: F) -> T
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Option<T>>,
{
    let deadline = Instant::now() + WAIT;
    loop {
        if let Some(value) = check().await {
            return value;
        }
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// The text of the first element at `css`, once there is one.
async fn text_of(client: &Client, css: &str) -> String {
    let element = client
        .wait()
        .at_most(WAIT)
        .for_element(Locator::Css(css))
        .await
        .unwrap_or_else(|e| panic!("no `{css}` on the page: {e}"));
    element.text().await.expect("an element's text")
}

/// Waits for the round page of `round` (its heading), after a navigation.
async fn wait_for_round(client: &Client, round: u32, rounds: u32) {
    let heading = format!("Round {round} of {rounds}");
    until(&format!("the heading `{heading}`"), || async {
        let h2 = client.find(Locator::Css("h2")).await.ok()?;
        h2.text().await.ok().filter(|t| *t == heading)
    })
    .await;
}

/// Checks that the round's Gantt chart is on the page with one bar per job
/// of the times form, and gives the number of jobs.
async fn check_chart(client: &Client, round: u32) -> usize {
    let chart = format!("svg[aria-label='schedule of round {round}']");
    let svg = client
        .wait()
        .at_most(WAIT)
        .for_element(Locator::Css(&chart))
        .await
        .unwrap_or_else(|e| panic!("no chart of round {round}: {e}"));
    assert!(svg.is_displayed().await.unwrap(), "the chart is hidden");
    let (_, _, width, height) = svg.rectangle().await.unwrap();
    assert!(
        width > 300.0 && height > 50.0,
        "the chart is {width} x {height} px"
    );
    let bars = svg.find_all(Locator::Css("rect")).await.unwrap();
    let fields = time_fields(client).await;
    assert!(!fields.is_empty(), "the round has no times form");
    assert_eq!(bars.len(), fields.len(), "one bar per job");
    fields.len()
}

/// The times form's seconds fields, in the schedule's order (`t0`, `t1`, ...).
async fn time_fields(client: &Client) -> Vec<Element> {
    client
        .find_all(Locator::Css("form[action*='/rounds/'] input[name^='t']"))
        .await
        .unwrap()
}

/// Replaces a field's text.
async fn type_into(field: &Element, text: &str) {
    field.clear().await.unwrap();
    field.send_keys(text).await.unwrap();
}

/// Clicks the element at `css` (a form's button).
async fn press(client: &Client, css: &str) {
    client
        .find(Locator::Css(css))
        .await
        .unwrap_or_else(|e| panic!("no `{css}` on the page: {e}"))
        .click()
        .await
        .unwrap();
}

/// Presses the submit button of round `round`'s form.
async fn submit_round(client: &Client, round: u32) {
    press(
        client,
        &format!("form[action*='/rounds/{round}'] button[type='submit']"),
    )
    .await;
}

/// The validation message beside field `i`, if any.
async fn message_beside(client: &Client, i: usize) -> Option<String> {
    let beside = format!("input#t{i} + span.error");
    let span = client.find(Locator::Css(&beside)).await.ok()?;
    span.text().await.ok()
}

/// How many rounds of session `id` have their times, as stored.
fn recorded(store: &Arc<dyn Store>, id: i64) -> u32 {
    store
        .get(id)
        .expect("the store reads")
        .expect("the session is stored")
        .recorded
}

/// A plausible time for job `i`, seconds.
fn seconds(i: usize) -> String {
    format!("{:.1}", 80.0 + 7.5 * i as f64)
}

/// The operator's round: create a session from the form, type one bad time
/// (refused beside its field, nothing recorded), then every time, and see
/// round 2's chart.
async fn operator_round(client: &Client, base: &str, store: &Arc<dyn Store>, artifacts: &Path) {
    let rounds = 2;
    // Scripts and page loads stop after a while; finding an element does not
    // wait (the waits below poll with their own limits).
    client
        .update_timeouts(TimeoutConfiguration::new(
            Some(WAIT),
            Some(WAIT),
            Some(Duration::ZERO),
        ))
        .await
        .unwrap();
    client.goto(&format!("{base}/")).await.unwrap();
    set_viewport(client).await;
    assert_eq!(client.title().await.unwrap(), "proficio sessions");
    // Typed and chosen as a person would (the form offers no number of
    // generations, so round 1's search runs with the default settings, at
    // most the configured time limit).
    let field = |name: &'static str| async move {
        let css = format!("form[action='/sessions'] [name='{name}']");
        client
            .find(Locator::Css(&css))
            .await
            .unwrap_or_else(|e| panic!("no `{name}` in the create form: {e}"))
    };
    type_into(&field("name").await, "browser test").await;
    field("source").await.select_by_value("lego").await.unwrap();
    field("strategy")
        .await
        .select_by_label("explore-exploit")
        .await
        .unwrap();
    type_into(&field("rounds").await, &rounds.to_string()).await;
    press(client, "form[action='/sessions'] button[type='submit']").await;

    wait_for_round(client, 1, rounds).await;
    let url = client.current_url().await.unwrap();
    let id: i64 = url
        .path()
        .strip_prefix("/sessions/")
        .and_then(|id| id.parse().ok())
        .unwrap_or_else(|| panic!("landed on {url}, not a session's page"));
    assert_eq!(
        text_of(client, "h1").await,
        format!("Session {id}: browser test")
    );
    let jobs = check_chart(client, 1).await;
    assert_eq!(recorded(store, id), 0);

    // One negative time among good ones: the library refuses it, and the
    // page shows its message beside that field, keeping what was typed.
    let bad = jobs / 2;
    for (i, field) in time_fields(client).await.iter().enumerate() {
        let text = if i == bad {
            "-5".to_string()
        } else {
            seconds(i)
        };
        type_into(field, &text).await;
    }
    submit_round(client, 1).await;
    let message = until("a message beside the bad time", || {
        message_beside(client, bad)
    })
    .await;
    assert!(
        message.contains("-5"),
        "the message names the time: {message}"
    );
    for i in (0..jobs).filter(|&i| i != bad) {
        assert_eq!(message_beside(client, i).await, None, "field {i} is fine");
    }
    wait_for_round(client, 1, rounds).await;
    let fields = time_fields(client).await;
    assert_eq!(fields.len(), jobs);
    let kept = fields[(bad + 1) % jobs].prop("value").await.unwrap();
    assert_eq!(kept.as_deref(), Some(seconds((bad + 1) % jobs).as_str()));
    assert_eq!(recorded(store, id), 0, "a refused round records nothing");
    client
        .execute(
            "arguments[0].scrollIntoView({block: 'center'})",
            vec![serde_json::to_value(&fields[bad]).unwrap()],
        )
        .await
        .unwrap();
    screenshot(client, artifacts, "console-round-1-refused.png").await;

    // Every time valid: the round is recorded and round 2 is planned.
    for (i, field) in fields.iter().enumerate() {
        type_into(field, &seconds(i)).await;
    }
    submit_round(client, 1).await;
    wait_for_round(client, 2, rounds).await;
    assert_eq!(client.current_url().await.unwrap().path(), url.path());
    assert_eq!(check_chart(client, 2).await, jobs);
    assert!(client.find(Locator::Css("span.error")).await.is_err());
    let history = client
        .find_all(Locator::XPath(
            "//h2[.='Rounds']/following-sibling::table[1]//tr",
        ))
        .await
        .unwrap();
    assert_eq!(history.len(), 2, "the rounds table: a heading and round 1");
    assert_eq!(recorded(store, id), 1);

    screenshot(client, artifacts, "console-round-2.png").await;
}

/// A console with a token in the browser: a page leads to the sign-in form,
/// the token typed there signs in (the cookie then goes with every page),
/// and the create form (its `csrf` field) starts a session.
async fn operator_signs_in(client: &Client, base: &str, store: &Arc<dyn Store>) {
    client.goto(&format!("{base}/sessions/1")).await.unwrap();
    until("the sign-in form", || async {
        let url = client.current_url().await.ok()?;
        (url.path() == "/login").then_some(())
    })
    .await;
    assert_eq!(client.title().await.unwrap(), "Sign in");
    let sign_in = |token: &'static str| async move {
        let field = client
            .find(Locator::Css("form[action='/login'] input[name='token']"))
            .await
            .unwrap();
        type_into(&field, token).await;
        press(client, "form[action='/login'] button[type='submit']").await;
    };
    sign_in("wrong").await;
    let refused = text_of(client, "p.error").await;
    assert!(refused.contains("not this console's token"), "{refused}");
    sign_in("browser-s3cret").await;
    // Back where it was asked for: no session 1 yet, so the error page.
    until("the page asked for", || async {
        let url = client.current_url().await.ok()?;
        (url.path() == "/sessions/1").then_some(())
    })
    .await;
    client.goto(&format!("{base}/")).await.unwrap();
    assert_eq!(client.title().await.unwrap(), "proficio sessions");
    // The cookie is not readable by the page's scripts.
    let cookies = client
        .execute("return document.cookie", vec![])
        .await
        .unwrap();
    assert_eq!(cookies, serde_json::json!(""), "the cookie is HttpOnly");
    let rounds = client
        .find(Locator::Css("form[action='/sessions'] [name='rounds']"))
        .await
        .unwrap();
    type_into(&rounds, "1").await;
    press(client, "form[action='/sessions'] button[type='submit']").await;
    wait_for_round(client, 1, 1).await;
    assert_eq!(
        store.list().unwrap().len(),
        1,
        "the signed-in form created it"
    );
}

/// One job of the live page's table: its id, agent and state, as shown.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    job: String,
    agent: String,
    state: String,
}

/// The live page's jobs table, read in one script (the page may swap its
/// `main` between two WebDriver calls); empty while there is none.
async fn rows(client: &Client) -> Vec<Row> {
    let value = client
        .execute(
            "return [...document.querySelectorAll('table.jobs tr[data-job]')].map(function(r){\
               return [r.dataset.job, r.cells[1].textContent, r.cells[2].textContent];})",
            vec![],
        )
        .await
        .expect("the jobs table");
    value
        .as_array()
        .map(|rows| {
            rows.iter()
                .map(|r| Row {
                    job: r[0].as_str().unwrap().to_string(),
                    agent: r[1].as_str().unwrap().to_string(),
                    state: r[2].as_str().unwrap().to_string(),
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Each job's bar on the live chart of round `round`: the lane it is drawn
/// in (the lane whose name, a `text` of the drawing outside every bar, has
/// its baseline within the bar's height) and its colour.
async fn bars(client: &Client, round: u32) -> HashMap<String, (String, String)> {
    let value = client
        .execute(
            "var svg=document.querySelector(\"svg[aria-label='live schedule of round \"+arguments[0]+\"']\");\
             if(!svg)return null;\
             var names=[...svg.children].filter(function(e){return e.tagName==='text';});\
             var out={};\
             svg.querySelectorAll('g').forEach(function(g){\
               var title=g.querySelector('title'),rect=g.querySelector('rect');if(!title||!rect)return;\
               var top=parseFloat(rect.getAttribute('y')),bottom=top+parseFloat(rect.getAttribute('height'));\
               var lane=names.find(function(t){var y=parseFloat(t.getAttribute('y'));return y>=top&&y<=bottom;});\
               out[title.textContent.split(' (')[0]]=[lane?lane.textContent:'?',rect.getAttribute('fill')];});\
             return out;",
            vec![json!(round)],
        )
        .await
        .expect("the chart's bars");
    serde_json::from_value(value).unwrap_or_default()
}

/// The texts of the elements at `css`, read in one script.
async fn texts(client: &Client, css: &str) -> Vec<String> {
    let value = client
        .execute(
            "return [...document.querySelectorAll(arguments[0])].map(function(e){return e.textContent;})",
            vec![json!(css)],
        )
        .await
        .expect("the elements' texts");
    serde_json::from_value(value).unwrap_or_default()
}

/// Clicks the button at `css` once the page shows it; the live page may
/// swap its `main` meanwhile (each load's stream starts with the current
/// state), so the button is looked for again until a click goes through.
async fn press_live(client: &Client, css: &str) {
    until(&format!("`{css}` to be pressed"), || async {
        let button = client.find(Locator::Css(css)).await.ok()?;
        button.click().await.ok()
    })
    .await;
}

/// Clicks the job button labelled `label` (`Start build-car#1`, `Done ...`).
async fn press_labelled(client: &Client, label: &str) {
    press_live(client, &format!("button[aria-label='{label}']")).await;
}

/// Waits for the live page to show `job` in `state`.
async fn until_row(client: &Client, job: &str, state: &str) {
    until(&format!("`{job}` {state} on the live page"), || async {
        rows(client)
            .await
            .iter()
            .any(|r| r.job == job && r.state == state)
            .then_some(())
    })
    .await;
}

/// Posts `body` to the console's API at `path` and gives the answer (200).
async fn api_post(http: &reqwest::Client, base: &str, path: &str, body: &Value) -> Value {
    let response = http
        .post(format!("{base}{path}"))
        .json(body)
        .send()
        .await
        .unwrap();
    let status = response.status();
    let answer: Value = response.json().await.unwrap();
    assert!(status.is_success(), "{path}: {status} {answer}");
    answer
}

/// The boxes of the elements at `css` (left, top, width, height, CSS
/// pixels) and their texts, read in one script.
async fn boxes(client: &Client, css: &str) -> Vec<(f64, f64, f64, f64, String)> {
    let value = client
        .execute(
            "return [...document.querySelectorAll(arguments[0])].map(function(e){\
               var r=e.getBoundingClientRect();return [r.left,r.top,r.width,r.height,e.textContent];})",
            vec![json!(css)],
        )
        .await
        .expect("the elements' boxes");
    serde_json::from_value(value).unwrap_or_default()
}

/// Checks that every button at `css` is at least a touch target.
async fn check_touch_targets(client: &Client, css: &str) {
    let buttons = boxes(client, css).await;
    assert!(!buttons.is_empty(), "no `{css}` on the page");
    for (_, _, width, height, label) in buttons {
        assert!(
            width >= TOUCH && height >= TOUCH,
            "`{label}` is {width} x {height} px: too small to press on a tablet"
        );
    }
}

/// A live round on the live page, as a team at tablets runs it. The round
/// was started an hour ago (through the API's `ago`, as when Start was
/// pressed late), so the robot's deadline is at risk from the start. A
/// team then plays the round through the API (the page follows the stream
/// without a reload) while one person's first job runs on; its Done pressed
/// on the page finishes it an hour late, and the console re-plans: the page
/// lists the re-plan, and a job moves to another person's lane and row. The
/// rest is pressed Start and Done on the page to the end, and the page's
/// Start button starts the next round.
async fn operator_runs_a_live_round(client: &Client, base: &str, artifacts: &Path) {
    let http = reqwest::Client::new();
    let body = json!({"problem": common::lego(), "strategy": "exploit", "rounds": 2,
                      "name": "live", "generations": 30, "seed": 7});
    let view = api_post(&http, base, "/api/sessions", &body).await;
    assert_eq!(view["id"], 1);
    let started = api_post(
        &http,
        base,
        "/api/sessions/1/rounds/1/start",
        &json!({"ago": 3600}),
    )
    .await;
    // The late job: the first of the person with more jobs, so that the
    // other has work to take over when it ends.
    let people = ["alex", "sam"];
    let lists: Vec<Vec<String>> = people
        .iter()
        .map(|p| serde_json::from_value(view["schedule"]["agents"][p].clone()).unwrap())
        .collect();
    let busiest = usize::from(lists[1].len() > lists[0].len());
    let late = lists[busiest][0].clone();
    assert!(lists[busiest].len() >= 2, "{}", view["schedule"]);

    client
        .goto(&format!("{base}/sessions/1/live"))
        .await
        .unwrap();
    set_viewport(client).await;
    assert_eq!(client.title().await.unwrap(), "Session 1: live round 1");
    until_row(client, &late, "planned").await;
    // A tablet's view: the now line on the chart, buttons big enough for a
    // finger, and the deadline at risk in a banner above the chart, on the
    // first screen.
    client
        .wait()
        .at_most(WAIT)
        .for_element(Locator::Css("svg line.now"))
        .await
        .expect("the now line");
    check_touch_targets(client, "table.jobs button").await;
    let banners = boxes(client, "ul.deadlines li.at-risk").await;
    let [(_, top, _, _, text)] = banners.as_slice() else {
        panic!("not one deadline at risk: {banners:?}");
    };
    assert!(
        text.contains("AT RISK") && text.contains("build-robot#1 by 900"),
        "{text}"
    );
    assert!(
        *top < f64::from(VIEWPORT.1) / 2.0,
        "the banner is at {top} px"
    );
    screenshot(client, artifacts, "console-live-at-risk.png").await;

    // The team plays its events through the API, the late job running on;
    // the first is on the page within a few seconds, without a reload (a
    // mark left on the window would not survive one), by the stream.
    client
        .execute("window.unreloaded = true", vec![])
        .await
        .unwrap();
    let mut team = Team::taking(&[(late.as_str(), 1e6)]);
    let mut state = started;
    let mut first = true;
    while let Some(event) = team.next(&state) {
        if event["job"] == late.as_str() && event["event"] == "finish" {
            team.events.pop();
            break;
        }
        state = api_post(&http, base, "/api/sessions/1/rounds/1/events", &event).await;
        if first {
            first = false;
            let job = event["job"].as_str().unwrap();
            let posted = Instant::now();
            until_row(client, job, "started").await;
            let took = posted.elapsed();
            assert!(took < FOLLOWS, "the page followed the stream in {took:?}");
        }
    }
    assert!(state["replans"].as_array().unwrap().is_empty(), "{state}");
    let running: Vec<&Value> = state["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|j| j["state"] != "finished")
        .collect();
    assert!(
        running
            .iter()
            .any(|j| j["job"] == late.as_str() && j["state"] == "started")
    );
    // The page shows what the API answered last, still without a reload.
    until("the page to show the team's last event", || async {
        let shown = rows(client).await;
        let planned = shown.iter().filter(|r| r.state == "planned").count();
        let expected = running.iter().filter(|j| j["state"] == "planned").count();
        (planned == expected && !shown.is_empty()).then_some(())
    })
    .await;
    let mark = client
        .execute("return window.unreloaded === true", vec![])
        .await
        .unwrap();
    assert_eq!(
        mark,
        json!(true),
        "the page reloaded instead of following the stream"
    );
    // A banner for exactly the deadlines the state has at risk.
    let at_risk = state["deadlines"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|d| d["met"] == false)
        .count();
    assert_eq!(
        boxes(client, "ul.deadlines li.at-risk").await.len(),
        at_risk,
        "{}",
        state["deadlines"]
    );

    // Done pressed on the page: the late job took an hour, and the console
    // re-plans its person's remaining jobs.
    let before_rows = rows(client).await;
    let before_bars = bars(client, 1).await;
    press_labelled(client, &format!("Done {late}")).await;
    let replans = until("the re-plan on the page", || async {
        let items = texts(client, "ul.replans li").await;
        (!items.is_empty()).then_some(items)
    })
    .await;
    assert!(
        replans[0].contains(&format!("`{late}` took")),
        "the re-plan says why: {replans:?}"
    );
    until_row(client, &late, "finished").await;
    let after_rows = rows(client).await;
    let after_bars = bars(client, 1).await;
    let moved: Vec<&Row> = after_rows
        .iter()
        .filter(|r| {
            before_rows
                .iter()
                .any(|b| b.job == r.job && b.agent != r.agent)
        })
        .collect();
    assert!(
        !moved.is_empty(),
        "no job changed hands: {before_rows:?} then {after_rows:?}"
    );
    for row in &moved {
        let (before, after) = (&before_bars[&row.job], &after_bars[&row.job]);
        assert_eq!(
            after.0, row.agent,
            "`{}`'s bar is in its new agent's lane",
            row.job
        );
        assert_ne!(before.0, after.0, "`{}`'s bar moved lanes", row.job);
    }
    // A bar keeps its task's colour through the re-plan.
    assert_eq!(before_bars.len(), rows(client).await.len());
    for (job, (_, colour)) in &before_bars {
        assert_eq!(&after_bars[job].1, colour, "`{job}` changed colour");
    }
    check_touch_targets(client, "table.jobs button").await;
    screenshot(client, artifacts, "console-live-replanned.png").await;

    // The rest with the page's buttons: one job at a time, each started and
    // then done, until the round is recorded and the next one shown.
    loop {
        let shown = rows(client).await;
        let heading = texts(client, "h1").await;
        if heading.iter().any(|h| h.ends_with("live round 2")) {
            break;
        }
        if let Some(row) = shown.iter().find(|r| r.state == "started") {
            press_labelled(client, &format!("Done {}", row.job)).await;
            let job = row.job.clone();
            until("the job done", || async {
                let now = rows(client).await;
                let heading = texts(client, "h1").await;
                (heading.iter().any(|h| h.ends_with("live round 2"))
                    || now.iter().any(|r| r.job == job && r.state == "finished"))
                .then_some(())
            })
            .await;
        } else if let Some(row) = shown.iter().find(|r| r.state == "planned") {
            press_labelled(client, &format!("Start {}", row.job)).await;
            until_row(client, &row.job.clone(), "started").await;
        } else {
            panic!("round 1 is neither running nor recorded: {shown:?}");
        }
    }
    // Round 1 was recorded from the events; round 2 starts with its button.
    let session = get_json(&http, &format!("{base}/api/sessions/1")).await;
    assert_eq!(session["round"], 2, "{session}");
    press_live(client, "form[action='/sessions/1/live/start'] button").await;
    until("round 2 running on the page", || async {
        let status = texts(client, "p.status").await;
        status.iter().any(|s| s.starts_with("Now")).then_some(())
    })
    .await;
    check_touch_targets(client, "table.jobs button").await;
    screenshot(client, artifacts, "console-live-round-2.png").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_operator_records_a_round_in_the_browser() {
    let chromium = binary("PROFICIO_CHROMIUM", "/usr/bin/chromium");
    let chromedriver = binary("PROFICIO_CHROMEDRIVER", "/usr/bin/chromedriver");
    let missing: Vec<String> = [&chromium, &chromedriver]
        .into_iter()
        .filter(|p| !p.is_file())
        .map(|p| p.display().to_string())
        .collect();
    if !missing.is_empty() {
        let what = missing.join(" and ");
        assert!(
            !browser_required(),
            "PROFICIO_REQUIRE_BROWSER is set but {what} is missing: run .ci/browser-deps"
        );
        eprintln!(
            "skipped: the browser test needs {what}; .ci/browser-deps installs Chromium and its driver"
        );
        return;
    }
    let started = Instant::now();

    let dir = tempfile::tempdir().unwrap();
    let store = sqlite_store(&dir.path().join("console.db"));
    let (base, server) = serve(store.clone(), Config::default()).await;

    let profile = dir.path().join("profile");
    std::fs::create_dir(&profile).unwrap();
    let driver = Driver::start(&chromedriver, dir.path());
    let mut builder = ClientBuilder::new(HttpConnector::new());
    builder.capabilities(capabilities(&chromium, &profile));
    let connect = builder.connect(&driver.url);
    let client = match tokio::time::timeout(WAIT, connect).await {
        Ok(Ok(client)) => client,
        Ok(Err(e)) => panic!("no browser session: {e}\n{}", driver.log_text()),
        Err(_) => panic!("no browser session within {WAIT:?}\n{}", driver.log_text()),
    };

    // The workspace's root is two folders above this crate's.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .unwrap();
    let artifacts = root.join("target/test-artifacts");
    // A second console, with a token, on a store of its own.
    let guarded_store = sqlite_store(&dir.path().join("guarded.db"));
    let config = Config {
        token: Some("browser-s3cret".into()),
        time_limit: 2.0,
    };
    let (guarded_base, guarded) = serve(guarded_store.clone(), config).await;
    // A third, for the live round, whose re-plans search for at most 2 s.
    let config = Config {
        time_limit: 2.0,
        ..Config::default()
    };
    let (live_base, live) = serve(sqlite_store(&dir.path().join("live.db")), config).await;
    let outcome = tokio::time::timeout(WHOLE, async {
        operator_round(&client, &base, &store, &artifacts).await;
        operator_signs_in(&client, &guarded_base, &guarded_store).await;
        operator_runs_a_live_round(&client, &live_base, &artifacts).await;
    })
    .await;
    // The session is closed on success; on a failure the driver's drop ends
    // the browser with it.
    let _ = tokio::time::timeout(Duration::from_secs(10), client.close()).await;
    drop(driver);
    server.abort();
    guarded.abort();
    live.abort();
    assert!(outcome.is_ok(), "the browser test took over {WHOLE:?}");
    eprintln!("browser test: {:.1} s", started.elapsed().as_secs_f64());
}
