//! How many sessions a study needs: the power of the study's test at each
//! number of sessions per strategy, before the study is run.
//!
//! Power is estimated by the bootstrap (Efron and Tibshirani 1993, ch. 6;
//! the "simulation from pilot data" of Arnold et al. 2011, *BMC Medical
//! Research Methodology* 11:94). Given pilot or earlier data, one improvement
//! per session, a replicate at size `n` draws `n` sessions with replacement
//! from each strategy's own sessions and runs the study's analysis on them:
//! Kruskal-Wallis across the strategies and Dunn's pairwise tests,
//! Holm-adjusted, as [`super::analyze`] does. The power is the share of
//! replicates whose test rejects at `alpha`, with its Monte Carlo standard
//! error `sqrt(p (1 - p) / R)` over `R` replicates. A replicate whose test
//! cannot be computed (every value drawn equal) does not reject.
//!
//! [`paired_power`] is the same for the paired design, where the same teams
//! are run under every strategy (in simulation, with common random numbers):
//! a replicate draws `n` teams with replacement, and the tests are Friedman's
//! across the strategies and Wilcoxon's signed-rank test per pair,
//! Holm-adjusted.
//!
//! Beside the bootstrap, [`detectable_effect`] gives the minimum detectable
//! effect of a two-sided comparison of two strategies at 80% power by the
//! normal approximation, `(z_{1-alpha/2} + z_{0.8}) sd sqrt(2 / n)` between
//! subjects (`sd` the pooled within-strategy sd) and `(z_{1-alpha/2} + z_{0.8})
//! sd_d / sqrt(n)` paired (`sd_d` the sd of the paired differences): the
//! smallest difference of means the study would find four times in five.
//!
//! Replicates are cut into chunks of [`CHUNK`]; chunk `c` of size `i` draws
//! from ChaCha8 stream `i * 2^32 + c` of the seed, so the result does not
//! depend on the number of threads.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::normal;
use crate::stats;

/// The power a study is usually designed for.
pub const TARGET_POWER: f64 = 0.8;

/// Replicates per chunk of one random stream.
pub const CHUNK: usize = 64;

/// The most replicates one size takes.
pub const MAX_REPLICATES: usize = 1_000_000;

/// The largest size tried, in sessions per strategy.
pub const MAX_SESSIONS: usize = 100_000;

/// How the power is estimated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PowerSettings {
    /// The sizes tried, in sessions per strategy (teams, in the paired design).
    pub sessions: Vec<usize>,
    /// The tests' level.
    pub alpha: f64,
    /// Bootstrap replicates per size.
    pub replicates: usize,
    /// The seed of the resampling.
    pub seed: u64,
}

impl Default for PowerSettings {
    fn default() -> Self {
        PowerSettings {
            sessions: vec![10, 20, 40, 80],
            alpha: 0.05,
            replicates: 2000,
            seed: 1,
        }
    }
}

/// Why a power analysis cannot be run.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum PowerError {
    /// A setting out of range; `setting` is its name in documents (`alpha`),
    /// `message` what it must do (the words after "must").
    #[error("{setting}: must {message}")]
    Setting {
        /// The setting.
        setting: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// The data cannot be resampled as the design needs.
    #[error("{0}")]
    Data(String),
}

impl PowerSettings {
    /// Checks the settings: at least one size, each from 2 to
    /// [`MAX_SESSIONS`]; `alpha` in (0, 1); 1 to [`MAX_REPLICATES`] replicates.
    pub fn check(&self) -> Result<(), PowerError> {
        let setting = |setting, message: String| Err(PowerError::Setting { setting, message });
        if self.sessions.is_empty() {
            return setting("sessions", "list at least one number of sessions".into());
        }
        if let Some(n) = self
            .sessions
            .iter()
            .find(|&&n| !(2..=MAX_SESSIONS).contains(&n))
        {
            return setting(
                "sessions",
                format!("be numbers of sessions from 2 to {MAX_SESSIONS}, found {n}"),
            );
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return setting("alpha", format!("lie in (0, 1), found {}", self.alpha));
        }
        if !(1..=MAX_REPLICATES).contains(&self.replicates) {
            return setting(
                "replicates",
                format!("be from 1 to {MAX_REPLICATES}, found {}", self.replicates),
            );
        }
        Ok(())
    }
}

/// A share of replicates that rejected, with its Monte Carlo standard error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rate {
    /// The share, in [0, 1].
    pub power: f64,
    /// `sqrt(power (1 - power) / replicates)`.
    pub se: f64,
}

impl Rate {
    fn of(rejected: usize, replicates: usize) -> Rate {
        let power = rejected as f64 / replicates as f64;
        Rate {
            power,
            se: (power * (1.0 - power) / replicates as f64).sqrt(),
        }
    }
}

/// The power of one pairwise comparison at one size.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairPower {
    /// The first strategy.
    pub a: String,
    /// The second strategy.
    pub b: String,
    /// How often its Holm-adjusted test rejected.
    #[serde(flatten)]
    pub rate: Rate,
}

/// The power at one size.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SizePower {
    /// Sessions per strategy (teams, in the paired design).
    pub sessions: usize,
    /// How often the overall test (Kruskal-Wallis, or Friedman paired) rejected.
    #[serde(flatten)]
    pub rate: Rate,
    /// The minimum detectable difference of two strategies' means at
    /// [`TARGET_POWER`] and this size ([`detectable_effect`], in the data's
    /// units); `None` when the data has no spread.
    pub detectable: Option<f64>,
    /// Each pair's test (Dunn-Holm, or Wilcoxon-Holm paired).
    pub pairs: Vec<PairPower>,
}

/// The smallest size tried at which a test reached [`TARGET_POWER`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Reached {
    /// The test: `"overall"` or `"a vs b"`.
    pub test: String,
    /// Sessions per strategy; `None` when no size tried reached it.
    pub sessions: Option<usize>,
}

/// One strategy's data as the power analysis read it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GroupSummary {
    /// The strategy.
    pub strategy: String,
    /// Its sessions (or teams) in the data.
    pub n: usize,
    /// Their mean.
    pub mean: f64,
    /// Their sample sd.
    pub sd: f64,
}

/// How many sessions the largest difference in the data would take.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Needed {
    /// The first strategy of the pair.
    pub a: String,
    /// The second.
    pub b: String,
    /// `mean(a) - mean(b)` in the data.
    pub difference: f64,
    /// Sessions per strategy to find it with [`TARGET_POWER`] by the normal
    /// approximation ([`sessions_for`]); `None` for no difference.
    pub sessions: Option<usize>,
}

/// A power analysis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PowerAnalysis {
    /// `"between"` (independent groups) or `"paired"` (the same teams under every strategy).
    pub design: &'static str,
    /// The overall test's name.
    pub test: &'static str,
    /// The pairwise tests' name.
    pub pair_test: &'static str,
    /// The settings used.
    pub alpha: f64,
    /// Replicates per size.
    pub replicates: usize,
    /// The seed.
    pub seed: u64,
    /// The data resampled.
    pub groups: Vec<GroupSummary>,
    /// The sd behind the detectable effects: the pooled within-strategy sd
    /// (between), or the mean over pairs of the paired differences' sd (paired).
    pub sd: f64,
    /// Per size, in the order given.
    pub sizes: Vec<SizePower>,
    /// The smallest size reaching [`TARGET_POWER`], overall then per pair.
    pub reached: Vec<Reached>,
    /// The pair with the largest difference of means in the data, and the
    /// sessions it would take.
    pub needed: Option<Needed>,
}

/// One size of a power analysis with the analysis's settings beside it: the
/// rows of `study power --json`, one object per size.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SizeRow<'a> {
    /// The size's figures (`sessions`, `power`, `se`, `detectable`, `pairs`).
    #[serde(flatten)]
    pub size: &'a SizePower,
    /// Whether the overall test reaches [`TARGET_POWER`] at this size.
    pub reaches_target: bool,
    /// The smallest size tried at which the overall test reaches it.
    pub smallest: Option<usize>,
    /// `"between"` or `"paired"`.
    pub design: &'static str,
    /// The tests' level.
    pub alpha: f64,
    /// Replicates per size.
    pub replicates: usize,
    /// The seed.
    pub seed: u64,
}

impl PowerAnalysis {
    /// One row per size, in the order tried ([`SizeRow`]).
    pub fn by_size(&self) -> Vec<SizeRow<'_>> {
        let smallest = self.reached.first().and_then(|r| r.sessions);
        self.sizes
            .iter()
            .map(|size| SizeRow {
                size,
                reaches_target: size.rate.power >= TARGET_POWER,
                smallest,
                design: self.design,
                alpha: self.alpha,
                replicates: self.replicates,
                seed: self.seed,
            })
            .collect()
    }
}

/// The minimum detectable difference of two means at [`TARGET_POWER`]:
/// `(z_{1-alpha/2} + z_{0.8}) sd sqrt(k / n)` with `k = 2` between subjects
/// (two groups of `n`, common sd `sd`) and `k = 1` paired (`sd` that of the
/// differences over `n` pairs), by the normal approximation.
pub fn detectable_effect(sd: f64, n: usize, alpha: f64, paired: bool) -> f64 {
    let z = normal::inverse_cdf(1.0 - alpha / 2.0) + normal::inverse_cdf(TARGET_POWER);
    let k = if paired { 1.0 } else { 2.0 };
    z * sd * (k / n as f64).sqrt()
}

/// The sessions per strategy (teams, paired) at which a difference of
/// means `difference` is found with [`TARGET_POWER`] by the normal
/// approximation: the `n` solving [`detectable_effect`]` = |difference|`,
/// rounded up; `None` for no difference or no spread.
pub fn sessions_for(difference: f64, sd: f64, alpha: f64, paired: bool) -> Option<usize> {
    let z = normal::inverse_cdf(1.0 - alpha / 2.0) + normal::inverse_cdf(TARGET_POWER);
    let k = if paired { 1.0 } else { 2.0 };
    let n = k * (z * sd / difference).powi(2);
    (difference != 0.0 && sd > 0.0 && n.is_finite()).then(|| (n.ceil() as usize).max(2))
}

/// The pair with the largest difference of means, with the sd that
/// `sd_of(a, b)` gives it.
fn largest_difference(
    names: &[String],
    means: &[f64],
    sd_of: &dyn Fn(usize, usize) -> f64,
    alpha: f64,
    paired: bool,
) -> Option<Needed> {
    let (a, b) = pair_indices(names.len())
        .into_iter()
        .max_by(|&(a, b), &(c, d)| {
            (means[a] - means[b])
                .abs()
                .total_cmp(&(means[c] - means[d]).abs())
        })?;
    let difference = means[a] - means[b];
    Some(Needed {
        a: names[a].clone(),
        b: names[b].clone(),
        difference,
        sessions: sessions_for(difference, sd_of(a, b), alpha, paired),
    })
}

/// One replicate at size `n`: whether the overall test and each pair's
/// test rejected.
type Replicate<'a> = dyn Fn(&mut ChaCha8Rng, usize) -> (bool, Vec<bool>) + Sync + 'a;

/// What a design adds to the resampled rates to make its analysis.
struct Design {
    name: &'static str,
    test: &'static str,
    pair_test: &'static str,
    paired: bool,
    groups: Vec<GroupSummary>,
    sd: f64,
    needed: Option<Needed>,
}

/// The resampling loop shared by both designs: for each size, `replicates`
/// draws, each giving whether the overall test and each pair's test
/// rejected. `draw(rng, n)` runs one replicate at size `n`.
fn resample(
    settings: &PowerSettings,
    pairs: usize,
    draw: &Replicate,
    progress: &(dyn Fn() + Sync),
) -> Vec<(Rate, Vec<Rate>)> {
    settings
        .sessions
        .iter()
        .enumerate()
        .map(|(size_index, &n)| {
            let chunks = settings.replicates.div_ceil(CHUNK);
            let counts: Vec<(usize, Vec<usize>)> = (0..chunks)
                .into_par_iter()
                .map(|chunk| {
                    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
                    rng.set_stream(((size_index as u64) << 32) | chunk as u64);
                    let count = CHUNK.min(settings.replicates - chunk * CHUNK);
                    let mut overall = 0;
                    let mut per_pair = vec![0; pairs];
                    for _ in 0..count {
                        let (any, each) = draw(&mut rng, n);
                        overall += usize::from(any);
                        for (c, hit) in per_pair.iter_mut().zip(each) {
                            *c += usize::from(hit);
                        }
                    }
                    progress();
                    (overall, per_pair)
                })
                .collect();
            let overall: usize = counts.iter().map(|c| c.0).sum();
            let per_pair: Vec<Rate> = (0..pairs)
                .map(|p| Rate::of(counts.iter().map(|c| c.1[p]).sum(), settings.replicates))
                .collect();
            (Rate::of(overall, settings.replicates), per_pair)
        })
        .collect()
}

/// How many progress calls a power analysis makes: one per chunk of
/// replicates at each size.
pub fn progress_steps(settings: &PowerSettings) -> u64 {
    (settings.sessions.len() * settings.replicates.div_ceil(CHUNK)) as u64
}

/// The pairs `(a, b)` with `a < b`, in the order of [`stats::dunn`].
fn pair_indices(k: usize) -> Vec<(usize, usize)> {
    (0..k)
        .flat_map(|a| (a + 1..k).map(move |b| (a, b)))
        .collect()
}

fn summaries(names: &[String], groups: &[Vec<f64>]) -> Vec<GroupSummary> {
    names
        .iter()
        .zip(groups)
        .map(|(name, values)| GroupSummary {
            strategy: name.clone(),
            n: values.len(),
            mean: stats::mean(values),
            sd: stats::sample_sd(values).unwrap_or(0.0),
        })
        .collect()
}

fn check_groups(names: &[String], groups: &[Vec<f64>]) -> Result<(), PowerError> {
    if names.len() != groups.len() {
        return Err(PowerError::Data(format!(
            "{} strategy names for {} groups",
            names.len(),
            groups.len()
        )));
    }
    if groups.len() < 2 {
        return Err(PowerError::Data(format!(
            "a power analysis compares strategies: it needs at least 2 with sessions of two or \
             more rounds, found {}",
            groups.len()
        )));
    }
    for (name, values) in names.iter().zip(groups) {
        if values.len() < 2 {
            return Err(PowerError::Data(format!(
                "strategy `{name}` has {} session(s) with an improvement: resampling needs at \
                 least 2 per strategy",
                values.len()
            )));
        }
        if let Some(x) = values.iter().find(|x| !x.is_finite()) {
            return Err(PowerError::Data(format!(
                "strategy `{name}` has an improvement that is not a finite number ({x})"
            )));
        }
    }
    Ok(())
}

fn assemble(
    design: Design,
    settings: &PowerSettings,
    names: &[String],
    rates: Vec<(Rate, Vec<Rate>)>,
) -> PowerAnalysis {
    let (sd, paired) = (design.sd, design.paired);
    let pairs = pair_indices(names.len());
    let sizes: Vec<SizePower> = settings
        .sessions
        .iter()
        .zip(rates)
        .map(|(&n, (overall, each))| SizePower {
            sessions: n,
            rate: overall,
            detectable: (sd > 0.0).then(|| detectable_effect(sd, n, settings.alpha, paired)),
            pairs: pairs
                .iter()
                .zip(each)
                .map(|(&(a, b), rate)| PairPower {
                    a: names[a].clone(),
                    b: names[b].clone(),
                    rate,
                })
                .collect(),
        })
        .collect();
    let smallest = |power: &dyn Fn(&SizePower) -> f64| {
        let mut reaching: Vec<usize> = sizes
            .iter()
            .filter(|s| power(s) >= TARGET_POWER)
            .map(|s| s.sessions)
            .collect();
        reaching.sort_unstable();
        reaching.first().copied()
    };
    let mut reached = vec![Reached {
        test: "overall".into(),
        sessions: smallest(&|s| s.rate.power),
    }];
    for (p, &(a, b)) in pairs.iter().enumerate() {
        reached.push(Reached {
            test: format!("{} vs {}", names[a], names[b]),
            sessions: smallest(&|s| s.pairs[p].rate.power),
        });
    }
    PowerAnalysis {
        design: design.name,
        test: design.test,
        pair_test: design.pair_test,
        alpha: settings.alpha,
        replicates: settings.replicates,
        seed: settings.seed,
        groups: design.groups,
        sd,
        sizes,
        reached,
        needed: design.needed,
    }
}

/// The power of a between-subjects study (module documentation): `groups[i]`
/// holds strategy `names[i]`'s improvements, one per session of the data.
/// `progress` is called [`progress_steps`] times.
pub fn between_power(
    names: &[String],
    groups: &[Vec<f64>],
    settings: &PowerSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<PowerAnalysis, PowerError> {
    settings.check()?;
    check_groups(names, groups)?;
    let k = groups.len();
    let pairs = pair_indices(k).len();
    let alpha = settings.alpha;
    let draw = |rng: &mut ChaCha8Rng, n: usize| {
        let drawn: Vec<Vec<f64>> = groups
            .iter()
            .map(|g| (0..n).map(|_| g[rng.random_range(0..g.len())]).collect())
            .collect();
        let slices: Vec<&[f64]> = drawn.iter().map(Vec::as_slice).collect();
        let overall = stats::kruskal_wallis(&slices).is_ok_and(|kw| kw.p < alpha);
        let each = match stats::dunn(&slices) {
            Ok(found) => found.iter().map(|pair| pair.p_holm < alpha).collect(),
            Err(_) => vec![false; pairs],
        };
        (overall, each)
    };
    let rates = resample(settings, pairs, &draw, progress);
    // The pooled within-strategy sd: sum of squares about each group's mean
    // over N - k.
    let (ss, dof) = groups.iter().fold((0.0, 0usize), |(ss, dof), g| {
        let m = stats::mean(g);
        (
            ss + g.iter().map(|x| (x - m).powi(2)).sum::<f64>(),
            dof + g.len() - 1,
        )
    });
    let sd = (ss / dof as f64).sqrt();
    let means: Vec<f64> = groups.iter().map(|g| stats::mean(g)).collect();
    let needed = largest_difference(names, &means, &|_, _| sd, settings.alpha, false);
    let design = Design {
        name: "between",
        test: "Kruskal-Wallis",
        pair_test: "Dunn (Holm)",
        paired: false,
        groups: summaries(names, groups),
        sd,
        needed,
    };
    Ok(assemble(design, settings, names, rates))
}

/// The power of a paired study (module documentation): `teams[t][i]` is team
/// `t`'s improvement under strategy `names[i]`. `progress` is called
/// [`progress_steps`] times.
pub fn paired_power(
    names: &[String],
    teams: &[Vec<f64>],
    settings: &PowerSettings,
    progress: &(dyn Fn() + Sync),
) -> Result<PowerAnalysis, PowerError> {
    settings.check()?;
    let k = names.len();
    if let Some((t, team)) = teams.iter().enumerate().find(|(_, t)| t.len() != k) {
        return Err(PowerError::Data(format!(
            "team {} has {} values for {k} strategies",
            t + 1,
            team.len()
        )));
    }
    // The columns, one per strategy, for the checks and the summaries.
    let columns: Vec<Vec<f64>> = (0..k)
        .map(|i| teams.iter().map(|t| t[i]).collect())
        .collect();
    check_groups(names, &columns)?;
    let pairs = pair_indices(k);
    let alpha = settings.alpha;
    let draw = |rng: &mut ChaCha8Rng, n: usize| {
        let drawn: Vec<&Vec<f64>> = (0..n)
            .map(|_| &teams[rng.random_range(0..teams.len())])
            .collect();
        let blocks: Vec<&[f64]> = drawn.iter().map(|t| t.as_slice()).collect();
        let overall = stats::friedman(&blocks).is_ok_and(|f| f.p < alpha);
        let p: Vec<f64> = pairs
            .iter()
            .map(|&(a, b)| {
                let d: Vec<f64> = drawn.iter().map(|t| t[a] - t[b]).collect();
                stats::wilcoxon_signed_rank(&d).p_value
            })
            .collect();
        let each = stats::holm(&p).into_iter().map(|p| p < alpha).collect();
        (overall, each)
    };
    let rates = resample(settings, pairs.len(), &draw, progress);
    let pair_sd = |a: usize, b: usize| {
        let d: Vec<f64> = teams.iter().map(|t| t[a] - t[b]).collect();
        stats::sample_sd(&d).unwrap_or(0.0)
    };
    let sd = stats::mean(
        &pairs
            .iter()
            .map(|&(a, b)| pair_sd(a, b))
            .collect::<Vec<_>>(),
    );
    let means: Vec<f64> = columns.iter().map(|c| stats::mean(c)).collect();
    let needed = largest_difference(names, &means, &pair_sd, settings.alpha, true);
    let design = Design {
        name: "paired",
        test: "Friedman",
        pair_test: "Wilcoxon signed-rank (Holm)",
        paired: true,
        groups: summaries(names, &columns),
        sd,
        needed,
    };
    Ok(assemble(design, settings, names, rates))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(k: usize) -> Vec<String> {
        ["a", "b", "c"][..k].iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn settings_out_of_range_are_refused_by_name() {
        let cases: [(PowerSettings, &str); 5] = [
            (
                PowerSettings {
                    sessions: vec![],
                    ..PowerSettings::default()
                },
                "sessions: must list at least one",
            ),
            (
                PowerSettings {
                    sessions: vec![10, 1],
                    ..PowerSettings::default()
                },
                "sessions: must be numbers of sessions from 2",
            ),
            (
                PowerSettings {
                    alpha: 1.0,
                    ..PowerSettings::default()
                },
                "alpha: must lie in (0, 1)",
            ),
            (
                PowerSettings {
                    alpha: f64::NAN,
                    ..PowerSettings::default()
                },
                "alpha",
            ),
            (
                PowerSettings {
                    replicates: 0,
                    ..PowerSettings::default()
                },
                "replicates: must be from 1",
            ),
        ];
        for (settings, expected) in cases {
            let message = settings.check().unwrap_err().to_string();
            assert!(message.starts_with(expected), "{message}");
        }
        assert!(PowerSettings::default().check().is_ok());
    }

    #[test]
    fn data_that_cannot_be_resampled_is_refused() {
        let s = PowerSettings::default();
        let none = &|| {};
        let e = between_power(&names(1), &[vec![1.0, 2.0]], &s, none).unwrap_err();
        assert!(e.to_string().contains("at least 2"), "{e}");
        let e = between_power(&names(2), &[vec![1.0, 2.0], vec![3.0]], &s, none).unwrap_err();
        assert!(e.to_string().contains("strategy `b` has 1 session"), "{e}");
        let e =
            between_power(&names(2), &[vec![1.0, f64::NAN], vec![3.0, 4.0]], &s, none).unwrap_err();
        assert!(e.to_string().contains("not a finite number"), "{e}");
        let e = paired_power(&names(2), &[vec![1.0, 2.0], vec![3.0]], &s, none).unwrap_err();
        assert!(e.to_string().contains("team 2 has 1 values"), "{e}");
    }

    /// Three groups of ten, drawn once from normals 5 apart with sd 10.
    fn pilot() -> Vec<Vec<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        (0..3)
            .map(|g| {
                (0..10)
                    .map(|_| {
                        let z: f64 =
                            rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
                        5.0 * g as f64 + 10.0 * z
                    })
                    .collect()
            })
            .collect()
    }

    #[test]
    fn power_does_not_depend_on_the_threads() {
        let settings = PowerSettings {
            sessions: vec![5, 12],
            replicates: 300,
            ..PowerSettings::default()
        };
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| between_power(&names(3), &pilot(), &settings, &|| {}).unwrap())
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn power_grows_with_the_sessions_and_counts_its_steps() {
        let settings = PowerSettings {
            sessions: vec![4, 16, 64],
            replicates: 400,
            ..PowerSettings::default()
        };
        let steps = std::sync::atomic::AtomicU64::new(0);
        let a = between_power(&names(3), &pilot(), &settings, &|| {
            steps.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!(steps.into_inner(), progress_steps(&settings));
        let p: Vec<f64> = a.sizes.iter().map(|s| s.rate.power).collect();
        // Each step up is many standard errors (at most 0.025 each here).
        assert!(
            p[0] + 0.1 < p[1] && p[1] + 0.1 < p[2],
            "{p:?} {:?}",
            a.groups
        );
        assert_eq!(a.sizes[2].pairs.len(), 3);
        // a vs c differ by about 10 = 1 sd: found far more often than a vs b.
        let pair = &a.sizes[1].pairs;
        assert!(pair[1].rate.power > pair[0].rate.power + 0.2, "{pair:?}");
        assert_eq!(a.reached[0].test, "overall");
        assert_eq!(a.reached[0].sessions, Some(64));
        // Standard errors as the binomial's.
        let s = &a.sizes[1].rate;
        assert!((s.se - (s.power * (1.0 - s.power) / 400.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn one_population_rejects_at_about_alpha() {
        // Every strategy resampled from the same 60 values: the null holds,
        // so the overall test rejects at about its level. The bootstrap's
        // discreteness and Kruskal-Wallis's chi-squared approximation keep it
        // near, not at, 5%; 4 standard errors of 2000 replicates is 0.02.
        let pool: Vec<f64> = pilot().concat();
        let groups = vec![pool.clone(), pool.clone(), pool];
        let settings = PowerSettings {
            sessions: vec![20],
            ..PowerSettings::default()
        };
        let a = between_power(&names(3), &groups, &settings, &|| {}).unwrap();
        let rate = a.sizes[0].rate;
        assert!(
            (rate.power - 0.05).abs() < 4.0 * rate.se.max(0.005),
            "{rate:?}"
        );
    }

    #[test]
    fn bootstrap_power_matches_an_independent_implementation() {
        // The same bootstrap written with NumPy and SciPy 1.17.1
        // (`scipy.stats.kruskal`, 20,000 replicates per size, so within
        // 0.4 points): 0.4833 at 8 sessions per strategy, 0.8300 at 15,
        // 0.9922 at 30. Ours has 4,000 replicates (a standard error up to
        // 0.8 points); the 3 points is 3.4 standard errors of the
        // difference.
        let groups = vec![
            vec![0.3, 13.6, 12.2, -5.1, -3.0, -5.3, 5.7, -0.6, 7.5, -18.5],
            vec![19.7, 3.0, 10.8, 2.6, 0.2, 8.6, 12.2, 2.0, 2.5, 10.9],
            vec![-0.7, -7.1, 11.9, 1.3, -11.2, -0.1, 3.3, -3.9, -6.9, 8.4],
        ];
        let settings = PowerSettings {
            sessions: vec![8, 15, 30],
            replicates: 4000,
            ..PowerSettings::default()
        };
        let a = between_power(&names(3), &groups, &settings, &|| {}).unwrap();
        for (size, reference) in a.sizes.iter().zip([0.4833, 0.8300, 0.9922]) {
            assert!(
                (size.rate.power - reference).abs() < 0.03,
                "{} sessions: {} against {reference}",
                size.sessions,
                size.rate.power
            );
        }
        assert_eq!(a.reached[0].sessions, Some(15));
    }

    #[test]
    fn pairing_finds_what_independent_groups_cannot() {
        // Teams differ a lot (sd 10) but strategy b is 1 point better on
        // every team, give or take 0.5: paired, 20 teams always find it;
        // between subjects, the team-to-team spread hides it.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let teams: Vec<Vec<f64>> = (0..30)
            .map(|_| {
                let z: f64 =
                    rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
                let e: f64 =
                    rand_distr::Distribution::sample(&rand_distr::StandardNormal, &mut rng);
                let level = 30.0 + 10.0 * z;
                vec![level, level + 1.0 + 0.5 * e]
            })
            .collect();
        let settings = PowerSettings {
            sessions: vec![20],
            replicates: 500,
            ..PowerSettings::default()
        };
        let paired = paired_power(&names(2), &teams, &settings, &|| {}).unwrap();
        let columns: Vec<Vec<f64>> = (0..2)
            .map(|i| teams.iter().map(|t| t[i]).collect())
            .collect();
        let between = between_power(&names(2), &columns, &settings, &|| {}).unwrap();
        assert_eq!(paired.design, "paired");
        assert!(paired.sizes[0].rate.power > 0.99, "{:?}", paired.sizes[0]);
        assert!(paired.sizes[0].pairs[0].rate.power > 0.99);
        assert!(between.sizes[0].rate.power < 0.2, "{:?}", between.sizes[0]);
        // The detectable effects say the same: the paired sd is that of the
        // differences (about 0.5), the between one the teams' (about 10).
        let (dp, db) = (
            paired.sizes[0].detectable.unwrap(),
            between.sizes[0].detectable.unwrap(),
        );
        assert!(dp < 0.5 && db > 5.0, "{dp} {db}");
    }

    #[test]
    fn detectable_effects_follow_the_normal_approximation() {
        // (1.959964 + 0.841621) 35 sqrt(2 / 15) = 35.78: the study's 36 s.
        let between = detectable_effect(35.0, 15, 0.05, false);
        assert!((between - 2.801585 * 35.0 * (2.0f64 / 15.0).sqrt()).abs() < 1e-4);
        assert!((detectable_effect(2.0, 16, 0.05, true) - 2.801585 * 0.5).abs() < 1e-5);
        // And back: 35.78 s at sd 35 takes 15 sessions; 5 s takes hundreds.
        assert_eq!(sessions_for(between, 35.0, 0.05, false), Some(15));
        assert_eq!(sessions_for(5.0, 35.0, 0.05, false), Some(770));
        assert_eq!(sessions_for(0.0, 35.0, 0.05, false), None);
    }
}
