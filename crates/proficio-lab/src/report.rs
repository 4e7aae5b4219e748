//! The files of a report: its folder and each file written into it, with the
//! errors the command reports.

use std::path::Path;

use crate::LabError;

/// Creates the output directory, or explains why it cannot.
pub fn prepare_out(dir: &Path) -> Result<(), LabError> {
    std::fs::create_dir_all(dir).map_err(|error| LabError::Unreadable {
        file: dir.display().to_string(),
        error,
    })
}

/// Writes one file of the report.
pub fn write_file(dir: &Path, name: &str, contents: &str) -> Result<(), LabError> {
    std::fs::write(dir.join(name), contents).map_err(LabError::Output)
}
