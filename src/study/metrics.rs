//! The comparable numbers of a run, flat: every timed value with its spread, and
//! every error. Written into each versioned output (`metrics`), read back by
//! `lightbench diff`, which judges each name against the same name of another
//! run.

use serde::{Deserialize, Serialize};
use std::time::Duration;

use crate::numerics::stats::ErrorStats;
use crate::study::main_job::{MainJobReport, Measured, PerBackend, ALL_BACKENDS};

/// Timed (lower is faster) or an error against the reference (lower is more
/// accurate).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MetricKind {
    Time,
    Error,
}

/// One number: a time's fastest, median and slowest run, or an error (all three
/// the same).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Metric {
    /// A path naming what was measured, e.g. `vertex/specialized/point/gpu`.
    pub name: String,
    pub kind: MetricKind,
    /// `ns/point` (a vertex or a texel), `seconds`, or for errors `abs` (linear or displayed color
    /// units) and `rel`.
    pub unit: String,
    pub min: f64,
    pub median: f64,
    pub max: f64,
}

impl Metric {
    pub fn time(name: impl Into<String>, unit: &str, min: f64, median: f64, max: f64) -> Metric {
        Metric {
            name: name.into(),
            kind: MetricKind::Time,
            unit: unit.to_string(),
            min,
            median,
            max,
        }
    }

    pub fn error(name: impl Into<String>, unit: &str, value: f64) -> Metric {
        Metric {
            name: name.into(),
            kind: MetricKind::Error,
            unit: unit.to_string(),
            min: value,
            median: value,
            max: value,
        }
    }
}

/// A measurement's time per `per` items (ns) and its errors, under `name`.
fn measured(out: &mut Vec<Metric>, name: &str, m: &Measured, per: f64) {
    let ns = |d: Duration| d.as_secs_f64() * 1e9 / per.max(1.0);
    out.push(Metric::time(
        name,
        "ns/point",
        ns(m.min),
        ns(m.median),
        ns(m.max),
    ));
    errors(out, name, &m.error);
}

fn errors(out: &mut Vec<Metric>, name: &str, e: &ErrorStats) {
    out.push(Metric::error(
        format!("{name}/max_abs_error"),
        "abs",
        e.max_abs,
    ));
    out.push(Metric::error(
        format!("{name}/max_rel_error"),
        "rel",
        e.max_rel,
    ));
}

fn per_backend(out: &mut Vec<Metric>, name: &str, p: &PerBackend, per: f64) {
    for (backend, pick) in ALL_BACKENDS {
        if let Some(m) = pick(p) {
            measured(out, &format!("{name}/{backend}"), &m, per);
        }
    }
}

impl MainJobReport {
    /// Every timed scene of the main job per backend (ns per vertex, or per texel
    /// for renders), and the errors beside them.
    pub fn metrics(&self) -> Vec<Metric> {
        let mut out = Vec::new();
        let n = self.options.vertices as f64;
        for (domain, costs) in [
            ("vertex/uber", &self.vertex_uber),
            ("vertex/specialized", &self.vertex),
            ("texel/specialized", &self.texel),
        ] {
            per_backend(&mut out, &format!("{domain}/baseline"), &costs.baseline, n);
            for ((kind, p), one) in costs.kinds.iter().zip(&costs.one_light) {
                per_backend(&mut out, &format!("{domain}/{}", kind.name()), p, n);
                if self.options.lights_per_kind > 1 {
                    let name = format!("{domain}/one_light/{}", kind.name());
                    per_backend(&mut out, &name, one, n);
                }
            }
        }
        per_backend(&mut out, "default_scene", &self.default_scene, n);
        for row in &self.numerics {
            let v = row.numerics.name();
            for (kind, p) in &row.costs.kinds {
                per_backend(&mut out, &format!("numerics/{v}/{}", kind.name()), p, n);
            }
            per_backend(
                &mut out,
                &format!("numerics/{v}/default_scene"),
                &row.default_scene,
                n,
            );
        }
        let profile = self.options.profile_vertices as f64;
        for (lights, p) in &self.light_count {
            per_backend(&mut out, &format!("light_count/{lights}"), p, profile);
        }
        for (size, p) in &self.sizes {
            per_backend(&mut out, &format!("size/{size}"), p, *size as f64);
        }
        for p in &self.presets {
            per_backend(&mut out, &format!("preset/{}", p.preset), &p.pair, profile);
        }
        let r = &self.render;
        measured(
            &mut out,
            &format!("render/{}", r.backend),
            &r.measured,
            (r.width as f64) * (r.height as f64),
        );
        for row in &self.many_lights {
            let what = match row.epsilon {
                Some(e) => format!("culled {e:e}"),
                None => "brute force".to_string(),
            };
            let name = format!("many_lights/{}/{what}", row.lights);
            out.push(Metric::time(
                format!("{name}/frame"),
                "seconds",
                row.frame_seconds_min,
                row.frame_seconds,
                row.frame_seconds_max,
            ));
            out.push(Metric::error(
                format!("{name}/max_abs_error"),
                "abs",
                row.max_abs_error,
            ));
        }
        out
    }
}
