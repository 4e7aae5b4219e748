//! Gantt charts: one lane per agent, each job a bar from its start to its
//! finish with a tooltip, and a time axis under the lanes.

use std::fmt::Write as _;

use super::{escape, label_ink, label_margin, text_width, tick_label, tick_step, ticks};

/// One job's bar.
pub struct Bar {
    /// Start time.
    pub start: f64,
    /// Finish time.
    pub finish: f64,
    /// The text on the bar, drawn only where it fits (the tooltip has it).
    pub label: String,
    /// The bar's colour (`#rrggbb`, for the label's ink).
    pub colour: &'static str,
    /// The tooltip.
    pub tooltip: String,
}

/// One agent's lane.
pub struct Lane {
    /// The agent's name, left of the lane.
    pub name: String,
    /// The agent's jobs.
    pub bars: Vec<Bar>,
}

/// A Gantt chart of lanes from time 0 to `horizon`.
pub struct Gantt {
    /// The image's accessible label (the page around it gives the heading).
    pub title: String,
    /// The lanes, top to bottom.
    pub lanes: Vec<Lane>,
    /// The time at the right end of the axis (the makespan).
    pub horizon: f64,
    /// The time unit written after each tick (`s`), or nothing.
    pub unit: String,
    /// The width of the drawing (the height follows the number of lanes).
    pub width: f64,
}

impl Gantt {
    /// The chart as an SVG element: exactly one `rect` per bar, so that a
    /// page's jobs can be counted on it.
    pub fn svg(&self) -> String {
        self.svg_at(None)
    }

    /// The chart with, when `now` is given, a vertical "now" line across the
    /// lanes at that time (a `line` of class `now`, carrying the axis's
    /// `data-left`, `data-width` and `data-span` so that a page's script can
    /// move it as time passes).
    pub fn svg_at(&self, now: Option<f64>) -> String {
        let (lane, top, right) = (44.0, 8.0, 28.0);
        let left = label_margin(self.lanes.iter().map(|l| l.name.as_str()), 16.0);
        let w = self.width;
        let plot_w = (w - left - right).max(1.0);
        let bottom_of_lanes = top + lane * self.lanes.len() as f64;
        let h = bottom_of_lanes + 34.0;
        let span = if self.horizon.is_finite() && self.horizon > 0.0 {
            self.horizon
        } else {
            1.0
        };
        // Times outside the axis (or not numbers) are drawn at its ends, so
        // that every bar keeps its rectangle.
        let x = |t: f64| left + plot_w * (if t.is_nan() { 0.0 } else { t.clamp(0.0, span) }) / span;
        let mut svg = super::svg_open(w, h, &self.title);
        // The time grid first, so that the bars are drawn over it.
        let step = tick_step(span, (plot_w / 70.0).clamp(2.0, 10.0) as usize, true);
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", escape(&self.unit))
        };
        for t in ticks((0.0, span), step) {
            let _ = write!(
                svg,
                "<line x1=\"{px:.1}\" y1=\"{top:.1}\" x2=\"{px:.1}\" y2=\"{:.1}\" stroke=\"#e3e3e3\"/>\
                 <line x1=\"{px:.1}\" y1=\"{bottom_of_lanes:.1}\" x2=\"{px:.1}\" y2=\"{:.1}\" stroke=\"#888\"/>\
                 <text x=\"{px:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#555\">{}{unit}</text>",
                bottom_of_lanes,
                bottom_of_lanes + 5.0,
                bottom_of_lanes + 20.0,
                tick_label(t, step),
                px = x(t),
            );
        }
        let _ = write!(
            svg,
            "<line x1=\"{left:.1}\" y1=\"{bottom_of_lanes:.1}\" x2=\"{:.1}\" y2=\"{bottom_of_lanes:.1}\" stroke=\"#888\"/>",
            left + plot_w
        );
        for (a, l) in self.lanes.iter().enumerate() {
            let y = top + lane * a as f64;
            let _ = write!(
                svg,
                "<text x=\"4\" y=\"{:.1}\">{}</text>",
                y + lane / 2.0 + 4.0,
                escape(&l.name)
            );
            for bar in &l.bars {
                let (x0, x1) = (x(bar.start), x(bar.finish));
                let width = (x1 - x0).max(1.0);
                // A label that does not fit its bar is left to the bar's tooltip.
                let label = if width >= text_width(&bar.label, 11.0) + 6.0 {
                    format!(
                        "<text x=\"{:.1}\" y=\"{:.1}\" fill=\"{}\" font-size=\"11\">{}</text>",
                        x0 + 3.0,
                        y + lane / 2.0 + 4.0,
                        label_ink(bar.colour),
                        escape(&bar.label)
                    )
                } else {
                    String::new()
                };
                let _ = write!(
                    svg,
                    "<g><title>{}</title>\
                     <rect x=\"{x0:.1}\" y=\"{:.1}\" width=\"{width:.1}\" height=\"{:.1}\" fill=\"{}\" stroke=\"#fff\"/>{label}</g>",
                    escape(&bar.tooltip),
                    y + 4.0,
                    lane - 8.0,
                    bar.colour,
                );
            }
        }
        if let Some(now) = now.filter(|t| t.is_finite()) {
            let _ = write!(
                svg,
                "<line class=\"now\" x1=\"{px:.1}\" y1=\"{:.1}\" x2=\"{px:.1}\" y2=\"{bottom_of_lanes:.1}\" \
                 stroke=\"#c62828\" stroke-width=\"2\" data-left=\"{left:.1}\" data-width=\"{plot_w:.1}\" \
                 data-span=\"{span}\"><title>now: {now:.0} s</title></line>",
                top - 4.0,
                px = x(now),
            );
        }
        svg.push_str("</svg>");
        svg
    }
}

#[cfg(test)]
mod tests {
    use super::super::{PALETTE, tests::assert_well_formed};
    use super::*;

    /// Bars in the palette's yellow from `(start, finish, label)`.
    fn bars(spec: &[(f64, f64, &str)]) -> Vec<Bar> {
        spec.iter()
            .map(|&(start, finish, label)| Bar {
                start,
                finish,
                label: label.into(),
                colour: PALETTE[5],
                tooltip: format!("{label}, the job"),
            })
            .collect()
    }

    #[test]
    fn a_now_line_is_drawn_where_asked_and_only_then() {
        let gantt = Gantt {
            title: "live".into(),
            lanes: vec![Lane {
                name: "alex".into(),
                bars: bars(&[(0.0, 100.0, "a")]),
            }],
            horizon: 200.0,
            unit: "s".into(),
            width: 400.0,
        };
        assert!(!gantt.svg().contains("class=\"now\""));
        let svg = gantt.svg_at(Some(100.0));
        assert_well_formed(&svg);
        let line = &svg[svg.find("class=\"now\"").unwrap()..];
        let x = |attr: &str| -> f64 {
            let rest = &line[line.find(attr).unwrap() + attr.len() + 2..];
            rest[..rest.find('"').unwrap()].parse().unwrap()
        };
        // Half way along the axis: from its left end, half its width.
        assert!((x("x1") - (x("data-left") + x("data-width") / 2.0)).abs() < 0.1);
        assert!(line.contains("now: 100 s"));
    }

    #[test]
    fn a_gantt_chart_has_a_rect_per_bar_and_its_time_axis() {
        let gantt = Gantt {
            title: "schedule of round 2".into(),
            lanes: vec![
                Lane {
                    name: "alex & co".into(),
                    bars: bars(&[(0.0, 120.0, "build-car#1"), (120.0, 121.0, "x")]),
                },
                Lane {
                    name: "idle".into(),
                    bars: Vec::new(),
                },
                Lane {
                    name: "sam".into(),
                    bars: bars(&[(f64::NAN, f64::INFINITY, "<odd>")]),
                },
            ],
            horizon: 400.0,
            unit: "s".into(),
            width: 900.0,
        };
        let svg = gantt.svg();
        assert_well_formed(&svg);
        assert!(svg.contains("aria-label=\"schedule of round 2\""));
        assert_eq!(svg.matches("<rect").count(), 3);
        assert!(svg.contains(">alex &amp; co</text>") && svg.contains(">idle</text>"));
        // The label fits the long bar, in black on the palette's yellow.
        assert!(svg.contains("fill=\"#000\" font-size=\"11\">build-car#1</text>"));
        assert!(svg.contains("<title>&lt;odd&gt;, the job</title>"));
        for tick in [">0 s</text>", ">100 s</text>", ">400 s</text>"] {
            assert!(svg.contains(tick), "no tick {tick}");
        }
    }

    #[test]
    fn a_gantt_chart_survives_no_lanes_and_no_horizon() {
        let svg = Gantt {
            title: "t".into(),
            lanes: Vec::new(),
            horizon: f64::NAN,
            unit: String::new(),
            width: 300.0,
        }
        .svg();
        assert_well_formed(&svg);
        assert!(svg.contains(">0</text>") && svg.contains(">1</text>"));
    }
}
