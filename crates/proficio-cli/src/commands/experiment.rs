//! `proficio experiment ...`: the experiments of `proficio-lab`, with the
//! command line's arguments as their settings and a progress bar on standard
//! error.

use indicatif::{ProgressBar, ProgressStyle};
use proficio::survey::Scale;
use proficio::survey::synthetic::StrategyEffect;
use proficio_lab::bound::BoundExperiment;
use proficio_lab::learning::LearningExperiment;
use proficio_lab::power::PowerExperiment;
use proficio_lab::search::{PeerSolver, SearchExperiment};
use proficio_lab::study::StudyExperiment;
use proficio_lab::{LabError, Progress};

use crate::args::{
    BoundExperimentArgs, ExperimentCommand, LearningExperimentArgs, PeerArg, PowerExperimentArgs,
    SearchExperimentArgs, StudyExperimentArgs,
};
use crate::commands::session::load_template;
use crate::failure::Failure;

/// Runs one experiment.
pub fn run(command: &ExperimentCommand) -> Result<(), Failure> {
    let progress = Bar::default();
    match command {
        ExperimentCommand::Bound(args) => proficio_lab::bound::run(&bound(args), &progress)?,
        ExperimentCommand::Learning(args) => {
            proficio_lab::learning::run(&learning(args), &progress)?
        }
        ExperimentCommand::Search(args) => proficio_lab::search::run(&search(args), &progress)?,
        ExperimentCommand::Study(args) => {
            let settings = study(args);
            // The settings are checked before the template is read, so that a
            // bad flag is reported whatever the file holds.
            settings.check()?;
            let template = load_template(&args.problem)?;
            proficio_lab::study::run(&settings, &template, &progress)?
        }
        ExperimentCommand::Power(args) => {
            let settings = power(args);
            settings.check()?;
            let template = load_template(&args.problem)?;
            proficio_lab::power::run(&settings, &template, &progress)?
        }
    }
    Ok(())
}

fn bound(args: &BoundExperimentArgs) -> BoundExperiment {
    BoundExperiment {
        out: args.out.clone(),
        problems: args.problems,
        sizes: args.sizes.clone(),
        agents: args.agents,
        samples: args.samples,
        seed: args.seed,
        timing_ms: args.timing_ms,
    }
}

fn learning(args: &LearningExperimentArgs) -> LearningExperiment {
    LearningExperiment {
        out: args.out.clone(),
        instances: args.instances,
        population: args.population,
        iterations: args.iterations,
        noisy_scale: args.noisy_scale,
        bootstrap: args.bootstrap,
        seed: args.seed,
    }
}

fn search(args: &SearchExperimentArgs) -> SearchExperiment {
    SearchExperiment {
        out: args.out.clone(),
        problems: args.problems,
        time_limit: args.time_limit,
        seed: args.seed,
        peer: args.peer.map(|peer| match peer {
            PeerArg::CpSat => PeerSolver::CpSat,
        }),
        peer_time_scale: args.peer_time_scale,
        peer_problems: args.peer_problems,
        peer_workers: args.peer_workers,
        python: args.python.clone(),
        peer_only: args.peer_only,
    }
}

fn study(args: &StudyExperimentArgs) -> StudyExperiment {
    StudyExperiment {
        out: args.out.clone(),
        problem: args.problem.clone(),
        sessions: args.sessions,
        rounds: args.rounds,
        generations: args.generations,
        shared: args.shared,
        transfer: args.transfer,
        no_replan: args.no_replan,
        sweep_sessions: args.sweep_sessions,
        lambdas: args.lambdas.clone(),
        sweep_strategy: args.sweep_strategy.strategy(),
        no_sweep: args.no_sweep,
        sweep_only: args.sweep_only,
        survey_effects: survey_effects(&args.survey_effect),
        seed: args.seed,
    }
}

/// The `--survey-effect` flags as one effect per strategy, in the order first named.
fn survey_effects(flags: &[(String, Scale, f64)]) -> Vec<StrategyEffect> {
    let mut effects: Vec<StrategyEffect> = Vec::new();
    for (strategy, scale, points) in flags {
        let at = match effects.iter().position(|e| &e.strategy == strategy) {
            Some(i) => i,
            None => {
                effects.push(StrategyEffect {
                    strategy: strategy.clone(),
                    fluency: 0.0,
                    trust: 0.0,
                    difficulty: 0.0,
                });
                effects.len() - 1
            }
        };
        let effect = &mut effects[at];
        match scale {
            Scale::Fluency => effect.fluency = *points,
            Scale::Trust => effect.trust = *points,
            Scale::Difficulty => effect.difficulty = *points,
        }
    }
    effects
}

fn power(args: &PowerExperimentArgs) -> PowerExperiment {
    PowerExperiment {
        out: args.out.clone(),
        problem: args.problem.clone(),
        strategies: args.strategies.iter().map(|s| s.strategy()).collect(),
        teams: args.teams,
        rounds: args.rounds,
        generations: args.generations,
        spread: args.spread,
        shared: args.shared,
        transfer: args.transfer,
        sessions: args.power.sessions.clone(),
        alpha: args.power.alpha,
        replicates: args.power.replicates,
        seed: args.power.seed,
    }
}

impl From<LabError> for Failure {
    fn from(error: LabError) -> Self {
        match error {
            LabError::Input { file, error } => Failure::Input { file, error },
            LabError::Unreadable { file, error } => Failure::Unreadable { file, error },
            LabError::Usage(message) => Failure::Usage(message),
            LabError::Output(error) => Failure::Output(error),
            LabError::External { command, detail } => Failure::External { command, detail },
        }
    }
}

/// An experiment's progress as a bar on standard error, cleared when done.
#[derive(Default)]
pub(crate) struct Bar {
    bar: std::sync::OnceLock<ProgressBar>,
}

impl Bar {
    fn bar(&self) -> Option<&ProgressBar> {
        self.bar.get()
    }
}

impl Progress for Bar {
    fn begin(&self, total: u64, unit: &'static str) {
        let style = ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{msg}}) eta {{eta}}"
        ))
        .expect("a valid template")
        .progress_chars("=> ");
        let _ = self.bar.set(ProgressBar::new(total).with_style(style));
    }

    fn message(&self, text: &str) {
        if let Some(bar) = self.bar() {
            bar.set_message(text.to_string());
        }
    }

    fn advance(&self) {
        if let Some(bar) = self.bar() {
            bar.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.bar() {
            bar.finish_and_clear();
        }
    }

    fn note(&self, text: &str) {
        match self.bar() {
            // Above a running bar, so that the bar is drawn again below it.
            Some(bar) if !bar.is_finished() => bar.suspend(|| eprintln!("proficio: {text}")),
            _ => eprintln!("proficio: {text}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::args::{Cli, Command};

    fn experiment(words: &[&str]) -> ExperimentCommand {
        let mut argv = vec!["proficio", "experiment"];
        argv.extend_from_slice(words);
        match Cli::try_parse_from(argv)
            .expect("the arguments parse")
            .command
        {
            Command::Experiment(command) => command,
            _ => unreachable!("an experiment was parsed"),
        }
    }

    /// The flags' defaults are the settings' defaults, which Python uses.
    #[test]
    fn the_flags_default_to_the_libraries_settings() {
        let out = std::path::PathBuf::from("out");
        let ExperimentCommand::Bound(args) = experiment(&["bound", "--out", "out"]) else {
            unreachable!()
        };
        let expected = BoundExperiment {
            out: out.clone(),
            ..BoundExperiment::default()
        };
        assert_eq!(bound(&args), expected);
        let ExperimentCommand::Learning(args) = experiment(&["learning", "--out", "out"]) else {
            unreachable!()
        };
        let expected = LearningExperiment {
            out: out.clone(),
            ..LearningExperiment::default()
        };
        assert_eq!(learning(&args), expected);
        let ExperimentCommand::Search(args) = experiment(&["search", "--out", "out"]) else {
            unreachable!()
        };
        let expected = SearchExperiment {
            out: out.clone(),
            ..SearchExperiment::default()
        };
        assert_eq!(search(&args), expected);
        let ExperimentCommand::Study(args) = experiment(&["study", "--out", "out"]) else {
            unreachable!()
        };
        let expected = StudyExperiment {
            out: out.clone(),
            ..StudyExperiment::default()
        };
        assert_eq!(study(&args), expected);
        let ExperimentCommand::Power(args) = experiment(&["power", "--out", "out"]) else {
            unreachable!()
        };
        let expected = PowerExperiment {
            out,
            ..PowerExperiment::default()
        };
        assert_eq!(power(&args), expected);
    }
}
