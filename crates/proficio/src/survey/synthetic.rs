//! Synthetic questionnaire answers, so that a simulated study's whole
//! analysis (sessions, questionnaire, H1 to H4, power) runs without people.
//!
//! The generator is a latent-variable model of the kind the questionnaire
//! analysis fits, plus the rounding of a Likert scale. For a person `p` of
//! session `s` under strategy `g`, the latent score of scale `c` is
//!
//! ```text
//! eta = base_c + effect_{g,c} + slope_c * (total_p - mean total) / 60 + u_s + e_p
//! ```
//!
//! with `total_p` the person's total recorded time over the session's rounds
//! (seconds; the slope is per minute above the study's mean), `u_s ~ N(0,
//! session_sd^2)` shared by the session's people (the random intercept) and
//! `e_p ~ N(0, person_sd^2)`. Each of the scale's items is answered
//! `round(eta + N(0, item_sd^2))` clamped to 1..7, and a reverse-scaled item
//! `8 -` that, so that its scored answer follows `eta` like the others. The
//! scale scores are then computed from the answers as the console does
//! ([`super::score`]).
//!
//! By default no strategy has an effect; `effects` adds one per strategy and
//! scale (in points of the 1 to 7 scale), which is how a study's power for
//! H2 to H4 can be explored.

use std::collections::HashMap;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use super::{ANSWER_RANGE, Answers, ITEMS, Scale, SurveyRow};
use crate::study::StudyRow;

/// One strategy's effect on the latent scores, in points of the scale.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrategyEffect {
    /// The strategy, as in the study file.
    pub strategy: String,
    /// Added to fluency.
    #[serde(default)]
    pub fluency: f64,
    /// Added to trust.
    #[serde(default)]
    pub trust: f64,
    /// Added to difficulty.
    #[serde(default)]
    pub difficulty: f64,
}

impl StrategyEffect {
    fn of(&self, scale: Scale) -> f64 {
        match scale {
            Scale::Fluency => self.fluency,
            Scale::Trust => self.trust,
            Scale::Difficulty => self.difficulty,
        }
    }
}

/// The generator's parameters (module documentation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SyntheticSurvey {
    /// Latent mean of fluency, trust and difficulty, in that order.
    pub base: [f64; 3],
    /// Change per minute of total time above the study's mean, per scale.
    pub slope: [f64; 3],
    /// Sd of the session's shared deviation.
    pub session_sd: f64,
    /// Sd of a person's own deviation.
    pub person_sd: f64,
    /// Sd of one answer around the person's latent score.
    pub item_sd: f64,
    /// Strategies' effects (none by default).
    pub effects: Vec<StrategyEffect>,
}

impl Default for SyntheticSurvey {
    /// Teams that find the work fluent and the robot fairly trustworthy,
    /// slower people finding it a little harder and less fluent; no strategy
    /// effect.
    fn default() -> Self {
        SyntheticSurvey {
            base: [5.0, 4.8, 3.0],
            slope: [-0.05, -0.05, 0.1],
            session_sd: 0.4,
            person_sd: 0.6,
            item_sd: 0.8,
            effects: Vec::new(),
        }
    }
}

fn scale_index(scale: Scale) -> usize {
    match scale {
        Scale::Fluency => 0,
        Scale::Trust => 1,
        Scale::Difficulty => 2,
    }
}

impl SyntheticSurvey {
    /// Checks that every number is finite and every sd at least 0.
    pub fn check(&self) -> Result<(), String> {
        let numbers = self.base.iter().chain(&self.slope).chain(
            self.effects
                .iter()
                .flat_map(|e| [&e.fluency, &e.trust, &e.difficulty]),
        );
        if numbers.clone().any(|x| !x.is_finite()) {
            return Err("the survey generator's numbers must be finite".into());
        }
        for (name, sd) in [
            ("session_sd", self.session_sd),
            ("person_sd", self.person_sd),
            ("item_sd", self.item_sd),
        ] {
            if !(sd.is_finite() && sd >= 0.0) {
                return Err(format!("{name} must be a finite number >= 0, found {sd}"));
            }
        }
        Ok(())
    }

    /// Answers for every person of `people` who has a job in each session of
    /// `rows`, in order of the sessions' first appearance and then of
    /// `people`; seeded, so the same inputs give the same answers.
    pub fn answers(&self, rows: &[StudyRow], people: &[String], seed: u64) -> Vec<SurveyRow> {
        // Each (session, person)'s total time, and the sessions' order.
        let mut sessions: Vec<(&str, &str)> = Vec::new();
        let mut totals: HashMap<(&str, &str), f64> = HashMap::new();
        for row in rows {
            if !sessions.iter().any(|(s, _)| *s == row.session) {
                sessions.push((&row.session, &row.strategy));
            }
            if people.contains(&row.agent) {
                *totals.entry((&row.session, &row.agent)).or_insert(0.0) += row.duration;
            }
        }
        let mean_total = if totals.is_empty() {
            0.0
        } else {
            totals.values().sum::<f64>() / totals.len() as f64
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let unit = Normal::new(0.0, 1.0).expect("a valid normal");
        let (low, high) = ANSWER_RANGE;
        let mut out = Vec::new();
        for (session, strategy) in sessions {
            let effect = self.effects.iter().find(|e| e.strategy == strategy);
            let shared: Vec<f64> = Scale::ALL
                .iter()
                .map(|_| self.session_sd * unit.sample(&mut rng))
                .collect();
            for person in people {
                let Some(&total) = totals.get(&(session, person.as_str())) else {
                    continue;
                };
                let latent: Vec<f64> = Scale::ALL
                    .iter()
                    .map(|&scale| {
                        let c = scale_index(scale);
                        self.base[c]
                            + effect.map_or(0.0, |e| e.of(scale))
                            + self.slope[c] * (total - mean_total) / 60.0
                            + shared[c]
                            + self.person_sd * unit.sample(&mut rng)
                    })
                    .collect();
                let answers: Vec<i64> = ITEMS
                    .iter()
                    .map(|item| {
                        let eta = latent[scale_index(item.scale)];
                        let answer = (eta + self.item_sd * unit.sample(&mut rng))
                            .round()
                            .clamp(f64::from(low), f64::from(high))
                            as i64;
                        if item.reversed {
                            i64::from(low + high) - answer
                        } else {
                            answer
                        }
                    })
                    .collect();
                out.push(SurveyRow {
                    session: session.to_string(),
                    strategy: strategy.to_string(),
                    person: person.clone(),
                    answers: Answers::new(answers).expect("answers clamped to the scale"),
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::survey::score;

    /// `sessions` sessions per strategy of two people (and a robot, who
    /// answers nothing), ann slower than bob.
    fn rows(strategies: &[&str], sessions: usize) -> Vec<StudyRow> {
        let mut rows = Vec::new();
        for strategy in strategies {
            for s in 0..sessions {
                for (agent, duration) in [("ann", 400.0), ("bob", 300.0), ("robot", 50.0)] {
                    rows.push(StudyRow {
                        session: format!("{strategy}-{s}"),
                        strategy: strategy.to_string(),
                        round: 1,
                        agent: agent.into(),
                        task: "kit".into(),
                        duration: duration + s as f64,
                        finish: None,
                    });
                }
            }
        }
        rows
    }

    fn people() -> Vec<String> {
        vec!["ann".into(), "bob".into()]
    }

    #[test]
    fn every_person_of_every_session_answers_and_the_seed_repeats_them() {
        let rows = rows(&["x", "y"], 3);
        let generator = SyntheticSurvey::default();
        let answers = generator.answers(&rows, &people(), 5);
        assert_eq!(answers.len(), 2 * 3 * 2);
        assert_eq!(
            (answers[0].session.as_str(), answers[0].person.as_str()),
            ("x-0", "ann")
        );
        assert!(answers.iter().all(|a| a.person != "robot"));
        assert_eq!(answers, generator.answers(&rows, &people(), 5));
        assert_ne!(answers, generator.answers(&rows, &people(), 6));
    }

    #[test]
    fn a_strategy_effect_moves_its_scores_by_about_the_effect() {
        // 200 sessions of two people per strategy; y gets +1 trust. The
        // scores' difference of means has sd below 0.1 here (session sd 0.4,
        // person sd 0.6, item sd 0.8 over 4 items, 400 people per strategy),
        // and rounding and clamping shrink an effect of 1 only slightly at
        // these levels; 0.75 to 1.25 is more than 2.5 sd either side.
        let rows = rows(&["x", "y"], 200);
        let generator = SyntheticSurvey {
            effects: vec![StrategyEffect {
                strategy: "y".into(),
                fluency: 0.0,
                trust: 1.0,
                difficulty: 0.0,
            }],
            ..SyntheticSurvey::default()
        };
        let answers = generator.answers(&rows, &people(), 1);
        let mean = |strategy: &str, scale: Scale| {
            let v: Vec<f64> = answers
                .iter()
                .filter(|a| a.strategy == strategy)
                .map(|a| score(&a.answers).of(scale))
                .collect();
            crate::stats::mean(&v)
        };
        let trust = mean("y", Scale::Trust) - mean("x", Scale::Trust);
        assert!((0.75..1.25).contains(&trust), "{trust}");
        let fluency = mean("y", Scale::Fluency) - mean("x", Scale::Fluency);
        assert!(fluency.abs() < 0.25, "{fluency}");
        // Slower people (ann, 100 s above bob) find it harder: slope 0.1 per
        // minute, so about 0.17 points.
        let harder: Vec<f64> = answers
            .chunks(2)
            .map(|pair| score(&pair[0].answers).difficulty - score(&pair[1].answers).difficulty)
            .collect();
        let d = crate::stats::mean(&harder);
        assert!(d > 0.0 && d < 0.4, "{d}");
    }

    #[test]
    fn bad_parameters_are_refused() {
        let bad = SyntheticSurvey {
            person_sd: -1.0,
            ..SyntheticSurvey::default()
        };
        assert!(bad.check().unwrap_err().starts_with("person_sd must be"));
        let bad = SyntheticSurvey {
            base: [f64::NAN, 0.0, 0.0],
            ..SyntheticSurvey::default()
        };
        assert!(bad.check().is_err());
        assert!(SyntheticSurvey::default().check().is_ok());
    }
}
