//! Box plots: one row per group, the box from the lower to the upper quartile
//! with the median, Tukey's whiskers, and the values themselves as points.

use std::fmt::Write as _;

use proficio::stats::percentile;

use super::{escape, label_margin, number, pad, tick_label, tick_step, ticks, widen};

/// A group of more values than this draws only those beyond its whiskers:
/// every point of a large sample would hide the box and swell the file.
const MOST_POINTS: usize = 500;

/// What a box shows of a group's values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxStats {
    /// The lower quartile.
    pub q1: f64,
    /// The median.
    pub median: f64,
    /// The upper quartile.
    pub q3: f64,
    /// The lower whisker: the smallest value within 1.5 interquartile ranges
    /// below the lower quartile.
    pub low: f64,
    /// The upper whisker: the largest value within 1.5 interquartile ranges
    /// above the upper quartile.
    pub high: f64,
}

impl BoxStats {
    /// The box of the finite values: quartiles by the library's
    /// [`percentile`] (linear interpolation, R's default) and Tukey's
    /// whiskers; `None` when no value is finite.
    pub fn of(values: &[f64]) -> Option<BoxStats> {
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if finite.is_empty() {
            return None;
        }
        let (q1, median, q3) = (
            percentile(&finite, 0.25),
            percentile(&finite, 0.5),
            percentile(&finite, 0.75),
        );
        let fence = 1.5 * (q3 - q1);
        let low = finite
            .iter()
            .copied()
            .filter(|&v| v >= q1 - fence)
            .fold(q1, f64::min);
        let high = finite
            .iter()
            .copied()
            .filter(|&v| v <= q3 + fence)
            .fold(q3, f64::max);
        Some(BoxStats {
            q1,
            median,
            q3,
            low,
            high,
        })
    }
}

/// One row of a box plot.
pub struct BoxGroup {
    /// The category's label, left of its row.
    pub label: String,
    /// The values (those not finite are left out).
    pub values: Vec<f64>,
    /// The colour of its box and points.
    pub colour: &'static str,
}

/// A box plot of groups, one row each, along a value axis that includes zero.
pub struct BoxPlot {
    /// The title above the plot (also the image's accessible label).
    pub title: String,
    /// The label of the value axis, with its unit.
    pub value_label: String,
    /// The groups, top to bottom.
    pub groups: Vec<BoxGroup>,
    /// Whether to draw a line at zero (where an improvement changes sign).
    pub zero_line: bool,
    /// The width of the drawing (the height follows the number of groups).
    pub width: f64,
}

impl BoxPlot {
    /// The box plot as an SVG element.
    pub fn svg(&self) -> String {
        let (row, top, bottom, right) = (44.0, 36.0, 46.0, 20.0);
        let left = label_margin(self.groups.iter().map(|g| g.label.as_str()), 20.0);
        let w = self.width;
        let plot_w = (w - left - right).max(1.0);
        let plot_h = row * self.groups.len().max(1) as f64;
        let h = top + plot_h + bottom;
        let finite = self
            .groups
            .iter()
            .flat_map(|g| g.values.iter().copied())
            .filter(|v| v.is_finite());
        let (lo, hi) = finite.fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let (v0, v1) = widen(pad((lo, hi), 0.05), false);
        let x = |v: f64| left + plot_w * (v - v0) / (v1 - v0);
        let mut svg = super::svg_open(w, h, &self.title);
        let _ = write!(
            svg,
            "<text x=\"{left:.1}\" y=\"20\" font-weight=\"bold\" font-size=\"14\">{}</text>",
            escape(&self.title)
        );
        let step = tick_step(v1 - v0, (plot_w / 60.0).clamp(2.0, 10.0) as usize, false);
        for v in ticks((v0, v1), step) {
            let _ = write!(
                svg,
                "<line x1=\"{px:.1}\" y1=\"{top:.1}\" x2=\"{px:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/>\
                 <text x=\"{px:.1}\" y=\"{:.1}\" text-anchor=\"middle\" fill=\"#444\">{}</text>",
                top + plot_h + 5.0,
                top + plot_h + 19.0,
                tick_label(v, step),
                px = x(v),
            );
        }
        let _ = write!(
            svg,
            "<rect x=\"{left:.1}\" y=\"{top:.1}\" width=\"{plot_w:.1}\" height=\"{plot_h:.1}\" fill=\"none\" stroke=\"#888\"/>\
             <text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
            left + plot_w / 2.0,
            h - 8.0,
            escape(&self.value_label),
        );
        if self.zero_line {
            let _ = write!(
                svg,
                "<line x1=\"{px:.1}\" y1=\"{top:.1}\" x2=\"{px:.1}\" y2=\"{:.1}\" stroke=\"#555\" stroke-width=\"1.5\"/>",
                top + plot_h,
                px = x(0.0),
            );
        }
        for (i, group) in self.groups.iter().enumerate() {
            let cy = top + row * (i as f64 + 0.5);
            let _ = write!(
                svg,
                "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                left - 8.0,
                cy + 4.0,
                escape(&group.label)
            );
            let Some(s) = BoxStats::of(&group.values) else {
                continue;
            };
            let values: Vec<f64> = group
                .values
                .iter()
                .copied()
                .filter(|v| v.is_finite())
                .collect();
            let colour = group.colour;
            let (half, cap) = (12.0, 7.0);
            let _ = write!(
                svg,
                "<g stroke=\"{colour}\" stroke-width=\"2\"><title>{label}: median {}, quartiles {} to {}, \
                 whiskers {} to {}, {} values</title>\
                 <rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{colour}\" fill-opacity=\"0.12\"/>\
                 <line x1=\"{xl:.1}\" y1=\"{cy:.1}\" x2=\"{xq1:.1}\" y2=\"{cy:.1}\"/>\
                 <line x1=\"{xq3:.1}\" y1=\"{cy:.1}\" x2=\"{xh:.1}\" y2=\"{cy:.1}\"/>\
                 <line x1=\"{xl:.1}\" y1=\"{:.1}\" x2=\"{xl:.1}\" y2=\"{:.1}\"/>\
                 <line x1=\"{xh:.1}\" y1=\"{:.1}\" x2=\"{xh:.1}\" y2=\"{:.1}\"/>\
                 <line x1=\"{xm:.1}\" y1=\"{:.1}\" x2=\"{xm:.1}\" y2=\"{:.1}\" stroke-width=\"3\"/></g>",
                number(s.median),
                number(s.q1),
                number(s.q3),
                number(s.low),
                number(s.high),
                values.len(),
                x(s.q1),
                cy - half,
                (x(s.q3) - x(s.q1)).max(1.0),
                2.0 * half,
                cy - cap,
                cy + cap,
                cy - cap,
                cy + cap,
                cy - half,
                cy + half,
                label = escape(&group.label),
                xl = x(s.low),
                xq1 = x(s.q1),
                xq3 = x(s.q3),
                xh = x(s.high),
                xm = x(s.median),
            );
            let many = values.len() > MOST_POINTS;
            for (j, &v) in values.iter().enumerate() {
                if many && (s.low..=s.high).contains(&v) {
                    continue;
                }
                // Spread the points over the row's height, the same way on
                // every run (a golden-ratio sequence), so that equal values
                // stay visible.
                let jitter = ((j as f64 * 0.618_033_988_75).fract() - 0.5) * 2.0 * (half - 2.0);
                let _ = write!(
                    svg,
                    "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"{colour}\" fill-opacity=\"0.6\">\
                     <title>{}: {}</title></circle>",
                    x(v),
                    cy + jitter,
                    escape(&group.label),
                    number(v)
                );
            }
        }
        svg.push_str("</svg>");
        svg
    }
}

#[cfg(test)]
mod tests {
    use super::super::{PALETTE, tests::assert_well_formed};
    use super::*;

    #[test]
    fn quartiles_are_the_librarys_and_whiskers_tukeys() {
        let s = BoxStats::of(&[1.0, 2.0, 3.0, 4.0, 100.0, f64::NAN]).unwrap();
        assert_eq!((s.q1, s.median, s.q3), (2.0, 3.0, 4.0));
        // 100 lies beyond 4 + 1.5 * 2: the whisker stops at 4.
        assert_eq!((s.low, s.high), (1.0, 4.0));
        assert_eq!(BoxStats::of(&[f64::INFINITY]), None);
    }

    #[test]
    fn a_box_plot_has_its_labels_points_and_zero_line() {
        let plot = BoxPlot {
            title: "Improvement & more".into(),
            value_label: "seconds".into(),
            groups: vec![
                BoxGroup {
                    label: "explore<1>".into(),
                    values: vec![-3.0, 5.0, 8.0, 12.0, f64::INFINITY],
                    colour: PALETTE[0],
                },
                BoxGroup {
                    label: "empty".into(),
                    values: vec![f64::NAN],
                    colour: PALETTE[1],
                },
            ],
            zero_line: true,
            width: 600.0,
        };
        let svg = plot.svg();
        assert_well_formed(&svg);
        assert!(svg.contains(">Improvement &amp; more</text>") && svg.contains(">seconds</text>"));
        assert!(svg.contains(">explore&lt;1&gt;</text>") && svg.contains(">empty</text>"));
        assert_eq!(
            svg.matches("<circle").count(),
            4,
            "a point per finite value"
        );
        assert!(svg.contains("stroke=\"#555\""), "the zero line");
        assert!(svg.contains("median 6.5, quartiles 3 to 9, whiskers -3 to 12, 4 values"));
    }

    #[test]
    fn a_large_group_draws_only_its_outliers() {
        let mut values: Vec<f64> = (0..1000).map(f64::from).collect();
        values.push(1e6);
        let plot = BoxPlot {
            title: "t".into(),
            value_label: "v".into(),
            groups: vec![BoxGroup {
                label: "a".into(),
                values,
                colour: PALETTE[0],
            }],
            zero_line: false,
            width: 400.0,
        };
        assert_eq!(plot.svg().matches("<circle").count(), 1);
    }
}
