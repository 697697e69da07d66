//! The error-against-run-time scatter plot (SVG, log-log), through plotters.

use std::path::Path;

use plotters::prelude::*;

use crate::error::{Error, Result};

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
        draw().map_err(|e| {
            Error::io(
                path.display().to_string(),
                std::io::Error::other(format!("drawing the plot failed: {e}")),
            )
        })?;
    }
    crate::output::write_atomically(path, |w| std::io::Write::write_all(w, svg.as_bytes()))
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
}
