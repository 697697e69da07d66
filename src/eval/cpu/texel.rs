//! The mirror of `shaders/texel.wgsl`: every G-buffer texel shaded, background black.

use rayon::prelude::*;

use super::lighting::xyz;
use super::scene::shade_fn;
use crate::input::gbuffer::GBuffer;
use crate::kernel::features::Variant;
use crate::kernel::pack::PackedScene;

/// Per-texel, as `shade_texels` in texel.wgsl: background texels (w = 0) are black.
pub fn evaluate_texels(
    scene: &PackedScene,
    gbuffer: &GBuffer,
    variant: impl Into<Variant>,
) -> Vec<[f32; 3]> {
    let shade = shade_fn(scene, variant);
    gbuffer
        .positions
        .par_iter()
        .zip(gbuffer.normals.par_iter())
        .with_min_len(1024)
        .map(|(p, n)| {
            if p[3] == 0.0 {
                return [0.0; 3];
            }
            shade(scene, xyz(*p), xyz(*n)).to_array()
        })
        .collect()
}
