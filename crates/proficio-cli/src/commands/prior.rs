//! `proficio prior`: a new person's skills from a population file.

use proficio::learning::{self, PriorConfig, TransferEstimate};

use crate::args::PriorArgs;
use crate::commands::print_json;
use crate::failure::Failure;
use crate::input::{in_file, read_text};

/// Fits the population prior of each task and prints `{"skills": [...],
/// "transfer": {...}}`, with `"person_effect"` when the file has two or more
/// tasks. The estimate of transfer across tasks is also noted on standard error.
pub fn run(args: &PriorArgs) -> Result<(), Failure> {
    if args.agent.is_empty() {
        return Err(Failure::Usage("--agent must be a non-empty id".into()));
    }
    if args.bootstrap > 100_000 {
        return Err(Failure::Usage(format!(
            "--bootstrap must be at most 100000, found {}",
            args.bootstrap
        )));
    }
    let text = read_text(&args.population)?;
    let config = PriorConfig {
        bootstrap: args.bootstrap,
        seed: args.seed,
        ..PriorConfig::default()
    };
    let out = learning::prior_output(&text, &args.agent, args.tasks.as_deref(), &config)
        .map_err(in_file(&args.population))?;
    let transfer = &out.transfer;
    eprintln!("proficio: {}", transfer_note(transfer));
    print_json(&out)
}

/// One line on the estimate: `transfer across tasks 0.42 ± 0.06 (...)`, or why there is none.
fn transfer_note(t: &TransferEstimate) -> String {
    if !t.identified {
        return format!(
            "transfer across tasks not estimated: {}",
            t.note.as_deref().unwrap_or("")
        );
    }
    let meaning = "the share of a person's practice at their other tasks that counts toward a task";
    match t.se {
        Some(se) => {
            // Two significant digits of the standard error, the estimate to match.
            let decimals = if se > 0.0 {
                (1.0 - se.log10().floor()).clamp(2.0, 6.0) as usize
            } else {
                2
            };
            format!(
                "transfer across tasks {:.*} ± {:.*} ({meaning})",
                decimals, t.tau, decimals, se
            )
        }
        None => format!(
            "transfer across tasks {:.2} ({meaning}; {})",
            t.tau,
            t.note.as_deref().unwrap_or("no standard error")
        ),
    }
}
