//! Where the console keeps sessions: the narrow [`Store`] interface and its
//! backends, SQLite ([`SqliteStore`], the default) and PostgreSQL
//! ([`PostgresStore`], for several consoles sharing one database); [`open`]
//! picks one from the `--db` argument.
//!
//! A store keeps each session as the library's session document
//! (`Session::to_json`, `FORMAT.md` "Session file") plus a few columns read
//! from it for listing, and each person's questionnaire answers. It never
//! interprets the documents: the library does. Every method is one
//! transaction. The methods are blocking; the server calls them off the async
//! threads (`tokio::task::spawn_blocking`), so a backend may block on its
//! connection. The unit tests of both backends run one contract (`contract`
//! below), and `tests/api.rs` runs the same tests against every backend.

mod postgres;
mod sqlite;

use std::sync::Arc;

pub use postgres::{POOL_SIZE, POSTGRES_SCHEMA_VERSION, PostgresStore, ScratchDatabase, redact};
pub use sqlite::{SCHEMA_VERSION, SqliteStore};

/// Whether `db` names a PostgreSQL database (a `postgres://` or
/// `postgresql://` URL) rather than an SQLite file.
pub fn is_postgres(db: &str) -> bool {
    db.starts_with("postgres://") || db.starts_with("postgresql://")
}

/// Opens the store `db` names: a `postgres://` or `postgresql://` URL is a
/// PostgreSQL database, anything else the path of an SQLite file (created if
/// missing). Errors name the database (a URL without its password).
///
/// Blocking: it connects (and migrates) before it returns. The store's
/// methods block too, so the server calls them off the async threads.
pub fn open(db: &str) -> Result<Arc<dyn Store>, StoreError> {
    if is_postgres(db) {
        Ok(Arc::new(PostgresStore::open(db)?))
    } else {
        let store = SqliteStore::open(std::path::Path::new(db))
            .map_err(|e| StoreError(format!("{db}: {}", e.0)))?;
        Ok(Arc::new(store))
    }
}

/// A stored session: its id, listing columns and document.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredSession {
    /// The session's id (from 1, never reused).
    pub id: i64,
    /// Its name (may be empty).
    pub name: String,
    /// Its strategy's name.
    pub strategy: String,
    /// Whether the strategy was drawn at random when the session was created.
    pub drawn: bool,
    /// The number of rounds.
    pub rounds: u32,
    /// How many rounds have their times.
    pub recorded: u32,
    /// The session document (the library's JSON).
    pub document: String,
}

/// A session to store (its id is given by the store).
#[derive(Clone, Debug, PartialEq)]
pub struct NewSession {
    /// Its name (may be empty).
    pub name: String,
    /// Its strategy's name.
    pub strategy: String,
    /// Whether the strategy was drawn at random.
    pub drawn: bool,
    /// The number of rounds.
    pub rounds: u32,
    /// The session document.
    pub document: String,
}

impl NewSession {
    /// The session as stored under `id`, no round recorded yet.
    fn stored(self, id: i64) -> StoredSession {
        StoredSession {
            id,
            name: self.name,
            strategy: self.strategy,
            drawn: self.drawn,
            rounds: self.rounds,
            recorded: 0,
            document: self.document,
        }
    }
}

/// What a conditional update did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Update {
    /// The document was replaced.
    Done,
    /// No session has that id.
    NotFound,
    /// The stored session had another count of recorded rounds: nothing changed.
    Conflict,
}

impl Update {
    /// The outcome of an update that changed `changed` rows: done if it
    /// changed the one, otherwise a conflict if the session exists (asked
    /// only then, in the update's transaction) and not found if it does not.
    fn of(
        changed: u64,
        session_exists: impl FnOnce() -> Result<bool, StoreError>,
    ) -> Result<Update, StoreError> {
        Ok(if changed == 1 {
            Update::Done
        } else if session_exists()? {
            Update::Conflict
        } else {
            Update::NotFound
        })
    }
}

/// One person's stored questionnaire.
#[derive(Clone, Debug, PartialEq)]
pub struct StoredSurvey {
    /// The session it belongs to.
    pub session: i64,
    /// The person (an agent id of the session's problem).
    pub person: String,
    /// The answers (the library's JSON: an array of eighteen numbers).
    pub answers: String,
}

/// What storing a questionnaire did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurveyAdded {
    /// The answers were stored.
    Done,
    /// No session has that id.
    NotFound,
    /// That person already has answers in that session: nothing changed.
    Exists,
}

impl SurveyAdded {
    /// The outcome of an insert into an existing session that added `added`
    /// rows: none means the person had answers there already.
    fn of(added: u64) -> SurveyAdded {
        if added == 1 {
            SurveyAdded::Done
        } else {
            SurveyAdded::Exists
        }
    }
}

/// A stored live round (`FORMAT.md`, "Live rounds"): the library's
/// `LiveRound` document of one round of a session, and how many times it
/// has been written (every write checks it, as sessions check `recorded`).
#[derive(Clone, Debug, PartialEq)]
pub struct StoredLive {
    /// The session.
    pub session: i64,
    /// The round, from 1.
    pub round: u32,
    /// How many times it has been written (from 1).
    pub version: u32,
    /// The live round document (the library's JSON).
    pub document: String,
}

/// A change of a live round to store in one transaction, with the change of
/// its session that the same event made (a re-plan, the round recorded).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveWrite<'a> {
    /// The session.
    pub session: i64,
    /// The round, from 1.
    pub round: u32,
    /// The stored version this change was made from (`None`: none was stored).
    pub read: Option<u32>,
    /// The new live round document.
    pub document: &'a str,
    /// The session's new document, when the event changed it.
    pub session_document: Option<SessionWrite<'a>>,
}

/// A session's new document, written only if it still has `read` rounds recorded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SessionWrite<'a> {
    /// The recorded rounds of the document the change was made from.
    pub read: u32,
    /// The recorded rounds of the new document.
    pub recorded: u32,
    /// The new document.
    pub document: &'a str,
}

/// A failure of the store itself (not of the input).
#[derive(Debug, thiserror::Error)]
#[error("store: {0}")]
pub struct StoreError(pub String);

/// The console's store: sessions, each changed only as a whole and only when
/// it is still as the caller read it.
pub trait Store: Send + Sync + 'static {
    /// Stores a new session and returns it with its id.
    fn create(&self, session: NewSession) -> Result<StoredSession, StoreError>;
    /// Every session, by id (documents included).
    fn list(&self) -> Result<Vec<StoredSession>, StoreError>;
    /// One session.
    fn get(&self, id: i64) -> Result<Option<StoredSession>, StoreError>;
    /// Replaces session `id`'s document by `document` (with `recorded` rounds
    /// recorded) only if the stored one has `expected` rounds recorded, in one
    /// transaction: of two submissions of the same round, one wins.
    fn update_if_recorded(
        &self,
        id: i64,
        expected: u32,
        recorded: u32,
        document: &str,
    ) -> Result<Update, StoreError>;
    /// Stores `person`'s questionnaire answers (the library's JSON) in
    /// session `session`, unless that person already has answers there.
    fn add_survey(
        &self,
        session: i64,
        person: &str,
        answers: &str,
    ) -> Result<SurveyAdded, StoreError>;
    /// The questionnaires of one session, or of all (by session, then in the
    /// order they were stored).
    fn surveys(&self, session: Option<i64>) -> Result<Vec<StoredSurvey>, StoreError>;
    /// Round `round` of session `session` as a live round, if it was run live.
    fn live_round(&self, session: i64, round: u32) -> Result<Option<StoredLive>, StoreError>;
    /// Stores a live round's change, and its session's when it has one, in
    /// one transaction: only if the live round is still the version it was
    /// read at (or still absent) and the session still has the rounds
    /// recorded that it was read with; otherwise nothing changes
    /// ([`Update::Conflict`]).
    fn write_live(&self, write: &LiveWrite<'_>) -> Result<Update, StoreError>;
}

/// The behaviour every backend must show, written once and run by each
/// backend's unit tests on a fresh, empty store.
#[cfg(test)]
pub(crate) mod contract {
    use super::*;

    pub fn new_session(name: &str) -> NewSession {
        NewSession {
            name: name.into(),
            strategy: "exploit".into(),
            drawn: false,
            rounds: 5,
            document: "{}".into(),
        }
    }

    pub fn updates_only_the_round_it_read(store: &dyn Store) {
        let a = store.create(new_session("a")).unwrap();
        assert_eq!(a.id, 1);
        assert_eq!(
            store.update_if_recorded(1, 0, 1, "{\"r\":1}").unwrap(),
            Update::Done
        );
        assert_eq!(
            store.update_if_recorded(1, 0, 1, "{\"r\":2}").unwrap(),
            Update::Conflict
        );
        assert_eq!(
            store.update_if_recorded(7, 0, 1, "{}").unwrap(),
            Update::NotFound
        );
        let got = store.get(1).unwrap().unwrap();
        assert_eq!((got.recorded, got.document.as_str()), (1, "{\"r\":1}"));
        assert!(store.get(2).unwrap().is_none());
        let drawn = store
            .create(NewSession {
                drawn: true,
                rounds: 100,
                ..new_session("b \u{e9}\u{1f916}")
            })
            .unwrap();
        assert_eq!(drawn.id, 2);
        assert_eq!(store.get(2).unwrap().unwrap(), drawn);
        let list = store.list().unwrap();
        assert_eq!(list.iter().map(|s| s.id).collect::<Vec<_>>(), [1, 2]);
        assert_eq!(list[0], got);
    }

    pub fn a_person_answers_once_per_session(store: &dyn Store) {
        store.create(new_session("a")).unwrap();
        store.create(new_session("b")).unwrap();
        for (session, person, answers, outcome) in [
            (1, "ann", "[1]", SurveyAdded::Done),
            (1, "ann", "[2]", SurveyAdded::Exists),
            (2, "ann", "[3]", SurveyAdded::Done),
            (9, "ann", "[4]", SurveyAdded::NotFound),
            (1, "bo", "[5]", SurveyAdded::Done),
        ] {
            assert_eq!(
                store.add_survey(session, person, answers).unwrap(),
                outcome,
                "{person}'s answers {answers} in session {session}"
            );
        }
        let all = store.surveys(None).unwrap();
        let answers: Vec<&str> = all.iter().map(|s| s.answers.as_str()).collect();
        assert_eq!(answers, ["[1]", "[5]", "[3]"]);
        assert_eq!(store.surveys(Some(2)).unwrap().len(), 1);
        assert_eq!(store.surveys(Some(1)).unwrap()[1].person, "bo");
        assert!(store.surveys(Some(9)).unwrap().is_empty());
    }

    /// Eight threads submit the same round of one session at once: exactly
    /// one replaces the document.
    pub fn concurrent_submissions_one_wins(store: &dyn Store) {
        store.create(new_session("race")).unwrap();
        let barrier = std::sync::Barrier::new(8);
        let outcomes: Vec<Update> = std::thread::scope(|scope| {
            let handles: Vec<_> = (0..8)
                .map(|i| {
                    let barrier = &barrier;
                    scope.spawn(move || {
                        barrier.wait();
                        store
                            .update_if_recorded(1, 0, 1, &format!("{{\"by\":{i}}}"))
                            .unwrap()
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let done = outcomes.iter().filter(|&&o| o == Update::Done).count();
        assert_eq!(done, 1, "{outcomes:?}");
        assert!(outcomes.iter().all(|&o| o != Update::NotFound));
        let winner = outcomes.iter().position(|&o| o == Update::Done).unwrap();
        let got = store.get(1).unwrap().unwrap();
        assert_eq!(got.document, format!("{{\"by\":{winner}}}"));
        assert_eq!(got.recorded, 1);
    }

    /// A live round's change is stored with its session's, both or neither,
    /// and only over the version it was made from.
    pub fn live_rounds_change_with_their_session(store: &dyn Store) {
        store.create(new_session("live")).unwrap();
        assert_eq!(store.live_round(1, 1).unwrap(), None);
        let first = LiveWrite {
            session: 1,
            round: 1,
            read: None,
            document: "{\"e\":1}",
            session_document: None,
        };
        assert_eq!(store.write_live(&first).unwrap(), Update::Done);
        assert_eq!(
            store.write_live(&first).unwrap(),
            Update::Conflict,
            "created twice"
        );
        let missing = LiveWrite {
            session: 9,
            ..first
        };
        assert_eq!(store.write_live(&missing).unwrap(), Update::NotFound);
        // A change whose session was recorded meanwhile changes neither.
        store.update_if_recorded(1, 0, 1, "{\"r\":1}").unwrap();
        let stale = LiveWrite {
            read: Some(1),
            document: "{\"e\":2}",
            session_document: Some(SessionWrite {
                read: 0,
                recorded: 1,
                document: "{\"r\":\"stale\"}",
            }),
            ..first
        };
        assert_eq!(store.write_live(&stale).unwrap(), Update::Conflict);
        let live = store.live_round(1, 1).unwrap().unwrap();
        assert_eq!((live.version, live.document.as_str()), (1, "{\"e\":1}"));
        assert_eq!(store.get(1).unwrap().unwrap().document, "{\"r\":1}");
        let fresh = LiveWrite {
            session_document: Some(SessionWrite {
                read: 1,
                recorded: 2,
                document: "{\"r\":2}",
            }),
            ..stale
        };
        assert_eq!(store.write_live(&fresh).unwrap(), Update::Done);
        let live = store.live_round(1, 1).unwrap().unwrap();
        assert_eq!((live.version, live.document.as_str()), (2, "{\"e\":2}"));
        let session = store.get(1).unwrap().unwrap();
        assert_eq!(
            (session.recorded, session.document.as_str()),
            (2, "{\"r\":2}")
        );
        assert_eq!(
            store.write_live(&fresh).unwrap(),
            Update::Conflict,
            "version 1 is gone"
        );
        assert_eq!(store.live_round(1, 2).unwrap(), None);
    }

    /// What one store wrote, the next one opened on the same database reads.
    pub fn reopening_keeps_sessions(open: &dyn Fn() -> Result<Box<dyn Store>, StoreError>) {
        {
            let store = open().unwrap();
            store.create(new_session("x")).unwrap();
            store.update_if_recorded(1, 0, 1, "{\"r\":1}").unwrap();
            store.add_survey(1, "ann", "[1]").unwrap();
        }
        let store = open().unwrap();
        let list = store.list().unwrap();
        assert_eq!(list.len(), 1);
        assert_eq!(
            (list[0].recorded, list[0].document.as_str()),
            (1, "{\"r\":1}")
        );
        assert_eq!(store.surveys(None).unwrap().len(), 1);
        assert_eq!(store.create(new_session("y")).unwrap().id, 2);
    }
}
