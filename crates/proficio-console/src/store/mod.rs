//! Where the console keeps sessions: the narrow [`Store`] interface and its
//! backends, SQLite ([`SqliteStore`], the default) and PostgreSQL.
//!
//! A store keeps each session as the library's session document
//! (`Session::to_json`, `FORMAT.md` "Session file") plus a few columns read
//! from it for listing, and each person's questionnaire answers. It never
//! interprets the documents: the library does. Every method is one
//! transaction. The methods are blocking; the server calls them off the async
//! threads (`tokio::task::spawn_blocking`), so a backend may block on its
//! connection. `tests/api.rs` runs the same tests against every backend.

mod sqlite;

pub use sqlite::{SCHEMA_VERSION, SqliteStore};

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
}
