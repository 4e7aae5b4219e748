//! `proficio experiment learning`: the paper's learning experiment (population
//! model against updated models), with our estimators beside the paper's filter.

use std::fmt::Write as _;
use std::path::PathBuf;

use proficio::learning::experiment::{
    InstanceResult, Model, ModelSummary, ProtocolConfig, models, run_instance, summarize,
};
use proficio::stats::{median, wilcoxon_signed_rank};
use rayon::prelude::*;
use serde::Deserialize;

use crate::chart::{BoxGroup, BoxPlot, Series, colour, line_chart_whole_x};
use crate::report::{prepare_out, write_file};
use crate::{LabError, Progress};

/// The settings of the learning experiment (`proficio experiment learning`).
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearningExperiment {
    /// Directory for report.md, results.csv and the plots (created if missing).
    pub out: PathBuf,
    /// Instances per class.
    pub instances: usize,
    /// People in each population.
    pub population: usize,
    /// Repetitions of the standard and noisy classes.
    pub iterations: usize,
    /// Noise multiplier of the noisy class.
    pub noisy_scale: f64,
    /// Bootstrap replicates of each prior.
    pub bootstrap: usize,
    /// Base seed.
    pub seed: u64,
}

impl Default for LearningExperiment {
    /// The command line's defaults (`proficio experiment learning --help`), with no folder.
    fn default() -> Self {
        LearningExperiment {
            out: PathBuf::new(),
            instances: 50,
            population: 50,
            iterations: 20,
            noisy_scale: 2.0,
            bootstrap: 100,
            seed: 1,
        }
    }
}

/// The paper's figures: median total error of the population model and of its
/// updated model over 50 instances, seconds and percent of the total duration.
const PAPER_POPULATION: (f64, f64) = (24.7, 10.1);
const PAPER_UPDATED: (f64, f64) = (19.0, 7.8);

/// Targets of the default estimator on the paper's protocol.
const TARGET_PERCENT: f64 = 5.0;
const TARGET_SHARE: f64 = 0.9;

/// One class of instances.
struct Class {
    name: &'static str,
    description: String,
    config: ProtocolConfig,
    results: Vec<InstanceResult>,
    summaries: Vec<ModelSummary>,
}

fn protocol(settings: &LearningExperiment, iterations: usize, noise: f64) -> ProtocolConfig {
    ProtocolConfig {
        instances: settings.instances,
        population: settings.population,
        population_iterations: iterations,
        iterations,
        noise_scale: noise,
        seed: settings.seed,
        prior: proficio::learning::PriorConfig {
            bootstrap: settings.bootstrap,
            ..proficio::learning::PriorConfig::default()
        },
        ..ProtocolConfig::default()
    }
}

fn svg_error(e: impl std::fmt::Display) -> LabError {
    LabError::Output(std::io::Error::other(e.to_string()))
}

/// Runs the experiment and writes the report.
pub fn run(settings: &LearningExperiment, progress: &dyn Progress) -> Result<(), LabError> {
    if settings.instances < 2 || settings.instances > 100_000 {
        return Err(LabError::Usage(format!(
            "--instances must lie in [2, 100000], found {}",
            settings.instances
        )));
    }
    if settings.population < proficio::learning::prior::MIN_PEOPLE || settings.population > 10_000 {
        return Err(LabError::Usage(format!(
            "--population must lie in [{}, 10000], found {}",
            proficio::learning::prior::MIN_PEOPLE,
            settings.population
        )));
    }
    if settings.iterations < proficio::learning::prior::MIN_REPETITIONS
        || settings.iterations > 10_000
    {
        return Err(LabError::Usage(format!(
            "--iterations must lie in [{}, 10000], found {}",
            proficio::learning::prior::MIN_REPETITIONS,
            settings.iterations
        )));
    }
    if settings.bootstrap > 100_000 {
        return Err(LabError::Usage(format!(
            "--bootstrap must be at most 100000, found {}",
            settings.bootstrap
        )));
    }
    if !(settings.noisy_scale.is_finite()
        && settings.noisy_scale > 0.0
        && settings.noisy_scale <= 10.0)
    {
        return Err(LabError::Usage(format!(
            "--noisy-scale must lie in (0, 10], found {}",
            settings.noisy_scale
        )));
    }
    prepare_out(&settings.out)?;
    let mut classes = vec![
        Class {
            name: "standard",
            description: format!(
                "the paper's protocol: {} people x {} repetitions for the prior, a new person performs {}",
                settings.population, settings.iterations, settings.iterations
            ),
            config: protocol(settings, settings.iterations, 1.0),
            results: Vec::new(),
            summaries: Vec::new(),
        },
        Class {
            name: "noisy",
            description: format!(
                "noisier people: the generator's noise sd times {}",
                settings.noisy_scale
            ),
            config: protocol(settings, settings.iterations, settings.noisy_scale),
            results: Vec::new(),
            summaries: Vec::new(),
        },
        Class {
            name: "short",
            description: format!(
                "5 repetitions: {} people x 5 repetitions for the prior (the pilot study's shape), \
                 a new person performs 5",
                settings.population
            ),
            config: protocol(settings, 5, 1.0),
            results: Vec::new(),
            summaries: Vec::new(),
        },
    ];
    let total = (classes.len() * settings.instances) as u64;
    progress.begin(total, "instances");
    for class in &mut classes {
        progress.message(class.name);
        let config = &class.config;
        let results: Result<Vec<InstanceResult>, _> = (0..config.instances)
            .into_par_iter()
            .map(|i| {
                let r = run_instance(config, i);
                progress.advance();
                r
            })
            .collect();
        class.results = results.map_err(|e| {
            LabError::Output(std::io::Error::other(format!(
                "an instance of the {} class failed: {e}",
                class.name
            )))
        })?;
        class.summaries = summarize(&models(config), &class.results);
    }
    progress.finish();

    let mut csv = String::from(
        "class,instance,seed,c,k,beta,noise_sd,total_true,model,total_error,percent\n",
    );
    for class in &classes {
        let models = models(&class.config);
        for r in &class.results {
            for (m, model) in models.iter().enumerate() {
                let _ = writeln!(
                    csv,
                    "{},{},{},{:.4},{:.4},{:.5},{:.4},{:.4},\"{}\",{:.6},{:.6}",
                    class.name,
                    r.index,
                    r.seed,
                    r.truth[0],
                    r.truth[1],
                    r.truth[2],
                    r.noise_sd,
                    r.total_true,
                    model.label(),
                    r.errors[m],
                    r.percent(m)
                );
            }
        }
    }
    write_file(&settings.out, "results.csv", &csv)?;
    let mut plots = Vec::new();
    for class in &classes {
        let name = format!("boxplot-{}.svg", class.name);
        write_file(&settings.out, &name, &boxplot(class))?;
        plots.push(name);
    }
    write_file(
        &settings.out,
        "error-by-repetition.svg",
        &by_repetition(&classes[0])?,
    )?;
    write_file(&settings.out, "report.md", &report(settings, &classes))?;
    progress.note(&format!(
        "wrote {} (and results.csv, {}, error-by-repetition.svg)",
        settings.out.join("report.md").display(),
        plots.join(", ")
    ));
    Ok(())
}

/// The models shown in the plots (the alpha sweep is in the tables).
fn plotted(model: &Model) -> bool {
    !matches!(model, Model::Kalman(a) if *a != 0.9)
}

/// Box plot of each model's total error (% of the total true duration), one
/// row per model, each instance a point.
fn boxplot(class: &Class) -> String {
    let models = models(&class.config);
    let groups = models
        .iter()
        .enumerate()
        .filter(|(_, m)| plotted(m))
        .enumerate()
        .map(|(row, (i, m))| BoxGroup {
            label: m.label(),
            values: class.results.iter().map(|r| r.percent(i)).collect(),
            colour: colour(row),
        })
        .collect();
    let plot = BoxPlot {
        title: format!(
            "Total prediction error, {} class ({} instances)",
            class.name,
            class.results.len()
        ),
        value_label: "total absolute error, % of the total true duration".into(),
        groups,
        zero_line: false,
        width: 900.0,
    };
    plot.svg()
}

/// Mean absolute error at each repetition, per model.
fn by_repetition(class: &Class) -> Result<String, LabError> {
    let models = models(&class.config);
    let series: Vec<Series> = models
        .iter()
        .enumerate()
        .filter(|(_, m)| plotted(m) && !matches!(m, Model::PosteriorWritten))
        .map(|(i, m)| Series {
            name: m.label(),
            points: (0..class.config.iterations)
                .map(|p| {
                    let v: f64 = class
                        .results
                        .iter()
                        .map(|r| r.step_errors[i][p])
                        .sum::<f64>()
                        / class.results.len() as f64;
                    (p as f64, v)
                })
                .collect(),
        })
        .collect();
    line_chart_whole_x(
        &format!(
            "Mean absolute prediction error by repetition ({} class)",
            class.name
        ),
        "repetitions completed before the predicted one",
        "seconds",
        &series,
    )
    .map_err(svg_error)
}

fn report(settings: &LearningExperiment, classes: &[Class]) -> String {
    let mut r = String::new();
    let _ = writeln!(r, "# Learning experiment\n");
    let _ = writeln!(
        r,
        "Command: `proficio experiment learning --out {} --instances {} --population {} \
         --iterations {} --noisy-scale {} --bootstrap {} --seed {}`\n",
        settings.out.display(),
        settings.instances,
        settings.population,
        settings.iterations,
        settings.noisy_scale,
        settings.bootstrap,
        settings.seed
    );
    let _ = writeln!(
        r,
        "The paper's protocol. In each instance a task and {} + 1 people are drawn by the \
         generator's recipe (`proficio generate --help`: task, agent and joint components of \
         `c`, `k`, `beta`; noise sd `(c + k) U(0.05, 0.15)`). The first {} people perform the \
         task and give the prior (`proficio prior`: hierarchical fit, bootstrap over people); \
         the last, the new person, then performs it, and before each of their repetitions \
         every model predicts it from the repetitions before. A model's error is the sum over \
         the repetitions of `|prediction - true curve|`, also given in percent of the sum of \
         the true curve. The population model (the population-average curve) is the \
         reference: *better* is the share of instances where a model's total error is below \
         it; the Wilcoxon signed-rank test is on the paired differences (model - population; \
         z < 0 means the model is better); *worst excess* is the largest amount by which a \
         model's error exceeds the population model's on one instance (% of the total true \
         duration).\n",
        settings.population, settings.population
    );
    let _ = writeln!(
        r,
        "Models: `population` predicts the population-average curve (the prior's predictive \
         mean, never updated); `population (mean parameters)` the curve at the population's \
         mean parameters (what averaging parameters instead of curves gives); `kalman a=...` \
         the paper's adaptive extended Kalman filter with that forgetting factor, started from \
         the population curve with `P` the between-person covariance; `kalman a=0.9, P = s.e. \
         of mean` the same with the paper's `P`, the bootstrap covariance of the population \
         mean; `map` the empirical-Bayes MAP refit; `posterior` the posterior predictive mean \
         by importance sampling (the default of `proficio update`); `posterior (written \
         curve)` the exponential curve that `update` writes into the skill from it.\n"
    );
    for class in classes {
        let _ = writeln!(r, "## Class `{}`\n", class.name);
        let _ = writeln!(
            r,
            "{} ({} instances).\n",
            class.description,
            class.results.len()
        );
        let _ = writeln!(
            r,
            "| model | median total error (s) | median total error (%) | better than population | Wilcoxon z | p | worst excess (%) |"
        );
        let _ = writeln!(r, "| --- | ---: | ---: | ---: | ---: | ---: | ---: |");
        for s in &class.summaries {
            let _ = writeln!(
                r,
                "| {} | {:.1} | {:.2} | {:.0}% | {:.2} | {:.2e} | {:+.2} |",
                s.label,
                s.median_error,
                s.median_percent,
                100.0 * s.share_better,
                s.wilcoxon.z,
                s.wilcoxon.p_value,
                s.worst_excess_percent
            );
        }
        if class.name == "standard" {
            let _ = writeln!(
                r,
                "| *paper: population model* | {} | {} | | | | |\n| *paper: updated model* | {} | {} | 60% better prediction | | | |",
                PAPER_POPULATION.0, PAPER_POPULATION.1, PAPER_UPDATED.0, PAPER_UPDATED.1
            );
        }
        let ess = class
            .results
            .iter()
            .map(|x| x.min_effective_size)
            .fold(f64::INFINITY, f64::min);
        let _ = writeln!(
            r,
            "\nSmallest effective sample size of the posterior's 1000 particles over all steps \
             and instances: {ess:.0}.\n\n![box plot](boxplot-{}.svg)\n",
            class.name
        );
        if class.name == "standard" {
            let _ = writeln!(r, "![error by repetition](error-by-repetition.svg)\n");
        }
    }

    let _ = writeln!(r, "## The default estimator against the paper's filter\n");
    let _ = writeln!(
        r,
        "Paired per instance, `posterior` minus `kalman a=0.9` (total error, % of the total true \
         duration); z < 0 means the posterior is better.\n"
    );
    let _ = writeln!(
        r,
        "| class | median difference (%) | posterior better | Wilcoxon z | p |"
    );
    let _ = writeln!(r, "| --- | ---: | ---: | ---: | ---: |");
    for class in classes {
        let models = models(&class.config);
        let find = |m: Model| models.iter().position(|x| *x == m);
        let (Some(post), Some(kf)) = (find(Model::Posterior), find(Model::Kalman(0.9))) else {
            continue;
        };
        let d: Vec<f64> = class
            .results
            .iter()
            .map(|x| x.percent(post) - x.percent(kf))
            .collect();
        let w = wilcoxon_signed_rank(&d);
        let better = d.iter().filter(|x| **x < 0.0).count();
        let _ = writeln!(
            r,
            "| {} | {:+.2} | {}/{} | {:.2} | {:.2e} |",
            class.name,
            median(&d),
            better,
            d.len(),
            w.z,
            w.p_value
        );
    }
    let _ = writeln!(r);

    let _ = writeln!(r, "## Targets\n");
    let _ = writeln!(
        r,
        "The default estimator (`posterior`) on the standard class: median total error at most \
         {TARGET_PERCENT}% and better than the population model in at least {:.0}% of instances; \
         never worse than the population model by more than noise on any class.\n",
        100.0 * TARGET_SHARE
    );
    let _ = writeln!(
        r,
        "| class | median (%) | better | Wilcoxon p | worst excess (%) | verdict |"
    );
    let _ = writeln!(r, "| --- | ---: | ---: | ---: | ---: | --- |");
    for class in classes {
        let Some(s) = class.summaries.iter().find(|s| s.label == "posterior") else {
            continue;
        };
        let mut verdict = Vec::new();
        if class.name == "standard" {
            verdict.push(if s.median_percent <= TARGET_PERCENT {
                format!("median <= {TARGET_PERCENT}%: met")
            } else {
                format!("median <= {TARGET_PERCENT}%: **missed**")
            });
            verdict.push(if s.share_better >= TARGET_SHARE {
                "share met".to_string()
            } else {
                "share **missed**".to_string()
            });
        }
        verdict.push(if s.wilcoxon.z < 0.0 && s.wilcoxon.p_value < 0.05 {
            "significantly better than the population model".to_string()
        } else if s.wilcoxon.z > 0.0 && s.wilcoxon.p_value < 0.05 {
            "**significantly worse** than the population model".to_string()
        } else {
            "not significantly different from the population model".to_string()
        });
        let _ = writeln!(
            r,
            "| {} | {:.2} | {:.0}% | {:.2e} | {:+.2} | {} |",
            class.name,
            s.median_percent,
            100.0 * s.share_better,
            s.wilcoxon.p_value,
            s.worst_excess_percent,
            verdict.join("; ")
        );
    }
    if let Some(standard) = classes.first()
        && let Some(reference) = standard
            .summaries
            .iter()
            .find(|s| s.label.starts_with("reference"))
    {
        let _ = writeln!(
            r,
            "\nThe reference row (the same posterior told each new person's true noise sd) reaches \
             {:.2}% and beats the population model in {:.0}% of the standard instances: what \
             remains is the information in a few noisy repetitions (noise sd 5-15% of the first \
             duration), not the estimator. A person close to the population average is predicted \
             best by the population model itself, which no estimator that learns can beat on \
             every instance.",
            reference.median_percent,
            100.0 * reference.share_better
        );
    }
    r
}
