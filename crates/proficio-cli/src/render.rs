//! Text rendering: tables and the terminal Gantt chart (its ticks by the
//! charts' tick rule, `proficio_lab::chart::round_step`).

use comfy_table::{Cell, CellAlignment, ContentArrangement, Table, presets};
use proficio::{AgentId, Deadline, Problem, Schedule, Timing};
use proficio_lab::chart::round_step;

/// One bar of a Gantt row: a job from `start` to `finish`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bar {
    /// Start time.
    pub start: f64,
    /// Finish time.
    pub finish: f64,
    /// The job's name.
    pub label: String,
}

/// A table in the house style: condensed borders, fitted to the terminal.
pub fn table(header: &[&str]) -> Table {
    let mut table = Table::new();
    table
        .load_style(presets::UTF8_FULL_CONDENSED)
        .set_content_arrangement(ContentArrangement::Dynamic)
        .set_header(header.iter().map(Cell::new));
    table
}

/// A right-aligned cell, for numbers.
pub fn num(text: impl ToString) -> Cell {
    Cell::new(text.to_string()).set_alignment(CellAlignment::Right)
}

/// A deadline in words: `job by T`, or `to within W of from's start`.
pub fn deadline_text(problem: &Problem, deadline: &Deadline) -> String {
    problem.describe_deadline(deadline)
}

/// Renders a Gantt chart: one row per agent, bars scaled so that `horizon`
/// spans `width` columns, with a time axis above.
///
/// A bar two or more columns wide is drawn `[label---]` (the label cut to
/// fit); a bar one column wide is `|`. Empty rows are idle agents.
pub fn gantt(rows: &[(String, Vec<Bar>)], horizon: f64, width: usize) -> String {
    let width = width.max(10);
    let label_width = rows
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(0);
    let horizon = if horizon > 0.0 { horizon } else { 1.0 };
    let scale = width as f64 / horizon;
    let column = |t: f64| ((t * scale).round().max(0.0) as usize).min(width);

    // A tick about every 12 columns, by the charts' one tick rule.
    let step = round_step(horizon / (width as f64 / 12.0));
    let mut axis_labels = vec![' '; width + 12];
    let mut axis_marks = vec!['-'; width];
    let mut t = 0.0;
    while t <= horizon + 1e-9 {
        let c = column(t);
        if c < width {
            axis_marks[c] = '+';
        }
        let text = format!("{t}");
        if c + text.len() <= axis_labels.len()
            && axis_labels[c..c + text.len()].iter().all(|&x| x == ' ')
        {
            for (i, ch) in text.chars().enumerate() {
                axis_labels[c + i] = ch;
            }
        }
        t += step;
    }
    let pad = " ".repeat(label_width + 1);
    let mut out = String::new();
    out.push_str(&format!(
        "{pad}{}\n",
        axis_labels.iter().collect::<String>().trim_end()
    ));
    out.push_str(&format!("{pad}{}\n", axis_marks.iter().collect::<String>()));
    for (name, bars) in rows {
        let mut cells = vec![' '; width];
        for bar in bars {
            let a = column(bar.start).min(width - 1);
            let b = column(bar.finish).max(a + 1).min(width);
            if b - a == 1 {
                cells[a] = '|';
                continue;
            }
            cells[a] = '[';
            cells[b - 1] = ']';
            let mut label = bar.label.chars();
            for cell in cells.iter_mut().take(b - 1).skip(a + 1) {
                *cell = label.next().unwrap_or('-');
            }
        }
        let line = if bars.is_empty() {
            format!("{name:<label_width$} (idle)")
        } else {
            format!("{name:<label_width$} {}", cells.iter().collect::<String>())
        };
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// A Gantt chart of a schedule for the given times (one row per agent, idle
/// ones included), fitted to `width` columns with the agents' names.
pub fn schedule_gantt(
    problem: &Problem,
    schedule: &Schedule,
    timing: &Timing,
    width: usize,
) -> String {
    let rows: Vec<(String, Vec<Bar>)> = problem
        .agents()
        .iter()
        .enumerate()
        .map(|(a, agent)| {
            let bars = schedule
                .jobs_of(AgentId::from_index(a))
                .iter()
                .map(|&j| Bar {
                    start: timing.start[j.index()],
                    finish: timing.finish[j.index()],
                    label: problem.job(j).name.clone(),
                })
                .collect();
            (agent.name.clone(), bars)
        })
        .collect();
    let label_width = rows
        .iter()
        .map(|(n, _)| n.chars().count())
        .max()
        .unwrap_or(0);
    let chart_width = width.saturating_sub(label_width + 1).max(20);
    gantt(&rows, timing.makespan, chart_width)
}

/// The jobs exploring moved, each with the agent that now does it:
/// `build-car#1 -> sam, build-boat#1 -> alex`.
pub fn moves_text(moves: &[(String, String)]) -> String {
    moves
        .iter()
        .map(|(job, agent)| format!("{job} -> {agent}"))
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar(start: f64, finish: f64, label: &str) -> Bar {
        Bar {
            start,
            finish,
            label: label.into(),
        }
    }

    #[test]
    fn bars_are_placed_in_proportion_to_time() {
        let rows = vec![
            (
                "a".to_string(),
                vec![bar(0.0, 50.0, "one"), bar(50.0, 100.0, "two")],
            ),
            ("bb".to_string(), vec![bar(25.0, 26.0, "x")]),
            ("idle".to_string(), vec![]),
        ];
        let chart = gantt(&rows, 100.0, 20);
        let lines: Vec<&str> = chart.lines().collect();
        assert_eq!(lines[2], "a    [one-----][two-----]");
        assert_eq!(lines[3], "bb        |");
        assert_eq!(lines[4], "idle (idle)");
    }

    #[test]
    fn long_labels_are_cut_to_the_bar() {
        let rows = vec![("a".to_string(), vec![bar(0.0, 40.0, "a-very-long-name")])];
        let chart = gantt(&rows, 100.0, 20);
        assert_eq!(chart.lines().nth(2).unwrap(), "a [a-very]");
    }

    #[test]
    fn axis_ticks_are_round_numbers() {
        let chart = gantt(&[], 1000.0, 60);
        assert!(chart.lines().next().unwrap().trim_start().starts_with("0"));
        assert!(chart.contains("200"));
    }
}
