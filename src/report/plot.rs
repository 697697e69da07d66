//! SVG plots through plotters: line plots with markers and the
//! error-against-run-time scatter plot. Every series has its own color and
//! marker, named in a legend beside the plot (never over the data); log axes have
//! a tick at each decade.

use std::path::Path;

use plotters::coord::Shift;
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

type DrawResult<'a> = std::result::Result<(), Box<dyn std::error::Error + 'a>>;

/// Ten distinct colors (Tableau 10), cycled with the four marker shapes.
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// How a series is drawn: its color and marker (0 circle, 1 triangle, 2 square,
/// 3 cross), and whether its points are joined by a line.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Style {
    color: RGBColor,
    shape: usize,
    line: bool,
}

impl Style {
    /// The `i`-th series' style: colors and shapes both change from one series
    /// to the next, so no two of the first forty look alike.
    fn nth(i: usize, line: bool) -> Style {
        Style {
            color: COLORS[i % COLORS.len()],
            shape: (i + i / COLORS.len()) % 4,
            line,
        }
    }
}

/// `style`'s marker of `size` pixels: drawn at every point of `$points` on a
/// chart (`series`), or at one pixel position on an area (`one`). Each shape is
/// its own element type, so the match sits around the drawing call.
macro_rules! markers {
    (series $chart:expr, $points:expr, $style:expr, $size:expr) => {{
        let (c, s) = ($style.color, $size);
        let at = |p| EmptyElement::at(p);
        match $style.shape {
            0 => $chart.draw_series($points.map(|p| at(p) + Circle::new((0, 0), s, c.filled()))),
            1 => $chart.draw_series(
                $points.map(|p| at(p) + TriangleMarker::new((0, 0), s + 2, c.filled())),
            ),
            2 => $chart.draw_series(
                $points.map(|p| at(p) + Rectangle::new([(-s, -s), (s, s)], c.filled())),
            ),
            _ => $chart
                .draw_series($points.map(|p| at(p) + Cross::new((0, 0), s, c.stroke_width(2)))),
        }
        .map(|_| ())
    }};
    (one $area:expr, $point:expr, $style:expr, $size:expr) => {{
        let (c, s, at) = ($style.color, $size, EmptyElement::at($point));
        match $style.shape {
            0 => $area.draw(&(at + Circle::new((0, 0), s, c.filled()))),
            1 => $area.draw(&(at + TriangleMarker::new((0, 0), s + 2, c.filled()))),
            2 => $area.draw(&(at + Rectangle::new([(-s, -s), (s, s)], c.filled()))),
            _ => $area.draw(&(at + Cross::new((0, 0), s, c.stroke_width(2)))),
        }
    }};
}

/// A log axis from the whole decades around [lo, hi], with a key point at each
/// decade (and at 2× and 5× when it spans at most two decades).
fn log_axis(lo: f64, hi: f64) -> (f64, f64, Vec<f64>) {
    let (a, mut b) = (lo.log10().floor(), hi.log10().ceil());
    if b <= a {
        b = a + 1.0;
    }
    let decades: Vec<f64> = (a as i32..=b as i32).map(|e| 10f64.powi(e)).collect();
    let mut keys = decades.clone();
    if b - a <= 2.0 {
        keys.extend(decades.iter().flat_map(|d| [2.0 * d, 5.0 * d]));
        keys.retain(|&k| k <= 10f64.powf(b) * (1.0 + 1e-9));
        keys.sort_by(f64::total_cmp);
    }
    (10f64.powf(a), 10f64.powf(b), keys)
}

/// A tick label: plain digits in [0.01, 10000), else `1e-6` notation.
fn tick(v: f64) -> String {
    if v == 0.0 || (1e-2..1e4).contains(&v.abs()) {
        let s = format!("{v:.3}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{v:.0e}")
    }
}

/// The legend beside the plot: each entry's marker (and line) and name.
fn legend<'a, DB: DrawingBackend + 'a>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, Style)],
) -> DrawResult<'a> {
    for (i, (name, style)) in entries.iter().enumerate() {
        let y = 40 + 24 * i as i32;
        if style.line {
            area.draw(&PathElement::new(
                vec![(8, y), (36, y)],
                style.color.stroke_width(2),
            ))?;
        }
        markers!(one area, (22, y), style, 5)?;
        area.draw(&Text::new(name.clone(), (44, y - 7), ("sans-serif", 14)))?;
    }
    Ok(())
}

/// One point of the error-against-run-time plot: a variant on a backend.
#[derive(Debug, Clone)]
pub struct TradeOff {
    /// The variant (one legend entry per backend and label).
    pub label: String,
    /// The backend's index in the plot's `series` names.
    pub series: usize,
    /// Cost per vertex-light, ns.
    pub ns: f64,
    /// Max error against the f64 reference.
    pub error: f64,
}

/// Writes the log-log scatter plot of `points` (non-positive values are left
/// out: no place on a log axis) to `path`, atomically. Each (backend, label)
/// pair is one legend entry with its own color and marker.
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
    let mut entries: Vec<(usize, String)> = Vec::new();
    for p in &shown {
        if !entries.iter().any(|(s, l)| *s == p.series && *l == p.label) {
            entries.push((p.series, p.label.clone()));
        }
    }
    let span = |f: &dyn Fn(&TradeOff) -> f64| match shown.is_empty() {
        true => log_axis(0.1, 10.0),
        false => log_axis(
            shown.iter().map(|p| f(p)).fold(f64::INFINITY, f64::min),
            shown.iter().map(|p| f(p)).fold(0.0, f64::max),
        ),
    };
    let ((x0, x1, xk), (y0, y1, yk)) = (span(&|p| p.ns), span(&|p| p.error));
    let styled: Vec<(String, Style)> = entries
        .iter()
        .enumerate()
        .map(|(i, (s, l))| {
            let backend = series.get(*s).copied().unwrap_or("?");
            let name = match l.is_empty() {
                true => backend.to_string(),
                false => format!("{backend} {l}"),
            };
            (name, Style::nth(i, false))
        })
        .collect();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 560)).into_drawing_area();
        let draw = || -> DrawResult<'_> {
            root.fill(&WHITE)?;
            let (plot, side) = root.split_horizontally(680);
            let mut chart = ChartBuilder::on(&plot)
                .caption(title, ("sans-serif", 18))
                .margin(16)
                .x_label_area_size(48)
                .y_label_area_size(72)
                .build_cartesian_2d(
                    (x0..x1).log_scale().with_key_points(xk.clone()),
                    (y0..y1).log_scale().with_key_points(yk.clone()),
                )?;
            chart
                .configure_mesh()
                .x_desc("cost per vertex-light (ns, log scale)")
                .y_desc("max abs error vs f64 (linear color, log scale)")
                .x_label_formatter(&|x| tick(*x))
                .y_label_formatter(&|y| tick(*y))
                .draw()?;
            for ((s, l), (_, style)) in entries.iter().zip(&styled) {
                let pts = shown.iter().filter(|p| p.series == *s && p.label == *l);
                markers!(series chart, pts.map(|p| (p.ns, p.error)), style, 5)?;
            }
            legend(&side, &styled)?;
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

/// Axes of a [`series_svg`] plot. Titles name their unit.
#[derive(Debug, Clone, Copy)]
pub struct Axes<'a> {
    pub x: &'a str,
    pub y: &'a str,
    pub log_x: bool,
    pub log_y: bool,
    /// Names for x = 1, 2, … (a categorical axis), instead of numbers.
    pub x_names: Option<&'a [&'a str]>,
}

/// A linear axis around [lo, hi] with some room, from 0 when that is close.
fn linear_axis(lo: f64, hi: f64) -> (f64, f64) {
    let pad = ((hi - lo) * 0.1).max(0.5);
    ((lo - pad).min(0.0), hi + pad)
}

/// Writes lines with markers, one color and marker per series (points with a
/// non-positive value on a log axis are left out), to `path`, atomically.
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
            (true, true) => log_axis(0.1, 10.0),
            (true, false) => (0.0, 1.0, Vec::new()),
            (false, true) => log_axis(lo, hi),
            (false, false) => {
                let (a, b) = linear_axis(lo, hi);
                (a, b, Vec::new())
            }
        }
    };
    let (x0, x1, xk) = span(all.iter().map(|p| p.0).collect(), axes.log_x);
    let (y0, y1, yk) = span(all.iter().map(|p| p.1).collect(), axes.log_y);
    let styled: Vec<(String, Style)> = series
        .iter()
        .enumerate()
        .map(|(i, s)| (s.name.clone(), Style::nth(i, true)))
        .collect();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 520)).into_drawing_area();
        let x_fmt = |x: &f64| match axes.x_names {
            Some(names) => {
                let i = x.round();
                if (x - i).abs() < 1e-9 && i >= 1.0 && (i as usize) <= names.len() {
                    names[i as usize - 1].to_string()
                } else {
                    String::new()
                }
            }
            None => tick(*x),
        };
        macro_rules! draw {
            ($chart:expr) => {{
                let mut chart = $chart;
                let mut mesh = chart.configure_mesh();
                mesh.x_desc(axes.x)
                    .y_desc(axes.y)
                    .x_label_formatter(&x_fmt)
                    .y_label_formatter(&|y| tick(*y));
                if let Some(names) = axes.x_names {
                    // One label per category, none between.
                    mesh.x_labels(names.len() + 2);
                }
                mesh.draw()?;
                for (s, (_, style)) in series.iter().zip(&styled) {
                    let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(ok).collect();
                    chart.draw_series(LineSeries::new(pts.clone(), style.color.stroke_width(2)))?;
                    markers!(series chart, pts.iter().copied(), style, 4)?;
                }
            }};
        }
        let draw = || -> DrawResult<'_> {
            root.fill(&WHITE)?;
            let (plot, side) = root.split_horizontally(700);
            let mut builder = ChartBuilder::on(&plot);
            builder
                .caption(title, ("sans-serif", 18))
                .margin(16)
                .x_label_area_size(48)
                .y_label_area_size(72);
            let (xl, yl) = ((x0..x1).log_scale(), (y0..y1).log_scale());
            match (axes.log_x, axes.log_y) {
                (true, true) => draw!(builder.build_cartesian_2d(
                    xl.with_key_points(xk.clone()),
                    yl.with_key_points(yk.clone())
                )?),
                (true, false) => {
                    draw!(builder.build_cartesian_2d(xl.with_key_points(xk.clone()), y0..y1)?)
                }
                (false, true) => {
                    draw!(builder.build_cartesian_2d(x0..x1, yl.with_key_points(yk.clone()))?)
                }
                (false, false) => draw!(builder.build_cartesian_2d(x0..x1, y0..y1)?),
            }
            legend(&side, &styled)?;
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

    #[test]
    fn every_series_has_its_own_color_and_marker() {
        let styles: Vec<(RGBColor, usize)> = (0..40)
            .map(|i| {
                let s = Style::nth(i, true);
                (s.color, s.shape)
            })
            .collect();
        for (i, a) in styles.iter().enumerate() {
            assert!(!styles[..i].contains(a), "series {i} repeats {a:?}");
        }
        // Neighbours differ in both, so two close series are never told apart by one alone.
        for w in styles.windows(2) {
            assert!(w[0].0 != w[1].0 && w[0].1 != w[1].1, "{w:?}");
        }
    }

    #[test]
    fn log_axes_have_a_tick_at_each_decade() {
        let (lo, hi, keys) = log_axis(3.0, 4000.0);
        assert_eq!((lo, hi), (1.0, 1e4));
        for d in [1.0, 10.0, 100.0, 1000.0, 1e4] {
            assert!(keys.contains(&d), "{d} in {keys:?}");
        }
        // Within one decade the axis still spans a whole one, with 2× and 5× ticks.
        let (lo, hi, keys) = log_axis(1.5, 4.0);
        assert_eq!((lo, hi), (1.0, 10.0));
        assert_eq!(keys, [1.0, 2.0, 5.0, 10.0]);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("log.svg");
        let s = Series {
            name: "a".into(),
            points: vec![(3.0, 2e-6), (4000.0, 3e-3)],
        };
        let axes = Axes {
            x: "x (count)",
            y: "y (s)",
            log_x: true,
            log_y: true,
            x_names: None,
        };
        series_svg(&path, "t", axes, &[s]).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        for label in [
            "1", "10", "100", "1000", "1e4", "1e-6", "1e-5", "1e-4", "1e-3", "0.01",
        ] {
            assert!(
                svg.contains(&format!(">\n{label}\n<")) || svg.contains(&format!(">{label}<")),
                "tick {label}"
            );
        }
    }

    #[test]
    fn scatter_points_are_named_once_in_the_legend_not_beside_each_point() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.svg");
        let p = |label: &str, series, ns| TradeOff {
            label: label.into(),
            series,
            ns,
            error: 1e-6,
        };
        let pts = [p("fast", 0, 2.0), p("fast", 0, 2.1), p("fast", 1, 2.05)];
        error_time_svg(&path, "t", &["cpu", "gpu"], &pts).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            svg.matches("cpu fast").count(),
            1,
            "one legend entry for two points"
        );
        assert_eq!(svg.matches("gpu fast").count(), 1);
        assert_eq!(
            svg.matches(">fast<").count() + svg.matches(">\nfast\n<").count(),
            0
        );
    }
}
