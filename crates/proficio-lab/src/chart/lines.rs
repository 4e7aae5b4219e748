//! Line charts: lines, bands and dots on a linear x axis and a linear or
//! logarithmic y axis, with labelled ticks, grid lines and a legend that
//! wraps under the title.

use std::fmt::Write as _;

use super::{escape, label_margin, text_width, tick_label, tick_step, ticks, widen};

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
    /// The y range shown (positive on a logarithmic axis).
    pub y_range: (f64, f64),
    /// Whether x ticks are whole numbers (rounds, repetitions).
    pub whole_x: bool,
    /// Whether the y axis is logarithmic (ticks at the decades, or at 1, 2
    /// and 5 times them when the range spans less than two).
    pub log_y: bool,
    /// The marks, drawn in order (later ones on top).
    pub marks: Vec<Mark>,
    /// The legend: a label per colour, dashed or not, drawn under the title.
    pub legend: Vec<(String, &'static str, bool)>,
    /// The width of the drawing, in SVG units (the page scales it).
    pub width: f64,
    /// The height of the drawing.
    pub height: f64,
}

/// Where values fall on one axis, in pixels.
struct Scale {
    lo: f64,
    hi: f64,
    log: bool,
    /// The pixel of `lo`.
    from: f64,
    /// The pixel of `hi`.
    to: f64,
}

impl Scale {
    fn at(&self, v: f64) -> f64 {
        let share = if self.log {
            (v.log10() - self.lo.log10()) / (self.hi.log10() - self.lo.log10())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        };
        self.from + (self.to - self.from) * share
    }
}

/// A tick of an axis: its value and label, or a grid line without a label
/// (the 2 to 9 between the decades of a logarithmic axis).
struct Tick {
    value: f64,
    label: Option<String>,
}

/// The ticks of a linear axis over `range`, at most `most` intervals.
fn linear_ticks(range: (f64, f64), most: usize, whole: bool) -> Vec<Tick> {
    let step = tick_step(range.1 - range.0, most, whole);
    ticks(range, step)
        .into_iter()
        .map(|value| Tick {
            value,
            label: Some(tick_label(value, step)),
        })
        .collect()
}

/// `m` times ten to the `k`, as a tick label: plainly for the usual sizes,
/// `5e-6` beyond them.
fn decade_label(m: f64, k: i32) -> String {
    if (-3..=5).contains(&k) {
        let decimals = (-k).max(0) as usize;
        format!("{:.decimals$}", m * 10f64.powi(k))
    } else {
        format!("{m}e{k}")
    }
}

/// The ticks of a logarithmic axis over `(lo, hi)` (positive): labelled
/// decades (every n-th when there are more than `most`), or 1, 2 and 5 times
/// them when fewer than two decades fall inside, and unlabelled grid lines
/// at the other multiples over spans of up to six decades. A range too
/// narrow for two such ticks gets linear ones.
fn log_ticks((lo, hi): (f64, f64), most: usize) -> Vec<Tick> {
    let (a, b) = (lo.log10(), hi.log10());
    // Compared by exponent, so that a range from exactly a decade keeps it
    // (`10^k` is not exact in binary below 1).
    let inside = |v: f64| (a - 1e-9..=b + 1e-9).contains(&v.log10());
    let first = (a.floor() as i32).max(-320);
    let last = (b.ceil() as i32).min(310);
    let decades = (first..=last).filter(|&k| inside(10f64.powi(k))).count();
    let every = decades.div_ceil(most.max(1)).max(1) as i32;
    let multiples: &[f64] = if decades >= 2 {
        &[1.0]
    } else {
        &[1.0, 2.0, 5.0]
    };
    let minor = b - a <= 6.0;
    let mut out = Vec::new();
    for k in first..=last {
        for m in 1..=9 {
            let m = f64::from(m);
            let value = m * 10f64.powi(k);
            if !inside(value) {
                continue;
            }
            let labelled = multiples.contains(&m) && (m != 1.0 || k.rem_euclid(every) == 0);
            if labelled || minor {
                out.push(Tick {
                    value,
                    label: labelled.then(|| decade_label(m, k)),
                });
            }
        }
    }
    if out.iter().filter(|t| t.label.is_some()).count() < 2 {
        return linear_ticks((lo, hi), most, false);
    }
    out
}

/// A legend's entries laid out in rows from `left`, wrapping before
/// `right`: each entry's x and row.
fn legend_layout(entries: &[(String, &str, bool)], left: f64, right: f64) -> Vec<(f64, usize)> {
    let mut at = Vec::with_capacity(entries.len());
    let (mut x, mut row) = (left, 0);
    for (label, _, _) in entries {
        let w = 27.0 + text_width(label, 13.0) + 18.0;
        if x > left && x + w > right {
            x = left;
            row += 1;
        }
        at.push((x, row));
        x += w;
    }
    at
}

impl Chart {
    /// The chart as an SVG element.
    pub fn svg(&self) -> String {
        let (w, h) = (self.width, self.height);
        let (x0, x1) = widen(self.x_range, false);
        let (y0, y1) = widen(self.y_range, self.log_y);
        // The number of y ticks follows the drawing's height, not the plot's,
        // which depends on the legend's rows, which depend on the width the
        // y tick labels take.
        let most_y = ((h - 100.0) / 35.0).clamp(2.0, 8.0) as usize;
        let y_ticks = if self.log_y {
            log_ticks((y0, y1), most_y)
        } else {
            linear_ticks((y0, y1), most_y, false)
        };
        let left = label_margin(y_ticks.iter().filter_map(|t| t.label.as_deref()), 34.0);
        let (right, bottom) = (16.0, 46.0);
        let placed = legend_layout(&self.legend, left, w - right);
        let rows = placed.last().map_or(0, |p| p.1 + 1);
        let top = 30.0 + 18.0 * rows as f64 + if rows > 0 { 10.0 } else { 0.0 };
        let plot_w = (w - left - right).max(1.0);
        let plot_h = (h - top - bottom).max(1.0);
        let xs = Scale {
            lo: x0,
            hi: x1,
            log: false,
            from: left,
            to: left + plot_w,
        };
        let ys = Scale {
            lo: y0,
            hi: y1,
            log: self.log_y,
            from: top + plot_h,
            to: top,
        };
        let x = |v: f64| xs.at(v);
        let y = |v: f64| ys.at(v);
        let mut svg = super::svg_open(w, h, &self.title);
        let _ = write!(
            svg,
            "<text x=\"{left}\" y=\"20\" font-weight=\"bold\" font-size=\"14\">{}</text>",
            escape(&self.title)
        );
        for ((label, colour, dashed), (lx, row)) in self.legend.iter().zip(&placed) {
            let ly = 38.0 + 18.0 * *row as f64;
            let _ = write!(
                svg,
                "<line x1=\"{lx:.1}\" y1=\"{:.1}\" x2=\"{:.1}\" y2=\"{:.1}\" stroke=\"{colour}\" stroke-width=\"2.5\"{}/>\
                 <text x=\"{:.1}\" y=\"{ly:.1}\">{}</text>",
                ly - 4.0,
                lx + 22.0,
                ly - 4.0,
                dash(*dashed),
                lx + 27.0,
                escape(label)
            );
        }
        // Grid lines and ticks first, so that the data are drawn over them.
        for tick in &y_ticks {
            let py = y(tick.value);
            let grid = if tick.label.is_some() {
                "#ddd"
            } else {
                "#f0f0f0"
            };
            let _ = write!(
                svg,
                "<line x1=\"{left:.1}\" y1=\"{py:.1}\" x2=\"{:.1}\" y2=\"{py:.1}\" stroke=\"{grid}\"/>",
                left + plot_w,
            );
            if let Some(label) = &tick.label {
                let _ = write!(
                    svg,
                    "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\" fill=\"#444\">{}</text>",
                    left - 6.0,
                    py + 4.0,
                    escape(label),
                );
            }
        }
        let most_x = (plot_w / 45.0).clamp(2.0, 12.0) as usize;
        for tick in linear_ticks((x0, x1), most_x, self.whole_x) {
            let label = tick.label.unwrap_or_default();
            let _ = write!(
                svg,
                "<line x1=\"{px:.1}\" y1=\"{:.1}\" x2=\"{px:.1}\" y2=\"{:.1}\" stroke=\"#444\"/>\
                 <text x=\"{px:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#444\">{}</text>",
                top + plot_h,
                top + plot_h + 5.0,
                top + plot_h + 19.0,
                escape(&label),
                px = x(tick.value),
            );
        }
        let _ = write!(
            svg,
            "<rect x=\"{left:.1}\" y=\"{top:.1}\" width=\"{plot_w:.1}\" height=\"{plot_h:.1}\" fill=\"none\" stroke=\"#888\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>\
             <text transform=\"translate(14 {:.1}) rotate(-90)\" text-anchor=\"middle\">{}</text>",
            left + plot_w / 2.0,
            h - 8.0,
            escape(&self.x_label),
            top + plot_h / 2.0,
            escape(&self.y_label),
        );
        // A point that falls outside the drawing's numbers (not finite, or not
        // positive on a logarithmic axis) is left out rather than written as NaN.
        let at = |a: f64, b: f64| {
            let p = (x(a), y(b));
            (p.0.is_finite() && p.1.is_finite()).then_some(p)
        };
        for mark in &self.marks {
            match mark {
                Mark::Line {
                    points,
                    colour,
                    dashed,
                } => {
                    let (path, count) =
                        points_attribute(points.iter().filter_map(|&(a, b)| at(a, b)));
                    if count >= 2 {
                        let _ = write!(
                            svg,
                            "<polyline points=\"{path}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2.5\"{}/>",
                            dash(*dashed)
                        );
                    }
                }
                Mark::Band { points, colour } => {
                    let upper = points.iter().filter_map(|&(a, _, hi)| at(a, hi.min(y1)));
                    let lower = points
                        .iter()
                        .rev()
                        .filter_map(|&(a, lo, _)| at(a, lo.max(y0)));
                    let (outline, count) = points_attribute(upper.chain(lower));
                    if count >= 4 {
                        let _ = write!(
                            svg,
                            "<polygon points=\"{outline}\" fill=\"{colour}\" fill-opacity=\"0.18\" stroke=\"none\"/>",
                        );
                    }
                }
                Mark::Dots {
                    points,
                    colour,
                    hollow,
                } => {
                    let fill = if *hollow { "#fff" } else { colour };
                    for (a, b, tip) in points {
                        let Some((px, py)) = at(*a, *b) else {
                            continue;
                        };
                        let _ = write!(
                            svg,
                            "<circle cx=\"{px:.1}\" cy=\"{py:.1}\" r=\"4.5\" fill=\"{fill}\" stroke=\"{colour}\" stroke-width=\"2\">\
                             <title>{}</title></circle>",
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

/// Pixel points as the value of a `points` attribute, and how many there are.
fn points_attribute(points: impl Iterator<Item = (f64, f64)>) -> (String, usize) {
    let mut text = String::new();
    let mut count = 0;
    for (px, py) in points {
        let gap = if count == 0 { "" } else { " " };
        let _ = write!(text, "{gap}{px:.1},{py:.1}");
        count += 1;
    }
    (text, count)
}

/// The stroke attribute of a dashed line (nothing for a solid one).
fn dash(dashed: bool) -> &'static str {
    if dashed {
        " stroke-dasharray=\"6 4\""
    } else {
        ""
    }
}

#[cfg(test)]
mod tests {
    use super::super::{BLUE, ORANGE, tests::assert_well_formed};
    use super::*;

    fn chart(x_range: (f64, f64), y_range: (f64, f64), log_y: bool) -> Chart {
        Chart {
            title: "<b>x</b>".into(),
            x_label: "round".into(),
            y_label: "seconds".into(),
            x_range,
            y_range,
            whole_x: true,
            log_y,
            marks: vec![
                Mark::Dots {
                    points: vec![(1.0, 2.0, "a & b".into()), (1.0, f64::NAN, "gone".into())],
                    colour: BLUE,
                    hollow: false,
                },
                Mark::Band {
                    points: vec![(1.0, 0.0, 3.0), (2.0, -1.0, f64::INFINITY)],
                    colour: ORANGE,
                },
            ],
            legend: vec![("observed".into(), BLUE, false)],
            width: 300.0,
            height: 200.0,
        }
    }

    #[test]
    fn a_chart_escapes_its_texts_and_survives_empty_and_infinite_ranges() {
        for (x_range, y_range) in [
            ((1.0, 1.0), (f64::NAN, f64::NAN)),
            ((f64::NEG_INFINITY, f64::INFINITY), (5.0, 2.0)),
            ((0.0, 3.0), (0.0, f64::INFINITY)),
        ] {
            for log_y in [false, true] {
                let svg = chart(x_range, y_range, log_y).svg();
                assert_well_formed(&svg);
                assert!(svg.contains("&lt;b&gt;x&lt;/b&gt;") && !svg.contains("<b>"));
                assert!(svg.contains("<title>a &amp; b</title>") && !svg.contains("gone"));
                assert!(svg.contains(">round</text>") && svg.contains(">seconds</text>"));
            }
        }
    }

    #[test]
    fn a_logarithmic_axis_has_decades_or_their_multiples() {
        let labels = |range| -> Vec<String> {
            log_ticks(range, 8)
                .into_iter()
                .filter_map(|t| t.label)
                .collect()
        };
        assert_eq!(labels((0.0005, 2.0)), ["0.001", "0.01", "0.1", "1"]);
        assert_eq!(labels((1.2, 30.0)), ["2", "5", "10", "20"]);
        assert_eq!(labels((1e-9, 1e-7)), ["1e-9", "1e-8", "1e-7"]);
        assert_eq!(labels((1e-20, 1e20)).len(), 7, "every sixth decade");
        // Too narrow for the rule: linear ticks on the logarithmic axis.
        assert_eq!(labels((3.0, 4.5))[..3], ["3.0", "3.2", "3.4"]);
        let grid = log_ticks((1.0, 100.0), 8);
        assert_eq!(grid.len(), 19, "1 to 9, 10 to 90 and 100");
    }

    #[test]
    fn a_long_legend_wraps() {
        let entries: Vec<(String, &str, bool)> = (0..6)
            .map(|i| (format!("a rather long series name {i}"), BLUE, false))
            .collect();
        let rows = legend_layout(&entries, 50.0, 600.0);
        assert_eq!(rows[0], (50.0, 0));
        assert!(rows.last().unwrap().1 >= 2, "{rows:?}");
        assert!(rows.iter().all(|&(x, _)| x < 600.0));
    }
}
