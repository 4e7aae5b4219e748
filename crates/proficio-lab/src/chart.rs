//! SVG charts (plotters' SVG backend, which needs no fonts from the system).

use plotters::prelude::*;

/// One named line of a chart.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points, in x order.
    pub points: Vec<(f64, f64)>,
}

/// The palette, by series index.
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// A line chart with points and a legend, as SVG text. A logarithmic y axis
/// suits ratios and times that span orders of magnitude.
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
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (860, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let all = series.iter().flat_map(|s| s.points.iter());
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(x, y) in all {
            if y.is_finite() && (!log_y || y > 0.0) {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if !x0.is_finite() {
            return Err("nothing to plot".into());
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        let mut builder = ChartBuilder::on(&root);
        builder
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(72);
        if log_y {
            let (lo, hi) = (y0 / 1.5, y1 * 1.5);
            let mut chart = builder
                .build_cartesian_2d(x0..x1, (lo..hi).log_scale())
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .draw()
                .map_err(|e| e.to_string())?;
            draw_series(&mut chart, series, log_y)?;
        } else {
            let pad = 0.08 * (y1 - y0).max(1e-12);
            let mut chart = builder
                .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
                .map_err(|e| e.to_string())?;
            let mut mesh = chart.configure_mesh();
            mesh.x_desc(x_label).y_desc(y_label);
            let whole = |x: &f64| format!("{x:.0}");
            if whole_x {
                // At most one tick per whole number: plotters then puts them on whole numbers.
                mesh.x_labels(((x1 - x0).round() as usize + 1).min(20))
                    .x_label_formatter(&whole);
            }
            mesh.draw().map_err(|e| e.to_string())?;
            draw_series(&mut chart, series, log_y)?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

fn draw_series<'a, DB: DrawingBackend + 'a, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    series: &[Series],
    log_y: bool,
) -> Result<(), String>
where
    CT: CoordTranslate<From = (f64, f64)>,
{
    for (i, s) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let points: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|&(_, y)| y.is_finite() && (!log_y || y > 0.0))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), colour.stroke_width(2)))
            .map_err(|e| format!("{e:?}"))?
            .label(s.name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
            });
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 3, colour.filled())))
            .map_err(|e| format!("{e:?}"))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(|e| format!("{e:?}"))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chart_is_svg_with_its_labels() {
        let series = vec![
            Series {
                name: "bound".into(),
                points: vec![(25.0, 1000.0), (50.0, 2000.0), (75.0, 3500.0)],
            },
            Series {
                name: "clark".into(),
                points: vec![(25.0, 10.0), (50.0, 20.0), (75.0, 30.0)],
            },
        ];
        let svg = line_chart("Speed-up", "jobs", "ratio", &series, true).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..60.min(svg.len())]);
        assert!(svg.contains("bound") && svg.contains("clark") && svg.contains("Speed-up"));
        let linear = line_chart("t", "x", "y", &series, false).unwrap();
        assert!(linear.contains("<polyline") || linear.contains("<path"));
        let whole = line_chart_whole_x("t", "x", "y", &series).unwrap();
        assert!(
            whole.contains("\n30\n") && !whole.contains("\n30.0\n"),
            "{whole}"
        );
    }
}
