//! `proficio experiment ...`: reproducible experiments with reports.

pub mod bound;
pub mod learning;
pub mod peer;
pub mod search;
pub mod study;

use std::path::Path;

use crate::args::ExperimentCommand;
use crate::failure::Failure;

/// Runs one experiment.
pub fn run(command: &ExperimentCommand) -> Result<(), Failure> {
    match command {
        ExperimentCommand::Bound(args) => bound::run(args),
        ExperimentCommand::Learning(args) => learning::run(args),
        ExperimentCommand::Search(args) => search::run(args),
        ExperimentCommand::Study(args) => study::run(args),
    }
}

/// Creates the output directory, or explains why it cannot.
pub fn prepare_out(dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir).map_err(|error| Failure::Unreadable {
        file: dir.display().to_string(),
        error,
    })
}

/// Writes one file of the report.
pub fn write_file(dir: &Path, name: &str, contents: &str) -> Result<(), Failure> {
    std::fs::write(dir.join(name), contents).map_err(Failure::Output)
}

/// The `q` quantile (0..=1) of values, by linear interpolation; NaN when empty.
pub fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = q * (v.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos - pos.floor());
    if i + 1 < v.len() {
        v[i] * (1.0 - frac) + v[i + 1] * frac
    } else {
        v[i]
    }
}

/// Mean of values (NaN when empty).
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate() {
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 1.0), 4.0);
        assert_eq!(percentile(&v, 0.5), 2.5);
        assert!(percentile(&[], 0.5).is_nan());
        assert_eq!(mean(&v), 2.5);
    }
}
