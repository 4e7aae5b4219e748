//! The limits of the settings front ends take from their users (a session's,
//! a simulated team's, a Monte Carlo sample count), written once.
//!
//! The command line, the console and the Python package each take these
//! settings from their users, each spelled its own way (`--time-limit`, the
//! JSON field `time_limit`, the keyword `time_limit`). They all check them here,
//! against one set of limits, and spell the setting in the message themselves
//! ([`SettingError::message`]). `Session::new` and `Session::from_json` apply the
//! same checks to a document's settings.

use std::fmt;

use super::session::{SessionConfig, Settings};
use super::team::TeamConfig;
use crate::learning::{self, Estimator};

/// The most rounds a session may have: a study's sessions have a handful, and
/// every round is a search.
pub const MAX_ROUNDS: u32 = 100;

/// The most generations of each round's search: about a minute of search per
/// round on the bundled cell, where the default is 60.
pub const MAX_GENERATIONS: usize = 10_000;

/// The most Monte Carlo samples an evaluation may draw: beyond it a run
/// takes minutes and the standard errors no longer move.
pub const MAX_SAMPLES: usize = 100_000_000;

/// A setting outside its limits.
#[derive(Clone, Debug, PartialEq)]
pub struct SettingError {
    /// The setting as the library's documents name it (`rounds`,
    /// `generations`, `time_limit`, `person_effect.share[1]`...).
    pub setting: String,
    /// What it must be, as the words after "must": `lie in [1, 100]`.
    pub expected: String,
    /// The value found, as text.
    pub found: String,
}

impl SettingError {
    fn new(setting: impl Into<String>, expected: impl Into<String>, found: impl ToString) -> Self {
        SettingError {
            setting: setting.into(),
            expected: expected.into(),
            found: found.to_string(),
        }
    }

    /// The message with the setting spelled as the front end spells it:
    /// `--time-limit must be a positive number of seconds, found -1`.
    pub fn message(&self, spelled: &str) -> String {
        format!("{spelled} must {}, found {}", self.expected, self.found)
    }

    /// The setting as a command-line flag: `time_limit` is `--time-limit`.
    pub fn flag(&self) -> String {
        format!("--{}", self.setting.replace('_', "-"))
    }
}

impl fmt::Display for SettingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message(&self.setting))
    }
}

impl std::error::Error for SettingError {}

/// `value` in `[low, high]`, or the error naming `setting`.
fn within<T: PartialOrd + fmt::Display>(
    setting: &str,
    value: T,
    low: T,
    high: T,
) -> Result<(), SettingError> {
    if low <= value && value <= high {
        Ok(())
    } else {
        Err(SettingError::new(
            setting,
            format!("lie in [{low}, {high}]"),
            value,
        ))
    }
}

/// A share: `value` in `[0, 1]`.
fn share(setting: &str, value: f64) -> Result<(), SettingError> {
    within(setting, value, 0.0, 1.0)
}

impl Settings {
    /// Checks the search and learning settings, and gives the estimator they name.
    pub fn check(&self) -> Result<Estimator, SettingError> {
        within("generations", self.generations, 1, MAX_GENERATIONS)?;
        if self.population == 0 {
            return Err(SettingError::new("population", "be at least 1", 0));
        }
        if let Some(t) = self.time_limit
            && !(t.is_finite() && t > 0.0)
        {
            return Err(SettingError::new(
                "time_limit",
                "be a positive number of seconds",
                t,
            ));
        }
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(SettingError::new(
                "lambda",
                "be a finite weight >= 0 (the paper's is 50)",
                self.lambda,
            ));
        }
        for (i, &value) in self.person_effect.share.iter().enumerate() {
            within(
                &format!("person_effect.share[{i}]"),
                value,
                0.0,
                learning::person::MAX_SHARE,
            )?;
        }
        Estimator::from_name(&self.estimator).ok_or_else(|| {
            SettingError::new(
                "estimator",
                "be posterior, map or kalman",
                format!("`{}`", self.estimator),
            )
        })
    }
}

impl SessionConfig {
    /// Checks the rounds and the settings.
    pub fn check(&self) -> Result<Estimator, SettingError> {
        check_rounds(self.rounds)?;
        self.settings.check()
    }
}

/// Checks a session's number of rounds.
pub fn check_rounds(rounds: u32) -> Result<(), SettingError> {
    within("rounds", rounds, 1, MAX_ROUNDS)
}

impl TeamConfig {
    /// Checks the simulated team's spread and shares.
    pub fn check(&self) -> Result<(), SettingError> {
        if !(self.spread.is_finite() && self.spread >= 0.0) {
            return Err(SettingError::new(
                "spread",
                "be a finite number >= 0",
                self.spread,
            ));
        }
        share("shared", self.shared)?;
        share("transfer", self.transfer)
    }
}

/// Checks a Monte Carlo sample count: 1 to [`MAX_SAMPLES`], or from 0 where
/// no samples is a choice (`show`, which then skips Monte Carlo).
pub fn check_samples(samples: usize, allow_zero: bool) -> Result<(), SettingError> {
    within("samples", samples, usize::from(!allow_zero), MAX_SAMPLES)
}

/// Checks the transfer share the scheduler's model is told (`model_transfer`).
pub fn check_model_transfer(transfer: f64) -> Result<(), SettingError> {
    share("model_transfer", transfer)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_limit_names_its_setting_and_value() {
        let mut config = SessionConfig::default();
        assert!(config.check().is_ok());
        config.rounds = 0;
        let error = config.check().unwrap_err();
        assert_eq!(
            error.message(&error.flag()),
            "--rounds must lie in [1, 100], found 0"
        );
        config.rounds = MAX_ROUNDS + 1;
        assert_eq!(config.check().unwrap_err().setting, "rounds");
        config.rounds = MAX_ROUNDS;
        assert!(config.check().is_ok());

        config.settings.time_limit = Some(-1.0);
        let error = config.check().unwrap_err();
        assert_eq!(
            error.message(&error.flag()),
            "--time-limit must be a positive number of seconds, found -1"
        );
        config.settings.time_limit = None;
        config.settings.generations = MAX_GENERATIONS + 1;
        assert_eq!(config.check().unwrap_err().setting, "generations");
        config.settings.generations = 1;
        config.settings.lambda = f64::NAN;
        assert_eq!(config.check().unwrap_err().setting, "lambda");
        config.settings.lambda = 0.0;
        config.settings.estimator = "oracle".into();
        let error = config.check().unwrap_err();
        assert_eq!(
            error.to_string(),
            "estimator must be posterior, map or kalman, found `oracle`"
        );
        config.settings.estimator = "kalman".into();
        assert_eq!(config.check(), Ok(Estimator::Kalman));
    }

    #[test]
    fn a_team_is_checked_share_by_share() {
        let mut team = TeamConfig::default();
        assert!(team.check().is_ok());
        team.transfer = 1.5;
        assert_eq!(
            team.check().unwrap_err().to_string(),
            "transfer must lie in [0, 1], found 1.5"
        );
        team.transfer = 1.0;
        team.shared = -0.1;
        assert_eq!(team.check().unwrap_err().setting, "shared");
        team.shared = 0.0;
        team.spread = f64::INFINITY;
        assert_eq!(team.check().unwrap_err().setting, "spread");
        assert!(check_model_transfer(0.5).is_ok() && check_model_transfer(2.0).is_err());
        let error = check_samples(0, false).unwrap_err();
        assert_eq!(
            error.message(&error.flag()),
            "--samples must lie in [1, 100000000], found 0"
        );
        assert!(check_samples(0, true).is_ok() && check_samples(MAX_SAMPLES, false).is_ok());
        assert_eq!(
            check_samples(MAX_SAMPLES + 1, true)
                .unwrap_err()
                .to_string(),
            "samples must lie in [0, 100000000], found 100000001"
        );
    }
}
