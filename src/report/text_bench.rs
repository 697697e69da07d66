//! `bench`'s printed result.

use std::fmt;

use crate::study::bench::*;

impl fmt::Display for BenchResult {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let ms = |s: f64| s * 1e3;
        writeln!(
            f,
            "bench: {} points x {} lights ({}), {} ({}), {}",
            self.points, self.lights, self.features, self.backend, self.device, self.variant
        )?;
        let k = &self.kernel_seconds;
        writeln!(
            f,
            "  kernel      median {:.3} ms (min {:.3}, max {:.3}) over {} runs [{}]",
            ms(k.median),
            ms(k.min),
            ms(k.max),
            self.runs,
            self.kernel_timer
        )?;
        let w = &self.wall_seconds;
        writeln!(
            f,
            "  wall        median {:.3} ms (min {:.3}, max {:.3})",
            ms(w.median),
            ms(w.min),
            ms(w.max)
        )?;
        if let (Some(u), Some(r)) = (self.upload_seconds, self.readback_seconds) {
            writeln!(
                f,
                "  upload {:.2} ms, first dispatch {:.2} ms, readback {:.2} ms, pipeline {}",
                ms(u),
                ms(self.first_dispatch_seconds.unwrap_or(0.0)),
                ms(r),
                self.pipeline_seconds
                    .map_or_else(|| "cached".to_string(), |p| format!("{:.2} ms", ms(p)))
            )?;
        }
        writeln!(
            f,
            "  throughput  {:.1} M vertex-lights/s ({:.1} M points/s)",
            self.vertex_lights_per_second * 1e-6,
            self.points_per_second * 1e-6
        )?;
        if let (Some(r), Some(c)) = (&self.roofline, self.copy_fraction) {
            writeln!(
                f,
                "  roofline    copy {:.1} GB/s ({:.1} M items/s of 48 B): this kernel runs at {:.1}% of its item rate; fma {:.1} GFLOP/s: one vertex-light takes the time of {} flops",
                r.copy_bytes_per_second * 1e-9,
                r.copy_items_per_second * 1e-6,
                100.0 * c,
                r.fma_flops_per_second * 1e-9,
                self.flops_per_vertex_light
                    .map_or_else(|| "n/a".to_string(), |x| format!("{x:.0}"))
            )?;
        }
        writeln!(
            f,
            "  check       {} sampled points within their derived bounds; max abs error vs f64 {:.3e}, max rel {:.3e}",
            self.sampled_points, self.max_abs_error, self.max_rel_error
        )
    }
}

/// `bench --light-fn`'s table: per light kind, the user's function beside the
/// built-in specialized precise kernel.
pub fn light_fn(r: &crate::study::light_fn::LightFnBench) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}: {} points, {} lights per kind, median of {} interleaved runs; ns per vertex-light: {} lights of a kind over one, per light added",
        r.function, r.points, r.lights_per_kind, r.runs, r.lights_per_kind
    );
    let _ = writeln!(
        s,
        "{:<16} {:>14} {:>14} {:>7}   {:>12}",
        "kind", "yours  ", "built-in  ", "ratio", "your max abs"
    );
    // A cost within the runs' spread is marked, and said what the mark means.
    let cell = |ns: f64, resolved: bool| format!("{ns:.3}{}", if resolved { "  " } else { " ~" });
    for k in &r.kinds {
        let _ = writeln!(
            s,
            "{:<16} {:>14} {:>14} {:>7.2}   {:>12.3e}",
            k.kind,
            cell(k.user_ns_per_vertex_light, k.user_resolved),
            cell(k.builtin_ns_per_vertex_light, k.builtin_resolved),
            k.ratio,
            k.user_check.max_abs
        );
    }
    if r.kinds
        .iter()
        .any(|k| !(k.user_resolved && k.builtin_resolved))
    {
        let more = format!("{}-light", r.lights_per_kind);
        let why = super::within_spread(&more, "one-light", "that cost (and its ratio)");
        let _ = writeln!(s, "~ in the noise: {why}");
    }
    let _ = writeln!(
        s,
        "(every result checked: the built-in one against its derived bound, yours as validate --light-fn does)"
    );
    s
}
