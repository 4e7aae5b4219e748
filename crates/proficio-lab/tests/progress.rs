//! An experiment reports its progress as it promises: it begins once with the
//! number of steps, advances exactly that many times, finishes, and notes what
//! it wrote; and its report does not depend on who watches.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use proficio_lab::learning::LearningExperiment;
use proficio_lab::study::StudyExperiment;
use proficio_lab::{Progress, Silent};

#[derive(Default)]
struct Counting {
    total: Mutex<Vec<(u64, &'static str)>>,
    advanced: AtomicU64,
    finished: AtomicU64,
    notes: Mutex<Vec<String>>,
}

impl Progress for Counting {
    fn begin(&self, total: u64, unit: &'static str) {
        self.total.lock().unwrap().push((total, unit));
    }
    fn message(&self, _: &str) {}
    fn advance(&self) {
        self.advanced.fetch_add(1, Ordering::SeqCst);
    }
    fn finish(&self) {
        self.finished.fetch_add(1, Ordering::SeqCst);
    }
    fn note(&self, text: &str) {
        self.notes.lock().unwrap().push(text.to_string());
    }
}

fn check(progress: &Counting, unit: &str) {
    let begun = progress.total.lock().unwrap().clone();
    assert_eq!(begun.len(), 1, "begun once: {begun:?}");
    assert_eq!(begun[0].1, unit);
    assert_eq!(progress.advanced.load(Ordering::SeqCst), begun[0].0);
    assert_eq!(progress.finished.load(Ordering::SeqCst), 1);
    let notes = progress.notes.lock().unwrap();
    assert!(
        notes.iter().any(|n| n.contains("report.md")),
        "the report is noted: {notes:?}"
    );
}

#[test]
fn the_learning_experiment_advances_once_per_instance() {
    let dir = tempfile::tempdir().unwrap();
    let settings = LearningExperiment {
        out: dir.path().join("watched"),
        instances: 2,
        population: 8,
        iterations: 4,
        bootstrap: 3,
        ..LearningExperiment::default()
    };
    let progress = Counting::default();
    proficio_lab::learning::run(&settings, &progress).unwrap();
    check(&progress, "instances");
    // Unwatched, the same settings write the same results.
    let unwatched = LearningExperiment {
        out: dir.path().join("unwatched"),
        ..settings.clone()
    };
    proficio_lab::learning::run(&unwatched, &Silent).unwrap();
    let read = |out: &std::path::Path| std::fs::read(out.join("results.csv")).unwrap();
    assert_eq!(read(&settings.out), read(&unwatched.out));
}

#[test]
fn the_study_experiment_advances_once_per_session_and_checks_first() {
    let dir = tempfile::tempdir().unwrap();
    let template = proficio::parse::from_text(proficio::bundled::LEGO_CELL).unwrap();
    let settings = StudyExperiment {
        out: dir.path().to_path_buf(),
        sessions: 3,
        rounds: 2,
        generations: 5,
        no_replan: true,
        sweep_sessions: 2,
        lambdas: vec![0.0, 50.0],
        ..StudyExperiment::default()
    };
    let progress = Counting::default();
    proficio_lab::study::run(&settings, &template, &progress).unwrap();
    check(&progress, "sessions");
    for name in [
        "report.md",
        "results.csv",
        "sessions.csv",
        "survey.csv",
        "sweep.csv",
    ] {
        assert!(dir.path().join(name).exists(), "{name}");
    }
    // The synthetic questionnaires are analysed in the report: two people
    // in each of 12 sessions.
    let report = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    assert!(report.contains("## The questionnaire in simulation: H2 to H4"));
    assert!(report.contains("24 respondents in 12 sessions"), "{report}");
    let bad = StudyExperiment {
        sessions: 2,
        ..settings
    };
    let error = proficio_lab::study::run(&bad, &template, &Silent).unwrap_err();
    assert!(error.is_usage());
    assert_eq!(
        error.to_string(),
        "--sessions must be at least 3 (the tests need a few sessions per strategy)"
    );
}
