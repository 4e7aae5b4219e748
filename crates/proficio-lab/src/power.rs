//! Power reports: how many sessions a study needs, from data
//! (`proficio study power`) or from simulated sessions of a world
//! (`proficio experiment power`, [`PowerExperiment`]), as `report.md`,
//! `power.csv` and a power curve (`power.svg`). The estimates are the
//! library's (`proficio::study::power`).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use proficio::format::ProblemFile;
use proficio::online::experiment::{StudyDesign, pilot_person_effect, run_study};
use proficio::online::session::Settings;
use proficio::online::{Strategy, TeamConfig};
use proficio::study::power::{
    self, Needed, PowerAnalysis, PowerError, PowerSettings, TARGET_POWER, between_power,
    paired_power,
};
use proficio::study::{self, StudyRow, improvement_percent};
use serde::Deserialize;

use crate::chart::{Chart, Mark, colour};
use crate::report::{prepare_out, write_file};
use crate::study_report::md;
use crate::{LabError, Progress, in_file};

/// The file name of the power curve.
pub const POWER_PLOT: &str = "power.svg";

/// A power error as the command line reports it: a setting by its flag.
pub fn power_error(error: PowerError) -> LabError {
    match error {
        PowerError::Setting { setting, message } => {
            LabError::Usage(format!("--{setting} must {message}"))
        }
        other => LabError::Usage(other.to_string()),
    }
}

/// `power.csv`: one row per design, size and test:
/// `design,sessions,test,power,se,detectable` (`test` is `overall` or
/// `a vs b`; `detectable` the size's minimum detectable effect, on the
/// overall rows).
pub fn power_csv(analyses: &[&PowerAnalysis]) -> String {
    let mut out = String::from("design,sessions,test,power,se,detectable\n");
    for a in analyses {
        for size in &a.sizes {
            let detectable = size
                .detectable
                .map(|d| format!("{d:.4}"))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "{},{},overall,{:.4},{:.4},{detectable}",
                a.design, size.sessions, size.rate.power, size.rate.se
            );
            for pair in &size.pairs {
                let _ = writeln!(
                    out,
                    "{},{},{},{:.4},{:.4},",
                    a.design,
                    size.sessions,
                    proficio::csv::field(&format!("{} vs {}", pair.a, pair.b)),
                    pair.rate.power,
                    pair.rate.se
                );
            }
        }
    }
    out
}

/// The power curve: power against sessions per strategy, a solid line for
/// each design's overall test and dashed ones for its pairs, a band of two
/// standard errors around the overall lines, and the 80% target.
pub fn power_chart(analyses: &[&PowerAnalysis]) -> String {
    let mut marks = Vec::new();
    let mut legend = Vec::new();
    let mut next = 0;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for a in analyses {
        let xs: Vec<f64> = a.sizes.iter().map(|s| s.sessions as f64).collect();
        lo = xs.iter().copied().fold(lo, f64::min);
        hi = xs.iter().copied().fold(hi, f64::max);
        let c = colour(next);
        next += 1;
        let points: Vec<(f64, f64)> = xs
            .iter()
            .zip(&a.sizes)
            .map(|(&x, s)| (x, s.rate.power))
            .collect();
        marks.push(Mark::Band {
            points: xs
                .iter()
                .zip(&a.sizes)
                .map(|(&x, s)| {
                    let (p, se) = (s.rate.power, s.rate.se);
                    (x, (p - 2.0 * se).max(0.0), (p + 2.0 * se).min(1.0))
                })
                .collect(),
            colour: c,
        });
        marks.push(Mark::Dots {
            points: points
                .iter()
                .map(|&(x, p)| (x, p, format!("{}, {x} sessions: power {p:.3}", a.test)))
                .collect(),
            colour: c,
            hollow: false,
        });
        marks.push(Mark::Line {
            points,
            colour: c,
            dashed: false,
        });
        legend.push((format!("{} ({})", a.test, a.design), c, false));
        for (p, pair) in a.sizes[0].pairs.iter().enumerate() {
            let c = colour(next);
            next += 1;
            marks.push(Mark::Line {
                points: xs
                    .iter()
                    .zip(&a.sizes)
                    .map(|(&x, s)| (x, s.pairs[p].rate.power))
                    .collect(),
                colour: c,
                dashed: true,
            });
            legend.push((format!("{} vs {} ({})", pair.a, pair.b, a.design), c, true));
        }
    }
    let span = (hi - lo).max(1.0);
    marks.push(Mark::Line {
        points: vec![
            (lo - 0.03 * span, TARGET_POWER),
            (hi + 0.03 * span, TARGET_POWER),
        ],
        colour: "#888888",
        dashed: true,
    });
    legend.push(("80% power".into(), "#888888", true));
    Chart {
        title: "Power by the number of sessions per strategy".into(),
        x_label: "sessions per strategy".into(),
        y_label: "power (share of studies that find the difference)".into(),
        x_range: (lo - 0.03 * span, hi + 0.03 * span),
        y_range: (0.0, 1.0),
        whole_x: true,
        log_y: false,
        marks,
        legend,
        width: 860.0,
        height: 520.0,
    }
    .svg()
}

/// One analysis as markdown under a heading of `level`: the data, the
/// power per size (overall and per pair, with standard errors), the
/// detectable effect, and the smallest size reaching 80%. `unit` names the
/// data's unit (`"%"`).
pub fn markdown(analysis: &PowerAnalysis, title: &str, unit: &str, level: &str) -> String {
    let mut r = format!("{level} {title}\n\n");
    let _ = writeln!(
        r,
        "At each size, each of {} replicates (seed {}) draws {}, and runs {} across the \
         strategies and {} per pair at alpha = {}. Power is the share of replicates that \
         rejected, ± its Monte Carlo standard error. The data:\n",
        analysis.replicates,
        analysis.seed,
        if analysis.design == "paired" {
            "that many teams with replacement, each with its improvement under every strategy"
        } else {
            "that many sessions with replacement from each strategy's sessions"
        },
        analysis.test,
        analysis.pair_test,
        analysis.alpha
    );
    let _ = writeln!(r, "| strategy | n | mean ({unit}) | sd ({unit}) |");
    let _ = writeln!(r, "| --- | ---: | ---: | ---: |");
    for g in &analysis.groups {
        let _ = writeln!(
            r,
            "| {} | {} | {:.2} | {:.2} |",
            md(&g.strategy),
            g.n,
            g.mean,
            g.sd
        );
    }
    let pairs: Vec<String> = analysis
        .sizes
        .first()
        .map(|s| {
            s.pairs
                .iter()
                .map(|p| format!("{} vs {}", p.a, p.b))
                .collect()
        })
        .unwrap_or_default();
    let _ = write!(
        r,
        "\n| {} per strategy | {} | detectable ({unit}) |",
        if analysis.design == "paired" {
            "teams"
        } else {
            "sessions"
        },
        analysis.test
    );
    for p in &pairs {
        let _ = write!(r, " {} |", md(p));
    }
    let _ = write!(r, "\n| ---: | ---: | ---: |");
    for _ in &pairs {
        r.push_str(" ---: |");
    }
    r.push('\n');
    for size in &analysis.sizes {
        let _ = write!(
            r,
            "| {} | {:.3} ± {:.3} | {} |",
            size.sessions,
            size.rate.power,
            size.rate.se,
            size.detectable
                .map(|d| format!("{d:.2}"))
                .unwrap_or_else(|| "-".into())
        );
        for p in &size.pairs {
            let _ = write!(r, " {:.3} ± {:.3} |", p.rate.power, p.rate.se);
        }
        r.push('\n');
    }
    let _ = writeln!(
        r,
        "\n*Detectable* is the smallest difference of two strategies' mean improvements found \
         with 80% power at that size by the normal approximation ({} sd {:.2} {unit}), one \
         comparison at alpha = {} without a multiplicity adjustment.\n",
        if analysis.design == "paired" {
            "2.80 sd_d / sqrt(n), with the paired differences'"
        } else {
            "2.80 sd sqrt(2 / n), with the pooled within-strategy"
        },
        analysis.sd,
        analysis.alpha
    );
    for reached in &analysis.reached {
        let _ = writeln!(
            r,
            "- {}: {}.",
            reached.test,
            match reached.sessions {
                Some(n) => format!("80% power from {n} sessions per strategy (of the sizes tried)"),
                None => "no size tried reaches 80% power".into(),
            }
        );
    }
    if let Some(needed) = &analysis.needed {
        let _ = writeln!(r, "- {}", needed_text(needed, unit));
    }
    r.push('\n');
    r
}

/// The sessions the data's largest difference would take, in a sentence.
pub fn needed_text(needed: &Needed, unit: &str) -> String {
    match needed.sessions {
        Some(n) => format!(
            "The largest difference in the data, {} against {} ({:+.2} {unit}), would take about \
             {n} sessions per strategy to find with 80% power (normal approximation).",
            needed.a, needed.b, needed.difference
        ),
        None => format!(
            "The data show no difference between {} and {} to find.",
            needed.a, needed.b
        ),
    }
}

/// Writes a power report into `dir` (created if missing): `report.md`
/// (titled `title`, `preamble` under it, then each analysis),
/// `power.csv` and `power.svg`.
pub fn write_power_report(
    dir: &std::path::Path,
    sections: &[(&str, &PowerAnalysis)],
    title: &str,
    preamble: &str,
    unit: &str,
) -> Result<(), LabError> {
    prepare_out(dir)?;
    let analyses: Vec<&PowerAnalysis> = sections.iter().map(|(_, a)| *a).collect();
    write_file(dir, "power.csv", &power_csv(&analyses))?;
    write_file(dir, POWER_PLOT, &power_chart(&analyses))?;
    let mut report = format!("# {title}\n\n{}\n\n", preamble.trim_end());
    let _ = writeln!(report, "![power by sessions per strategy]({POWER_PLOT})\n");
    for (heading, analysis) in sections {
        report.push_str(&markdown(analysis, heading, unit, "##"));
    }
    write_file(dir, "report.md", &report)
}

/// The settings of the power experiment (`proficio experiment power`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PowerExperiment {
    /// Directory for report.md, power.csv, power.svg and sessions.csv.
    pub out: PathBuf,
    /// The round template's name in messages.
    pub problem: String,
    /// The strategies compared.
    #[serde(deserialize_with = "strategies_by_name")]
    pub strategies: Vec<Strategy>,
    /// The simulated teams, each run under every strategy.
    pub teams: usize,
    /// Rounds per session.
    pub rounds: u32,
    /// Generations of each round's search.
    pub generations: usize,
    /// How much more than the prior's spread the people differ.
    pub spread: f64,
    /// Share of a person's deviation common to all their tasks.
    pub shared: f64,
    /// Cross-training in the simulated people (the model is told it).
    pub transfer: f64,
    /// The sizes tried, in sessions per strategy.
    pub sessions: Vec<usize>,
    /// The tests' level.
    pub alpha: f64,
    /// Bootstrap replicates per size.
    pub replicates: usize,
    /// Seed of the teams (team `i` uses seed + i) and of the resampling.
    pub seed: u64,
}

impl Default for PowerExperiment {
    /// The command line's defaults (`proficio experiment power --help`).
    fn default() -> Self {
        let power = PowerSettings::default();
        PowerExperiment {
            out: PathBuf::new(),
            problem: "examples/lego-cell.json".into(),
            strategies: vec![
                Strategy::Exploit,
                Strategy::ExploreExploit,
                Strategy::Annealed,
            ],
            teams: 30,
            rounds: 5,
            generations: proficio::online::session::DEFAULT_GENERATIONS,
            spread: 1.0,
            shared: 0.7,
            transfer: 0.0,
            sessions: power.sessions,
            alpha: power.alpha,
            replicates: power.replicates,
            seed: power.seed,
        }
    }
}

fn strategies_by_name<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Strategy>, D::Error> {
    let names = Vec::<String>::deserialize(d)?;
    names
        .iter()
        .map(|name| {
            Strategy::from_name(name).ok_or_else(|| {
                serde::de::Error::custom(format!(
                    "unknown strategy `{name}` (expected one of {})",
                    Strategy::ALL.map(Strategy::as_str).join(", ")
                ))
            })
        })
        .collect()
}

impl PowerExperiment {
    fn power_settings(&self) -> PowerSettings {
        PowerSettings {
            sessions: self.sessions.clone(),
            alpha: self.alpha,
            replicates: self.replicates,
            seed: self.seed,
        }
    }

    /// Checks the settings, before any template is read or session run.
    pub fn check(&self) -> Result<(), LabError> {
        self.power_settings().check().map_err(power_error)?;
        if self.strategies.len() < 2 {
            return Err(LabError::Usage(
                "--strategies must name at least 2 strategies to compare".into(),
            ));
        }
        if let Some(s) = self
            .strategies
            .iter()
            .enumerate()
            .find(|(i, s)| self.strategies[..*i].contains(s))
        {
            return Err(LabError::Usage(format!(
                "--strategies names `{}` twice",
                s.1.as_str()
            )));
        }
        if self.teams < 3 {
            return Err(LabError::Usage(
                "--teams must be at least 3 (the resampled teams need some variety)".into(),
            ));
        }
        if self.rounds < 2 {
            return Err(LabError::Usage(
                "--rounds must be at least 2 (the improvement is from the first round to the last)"
                    .into(),
            ));
        }
        proficio::online::limits::check_rounds(self.rounds)
            .map_err(|e| LabError::Usage(e.message("--rounds")))?;
        if self.generations == 0 {
            return Err(LabError::Usage("--generations must be at least 1".into()));
        }
        TeamConfig {
            spread: self.spread,
            shared: self.shared,
            transfer: self.transfer,
        }
        .check()
        .map_err(|e| LabError::Usage(e.message(&e.flag())))?;
        Ok(())
    }
}

/// Runs the power experiment on the round template `template` and writes
/// the report: every team under every strategy, the improvements resampled
/// between subjects and paired.
pub fn run(
    settings: &PowerExperiment,
    template: &ProblemFile,
    progress: &dyn Progress,
) -> Result<(), LabError> {
    settings.check()?;
    prepare_out(&settings.out)?;
    let team = TeamConfig {
        spread: settings.spread,
        shared: settings.shared,
        transfer: settings.transfer,
    };
    let power_settings = settings.power_settings();
    let steps = power::progress_steps(&power_settings);
    progress.begin(
        (settings.teams * settings.strategies.len()) as u64 + 2 * steps,
        "steps",
    );
    progress.message("simulated sessions");
    let effect =
        pilot_person_effect(template, &team, settings.seed).map_err(in_file(&settings.problem))?;
    let design = StudyDesign {
        sessions: settings.teams,
        rounds: settings.rounds,
        strategies: settings.strategies.clone(),
        team,
        settings: Settings {
            generations: settings.generations,
            person_effect: effect,
            ..Settings::default()
        },
        replan: false,
        model_transfer: Some(settings.transfer),
        seed: settings.seed,
    };
    let clock = Instant::now();
    let sessions =
        run_study(template, &design, &|| progress.advance()).map_err(in_file(&settings.problem))?;
    let simulated = clock.elapsed().as_secs_f64();
    let names: Vec<String> = settings
        .strategies
        .iter()
        .map(|s| s.as_str().to_string())
        .collect();
    // teams[t][i]: team t's improvement under strategy i.
    let mut teams = vec![vec![f64::NAN; names.len()]; settings.teams];
    for s in &sessions {
        let i = settings
            .strategies
            .iter()
            .position(|x| *x == s.strategy)
            .expect("every session's strategy was asked for");
        let (first, last) = (s.makespans[0], s.makespans[s.makespans.len() - 1]);
        teams[s.index][i] = improvement_percent(first, last);
    }
    let groups: Vec<Vec<f64>> = (0..names.len())
        .map(|i| teams.iter().map(|t| t[i]).collect())
        .collect();
    progress.message("between subjects");
    let between = between_power(&names, &groups, &power_settings, &|| progress.advance())
        .map_err(power_error)?;
    progress.message("paired");
    let paired = paired_power(&names, &teams, &power_settings, &|| progress.advance())
        .map_err(power_error)?;
    progress.finish();

    let rows: Vec<StudyRow> = sessions.iter().flat_map(|s| s.rows.clone()).collect();
    write_file(
        &settings.out,
        "sessions.csv",
        &study::write_study_csv(&rows),
    )?;
    let preamble = format!(
        "{} simulated teams on `{}` (spread {} x the prior's, {:.0}% shared across tasks, \
         transfer {}), each run under every strategy ({}), {} rounds, every round's search \
         bounded by {} generations; {} sessions in {simulated:.0} s on this machine. A session's \
         improvement is the paper's: the percentage by which its last round is faster than its \
         first. *Between subjects* resamples each strategy's sessions independently, as the \
         paper's study (one team per session) must; *paired* resamples the teams, each with its \
         improvement under every strategy (common random numbers), which only a simulation, or \
         a within-subjects study, can do. `sessions.csv` holds every session's jobs \
         (`proficio study power sessions.csv` repeats the between-subjects analysis). Rerun \
         with `proficio experiment power --out DIR --teams {} --sessions {} --replicates {} \
         --seed {}`.",
        settings.teams,
        settings.problem,
        settings.spread,
        100.0 * settings.shared,
        settings.transfer,
        names.join(", "),
        settings.rounds,
        settings.generations,
        sessions.len(),
        settings.teams,
        settings
            .sessions
            .iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(","),
        settings.replicates,
        settings.seed
    );
    let mut preamble = preamble;
    let _ = write!(
        preamble,
        "\n\n{}",
        detectable_sentence(&between, &paired, &settings.sessions)
    );
    write_power_report(
        &settings.out,
        &[
            ("Between subjects", &between),
            ("Paired (the same teams under every strategy)", &paired),
        ],
        "How many sessions: power in simulation",
        &preamble,
        "%",
    )?;
    progress.note(&format!(
        "wrote report.md, power.csv, {POWER_PLOT} and sessions.csv to {}",
        settings.out.display()
    ));
    Ok(())
}

/// What the two designs resolve at the largest size, in one sentence.
fn detectable_sentence(between: &PowerAnalysis, paired: &PowerAnalysis, sizes: &[usize]) -> String {
    let at = |a: &PowerAnalysis, n: usize| {
        a.sizes
            .iter()
            .find(|s| s.sessions == n)
            .and_then(|s| s.detectable)
    };
    let n = sizes.iter().copied().max().unwrap_or(0);
    match (at(between, n), at(paired, n)) {
        (Some(b), Some(p)) => format!(
            "At {n} sessions per strategy, a between-subjects study detects (80% power) a \
             difference of mean improvements of {b:.2} percentage points; the paired design \
             {p:.2} ({:.0} times finer).",
            b / p
        ),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_pass_their_checks_and_bad_settings_name_their_flag() {
        assert!(PowerExperiment::default().check().is_ok());
        let cases = [
            (
                PowerExperiment {
                    strategies: vec![Strategy::Exploit],
                    ..PowerExperiment::default()
                },
                "--strategies must name at least 2",
            ),
            (
                PowerExperiment {
                    strategies: vec![Strategy::Exploit, Strategy::Exploit],
                    ..PowerExperiment::default()
                },
                "--strategies names `exploit` twice",
            ),
            (
                PowerExperiment {
                    alpha: 2.0,
                    ..PowerExperiment::default()
                },
                "--alpha must lie in (0, 1)",
            ),
            (
                PowerExperiment {
                    teams: 2,
                    ..PowerExperiment::default()
                },
                "--teams must be at least 3",
            ),
            (
                PowerExperiment {
                    spread: -1.0,
                    ..PowerExperiment::default()
                },
                "--spread",
            ),
        ];
        for (settings, expected) in cases {
            let message = settings.check().unwrap_err().to_string();
            assert!(message.starts_with(expected), "{message}");
        }
    }

    #[test]
    fn the_report_parts_hold_the_figures() {
        let names = vec!["a".to_string(), "b".to_string()];
        let groups = vec![vec![1.0, 2.0, 3.0, 4.0], vec![5.0, 6.0, 7.0, 8.0]];
        let settings = PowerSettings {
            sessions: vec![3, 6],
            replicates: 100,
            ..PowerSettings::default()
        };
        let a = between_power(&names, &groups, &settings, &|| {}).unwrap();
        let csv = power_csv(&[&a]);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "design,sessions,test,power,se,detectable");
        assert_eq!(lines.len(), 1 + 2 * 2);
        assert!(lines[1].starts_with("between,3,overall,"), "{csv}");
        assert!(lines[2].starts_with("between,3,a vs b,"), "{csv}");
        let text = markdown(&a, "Between", "%", "##");
        assert!(text.contains("| a | 4 | 2.50 | 1.29 |"), "{text}");
        assert!(
            text.contains("| sessions per strategy | Kruskal-Wallis |"),
            "{text}"
        );
        let svg = power_chart(&[&a]);
        crate::chart::tests::assert_well_formed(&svg);
        assert!(svg.contains("80% power"));
    }
}
