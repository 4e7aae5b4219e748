//! The recorded rounds of a session as study rows ([`study_rows`]), for
//! exports and the study's analysis.

use super::Session;

/// The recorded rounds of a session as study rows (one per job, `FORMAT.md`,
/// "Study file"), named `name`. Finish times are written only when every
/// recorded time has one (the column is on every row or on none).
pub fn study_rows(session: &Session, name: &str) -> Vec<crate::study::StudyRow> {
    let recorded = || {
        session
            .history()
            .iter()
            .filter_map(|r| r.times.as_ref().map(|t| (r.round, t)))
    };
    let with_finish = recorded().all(|(_, times)| times.iter().all(|t| t.finish.is_some()));
    recorded()
        .flat_map(|(round, times)| {
            times.iter().map(move |t| crate::study::StudyRow {
                session: name.to_string(),
                strategy: session.strategy().as_str().into(),
                round,
                agent: t.agent.clone(),
                task: t.task.clone(),
                duration: t.duration,
                finish: if with_finish { t.finish } else { None },
            })
        })
        .collect()
}
