//! The SQLite backend: one file, WAL mode, the schema's version in
//! `PRAGMA user_version`.

use std::path::Path;
use std::sync::Mutex;

use rusqlite::{Connection, OptionalExtension, Transaction, params};

use super::{
    LiveWrite, NewSession, Store, StoreError, StoredLive, StoredSession, StoredSurvey, SurveyAdded,
    Update,
};

impl From<rusqlite::Error> for StoreError {
    fn from(e: rusqlite::Error) -> Self {
        StoreError(e.to_string())
    }
}

/// The schema, one migration per version (`PRAGMA user_version` is the
/// number applied). Append; never edit a released one.
const MIGRATIONS: &[&str] = &[
    "CREATE TABLE sessions (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        name TEXT NOT NULL,
        strategy TEXT NOT NULL,
        drawn INTEGER NOT NULL,
        rounds INTEGER NOT NULL,
        recorded INTEGER NOT NULL,
        document TEXT NOT NULL,
        created TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
        updated TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now'))
    );",
    "CREATE TABLE surveys (
        id INTEGER PRIMARY KEY AUTOINCREMENT,
        session INTEGER NOT NULL REFERENCES sessions (id),
        person TEXT NOT NULL,
        answers TEXT NOT NULL,
        created TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
        UNIQUE (session, person)
    );",
    "CREATE TABLE live_rounds (
        session INTEGER NOT NULL REFERENCES sessions (id),
        round INTEGER NOT NULL,
        version INTEGER NOT NULL,
        document TEXT NOT NULL,
        updated TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%fZ', 'now')),
        PRIMARY KEY (session, round)
    );",
];

/// The schema version this build writes.
pub const SCHEMA_VERSION: usize = MIGRATIONS.len();

/// Sessions in an SQLite file (WAL mode, one connection behind a mutex).
pub struct SqliteStore {
    connection: Mutex<Connection>,
}

impl SqliteStore {
    /// Opens (creating if needed) the database at `path` and brings its
    /// schema up to date. A database of a newer schema is refused.
    pub fn open(path: &Path) -> Result<SqliteStore, StoreError> {
        let mut connection = Connection::open(path)?;
        connection.pragma_update(None, "journal_mode", "WAL")?;
        connection.pragma_update(None, "synchronous", "NORMAL")?;
        connection.pragma_update(None, "foreign_keys", "ON")?;
        connection.busy_timeout(std::time::Duration::from_secs(5))?;
        migrate(&mut connection)?;
        Ok(SqliteStore {
            connection: Mutex::new(connection),
        })
    }

    fn connection(&self) -> std::sync::MutexGuard<'_, Connection> {
        // A panic while holding the lock cannot leave a half-written
        // transaction (SQLite rolls it back), so the connection stays usable.
        self.connection
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

fn migrate(connection: &mut Connection) -> Result<(), StoreError> {
    let version: usize =
        connection.pragma_query_value(None, "user_version", |row| row.get::<_, i64>(0))? as usize;
    if version > MIGRATIONS.len() {
        return Err(StoreError(format!(
            "the database has schema version {version}; this proficio knows up to {}",
            MIGRATIONS.len()
        )));
    }
    for (i, sql) in MIGRATIONS.iter().enumerate().skip(version) {
        let tx = connection.transaction()?;
        tx.execute_batch(sql)?;
        tx.pragma_update(None, "user_version", (i + 1) as i64)?;
        tx.commit()?;
    }
    Ok(())
}

const COLUMNS: &str = "id, name, strategy, drawn, rounds, recorded, document";

fn row_to_session(row: &rusqlite::Row<'_>) -> rusqlite::Result<StoredSession> {
    Ok(StoredSession {
        id: row.get(0)?,
        name: row.get(1)?,
        strategy: row.get(2)?,
        drawn: row.get(3)?,
        rounds: row.get(4)?,
        recorded: row.get(5)?,
        document: row.get(6)?,
    })
}

/// Whether session `id` exists, asked in the transaction `tx`.
fn session_exists(tx: &Transaction, id: i64) -> Result<bool, StoreError> {
    let found: Option<i64> = tx
        .query_row("SELECT id FROM sessions WHERE id = ?1", [id], |r| r.get(0))
        .optional()?;
    Ok(found.is_some())
}

impl Store for SqliteStore {
    fn create(&self, session: NewSession) -> Result<StoredSession, StoreError> {
        let connection = self.connection();
        let id = connection.query_row(
            "INSERT INTO sessions (name, strategy, drawn, rounds, recorded, document)
             VALUES (?1, ?2, ?3, ?4, 0, ?5) RETURNING id",
            params![
                session.name,
                session.strategy,
                session.drawn,
                session.rounds,
                session.document
            ],
            |row| row.get(0),
        )?;
        Ok(session.stored(id))
    }

    fn list(&self) -> Result<Vec<StoredSession>, StoreError> {
        let connection = self.connection();
        let mut statement =
            connection.prepare_cached(&format!("SELECT {COLUMNS} FROM sessions ORDER BY id"))?;
        let rows = statement.query_map([], row_to_session)?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    fn get(&self, id: i64) -> Result<Option<StoredSession>, StoreError> {
        let connection = self.connection();
        let mut statement =
            connection.prepare_cached(&format!("SELECT {COLUMNS} FROM sessions WHERE id = ?1"))?;
        Ok(statement.query_row([id], row_to_session).optional()?)
    }

    fn update_if_recorded(
        &self,
        id: i64,
        expected: u32,
        recorded: u32,
        document: &str,
    ) -> Result<Update, StoreError> {
        let mut connection = self.connection();
        let tx = connection.transaction()?;
        let changed = tx.execute(
            "UPDATE sessions SET document = ?1, recorded = ?2,
                 updated = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')
             WHERE id = ?3 AND recorded = ?4",
            params![document, recorded, id, expected],
        )?;
        let outcome = Update::of(changed as u64, || session_exists(&tx, id))?;
        tx.commit()?;
        Ok(outcome)
    }

    fn add_survey(
        &self,
        session: i64,
        person: &str,
        answers: &str,
    ) -> Result<SurveyAdded, StoreError> {
        let mut connection = self.connection();
        let tx = connection.transaction()?;
        if !session_exists(&tx, session)? {
            return Ok(SurveyAdded::NotFound);
        }
        let added = tx.execute(
            "INSERT INTO surveys (session, person, answers) VALUES (?1, ?2, ?3)
             ON CONFLICT (session, person) DO NOTHING",
            params![session, person, answers],
        )?;
        tx.commit()?;
        Ok(SurveyAdded::of(added as u64))
    }

    fn surveys(&self, session: Option<i64>) -> Result<Vec<StoredSurvey>, StoreError> {
        let connection = self.connection();
        let mut statement = connection.prepare_cached(
            "SELECT session, person, answers FROM surveys
             WHERE ?1 IS NULL OR session = ?1 ORDER BY session, id",
        )?;
        let rows = statement.query_map([session], |row| {
            Ok(StoredSurvey {
                session: row.get(0)?,
                person: row.get(1)?,
                answers: row.get(2)?,
            })
        })?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    fn live_round(&self, session: i64, round: u32) -> Result<Option<StoredLive>, StoreError> {
        let connection = self.connection();
        let mut statement = connection.prepare_cached(
            "SELECT version, document FROM live_rounds WHERE session = ?1 AND round = ?2",
        )?;
        Ok(statement
            .query_row(params![session, round], |row| {
                Ok(StoredLive {
                    session,
                    round,
                    version: row.get(0)?,
                    document: row.get(1)?,
                })
            })
            .optional()?)
    }

    fn write_live(&self, write: &LiveWrite<'_>) -> Result<Update, StoreError> {
        let mut connection = self.connection();
        let tx = connection.transaction()?;
        if !session_exists(&tx, write.session)? {
            return Ok(Update::NotFound);
        }
        // Dropping the transaction without a commit rolls back whatever of
        // the change was written before a conflict.
        let changed = match write.read {
            None => tx.execute(
                "INSERT INTO live_rounds (session, round, version, document)
                 VALUES (?1, ?2, 1, ?3) ON CONFLICT (session, round) DO NOTHING",
                params![write.session, write.round, write.document],
            )?,
            Some(read) => tx.execute(
                "UPDATE live_rounds SET document = ?1, version = ?2,
                     updated = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')
                 WHERE session = ?3 AND round = ?4 AND version = ?5",
                params![write.document, read + 1, write.session, write.round, read],
            )?,
        };
        if changed != 1 {
            return Ok(Update::Conflict);
        }
        if let Some(session) = write.session_document {
            let changed = tx.execute(
                "UPDATE sessions SET document = ?1, recorded = ?2,
                     updated = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')
                 WHERE id = ?3 AND recorded = ?4",
                params![
                    session.document,
                    session.recorded,
                    write.session,
                    session.read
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

#[cfg(test)]
mod tests {
    use super::super::contract;
    use super::*;

    fn store(dir: &tempfile::TempDir) -> SqliteStore {
        SqliteStore::open(&dir.path().join("s.db")).unwrap()
    }

    /// Runs a contract test on a fresh store in a temporary directory.
    fn on_a_fresh_store(check: fn(&dyn Store)) {
        let dir = tempfile::tempdir().unwrap();
        check(&store(&dir));
    }

    #[test]
    fn contract_updates_only_the_round_it_read() {
        on_a_fresh_store(contract::updates_only_the_round_it_read);
    }

    #[test]
    fn contract_a_person_answers_once_per_session() {
        on_a_fresh_store(contract::a_person_answers_once_per_session);
    }

    #[test]
    fn contract_concurrent_submissions_one_wins() {
        on_a_fresh_store(contract::concurrent_submissions_one_wins);
    }

    #[test]
    fn contract_live_rounds_change_with_their_session() {
        on_a_fresh_store(contract::live_rounds_change_with_their_session);
    }

    #[test]
    fn reopening_keeps_sessions_and_refuses_a_newer_schema() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.db");
        contract::reopening_keeps_sessions(&|| {
            SqliteStore::open(&path).map(|s| Box::new(s) as Box<dyn Store>)
        });
        let connection = Connection::open(&path).unwrap();
        let version: i64 = connection
            .pragma_query_value(None, "user_version", |r| r.get(0))
            .unwrap();
        assert_eq!(version as usize, SCHEMA_VERSION);
        let mode: String = connection
            .pragma_query_value(None, "journal_mode", |r| r.get(0))
            .unwrap();
        assert_eq!(mode, "wal");
        connection.pragma_update(None, "user_version", 99).unwrap();
        drop(connection);
        let message = SqliteStore::open(&path).err().expect("refused").0;
        assert!(
            message.contains("the database has schema version 99; this proficio knows up to 3"),
            "{message}"
        );
    }
}
