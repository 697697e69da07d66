//! The mirror of `shaders/scene.wgsl`: the light loops of the uber and the
//! specialized kernels, and the model-matrix transform. WGSL's `light_loops`
//! (split out so a pass of a split loop can carry its sum) is the loop part of
//! `shade_point_uber` and `shade_point_specialized` here: the cpu has no loop
//! budget, so it never splits. The WGSL spells out up to `UNROLLED_LIGHTS` (8, 16
//! or 32, `kernel::wgsl::unroll_tier`) of a kind with constant indices
//! (`point_lights` and its siblings), for llvmpipe's compiler; that is the same sum
//! in the same order as the loop here.

use glam::Vec3;

use super::lighting::*;
use crate::kernel::features::{Kernel, Numerics, Variant};
use crate::kernel::layout::*;
use crate::kernel::pack::PackedScene;
use crate::scene::SpecularModel;

pub(crate) fn frame<const N: u32>(scene: &PackedScene, p: Vec3, n_raw: Vec3) -> (Vec3, Vec3, Sum) {
    let s = &scene.params;
    (
        unit::<N>(n_raw),
        unit::<N>(xyz(s.camera) - p),
        Sum {
            s: xyz(s.base),
            c: Vec3::ZERO,
        },
    )
}

/// The uber kernel: one loop over every light, branching on kind.
pub fn shade_point_uber<const N: u32>(scene: &PackedScene, p: Vec3, n_raw: Vec3) -> Vec3 {
    let s = &scene.params;
    let (n, v, mut color) = frame::<N>(scene, p, n_raw);
    for light in &scene.lights {
        sum_add::<N>(
            &mut color,
            light_contribution::<N>(s, light, p, n, v),
            s.gamma[2],
        );
    }
    apply_gamma::<N>(s, color.s)
}

/// The specialized kernel: a loop per kind over the kind-packed lights.
pub fn shade_point_specialized<
    const SPECULAR: bool,
    const ATTENUATION: bool,
    const MODEL: u32,
    const N: u32,
>(
    scene: &PackedScene,
    p: Vec3,
    n_raw: Vec3,
) -> Vec3 {
    let s = &scene.params;
    let (n, v, mut color) = frame::<N>(scene, p, n_raw);
    let first_point = s.counts[0] as usize;
    let first_spot = first_point + s.counts[1] as usize;
    for light in &scene.lights[..first_point] {
        let x = directional_contribution::<SPECULAR, MODEL, N>(s, light, n, v);
        sum_add::<N>(&mut color, x, s.gamma[2]);
    }
    for light in &scene.lights[first_point..first_spot] {
        let x = point_contribution::<SPECULAR, ATTENUATION, MODEL, N>(s, light, p, n, v);
        sum_add::<N>(&mut color, x, s.gamma[2]);
    }
    for light in &scene.lights[first_spot..] {
        let x = spot_contribution::<SPECULAR, ATTENUATION, MODEL, N>(s, light, p, n, v);
        sum_add::<N>(&mut color, x, s.gamma[2]);
    }
    apply_gamma::<N>(s, color.s)
}

/// A per-point shading function.
pub type ShadeFn = fn(&PackedScene, Vec3, Vec3) -> Vec3;

/// The instantiation that evaluates `scene` with `variant` (a [`Kernel`] means
/// its precise numerics).
pub fn shade_fn(scene: &PackedScene, variant: impl Into<Variant>) -> ShadeFn {
    let v = variant.into();
    match v.numerics {
        Numerics::Precise => shade_fn_n::<NUMERICS_PRECISE>(scene, v.kernel),
        Numerics::Lecture => shade_fn_n::<NUMERICS_LECTURE>(scene, v.kernel),
        Numerics::Fast => shade_fn_n::<NUMERICS_FAST>(scene, v.kernel),
        Numerics::Compensated => shade_fn_n::<NUMERICS_COMPENSATED>(scene, v.kernel),
    }
}

fn shade_fn_n<const N: u32>(scene: &PackedScene, kernel: Kernel) -> ShadeFn {
    let f = &scene.features;
    if kernel == Kernel::Uber {
        return shade_point_uber::<N>;
    }
    const P: u32 = SPECULAR_PHONG;
    const B: u32 = SPECULAR_BLINN;
    match (
        f.specular,
        f.attenuation_model() != ATTENUATION_SKIP,
        f.specular_model,
    ) {
        (true, true, SpecularModel::Phong) => shade_point_specialized::<true, true, P, N>,
        (true, true, SpecularModel::Blinn) => shade_point_specialized::<true, true, B, N>,
        (true, false, SpecularModel::Phong) => shade_point_specialized::<true, false, P, N>,
        (true, false, SpecularModel::Blinn) => shade_point_specialized::<true, false, B, N>,
        // Without specular the model is irrelevant.
        (false, true, _) => shade_point_specialized::<false, true, P, N>,
        (false, false, _) => shade_point_specialized::<false, false, P, N>,
    }
}

/// `model_point` in scene.wgsl: c_x·x + c_y·y + c_z·z + c_w, in that order.
pub fn model_point(s: &SceneParams, p: Vec3) -> Vec3 {
    xyz(s.model_x) * p.x + xyz(s.model_y) * p.y + xyz(s.model_z) * p.z + xyz(s.model_w)
}

/// `model_normal` in scene.wgsl.
pub fn model_normal(s: &SceneParams, n: Vec3) -> Vec3 {
    xyz(s.normal_x) * n.x + xyz(s.normal_y) * n.y + xyz(s.normal_z) * n.z
}
