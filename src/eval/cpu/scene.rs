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

/// The running sum's start: emissive + ambient (zero where the scene has neither,
/// which is what the kernels' `BASE` gate skips).
pub(crate) fn base_sum(s: &SceneParams) -> Sum {
    Sum {
        s: xyz(s.base),
        c: Vec3::ZERO,
    }
}

/// The unit normal, the unit view vector and the sum's start of point `p`.
pub(crate) fn frame<const N: u32>(scene: &PackedScene, p: Vec3, n_raw: Vec3) -> (Vec3, Vec3, Sum) {
    let s = &scene.params;
    (unit::<N>(n_raw), unit::<N>(xyz(s.camera) - p), base_sum(s))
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

/// The specialized kernel: a loop per kind over the kind-packed lights, with the
/// specular exponent compiled in as `POWER` (`specular_power` says how).
pub fn shade_point_specialized<
    const SPECULAR: bool,
    const ATTENUATION: bool,
    const MODEL: u32,
    const N: u32,
    const POWER: u32,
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
        let x = directional_contribution::<SPECULAR, MODEL, N, POWER>(s, light, n, v);
        sum_add::<N>(&mut color, x, s.gamma[2]);
    }
    for light in &scene.lights[first_point..first_spot] {
        let x = point_contribution::<SPECULAR, ATTENUATION, MODEL, N, POWER>(s, light, p, n, v);
        sum_add::<N>(&mut color, x, s.gamma[2]);
    }
    for light in &scene.lights[first_spot..] {
        let x = spot_contribution::<SPECULAR, ATTENUATION, MODEL, N, POWER>(s, light, p, n, v);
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
    let power = compiled_power(f.specular_power);
    match (
        f.specular,
        f.attenuation_model() != ATTENUATION_SKIP,
        f.specular_model,
    ) {
        (true, true, SpecularModel::Phong) => specular_shade_fn::<true, P, N>(power),
        (true, true, SpecularModel::Blinn) => specular_shade_fn::<true, B, N>(power),
        (true, false, SpecularModel::Phong) => specular_shade_fn::<false, P, N>(power),
        (true, false, SpecularModel::Blinn) => specular_shade_fn::<false, B, N>(power),
        // Without specular the model and the power are irrelevant.
        (false, true, _) => shade_point_specialized::<false, true, P, N, 0>,
        (false, false, _) => shade_point_specialized::<false, false, P, N, 0>,
    }
}

/// The specialized kernel with a specular term, its power compiled for `power`
/// (one of `COMPILED_POWERS`) or raised at run time (0, and in the lecture's
/// variant, whose `pow` is as written).
fn specular_shade_fn<const ATTENUATION: bool, const MODEL: u32, const N: u32>(
    power: u32,
) -> ShadeFn {
    if N == NUMERICS_LECTURE {
        return shade_point_specialized::<true, ATTENUATION, MODEL, N, 0>;
    }
    with_compiled_power!(
        power,
        shade_point_specialized::<true, ATTENUATION, MODEL, N>
    )
}

/// `model_point` in scene.wgsl: c_x·x + c_y·y + c_z·z + c_w, in that order.
pub fn model_point(s: &SceneParams, p: Vec3) -> Vec3 {
    xyz(s.model_x) * p.x + xyz(s.model_y) * p.y + xyz(s.model_z) * p.z + xyz(s.model_w)
}

/// `model_normal` in scene.wgsl.
pub fn model_normal(s: &SceneParams, n: Vec3) -> Vec3 {
    xyz(s.normal_x) * n.x + xyz(s.normal_y) * n.y + xyz(s.normal_z) * n.z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin::{default_scene, torus};

    fn colors(scene: &PackedScene, shade: ShadeFn) -> Vec<[u32; 3]> {
        let points = torus(2000);
        let pairs = points.positions.iter().zip(&points.normals);
        pairs
            .map(|(p, n)| shade(scene, xyz(*p), xyz(*n)).to_array().map(f32::to_bits))
            .collect()
    }

    /// The shading that `shade_fn` picks for `numerics` has the power compiled
    /// in (a function of its own, not the run-time one), and gives the run-time
    /// power's bits at every point, most of them lit.
    fn compiled_matches_run_time<const MODEL: u32, const N: u32>(
        scene: &PackedScene,
        numerics: Numerics,
    ) {
        let power = compiled_power(scene.features.specular_power);
        let picked = shade_fn(scene, Variant::new(Kernel::Specialized, numerics));
        let run_time = specular_shade_fn::<true, MODEL, N>(0);
        assert_eq!(
            picked as usize,
            specular_shade_fn::<true, MODEL, N>(power) as usize
        );
        assert_ne!(picked as usize, run_time as usize, "{numerics:?} {power}");
        let (compiled, reference) = (colors(scene, picked), colors(scene, run_time));
        let lit = compiled
            .iter()
            .filter(|c| c.iter().any(|&x| x != 0))
            .count();
        assert!(lit > compiled.len() / 2, "{numerics:?} {power}: {lit} lit");
        for (i, (a, b)) in compiled.iter().zip(&reference).enumerate() {
            assert_eq!(a, b, "{numerics:?} {power}, point {i}");
        }
    }

    /// `compiled_matches_run_time` in each variant that compiles a power.
    fn in_each_variant<const MODEL: u32>(scene: &PackedScene) {
        compiled_matches_run_time::<MODEL, NUMERICS_PRECISE>(scene, Numerics::Precise);
        compiled_matches_run_time::<MODEL, NUMERICS_FAST>(scene, Numerics::Fast);
        compiled_matches_run_time::<MODEL, NUMERICS_COMPENSATED>(scene, Numerics::Compensated);
    }

    /// Every compiled power, under both models and in each variant that
    /// compiles it, gives the bits of the power raised at run time. The
    /// default scene has a light of each kind, attenuated.
    #[test]
    fn a_compiled_power_gives_the_run_time_bits() {
        for e in [8.0, 16.0, 32.0, 64.0, 128.0] {
            for model in [SpecularModel::Phong, SpecularModel::Blinn] {
                let mut scene = default_scene();
                scene.material.shininess = e;
                scene.specular_model = model;
                let packed = PackedScene::new(&scene);
                assert_eq!(compiled_power(packed.features.specular_power), e as u32);
                match model {
                    SpecularModel::Phong => in_each_variant::<SPECULAR_PHONG>(&packed),
                    SpecularModel::Blinn => in_each_variant::<SPECULAR_BLINN>(&packed),
                }
            }
        }
    }

    /// The lecture's variant raises its `pow` as written, so it compiles no power.
    #[test]
    fn the_lectures_variant_compiles_no_power() {
        let packed = PackedScene::new(&default_scene());
        assert_eq!(compiled_power(packed.features.specular_power), 32);
        let picked = shade_fn(
            &packed,
            Variant::new(Kernel::Specialized, Numerics::Lecture),
        );
        let run_time = specular_shade_fn::<true, SPECULAR_PHONG, NUMERICS_LECTURE>(0);
        assert_eq!(picked as usize, run_time as usize);
    }
}
