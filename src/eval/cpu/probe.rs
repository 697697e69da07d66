//! The device probe of `shaders/probe.wgsl` run on this CPU's f32 path, so
//! validate can show the two side by side.

use crate::gpu::{probe_inputs, Behaviour};
use crate::kernel::layout::NUMERICS_COMPENSATED;

/// Kahan's sum as written, with no guard (what an unguarded kernel computes).
fn kahan_plain(terms: &[f32]) -> f32 {
    let (mut s, mut c) = (0.0f32, 0.0f32);
    for &t in terms {
        let y = t - c;
        let u = s + y;
        c = (u - s) - y;
        s = u;
    }
    s
}

/// The gpu probe (`shaders/probe.wgsl`) on this CPU's f32 path (what `cpu` computes), for comparison.
pub fn cpu_behaviour() -> Behaviour {
    use std::hint::black_box;
    let x = black_box(probe_inputs());
    let mut naive = 0.0f32;
    let mut acc = super::Sum {
        s: glam::Vec3::ZERO,
        c: glam::Vec3::ZERO,
    };
    for &t in &x[8..] {
        naive += t;
        super::sum_add::<NUMERICS_COMPENSATED>(&mut acc, glam::Vec3::splat(t), x[1]);
    }
    Behaviour {
        subnormal_inputs_kept: x[0] * x[1] != 0.0,
        subnormal_results_kept: x[2] * x[2] != 0.0,
        fma_contraction: x[3] * x[3] - x[4] != 0.0,
        pow_0_0: x[5].powf(x[5]),
        acos_above_1: x[6].acos(),
        naive_sum: naive,
        compensated_sum: acc.s.x,
        plain_kahan_sum: kahan_plain(&x[8..]),
        loop_budget: None,
    }
}
