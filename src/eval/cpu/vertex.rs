//! The mirror of `shaders/vertex.wgsl` (with the f16 normals of
//! `vertex_inputs_f16.wgsl`): every point shaded, in parallel.

use glam::Vec3;
use rayon::prelude::*;

use super::lighting::xyz;
use super::scene::{model_normal, model_point, shade_fn};
use crate::input::points::Points;
use crate::kernel::features::{Kernel, Variant};
use crate::kernel::pack::PackedScene;
use crate::scene::Scene;

/// Evaluates every point with the specialized kernel, in parallel over points.
pub fn evaluate(scene: &Scene, points: &Points) -> Vec<[f32; 3]> {
    evaluate_packed(&PackedScene::new(scene), points, Kernel::Specialized)
}

/// As [`evaluate`], for a scene already packed, with the chosen kernel.
pub fn evaluate_packed(
    scene: &PackedScene,
    points: &Points,
    variant: impl Into<Variant>,
) -> Vec<[f32; 3]> {
    let variant = variant.into();
    let shade = shade_fn(scene, variant);
    let f16 = variant.numerics.f16_vertex_normals();
    // The uber kernel transforms by the identity when there is no model, exactly.
    let model = scene.features.model_matrix;
    points
        .positions
        .par_iter()
        .zip(points.normals.par_iter())
        .with_min_len(1024)
        .map(|(p, n)| {
            // The fast variant's vertex normals are stored as f16, as on the gpu.
            let n = if f16 { f16_rounded(xyz(*n)) } else { xyz(*n) };
            let (p, n) = if model {
                (
                    model_point(&scene.params, xyz(*p)),
                    model_normal(&scene.params, n),
                )
            } else {
                (xyz(*p), n)
            };
            shade(scene, p, n).to_array()
        })
        .collect()
}

/// x with each component rounded to f16 and back.
pub fn f16_rounded(x: Vec3) -> Vec3 {
    let r = |c: f32| half::f16::from_f32(c).to_f32();
    Vec3::new(r(x.x), r(x.y), r(x.z))
}
