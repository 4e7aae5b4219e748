//! Small hand-written SVG line charts for the summary page: lines, bands and
//! dots on linear axes with labelled ticks. The data come from the library;
//! this module only draws them. Every text goes through [`escape`].

use std::fmt::Write as _;

use super::escape;

/// The colours of the charts, chosen to stay apart for colour-blind readers
/// (the first two of the Tableau 10 palette, as in the Gantt chart).
pub const BLUE: &str = "#4e79a7";
/// The second series' colour.
pub const ORANGE: &str = "#f28e2b";

/// What is drawn on a chart.
pub enum Mark {
    /// A polyline through the points, solid or dashed.
    Line {
        /// The points, in data units.
        points: Vec<(f64, f64)>,
        /// The stroke colour.
        colour: &'static str,
        /// Whether the line is dashed.
        dashed: bool,
    },
    /// A shaded area between two curves sampled at the same x.
    Band {
        /// `(x, low, high)` in data units.
        points: Vec<(f64, f64, f64)>,
        /// The fill colour (drawn translucent).
        colour: &'static str,
    },
    /// Dots, each with a tooltip.
    Dots {
        /// `(x, y, tooltip)` in data units.
        points: Vec<(f64, f64, String)>,
        /// The colour.
        colour: &'static str,
        /// Whether the dots are drawn as rings (for a second series).
        hollow: bool,
    },
}

/// A line chart: a title, two labelled axes and its marks.
pub struct Chart {
    /// The title above the plot (also the image's accessible label).
    pub title: String,
    /// The label of the x axis, with its unit.
    pub x_label: String,
    /// The label of the y axis, with its unit.
    pub y_label: String,
    /// The x range shown.
    pub x_range: (f64, f64),
    /// The y range shown.
    pub y_range: (f64, f64),
    /// Whether x ticks are whole numbers (rounds, repetitions).
    pub whole_x: bool,
    /// The marks, drawn in order (later ones on top).
    pub marks: Vec<Mark>,
    /// The legend: a label per colour, dashed or not, drawn under the title.
    pub legend: Vec<(String, &'static str, bool)>,
    /// The width of the drawing, in SVG units (the page scales it).
    pub width: f64,
    /// The height of the drawing.
    pub height: f64,
}

/// A step of 1, 2 or 5 times a power of ten that cuts `span` into at most
/// `most` intervals.
pub fn tick_step(span: f64, most: usize, whole: bool) -> f64 {
    let span = if span.is_finite() && span > 0.0 {
        span
    } else {
        1.0
    };
    let raw = span / most.max(1) as f64;
    let power = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * power)
        .find(|&s| s >= raw)
        .unwrap_or(10.0 * power);
    if whole { step.max(1.0).round() } else { step }
}

/// The tick values of `range` at `step`: multiples of the step inside it.
fn ticks(range: (f64, f64), step: f64) -> Vec<f64> {
    let first = (range.0 / step).ceil() as i64;
    let last = (range.1 / step + 1e-9).floor() as i64;
    (first..=last.min(first + 50))
        .map(|i| i as f64 * step)
        .collect()
}

/// A tick's label: no decimals for whole steps, else as many as the step needs.
fn tick_label(value: f64, step: f64) -> String {
    if step >= 1.0 {
        format!("{value:.0}")
    } else {
        let decimals = (-step.log10()).ceil().max(0.0) as usize;
        format!("{value:.decimals$}")
    }
}

impl Chart {
    /// The chart as an SVG element.
    pub fn svg(&self) -> String {
        let (left, right, bottom) = (58.0, 14.0, 46.0);
        let top = if self.legend.is_empty() { 30.0 } else { 50.0 };
        let (w, h) = (self.width, self.height);
        let plot_w = w - left - right;
        let plot_h = h - top - bottom;
        let (x0, x1) = widen(self.x_range);
        let (y0, y1) = widen(self.y_range);
        let x = |v: f64| left + plot_w * (v - x0) / (x1 - x0);
        let y = |v: f64| top + plot_h * (1.0 - (v - y0) / (y1 - y0));
        let mut svg = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" role=\"img\" \
             aria-label=\"{title}\" font-family=\"sans-serif\" font-size=\"13\">\
             <text x=\"{left}\" y=\"18\" font-weight=\"bold\" font-size=\"14\">{title}</text>",
            title = escape(&self.title),
        );
        let mut lx = left;
        for (label, colour, dashed) in &self.legend {
            let dash = if *dashed {
                " stroke-dasharray=\"6 4\""
            } else {
                ""
            };
            let _ = write!(
                svg,
                "<line x1=\"{lx:.1}\" y1=\"34\" x2=\"{:.1}\" y2=\"34\" stroke=\"{colour}\" stroke-width=\"2.5\"{dash}/>\
                 <text x=\"{:.1}\" y=\"38\">{}</text>",
                lx + 22.0,
                lx + 27.0,
                escape(label)
            );
            lx += 40.0 + 7.0 * label.chars().count() as f64;
        }
        // Grid lines and ticks first, so that the data are drawn over them.
        let y_step = tick_step(y1 - y0, 5, false);
        for v in ticks((y0, y1), y_step) {
            let _ = write!(
                svg,
                "<line x1=\"{left}\" y1=\"{py:.1}\" x2=\"{:.1}\" y2=\"{py:.1}\" stroke=\"#ddd\"/>\
                 <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" fill=\"#444\">{}</text>",
                left + plot_w,
                left - 6.0,
                y(v) + 4.0,
                tick_label(v, y_step),
                py = y(v),
            );
        }
        let x_step = tick_step(x1 - x0, 8, self.whole_x);
        for v in ticks((x0, x1), x_step) {
            let _ = write!(
                svg,
                "<line x1=\"{px:.1}\" y1=\"{:.1}\" x2=\"{px:.1}\" y2=\"{:.1}\" stroke=\"#444\"/>\
                 <text x=\"{px:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#444\">{}</text>",
                top + plot_h,
                top + plot_h + 5.0,
                top + plot_h + 19.0,
                tick_label(v, x_step),
                px = x(v),
            );
        }
        let _ = write!(
            svg,
            "<rect x=\"{left}\" y=\"{top}\" width=\"{plot_w:.1}\" height=\"{plot_h:.1}\" fill=\"none\" stroke=\"#888\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>\
             <text transform=\"translate(14 {:.1}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            left + plot_w / 2.0,
            h - 8.0,
            escape(&self.x_label),
            top + plot_h / 2.0,
            escape(&self.y_label),
        );
        for mark in &self.marks {
            match mark {
                Mark::Line {
                    points,
                    colour,
                    dashed,
                } => {
                    if points.len() < 2 {
                        continue;
                    }
                    let path: Vec<String> = points
                        .iter()
                        .map(|&(a, b)| format!("{:.1},{:.1}", x(a), y(b)))
                        .collect();
                    let dash = if *dashed {
                        " stroke-dasharray=\"6 4\""
                    } else {
                        ""
                    };
                    let _ = write!(
                        svg,
                        "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2.5\"{dash}/>",
                        path.join(" ")
                    );
                }
                Mark::Band { points, colour } => {
                    if points.len() < 2 {
                        continue;
                    }
                    let upper = points
                        .iter()
                        .map(|&(a, _, hi)| format!("{:.1},{:.1}", x(a), y(hi.min(y1))));
                    let lower = points
                        .iter()
                        .rev()
                        .map(|&(a, lo, _)| format!("{:.1},{:.1}", x(a), y(lo.max(y0))));
                    let outline: Vec<String> = upper.chain(lower).collect();
                    let _ = write!(
                        svg,
                        "<polygon points=\"{}\" fill=\"{colour}\" fill-opacity=\"0.18\" stroke=\"none\"/>",
                        outline.join(" ")
                    );
                }
                Mark::Dots {
                    points,
                    colour,
                    hollow,
                } => {
                    let fill = if *hollow { "#fff" } else { colour };
                    for (a, b, tip) in points {
                        let _ = write!(
                            svg,
                            "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"5\" fill=\"{fill}\" stroke=\"{colour}\" stroke-width=\"2\">\
                             <title>{}</title></circle>",
                            x(*a),
                            y(*b),
                            escape(tip)
                        );
                    }
                }
            }
        }
        svg.push_str("</svg>");
        svg
    }
}

/// A range with some width (a single value or a reversed range would divide by zero).
fn widen((lo, hi): (f64, f64)) -> (f64, f64) {
    if hi.is_finite() && lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo, lo + 1.0)
    } else {
        (0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(tick_step(430.0, 5, false), 100.0);
        assert_eq!(tick_step(100.0, 5, false), 20.0);
        assert_eq!(tick_step(5.0, 8, true), 1.0);
        assert_eq!(tick_step(0.3, 8, true), 1.0);
        assert_eq!(tick_step(0.3, 6, false), 0.05);
        assert_eq!(
            ticks((0.0, 430.0), 100.0),
            [0.0, 100.0, 200.0, 300.0, 400.0]
        );
        assert_eq!(tick_label(0.15, 0.05), "0.15");
    }

    #[test]
    fn a_chart_escapes_its_texts_and_survives_empty_ranges() {
        let chart = Chart {
            title: "<b>x</b>".into(),
            x_label: "round".into(),
            y_label: "seconds".into(),
            x_range: (1.0, 1.0),
            y_range: (f64::NAN, f64::NAN),
            whole_x: true,
            marks: vec![Mark::Dots {
                points: vec![(1.0, 2.0, "a & b".into())],
                colour: BLUE,
                hollow: false,
            }],
            legend: vec![("observed".into(), BLUE, false)],
            width: 300.0,
            height: 200.0,
        };
        let svg = chart.svg();
        assert!(svg.contains("&lt;b&gt;x&lt;/b&gt;") && !svg.contains("<b>"));
        assert!(svg.contains("<title>a &amp; b</title>"));
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
    }
}
