//! The SVG charts of every front end, hand-written: line charts with bands,
//! dots and a linear or logarithmic y axis ([`Chart`], and [`line_chart`] for
//! the reports' series), box plots ([`BoxPlot`]) and Gantt charts of lanes
//! ([`Gantt`]). The reports of this crate and the console's pages draw with
//! them, and the command line's terminal Gantt chart takes its ticks from
//! [`round_step`].
//!
//! One palette ([`PALETTE`]), one tick rule (1, 2 or 5 times a power of ten:
//! [`round_step`], [`tick_step`]; decades on a logarithmic axis), one quartile
//! rule (the library's [`proficio::stats::percentile`], R's default) and one
//! [`escape`] for every text. The data come from the library; these modules
//! only draw them. A chart needs no fonts from the system and no script: each
//! is one `<svg>` element with an accessible label (`role="img"`,
//! `aria-label`) and tooltips (`<title>`) on its marks.

mod boxplot;
mod gantt;
mod lines;

pub use boxplot::{BoxGroup, BoxPlot, BoxStats};
pub use gantt::{Bar, Gantt, Lane};
pub use lines::{Chart, Mark};

/// The colours of every chart, by series index: Tableau 10, whose colours
/// stay apart for colour-blind readers.
pub const PALETTE: [&str; 10] = [
    "#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948", "#b07aa1", "#ff9da7",
    "#9c755f", "#bab0ac",
];
/// The first series' colour.
pub const BLUE: &str = PALETTE[0];
/// The second series' colour.
pub const ORANGE: &str = PALETTE[1];

/// The colour of series `i`, the palette repeating after ten.
pub fn colour(i: usize) -> &'static str {
    PALETTE[i % PALETTE.len()]
}

/// Escapes text for XML and HTML content and quoted attribute values: every
/// text of a chart goes through it, and the console's pages use it too.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            _ => out.push(c),
        }
    }
    out
}

/// The colour of a label on a bar of `colour` (`#rrggbb`): black on light
/// bars, white on dark ones, by the WCAG relative luminance (white text on
/// the palette's yellow is unreadable).
pub fn label_ink(colour: &str) -> &'static str {
    let channel = |i: usize| {
        let c =
            f64::from(u8::from_str_radix(colour.get(i..i + 2).unwrap_or("00"), 16).unwrap_or(0))
                / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let luminance = 0.2126 * channel(1) + 0.7152 * channel(3) + 0.0722 * channel(5);
    // White's contrast is 1.05 / (L + 0.05). White is kept wherever it
    // reaches 3:1, WCAG's minimum for large text and graphics, because on
    // mid-tone bars it reads better than black at equal contrast.
    if 1.05 / (luminance + 0.05) >= 3.0 {
        "#fff"
    } else {
        "#000"
    }
}

/// The tick rule: the smallest of 1, 2, 5 or 10 times the power of ten at or
/// below `raw` that is at least `raw` (1 for a step that is not a positive
/// number).
pub fn round_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let power = 10f64.powf(raw.log10().floor());
    // Comparing the fraction, not `m * power` with `raw`, decides the ties
    // (`raw` a round number already) the same way at every power.
    let fraction = raw / power;
    let nice = if fraction <= 1.0 {
        1.0
    } else if fraction <= 2.0 {
        2.0
    } else if fraction <= 5.0 {
        5.0
    } else {
        10.0
    };
    nice * power
}

/// The step of [`round_step`] that cuts `span` into at most `most` intervals;
/// with `whole`, at least 1 and a whole number (rounds, repetitions).
pub fn tick_step(span: f64, most: usize, whole: bool) -> f64 {
    let span = if span.is_finite() && span > 0.0 {
        span
    } else {
        1.0
    };
    let step = round_step(span / most.max(1) as f64);
    if whole { step.max(1.0).round() } else { step }
}

/// The tick values of `range` at `step`: the multiples of the step inside it
/// (at most 51, whatever the range).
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

/// A value for a tooltip: four significant digits (trailing zeros dropped),
/// in exponent form when very large or small.
fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let magnitude = v.abs().log10().floor();
    if !(-3.0..6.0).contains(&magnitude) {
        format!("{v:.3e}")
    } else {
        let decimals = (3.0 - magnitude).max(0.0) as usize;
        let text = format!("{v:.decimals$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        }
    }
}

/// The width of `text` at `size` pixels, estimated (a chart cannot measure
/// text; sans-serif averages a little over half the size per character).
fn text_width(text: &str, size: f64) -> f64 {
    0.56 * size * text.chars().count() as f64
}

/// A left margin that fits the widest of `labels` (at the charts' 13
/// pixels) and `gap` more, at least 60 pixels.
fn label_margin<'a>(labels: impl Iterator<Item = &'a str>, gap: f64) -> f64 {
    let widest = labels.map(|l| text_width(l, 13.0)).fold(0.0, f64::max);
    (widest + gap).max(60.0)
}

/// A range with some width (a single value or a reversed range would divide
/// by zero); on a logarithmic axis, a positive one.
fn widen((lo, hi): (f64, f64), log: bool) -> (f64, f64) {
    if log {
        return if lo.is_finite() && lo > 0.0 && hi.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() && lo > 0.0 {
            (lo, lo * 10.0)
        } else {
            (1.0, 10.0)
        };
    }
    if hi.is_finite() && lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo, lo + 1.0)
    } else {
        (0.0, 1.0)
    }
}

/// `(lo, hi)` with `share` of its span added on each side; a single value
/// gets a span of its own (a tenth of its size, at least one unit).
fn pad((lo, hi): (f64, f64), share: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 {
        (lo - share * span, hi + share * span)
    } else {
        let half = (0.1 * lo.abs()).max(1.0) / 2.0;
        (lo - half, hi + half)
    }
}

/// The opening tag of a chart: its size, accessible label and text style.
fn svg_open(width: f64, height: f64, label: &str) -> String {
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {width} {height}\" \
         width=\"{width}\" height=\"{height}\" role=\"img\" aria-label=\"{}\" \
         font-family=\"sans-serif\" font-size=\"13\">",
        escape(label)
    )
}

/// One named line of a report's chart.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points, in x order.
    pub points: Vec<(f64, f64)>,
}

/// A report's line chart: each series a line with a dot at each point (its
/// values in a tooltip), a legend, and a logarithmic y axis (decade ticks)
/// with `log_y`, which suits ratios and times that span orders of magnitude.
/// Points with a y that cannot be drawn (not finite, or not positive on a
/// logarithmic axis) are left out; an error when no point is left.
pub fn line_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_y: bool,
) -> Result<String, String> {
    line_chart_with(title, x_label, y_label, series, log_y, false)
}

/// [`line_chart`] with a linear y axis and ticks on whole numbers of x (rounds,
/// counts), labelled without decimals.
pub fn line_chart_whole_x(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<String, String> {
    line_chart_with(title, x_label, y_label, series, false, true)
}

fn line_chart_with(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_y: bool,
    whole_x: bool,
) -> Result<String, String> {
    let shown = |&(x, y): &(f64, f64)| x.is_finite() && y.is_finite() && (!log_y || y > 0.0);
    let drawn: Vec<Vec<(f64, f64)>> = series
        .iter()
        .map(|s| s.points.iter().copied().filter(shown).collect())
        .collect();
    let all = || drawn.iter().flatten();
    let (x0, x1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let (y0, y1) = all().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.1), hi.max(p.1))
    });
    if !x0.is_finite() {
        return Err("nothing to plot".into());
    }
    let x_range = if whole_x {
        (x0 - 0.5, x1 + 0.5)
    } else {
        pad((x0, x1), 0.03)
    };
    let y_range = if log_y {
        (y0 / 1.5, y1 * 1.5)
    } else {
        pad((y0, y1), 0.08)
    };
    let mut marks = Vec::new();
    for (i, (s, points)) in series.iter().zip(drawn).enumerate() {
        let colour = colour(i);
        let dots = points
            .iter()
            .map(|&(x, y)| (x, y, format!("{}: {}, {}", s.name, number(x), number(y))))
            .collect();
        marks.push(Mark::Line {
            points,
            colour,
            dashed: false,
        });
        marks.push(Mark::Dots {
            points: dots,
            colour,
            hollow: false,
        });
    }
    let chart = Chart {
        title: title.into(),
        x_label: x_label.into(),
        y_label: y_label.into(),
        x_range,
        y_range,
        whole_x,
        log_y,
        marks,
        legend: series
            .iter()
            .enumerate()
            .map(|(i, s)| (s.name.clone(), colour(i), false))
            .collect(),
        width: 860.0,
        height: 520.0,
    };
    Ok(chart.svg())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Checks that `svg` is well-formed XML as far as a chart goes: tags
    /// nest and close, attribute values are quoted, and every `&` starts an
    /// entity. (The crate has no XML parser; the reports' files are also
    /// read by a real one in review.)
    pub(crate) fn assert_well_formed(svg: &str) {
        let mut open: Vec<&str> = Vec::new();
        let mut rest = svg;
        while let Some(at) = rest.find('<') {
            check_text(&rest[..at]);
            let end = rest[at..].find('>').expect("a tag is closed") + at;
            let tag = &rest[at + 1..end];
            if let Some(name) = tag.strip_prefix('/') {
                assert_eq!(open.pop(), Some(name), "closing tag </{name}>");
            } else {
                let name = tag.split([' ', '/']).next().unwrap();
                assert!(!name.is_empty(), "a tag without a name: <{tag}>");
                assert_eq!(tag.matches('"').count() % 2, 0, "quotes in <{tag}>");
                check_text(tag);
                if !tag.ends_with('/') {
                    open.push(name);
                }
            }
            rest = &rest[end + 1..];
        }
        check_text(rest);
        assert!(open.is_empty(), "unclosed: {open:?}");
        assert!(!svg.contains("NaN") && !svg.contains("inf"), "{svg}");
    }

    fn check_text(text: &str) {
        for (i, _) in text.match_indices('&') {
            let entity = &text[i..text[i..].find(';').map_or(text.len(), |e| i + e + 1)];
            assert!(
                ["&amp;", "&lt;", "&gt;", "&quot;", "&#39;"].contains(&entity),
                "bare & in {text}"
            );
        }
    }

    #[test]
    fn the_tick_rule_is_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(round_step(37.0), 50.0);
        assert_eq!(round_step(0.013), 0.02);
        assert_eq!(round_step(100.0), 100.0);
        assert_eq!(round_step(f64::NAN), 1.0);
        assert_eq!(tick_step(430.0, 5, false), 100.0);
        assert_eq!(tick_step(100.0, 5, false), 20.0);
        assert_eq!(tick_step(5.0, 8, true), 1.0);
        assert_eq!(tick_step(0.3, 8, true), 1.0);
        assert_eq!(tick_step(0.3, 6, false), 0.05);
        assert_eq!(tick_step(f64::INFINITY, 4, false), 0.5);
        assert_eq!(
            ticks((0.0, 430.0), 100.0),
            [0.0, 100.0, 200.0, 300.0, 400.0]
        );
        assert_eq!(tick_label(0.15, 0.05), "0.15");
        assert_eq!(number(0.000123456), "1.235e-4");
        assert_eq!(number(12.3456), "12.35");
        assert_eq!(number(6.5), "6.5");
        assert_eq!(number(-300.0), "-300");
    }

    #[test]
    fn labels_contrast_with_their_bars() {
        assert_eq!(label_ink("#edc948"), "#000");
        assert_eq!(label_ink("#f28e2b"), "#000");
        assert_eq!(label_ink("#4e79a7"), "#fff");
        assert_eq!(label_ink("#ffffff"), "#000");
        assert_eq!(label_ink("#000000"), "#fff");
    }

    fn two_series() -> Vec<Series> {
        vec![
            Series {
                name: "bound".into(),
                points: vec![(25.0, 1000.0), (50.0, 2000.0), (75.0, 3500.0)],
            },
            Series {
                name: "clark & <co>".into(),
                points: vec![(25.0, 10.0), (50.0, f64::INFINITY), (75.0, 30.0)],
            },
        ]
    }

    #[test]
    fn a_line_chart_is_svg_with_its_title_labels_and_legend() {
        let svg = line_chart("Speed-up", "jobs", "ratio", &two_series(), true).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..60.min(svg.len())]);
        assert_well_formed(&svg);
        assert!(svg.contains("aria-label=\"Speed-up\"") && svg.contains(">Speed-up</text>"));
        assert!(svg.contains(">jobs</text>") && svg.contains(">ratio</text>"));
        assert!(svg.contains(">bound</text>") && svg.contains(">clark &amp; &lt;co&gt;</text>"));
        // Decades from 10 to 1000 on the logarithmic axis; the infinite point left out.
        for decade in [">10</text>", ">100</text>", ">1000</text>"] {
            assert!(svg.contains(decade), "no tick {decade}");
        }
        assert_eq!(svg.matches("<circle").count(), 5);
        let linear = line_chart("t", "x", "y", &two_series(), false).unwrap();
        assert_well_formed(&linear);
        assert_eq!(linear.matches("<polyline").count(), 2);
        let whole = line_chart_whole_x("t", "x", "y", &two_series()).unwrap();
        assert!(whole.contains(">30</text>") && !whole.contains(">30.0</text>"));
        assert!(!whole.contains(">27.5</text>"), "whole-number x ticks");
    }

    #[test]
    fn a_line_chart_of_nothing_is_an_error_and_one_point_is_a_chart() {
        let none = [Series {
            name: "a".into(),
            points: vec![(1.0, f64::NAN), (2.0, -1.0)],
        }];
        assert!(line_chart("t", "x", "y", &none, true).is_err());
        let one = [Series {
            name: "a".into(),
            points: vec![(1.0, 5.0)],
        }];
        for log in [false, true] {
            assert_well_formed(&line_chart("t", "x", "y", &one, log).unwrap());
        }
    }
}
