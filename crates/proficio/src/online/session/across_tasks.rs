//! Learning across tasks within a session: each skill's population prior
//! informed by the person's observations at their other tasks
//! ([`informed_states`], the person effect of `learning::person`), and the
//! current skills rewritten with the estimates under those priors after a
//! round is recorded.

use super::document::agent_kind;
use super::invalid;
use crate::error::InputError;
use crate::format::{ProblemFile, SkillEntry};
use crate::learning::{self, Estimator, PersonEffect, PosteriorConfig, SkillState};

/// Each skill's learning state with its population prior informed by the
/// person's observations at their other tasks (`None` for flat curves and
/// unreadable states). With [`PersonEffect::NONE`] the priors are the skills' own.
pub fn informed_states(
    template: &ProblemFile,
    skills: &[SkillEntry],
    effect: &PersonEffect,
) -> Vec<Option<SkillState>> {
    inform(&own_states(template, skills), skills, effect)
}

/// Each skill's own learning state (`None` for flat curves and unreadable states).
fn own_states(template: &ProblemFile, skills: &[SkillEntry]) -> Vec<Option<SkillState>> {
    skills
        .iter()
        .enumerate()
        .map(|(i, entry)| {
            let kind = agent_kind(template, entry);
            SkillState::read(&format!("skills[{i}]"), entry, kind)
                .ok()
                .filter(|s| !s.is_flat())
        })
        .collect()
}

/// The states of [`own_states`] with each population prior informed by the
/// person's observations at their other tasks.
fn inform(
    base: &[Option<SkillState>],
    skills: &[SkillEntry],
    effect: &PersonEffect,
) -> Vec<Option<SkillState>> {
    base.iter()
        .enumerate()
        .map(|(i, state)| {
            let state = state.as_ref()?;
            let others: Vec<(&learning::PopulationPrior, &[learning::Sample])> = base
                .iter()
                .enumerate()
                .filter(|&(j, other)| {
                    j != i
                        && skills[j].agent == skills[i].agent
                        && other.as_ref().is_some_and(|o| !o.history.is_empty())
                })
                .filter_map(|(_, other)| other.as_ref())
                .map(|o| (&o.population, o.history.as_slice()))
                .collect();
            let mut informed = state.clone();
            informed.population = effect.informed_prior(&state.population, &others);
            Some(informed)
        })
        .collect()
}

/// Rewrites every person's curve and sd (not their learning state, whose
/// population prior stays the task's own) with the estimate under the prior
/// informed by their other tasks. The Kalman filter does not use the
/// population prior and is left as it is.
pub(super) fn inform_across_tasks(
    template: &ProblemFile,
    skills: &mut [SkillEntry],
    effect: &PersonEffect,
    estimator: Estimator,
) -> Result<(), InputError> {
    if effect.is_none() || estimator == Estimator::Kalman {
        return Ok(());
    }
    let own = own_states(template, skills);
    let informed = inform(&own, skills, effect);
    let config = PosteriorConfig::default();
    let practice: Vec<f64> = (0..skills.len())
        .map(|i| learning::effective_practice_of(skills, i))
        .collect();
    for (i, ((entry, own), informed)) in skills.iter_mut().zip(own).zip(informed).enumerate() {
        let (Some(own), Some(informed)) = (own, informed) else {
            continue;
        };
        if own.population == informed.population {
            continue;
        }
        let estimate = informed.estimate(estimator, practice[i], &config);
        // The state is written first so that a skill without one keeps the prior
        // of its own original curve.
        own.write(entry, estimator);
        entry.c = estimate.theta[0];
        entry.k = estimate.theta[1];
        entry.beta = estimate.theta[2];
        entry.sd = estimate.sd;
        if !learning::state::is_finite_entry(entry) {
            return Err(invalid(
                format!("skills[{i}]"),
                "learning across tasks gave a curve that is not finite",
            ));
        }
    }
    Ok(())
}
