//! The error-against-run-time scatter plot (SVG, log-log), through plotters.

use std::path::Path;

use plotters::prelude::*;

use crate::error::{Error, Result};

fn draw_failed(path: &Path, e: &dyn std::error::Error) -> Error {
    Error::io(
        path.display().to_string(),
        std::io::Error::other(format!("drawing the plot failed: {e}")),
    )
}

fn save(path: &Path, svg: &str) -> Result<()> {
    crate::report::files::write_atomically(path, |w| std::io::Write::write_all(w, svg.as_bytes()))
}

/// One point of the plot: a variant on a backend.
#[derive(Debug, Clone)]
pub struct TradeOff {
    pub label: String,
    /// 0 for the cpu, 1 for the gpu: the marker and color.
    pub series: usize,
    /// Cost per vertex-light, ns.
    pub ns: f64,
    /// Max error against the f64 reference.
    pub error: f64,
}

/// Writes the scatter plot of `points` (non-positive values are left out: no
/// place on a log axis) to `path`, atomically.
pub fn error_time_svg(
    path: &Path,
    title: &str,
    series: &[&str],
    points: &[TradeOff],
) -> Result<()> {
    let shown: Vec<&TradeOff> = points
        .iter()
        .filter(|p| p.ns > 0.0 && p.error > 0.0 && p.ns.is_finite() && p.error.is_finite())
        .collect();
    let range = |f: &dyn Fn(&TradeOff) -> f64| {
        let lo = shown.iter().map(|p| f(p)).fold(f64::INFINITY, f64::min);
        let hi = shown.iter().map(|p| f(p)).fold(0.0, f64::max);
        if shown.is_empty() {
            (0.1, 10.0)
        } else {
            (lo / 2.0, hi * 2.0)
        }
    };
    let (x0, x1) = range(&|p| p.ns);
    let (y0, y1) = range(&|p| p.error);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 560)).into_drawing_area();
        let draw = || -> std::result::Result<(), Box<dyn std::error::Error + '_>> {
            root.fill(&WHITE)?;
            let mut chart = ChartBuilder::on(&root)
                .caption(title, ("sans-serif", 18))
                .margin(16)
                .x_label_area_size(44)
                .y_label_area_size(72)
                .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
            chart
                .configure_mesh()
                .x_desc("cost per vertex-light (ns, log)")
                .y_desc("max error vs f64 (log)")
                .x_label_formatter(&|x| format!("{x:.2}"))
                .y_label_formatter(&|y| format!("{y:.0e}"))
                .draw()?;
            let colors = [RGBColor(31, 119, 180), RGBColor(214, 39, 40)];
            for (s, name) in series.iter().enumerate() {
                let color = colors[s % colors.len()];
                let pts: Vec<&&TradeOff> = shown.iter().filter(|p| p.series == s).collect();
                chart
                    .draw_series(pts.iter().map(|p| {
                        EmptyElement::at((p.ns, p.error))
                            + Circle::new((0, 0), 5, color.filled())
                            + Text::new(p.label.clone(), (8, -6), ("sans-serif", 13))
                    }))?
                    .label(*name)
                    .legend(move |(x, y)| Circle::new((x, y), 5, color.filled()));
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()?;
            root.present()?;
            Ok(())
        };
        draw().map_err(|e| draw_failed(path, &*e))?;
    }
    save(path, &svg)
}

/// One named line of a [`series_svg`] plot.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// Axes of a [`series_svg`] plot.
#[derive(Debug, Clone, Copy)]
pub struct Axes<'a> {
    pub x: &'a str,
    pub y: &'a str,
    pub log_x: bool,
    pub log_y: bool,
    /// Names for x = 1, 2, … (a categorical axis), instead of numbers.
    pub x_names: Option<&'a [&'a str]>,
}

/// Writes lines with markers, one per series (points with a non-positive value on
/// a log axis are left out), to `path`, atomically.
pub fn series_svg(path: &Path, title: &str, axes: Axes, series: &[Series]) -> Result<()> {
    let ok = |(x, y): &(f64, f64)| {
        x.is_finite() && y.is_finite() && (!axes.log_x || *x > 0.0) && (!axes.log_y || *y > 0.0)
    };
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied().filter(ok))
        .collect();
    let span = |v: Vec<f64>, log: bool| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        match (v.is_empty(), log) {
            (true, _) => (0.1, 10.0),
            (false, true) => (lo / 1.5, hi * 1.5),
            (false, false) => {
                let pad = ((hi - lo) * 0.1).max(0.5);
                ((lo - pad).min(0.0), hi + pad)
            }
        }
    };
    let (x0, x1) = span(all.iter().map(|p| p.0).collect(), axes.log_x);
    let (y0, y1) = span(all.iter().map(|p| p.1).collect(), axes.log_y);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 520)).into_drawing_area();
        let colors = [
            RGBColor(31, 119, 180),
            RGBColor(44, 160, 44),
            RGBColor(214, 39, 40),
            RGBColor(148, 103, 189),
        ];
        let x_fmt = |x: &f64| match axes.x_names {
            Some(names) => {
                let i = x.round();
                if (x - i).abs() < 1e-9 && i >= 1.0 && (i as usize) <= names.len() {
                    names[i as usize - 1].to_string()
                } else {
                    String::new()
                }
            }
            None => format!("{x:.3e}"),
        };
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                chart
                    .configure_mesh()
                    .x_desc(axes.x)
                    .y_desc(axes.y)
                    .x_label_formatter(&x_fmt)
                    .y_label_formatter(&|y| format!("{y:.3}"))
                    .draw()?;
                for (i, s) in series.iter().enumerate() {
                    let color = colors[i % colors.len()];
                    let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(ok).collect();
                    chart
                        .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
                        .label(s.name.clone())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                        });
                    chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))?;
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()?;
            }};
        }
        let draw = || -> std::result::Result<(), Box<dyn std::error::Error + '_>> {
            root.fill(&WHITE)?;
            let mut builder = ChartBuilder::on(&root);
            builder
                .caption(title, ("sans-serif", 18))
                .margin(16)
                .x_label_area_size(44)
                .y_label_area_size(72);
            match (axes.log_x, axes.log_y) {
                (true, true) => {
                    draw!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?)
                }
                (true, false) => draw!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1)?),
                (false, true) => draw!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale())?),
                (false, false) => draw!(builder.build_cartesian_2d(x0..x1, y0..y1)?),
            }
            root.present()?;
            Ok(())
        };
        draw().map_err(|e| draw_failed(path, &*e))?;
    }
    save(path, &svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_an_svg_with_every_label() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.svg");
        let pts = [
            TradeOff {
                label: "precise".into(),
                series: 0,
                ns: 3.0,
                error: 1e-6,
            },
            TradeOff {
                label: "fast".into(),
                series: 1,
                ns: 1.5,
                error: 3e-5,
            },
            // No place on a log axis: left out, not a failure.
            TradeOff {
                label: "exact".into(),
                series: 1,
                ns: 2.0,
                error: 0.0,
            },
        ];
        error_time_svg(&path, "t", &["cpu", "gpu"], &pts).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..80.min(svg.len())]);
        for label in ["precise", "fast", "cpu", "gpu"] {
            assert!(svg.contains(label), "{label} missing");
        }
        assert!(!svg.contains(">exact<"));
    }

    #[test]
    fn writes_line_plots_on_log_and_categorical_axes() {
        let dir = tempfile::tempdir().unwrap();
        let series = [
            Series {
                name: "cpu".into(),
                points: vec![(1.0, 2.0), (2.0, 7.0), (3.0, 8.5)],
            },
            Series {
                name: "gpu".into(),
                points: vec![(1.0, 3.0), (2.0, 7.5), (3.0, 0.0)],
            },
        ];
        for (log, names) in [(true, None), (false, Some(&["a", "b", "c"][..]))] {
            let path = dir.path().join(format!("{log}.svg"));
            let axes = Axes {
                x: "x",
                y: "y",
                log_x: log,
                log_y: log,
                x_names: names,
            };
            series_svg(&path, "t", axes, &series).unwrap();
            let svg = std::fs::read_to_string(&path).unwrap();
            assert!(svg.starts_with("<svg") && svg.contains("cpu") && svg.contains("gpu"));
            if names.is_some() {
                assert!(
                    svg.contains(">\nb\n<") || svg.contains(">b<"),
                    "category label"
                );
            }
        }
    }
}
