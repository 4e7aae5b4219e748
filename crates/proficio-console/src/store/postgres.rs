//! The PostgreSQL backend: several consoles may share one database.
//!
//! It uses the synchronous `postgres` crate (no sqlite linked, unlike sqlx,
//! which cannot share a build with rusqlite) behind a small bounded pool of
//! connections, because the server calls the store from many blocking
//! threads at once. Connections are plain TCP or Unix-socket connections
//! without TLS (`NoTls`): for a database on the same machine or a lab's own
//! network, not across the internet.
//!
//! Each `postgres::Client` drives its connection with a runtime of its own
//! and blocks on it, which is allowed on the server's blocking threads
//! (`spawn_blocking`) but panics on an async worker thread; so a connection
//! is only ever used by the store's methods, and every connection that is
//! closed is closed on a thread of its own (see [`discard`]), wherever the
//! store happens to be dropped.

use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};
use std::time::Duration;

use postgres::{Client, NoTls, Row, Transaction};

use super::{
    LiveWrite, NewSession, Store, StoreError, StoredLive, StoredSession, StoredSurvey, SurveyAdded,
    Update,
};

impl From<postgres::Error> for StoreError {
    fn from(e: postgres::Error) -> Self {
        // The crate's Display of a server error is only "db error"; the
        // server's own message says what went wrong.
        match e.as_db_error() {
            Some(db) => StoreError(format!("PostgreSQL: {}", db.message())),
            None => StoreError(format!("PostgreSQL: {}", with_causes(&e))),
        }
    }
}

/// An error's message followed by its causes' (the crate's own message for a
/// failed connection is only "error connecting to server").
fn with_causes(e: &dyn std::error::Error) -> String {
    let mut message = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        message.push_str(": ");
        message.push_str(&c.to_string());
        cause = c.source();
    }
    message
}

/// The schema, one migration per version (the table `proficio_schema` has a
/// row for each version applied). Append; never edit a released one.
///
/// Session documents are stored uncompressed (`STORAGE EXTERNAL`): every
/// recorded round rewrites the whole document, and PostgreSQL's default
/// compression (pglz) of a 130 kB document took about 5 ms of the server's
/// time per write, measured, against well under 1 ms to store it as it is.
const MIGRATIONS: &[&str] = &[
    "CREATE TABLE sessions (
        id BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
        name TEXT NOT NULL,
        strategy TEXT NOT NULL,
        drawn BOOLEAN NOT NULL,
        rounds INTEGER NOT NULL,
        recorded INTEGER NOT NULL,
        document TEXT NOT NULL,
        created TIMESTAMPTZ NOT NULL DEFAULT now(),
        updated TIMESTAMPTZ NOT NULL DEFAULT now()
    );
    ALTER TABLE sessions ALTER COLUMN document SET STORAGE EXTERNAL;",
    "CREATE TABLE surveys (
        id BIGINT GENERATED ALWAYS AS IDENTITY PRIMARY KEY,
        session BIGINT NOT NULL REFERENCES sessions (id),
        person TEXT NOT NULL,
        answers TEXT NOT NULL,
        created TIMESTAMPTZ NOT NULL DEFAULT now(),
        UNIQUE (session, person)
    );",
    "CREATE TABLE live_rounds (
        session BIGINT NOT NULL REFERENCES sessions (id),
        round INTEGER NOT NULL,
        version INTEGER NOT NULL,
        document TEXT NOT NULL,
        updated TIMESTAMPTZ NOT NULL DEFAULT now(),
        PRIMARY KEY (session, round)
    );",
];

/// The schema version this build writes.
pub const POSTGRES_SCHEMA_VERSION: usize = MIGRATIONS.len();

/// The key of the advisory lock that serialises migrations (any fixed
/// number; this one is "proficio" in ASCII, folded to 63 bits).
const MIGRATION_LOCK: i64 = 0x7072_6f66_6963_696f;

/// How many connections the pool opens at most. The store's methods are
/// short (one statement or two), so a few connections serve many blocking
/// threads; the rest wait their turn rather than crowding the server.
pub const POOL_SIZE: usize = 8;

/// How long a connection may take to open, unless the URL's
/// `connect_timeout` says otherwise.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);

/// How long a method waits for a free connection before it fails.
const POOL_WAIT: Duration = Duration::from_secs(30);

/// Sessions in a PostgreSQL database, through a bounded pool of connections.
pub struct PostgresStore {
    pool: Pool,
}

impl PostgresStore {
    /// Connects to the database at `url` (`postgres://` or `postgresql://`,
    /// the libpq URL form) and brings its schema up to date, under an
    /// advisory lock so that consoles starting at once migrate it once. A
    /// database of a newer schema is refused. Errors name the URL without its
    /// password.
    pub fn open(url: &str) -> Result<PostgresStore, StoreError> {
        let shown = redact(url);
        let mut config: postgres::Config = url.parse().map_err(|e| {
            StoreError(format!(
                "{shown}: not a PostgreSQL URL: {}",
                with_causes(&e)
            ))
        })?;
        // A server that does not answer (a wrong address, a firewall) should
        // fail the start within seconds, not after the system's TCP timeout.
        if config.get_connect_timeout().is_none() {
            config.connect_timeout(CONNECT_TIMEOUT);
        }
        // On a thread of its own, so that opening is safe from any thread,
        // an async one included (the first connection then joins the pool).
        let pool = off_thread(move || {
            let pool = Pool::new(config, POOL_SIZE);
            let mut client = pool.get().map_err(|e| {
                let reason = e.0.trim_start_matches("PostgreSQL: ");
                StoreError(format!("cannot connect to PostgreSQL at {shown}: {reason}"))
            })?;
            migrate(&mut client).map_err(|e| StoreError(format!("{shown}: {}", e.0)))?;
            drop(client);
            Ok(pool)
        })?;
        Ok(PostgresStore { pool })
    }
}

fn migrate(client: &mut Client) -> Result<(), StoreError> {
    let mut tx = client.transaction()?;
    // Held until the transaction ends: a second console starting at the same
    // time waits here, then finds the schema already applied.
    tx.execute("SELECT pg_advisory_xact_lock($1)", &[&MIGRATION_LOCK])?;
    tx.batch_execute(
        "CREATE TABLE IF NOT EXISTS proficio_schema (
            version INTEGER PRIMARY KEY,
            applied TIMESTAMPTZ NOT NULL DEFAULT now()
        )",
    )?;
    let version: i32 = tx
        .query_one("SELECT coalesce(max(version), 0) FROM proficio_schema", &[])?
        .get(0);
    let version = usize::try_from(version).unwrap_or(0);
    if version > MIGRATIONS.len() {
        return Err(StoreError(format!(
            "the database has schema version {version}; this proficio knows up to {}",
            MIGRATIONS.len()
        )));
    }
    for (i, sql) in MIGRATIONS.iter().enumerate().skip(version) {
        tx.batch_execute(sql)?;
        tx.execute(
            "INSERT INTO proficio_schema (version) VALUES ($1)",
            &[&(i as i32 + 1)],
        )?;
    }
    tx.commit()?;
    Ok(())
}

/// `url` with the password of its user part replaced by `***`, for messages.
pub fn redact(url: &str) -> String {
    let Some((scheme, rest)) = url.split_once("://") else {
        return url.to_string();
    };
    let end = rest.find(['/', '?']).unwrap_or(rest.len());
    let (authority, tail) = rest.split_at(end);
    let authority = match authority.rsplit_once('@') {
        Some((user, host)) => match user.split_once(':') {
            Some((name, _)) => format!("{name}:***@{host}"),
            None => format!("{user}@{host}"),
        },
        None => authority.to_string(),
    };
    // A password may also be given as a query parameter.
    let tail = match tail.split_once('?') {
        Some((path, query)) => {
            let query: Vec<String> = query
                .split('&')
                .map(|pair| match pair.split_once('=') {
                    Some(("password", _)) => "password=***".to_string(),
                    _ => pair.to_string(),
                })
                .collect();
            format!("{path}?{}", query.join("&"))
        }
        None => tail.to_string(),
    };
    format!("{scheme}://{authority}{tail}")
}

const COLUMNS: &str = "id, name, strategy, drawn, rounds, recorded, document";

fn count(value: i32, what: &str) -> Result<u32, StoreError> {
    u32::try_from(value).map_err(|_| StoreError(format!("stored {what} {value} is negative")))
}

fn row_to_session(row: &Row) -> Result<StoredSession, StoreError> {
    Ok(StoredSession {
        id: row.try_get(0)?,
        name: row.try_get(1)?,
        strategy: row.try_get(2)?,
        drawn: row.try_get(3)?,
        rounds: count(row.try_get(4)?, "rounds")?,
        recorded: count(row.try_get(5)?, "recorded")?,
        document: row.try_get(6)?,
    })
}

/// PostgreSQL's text cannot hold U+0000 (SQLite's can): say so plainly
/// rather than pass on the server's "invalid byte sequence".
fn text<'a>(value: &'a str, what: &str) -> Result<&'a str, StoreError> {
    if value.contains('\0') {
        Err(StoreError(format!(
            "PostgreSQL cannot store the character U+0000, found in the {what}"
        )))
    } else {
        Ok(value)
    }
}

fn int(value: u32) -> Result<i32, StoreError> {
    i32::try_from(value).map_err(|_| StoreError(format!("{value} is too large to store")))
}

/// Whether session `id` exists, asked in the transaction `tx`.
fn session_exists(tx: &mut Transaction, id: i64) -> Result<bool, StoreError> {
    Ok(tx
        .query_opt("SELECT 1 FROM sessions WHERE id = $1", &[&id])?
        .is_some())
}

impl Store for PostgresStore {
    fn create(&self, session: NewSession) -> Result<StoredSession, StoreError> {
        let mut client = self.pool.get()?;
        let row = client.query_one(
            "INSERT INTO sessions (name, strategy, drawn, rounds, recorded, document)
             VALUES ($1, $2, $3, $4, 0, $5) RETURNING id",
            &[
                &text(&session.name, "session's name")?,
                &session.strategy,
                &session.drawn,
                &int(session.rounds)?,
                &session.document,
            ],
        )?;
        Ok(session.stored(row.try_get(0)?))
    }

    fn list(&self) -> Result<Vec<StoredSession>, StoreError> {
        let mut client = self.pool.get()?;
        let rows = client.query(&format!("SELECT {COLUMNS} FROM sessions ORDER BY id"), &[])?;
        rows.iter().map(row_to_session).collect()
    }

    fn get(&self, id: i64) -> Result<Option<StoredSession>, StoreError> {
        let mut client = self.pool.get()?;
        let row = client.query_opt(
            &format!("SELECT {COLUMNS} FROM sessions WHERE id = $1"),
            &[&id],
        )?;
        row.as_ref().map(row_to_session).transpose()
    }

    fn update_if_recorded(
        &self,
        id: i64,
        expected: u32,
        recorded: u32,
        document: &str,
    ) -> Result<Update, StoreError> {
        let mut client = self.pool.get()?;
        let mut tx = client.transaction()?;
        // Under READ COMMITTED a second UPDATE of the same row waits for the
        // first to commit, then checks its WHERE against the row as the first
        // left it: `recorded` no longer matches, so it changes nothing.
        let changed = tx.execute(
            "UPDATE sessions SET document = $1, recorded = $2, updated = now()
             WHERE id = $3 AND recorded = $4",
            &[&document, &int(recorded)?, &id, &int(expected)?],
        )?;
        let outcome = Update::of(changed, || session_exists(&mut tx, id))?;
        tx.commit()?;
        Ok(outcome)
    }

    fn add_survey(
        &self,
        session: i64,
        person: &str,
        answers: &str,
    ) -> Result<SurveyAdded, StoreError> {
        let mut client = self.pool.get()?;
        let mut tx = client.transaction()?;
        if !session_exists(&mut tx, session)? {
            return Ok(SurveyAdded::NotFound);
        }
        let added = tx.execute(
            "INSERT INTO surveys (session, person, answers) VALUES ($1, $2, $3)
             ON CONFLICT (session, person) DO NOTHING",
            &[&session, &text(person, "person's name")?, &answers],
        )?;
        tx.commit()?;
        Ok(SurveyAdded::of(added))
    }

    fn surveys(&self, session: Option<i64>) -> Result<Vec<StoredSurvey>, StoreError> {
        let mut client = self.pool.get()?;
        let rows = client.query(
            "SELECT session, person, answers FROM surveys
             WHERE $1::BIGINT IS NULL OR session = $1 ORDER BY session, id",
            &[&session],
        )?;
        rows.iter()
            .map(|row| {
                Ok(StoredSurvey {
                    session: row.try_get(0)?,
                    person: row.try_get(1)?,
                    answers: row.try_get(2)?,
                })
            })
            .collect()
    }

    fn live_round(&self, session: i64, round: u32) -> Result<Option<StoredLive>, StoreError> {
        let mut client = self.pool.get()?;
        let row = client.query_opt(
            "SELECT version, document FROM live_rounds WHERE session = $1 AND round = $2",
            &[&session, &int(round)?],
        )?;
        row.map(|row| {
            Ok(StoredLive {
                session,
                round,
                version: count(row.try_get(0)?, "version")?,
                document: row.try_get(1)?,
            })
        })
        .transpose()
    }

    fn write_live(&self, write: &LiveWrite<'_>) -> Result<Update, StoreError> {
        let mut client = self.pool.get()?;
        let mut tx = client.transaction()?;
        if !session_exists(&mut tx, write.session)? {
            return Ok(Update::NotFound);
        }
        let round = int(write.round)?;
        // As for sessions: under READ COMMITTED a second writer of the same
        // version waits for the first's row lock, then finds the version
        // moved on. Dropping the transaction uncommitted rolls it all back.
        let changed = match write.read {
            None => tx.execute(
                "INSERT INTO live_rounds (session, round, version, document)
                 VALUES ($1, $2, 1, $3) ON CONFLICT (session, round) DO NOTHING",
                &[&write.session, &round, &write.document],
            )?,
            Some(read) => tx.execute(
                "UPDATE live_rounds SET document = $1, version = $2, updated = now()
                 WHERE session = $3 AND round = $4 AND version = $5",
                &[
                    &write.document,
                    &int(read + 1)?,
                    &write.session,
                    &round,
                    &int(read)?,
                ],
            )?,
        };
        if changed != 1 {
            return Ok(Update::Conflict);
        }
        if let Some(session) = write.session_document {
            let changed = tx.execute(
                "UPDATE sessions SET document = $1, recorded = $2, updated = now()
                 WHERE id = $3 AND recorded = $4",
                &[
                    &session.document,
                    &int(session.recorded)?,
                    &write.session,
                    &int(session.read)?,
                ],
            )?;
            if changed != 1 {
                return Ok(Update::Conflict);
            }
        }
        tx.commit()?;
        Ok(Update::Done)
    }
}

/// Closes `clients` on a thread of its own and waits for it: closing a
/// `postgres::Client` blocks on its runtime, which would panic on an async
/// worker thread (where the last handle to the store may be dropped).
fn discard(clients: Vec<Client>) {
    if clients.is_empty() {
        return;
    }
    let _ = std::thread::spawn(move || drop(clients)).join();
}

/// A bounded pool: at most `size` connections open, idle ones reused, a
/// caller waiting (up to [`POOL_WAIT`]) when all are in use. Hand-written
/// rather than r2d2: it is forty lines, needs no background threads, and
/// controls where connections are closed (see [`discard`]).
struct Pool {
    config: postgres::Config,
    size: usize,
    state: Mutex<PoolState>,
    freed: Condvar,
}

struct PoolState {
    idle: Vec<Client>,
    open: usize,
}

impl Pool {
    fn new(config: postgres::Config, size: usize) -> Pool {
        Pool {
            config,
            size,
            state: Mutex::new(PoolState {
                idle: Vec::new(),
                open: 0,
            }),
            freed: Condvar::new(),
        }
    }

    fn lock(&self) -> MutexGuard<'_, PoolState> {
        // The state is a list and a count, consistent between statements,
        // so it stays usable after a panic elsewhere.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn get(&self) -> Result<Pooled<'_>, StoreError> {
        let deadline = std::time::Instant::now() + POOL_WAIT;
        let mut state = self.lock();
        loop {
            if let Some(client) = state.idle.pop() {
                if client.is_closed() {
                    // The server ended it (a restart, an idle timeout): open
                    // another in its place.
                    state.open -= 1;
                    drop(state);
                    discard(vec![client]);
                    state = self.lock();
                    continue;
                }
                return Ok(Pooled {
                    pool: self,
                    client: Some(client),
                });
            }
            if state.open < self.size {
                state.open += 1;
                drop(state);
                return match self.config.connect(NoTls) {
                    Ok(client) => Ok(Pooled {
                        pool: self,
                        client: Some(client),
                    }),
                    Err(e) => {
                        self.lock().open -= 1;
                        self.freed.notify_one();
                        Err(e.into())
                    }
                };
            }
            let now = std::time::Instant::now();
            if now >= deadline {
                return Err(StoreError(format!(
                    "no PostgreSQL connection came free within {} s (all {} in use)",
                    POOL_WAIT.as_secs(),
                    self.size
                )));
            }
            state = self
                .freed
                .wait_timeout(state, deadline - now)
                .unwrap_or_else(PoisonError::into_inner)
                .0;
        }
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        let idle = std::mem::take(&mut self.lock().idle);
        discard(idle);
    }
}

/// A connection taken from the pool, given back when dropped.
struct Pooled<'a> {
    pool: &'a Pool,
    client: Option<Client>,
}

impl std::ops::Deref for Pooled<'_> {
    type Target = Client;
    fn deref(&self) -> &Client {
        self.client
            .as_ref()
            .expect("a pooled connection until dropped")
    }
}

impl std::ops::DerefMut for Pooled<'_> {
    fn deref_mut(&mut self) -> &mut Client {
        self.client
            .as_mut()
            .expect("a pooled connection until dropped")
    }
}

impl Drop for Pooled<'_> {
    fn drop(&mut self) {
        let Some(client) = self.client.take() else {
            return;
        };
        let mut state = self.pool.lock();
        if client.is_closed() {
            state.open -= 1;
            drop(state);
            discard(vec![client]);
        } else {
            state.idle.push(client);
            drop(state);
        }
        self.pool.freed.notify_one();
    }
}

/// A database of its own for one test or benchmark run, created on the
/// PostgreSQL server of an admin URL and dropped (with whatever is still
/// connected to it) when this is dropped.
pub struct ScratchDatabase {
    admin: String,
    name: String,
    url: String,
}

impl ScratchDatabase {
    /// Creates a database with a fresh name on the server of `admin_url` (a
    /// URL whose user may create databases).
    pub fn create(admin_url: &str) -> Result<ScratchDatabase, StoreError> {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static NEXT: AtomicUsize = AtomicUsize::new(0);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos())
            .unwrap_or(0);
        let name = format!(
            "proficio_test_{}_{}_{}",
            std::process::id(),
            NEXT.fetch_add(1, Ordering::Relaxed),
            nanos % 1_000_000_000
        );
        let url = database_url(admin_url, &name)?;
        let admin = admin_url.to_string();
        let sql = format!("CREATE DATABASE {name}");
        off_thread(move || admin_execute(&admin, &sql))?;
        Ok(ScratchDatabase {
            admin: admin_url.to_string(),
            name,
            url,
        })
    }

    /// The database's URL.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// The database's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The database for a test, from the admin URL in the environment
    /// variable `PROFICIO_TEST_POSTGRES`. Without it the test is skipped
    /// (`None`, and a line on stderr saying so), unless
    /// `PROFICIO_REQUIRE_POSTGRES` is set: then this panics, failing the test.
    ///
    /// # Panics
    ///
    /// When PostgreSQL is required but not given, or the database cannot be
    /// created: these are the tests' failures.
    pub fn for_test(test: &str) -> Option<ScratchDatabase> {
        match std::env::var("PROFICIO_TEST_POSTGRES") {
            Ok(admin) if !admin.is_empty() => Some(
                ScratchDatabase::create(&admin)
                    .unwrap_or_else(|e| panic!("{test}: PROFICIO_TEST_POSTGRES: {}", e.0)),
            ),
            _ if std::env::var_os("PROFICIO_REQUIRE_POSTGRES").is_some() => panic!(
                "{test}: PROFICIO_REQUIRE_POSTGRES is set but PROFICIO_TEST_POSTGRES is not: \
                 set it to an admin URL (see .ci/postgres)"
            ),
            _ => {
                // Straight to the process's stderr: the test harness
                // captures `eprintln!`, and a skip should be seen.
                use std::io::Write;
                let _ = writeln!(
                    std::io::stderr().lock(),
                    "{test}: skipped: set PROFICIO_TEST_POSTGRES (see .ci/postgres)"
                );
                None
            }
        }
    }
}

impl Drop for ScratchDatabase {
    fn drop(&mut self) {
        let admin = self.admin.clone();
        let sql = format!("DROP DATABASE IF EXISTS {} WITH (FORCE)", self.name);
        // A database left behind is harmless (the server is a throwaway one).
        let _ = off_thread(move || admin_execute(&admin, &sql));
    }
}

/// Runs `work` on a thread of its own (the `postgres` crate must not block
/// an async worker thread) and waits for it.
fn off_thread<T: Send + 'static>(
    work: impl FnOnce() -> Result<T, StoreError> + Send + 'static,
) -> Result<T, StoreError> {
    std::thread::spawn(work)
        .join()
        .unwrap_or_else(|_| Err(StoreError("a PostgreSQL thread panicked".into())))
}

fn admin_execute(admin: &str, sql: &str) -> Result<(), StoreError> {
    let mut client = Client::connect(admin, NoTls).map_err(|e| {
        StoreError(format!(
            "cannot connect to PostgreSQL at {}: {}",
            redact(admin),
            StoreError::from(e).0.trim_start_matches("PostgreSQL: ")
        ))
    })?;
    client.batch_execute(sql)?;
    Ok(())
}

/// The URL of database `name` on the server of `admin_url`: its path
/// replaced, its query kept.
fn database_url(admin_url: &str, name: &str) -> Result<String, StoreError> {
    let Some((scheme, rest)) = admin_url.split_once("://") else {
        return Err(StoreError(format!(
            "{}: not a postgres:// URL",
            redact(admin_url)
        )));
    };
    let end = rest.find(['/', '?']).unwrap_or(rest.len());
    let (authority, tail) = rest.split_at(end);
    let query = tail.split_once('?').map(|(_, q)| q);
    Ok(match query {
        Some(q) => format!("{scheme}://{authority}/{name}?{q}"),
        None => format!("{scheme}://{authority}/{name}"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passwords_are_kept_out_of_messages() {
        assert_eq!(
            redact("postgres://ann:s3cret@db.lab:5432/proficio"),
            "postgres://ann:***@db.lab:5432/proficio"
        );
        assert_eq!(
            redact("postgresql://ann@db/p?sslmode=disable&password=s3cret"),
            "postgresql://ann@db/p?sslmode=disable&password=***"
        );
        assert_eq!(redact("postgres://db"), "postgres://db");
        assert_eq!(redact("postgres://a:b:c@h/d"), "postgres://a:***@h/d");
        assert_eq!(redact("not a url"), "not a url");
    }

    #[test]
    fn a_nul_character_is_named_not_sent() {
        assert_eq!(text("ann", "x").unwrap(), "ann");
        let e = text("a\0b", "session's name").unwrap_err();
        assert!(
            e.0.contains("U+0000, found in the session's name"),
            "{}",
            e.0
        );
    }

    #[test]
    fn a_scratch_database_keeps_the_servers_address() {
        assert_eq!(
            database_url("postgres://u:p@127.0.0.1:5433/postgres?x=1", "t1").unwrap(),
            "postgres://u:p@127.0.0.1:5433/t1?x=1"
        );
        assert_eq!(
            database_url("postgresql://h", "t2").unwrap(),
            "postgresql://h/t2"
        );
        assert!(database_url("h", "t").is_err());
    }

    #[test]
    fn an_unreachable_server_is_a_clear_error_without_the_password() {
        // Port 1 on loopback: nothing listens there, the refusal is immediate.
        let e = PostgresStore::open("postgres://ann:s3cret@127.0.0.1:1/x").err();
        let message = e.expect("no server there").0;
        assert!(
            message
                .starts_with("cannot connect to PostgreSQL at postgres://ann:***@127.0.0.1:1/x:"),
            "{message}"
        );
        assert!(!message.contains("s3cret"), "{message}");
        let e = PostgresStore::open("postgres://h/x?sslmode=sometimes").err();
        assert!(e.expect("a bad URL").0.contains("not a PostgreSQL URL"));
    }

    fn store(test: &str) -> Option<(ScratchDatabase, PostgresStore)> {
        let db = ScratchDatabase::for_test(test)?;
        let store = PostgresStore::open(db.url()).expect("the store opens");
        Some((db, store))
    }

    /// Runs a contract test on a fresh scratch database named after `test`
    /// (nothing where no PostgreSQL server is configured).
    fn on_a_fresh_store(test: &str, check: fn(&dyn Store)) {
        if let Some((_db, store)) = store(test) {
            check(&store);
        }
    }

    #[test]
    fn contract_updates_only_the_round_it_read() {
        on_a_fresh_store(
            "contract_updates_only_the_round_it_read",
            super::super::contract::updates_only_the_round_it_read,
        );
    }

    #[test]
    fn contract_a_person_answers_once_per_session() {
        on_a_fresh_store(
            "contract_a_person_answers_once_per_session",
            super::super::contract::a_person_answers_once_per_session,
        );
    }

    #[test]
    fn contract_concurrent_submissions_one_wins() {
        on_a_fresh_store(
            "contract_concurrent_submissions_one_wins",
            super::super::contract::concurrent_submissions_one_wins,
        );
    }

    #[test]
    fn contract_live_rounds_change_with_their_session() {
        on_a_fresh_store(
            "contract_live_rounds_change_with_their_session",
            super::super::contract::live_rounds_change_with_their_session,
        );
    }

    #[test]
    fn reopening_keeps_sessions_and_refuses_a_newer_schema() {
        let Some(db) =
            ScratchDatabase::for_test("reopening_keeps_sessions_and_refuses_a_newer_schema")
        else {
            return;
        };
        super::super::contract::reopening_keeps_sessions(&|| {
            PostgresStore::open(db.url()).map(|s| Box::new(s) as Box<dyn Store>)
        });
        let mut client = Client::connect(db.url(), NoTls).unwrap();
        let version: i32 = client
            .query_one("SELECT max(version) FROM proficio_schema", &[])
            .unwrap()
            .get(0);
        assert_eq!(version as usize, POSTGRES_SCHEMA_VERSION);
        client
            .execute("INSERT INTO proficio_schema (version) VALUES (99)", &[])
            .unwrap();
        drop(client);
        let message = PostgresStore::open(db.url()).err().expect("refused").0;
        assert!(
            message.contains("the database has schema version 99; this proficio knows up to 3"),
            "{message}"
        );
    }

    #[test]
    fn consoles_starting_at_once_migrate_once() {
        let Some(db) = ScratchDatabase::for_test("consoles_starting_at_once_migrate_once") else {
            return;
        };
        let url = db.url().to_string();
        let starts: Vec<_> = (0..6)
            .map(|_| {
                let url = url.clone();
                std::thread::spawn(move || PostgresStore::open(&url).map(|_| ()))
            })
            .collect();
        for start in starts {
            start.join().unwrap().expect("every console starts");
        }
        let mut client = Client::connect(&url, NoTls).unwrap();
        let rows = client
            .query("SELECT version FROM proficio_schema ORDER BY version", &[])
            .unwrap();
        let versions: Vec<i32> = rows.iter().map(|r| r.get(0)).collect();
        assert_eq!(versions, [1, 2, 3]);
    }

    #[test]
    fn the_pool_is_bounded_and_reuses_connections() {
        let Some((db, store)) = store("the_pool_is_bounded_and_reuses_connections") else {
            return;
        };
        let store = std::sync::Arc::new(store);
        store
            .create(super::super::contract::new_session("a"))
            .unwrap();
        let readers: Vec<_> = (0..32)
            .map(|_| {
                let store = store.clone();
                std::thread::spawn(move || {
                    for _ in 0..20 {
                        assert!(store.get(1).unwrap().is_some());
                    }
                })
            })
            .collect();
        for reader in readers {
            reader.join().unwrap();
        }
        assert!(store.pool.lock().open <= POOL_SIZE);
        let mut client = Client::connect(db.url(), NoTls).unwrap();
        let connected: i64 = client
            .query_one(
                "SELECT count(*) FROM pg_stat_activity WHERE datname = $1",
                &[&db.name()],
            )
            .unwrap()
            .get(0);
        // The pool's connections and this one.
        assert!(
            connected as usize <= POOL_SIZE + 1,
            "{connected} connections"
        );
    }
}
