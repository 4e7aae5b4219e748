//! Reading and validating every file kind never panics: problems,
//! schedules and observations against a fixed problem, and session documents.

#![no_main]

use libfuzzer_sys::fuzz_target;
use proficio::format::ObservationsFile;
use proficio::observations::{check_observations_file, validate_observations};
use proficio::online::Session;
use proficio::parse::{detect_kind, from_text, parse_value};
use proficio::{Problem, Schedule};
use std::sync::OnceLock;

/// The bundled example, against which schedules and observations are read.
fn lego_cell() -> &'static Problem {
    static PROBLEM: OnceLock<Problem> = OnceLock::new();
    PROBLEM.get_or_init(|| {
        Problem::from_json(include_str!("../../examples/lego-cell.json"))
            .expect("the bundled example is valid")
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(value) = parse_value(text) {
        let _ = detect_kind(&value);
    }
    let problem = Problem::from_json(text);
    if let Ok(problem) = &problem {
        // A problem that reads back must write out and read back the same.
        let written = serde_json::to_string(&problem.to_file()).expect("a problem serialises");
        let again = Problem::from_json(&written).expect("a written problem reads back");
        assert_eq!(again.jobs().len(), problem.jobs().len());
    }
    let _ = Schedule::from_json(lego_cell(), text);
    if let Ok(file) = from_text::<ObservationsFile>(text) {
        let _ = check_observations_file(&file);
        let _ = validate_observations(lego_cell(), &file);
    }
    let _ = Session::from_json(text);
});
