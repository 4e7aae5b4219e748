//! The console's pages in a real browser: the app on a free loopback port
//! with a temporary database, Debian's headless Chromium driven over
//! WebDriver (chromedriver, with fantoccini), an operator's round typed in,
//! then a sign-in to a console with a token.
//!
//! It needs `/usr/bin/chromium` and `/usr/bin/chromedriver` (`.ci/browser-deps`
//! installs them; `PROFICIO_CHROMIUM` and `PROFICIO_CHROMEDRIVER` name other
//! binaries). Without them the test says it is skipped and passes, unless
//! `PROFICIO_REQUIRE_BROWSER` is set (as `.ci/run` does), when it fails. The
//! last page is saved as `target/test-artifacts/console-round-2.png`, and the
//! page with the refused time as `console-round-1-refused.png` beside it.

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use fantoccini::elements::Element;
use fantoccini::wd::TimeoutConfiguration;
use fantoccini::{Client, ClientBuilder, Locator};
use hyper_util::client::legacy::connect::HttpConnector;
use proficio_console::store::{SqliteStore, Store};
use proficio_console::{Config, app};
use serde_json::json;

/// The longest any one wait may take: a page load (which may include a
/// round's search, at most `Config::default().time_limit` seconds), the
/// driver's start or an element's appearance. Nothing waits without a limit,
/// so a hung browser fails the test instead of holding CI.
const WAIT: Duration = Duration::from_secs(60);

/// The whole test's limit, on top of the waits' own.
const WHOLE: Duration = Duration::from_secs(240);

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
    let store: Arc<dyn Store> =
        Arc::new(SqliteStore::open(&dir.path().join("console.db")).expect("the store opens"));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let base = format!("http://{}", listener.local_addr().unwrap());
    let server = tokio::spawn({
        let app = app(store.clone(), Config::default());
        async move { axum::serve(listener, app).await.unwrap() }
    });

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
    let guarded_store: Arc<dyn Store> =
        Arc::new(SqliteStore::open(&dir.path().join("guarded.db")).expect("the store opens"));
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let guarded_base = format!("http://{}", listener.local_addr().unwrap());
    let guarded = tokio::spawn({
        let config = Config {
            token: Some("browser-s3cret".into()),
            time_limit: 2.0,
        };
        let app = app(guarded_store.clone(), config);
        async move { axum::serve(listener, app).await.unwrap() }
    });
    let outcome = tokio::time::timeout(WHOLE, async {
        operator_round(&client, &base, &store, &artifacts).await;
        operator_signs_in(&client, &guarded_base, &guarded_store).await;
    })
    .await;
    // The session is closed on success; on a failure the driver's drop ends
    // the browser with it.
    let _ = tokio::time::timeout(Duration::from_secs(10), client.close()).await;
    drop(driver);
    server.abort();
    guarded.abort();
    assert!(outcome.is_ok(), "the browser test took over {WHOLE:?}");
    eprintln!("browser test: {:.1} s", started.elapsed().as_secs_f64());
}
