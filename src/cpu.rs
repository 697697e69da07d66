//! The f32 CPU evaluator. Mirrors `shaders/lighting.wgsl` and `shaders/scene.wgsl`
//! function for function, with the same names and the same operation order, and
//! reads the same packed constants the GPU gets, so the two can be read side by side.

use glam::{Vec3, Vec4};
use rayon::prelude::*;

use crate::gbuffer::GBuffer;
use crate::gpu_types::*;
use crate::model::PackedScene;
use crate::points::Points;
use crate::scene::Scene;

fn xyz(v: [f32; 4]) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

/// x / |x|, or the zero vector for a zero-length x.
pub fn safe_normalize(x: Vec3) -> Vec3 {
    let len2 = x.dot(x);
    if len2 > 0.0 {
        return x * (1.0 / len2.sqrt());
    }
    Vec3::ZERO
}

/// x^e with x^0 = 1 (also 0^0) and x <= 0 giving 0 for e > 0.
pub fn pow0(x: f32, e: f32) -> f32 {
    if e == 0.0 {
        return 1.0;
    }
    if x <= 0.0 {
        return 0.0;
    }
    x.powf(e)
}

/// 1 / (constant + linear*d + quadratic*d²), in Horner form.
pub fn attenuation(k: Vec4, d: f32) -> f32 {
    1.0 / (k.x + d * (k.y + k.z * d))
}

pub fn spot_factor(light: &LightData, cos_t: f32) -> f32 {
    let cone = light.cone;
    let mut f = if light.kind[1] == CONE_SMOOTH {
        let t = ((cos_t - cone[0]) * cone[1]).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    } else if cos_t >= cone[0] {
        1.0
    } else {
        0.0
    };
    if cone[2] != 0.0 {
        f *= pow0(cos_t.max(0.0), cone[2]);
    }
    f
}

/// WGSL's `reflect(e1, e2) = e1 - 2 dot(e2, e1) e2`.
fn reflect(e1: Vec3, e2: Vec3) -> Vec3 {
    e1 - 2.0 * e2.dot(e1) * e2
}

pub fn specular_term(s: &SceneParams, n: Vec3, l: Vec3, v: Vec3) -> f32 {
    let x = if s.modes[0] == SPECULAR_BLINN {
        n.dot(safe_normalize(l + v))
    } else {
        reflect(-l, n).dot(v)
    };
    pow0(x.max(0.0), s.specular[3])
}

pub fn surface_response(s: &SceneParams, n: Vec3, l: Vec3, v: Vec3) -> Vec3 {
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return Vec3::ZERO;
    }
    xyz(s.diffuse) * ndl + xyz(s.specular) * specular_term(s, n, l, v)
}

pub fn directional_contribution(s: &SceneParams, light: &LightData, n: Vec3, v: Vec3) -> Vec3 {
    xyz(light.radiance) * surface_response(s, n, xyz(light.direction), v)
}

pub fn positional_contribution(
    s: &SceneParams,
    light: &LightData,
    p: Vec3,
    n: Vec3,
    v: Vec3,
) -> Vec3 {
    let w = xyz(light.position) - p;
    let d2 = w.dot(w);
    if d2 <= 0.0 {
        return Vec3::ZERO;
    }
    let inv_d = 1.0 / d2.sqrt();
    let l = w * inv_d;
    let mut f = attenuation(Vec4::from_array(light.attenuation), d2 * inv_d);
    if light.kind[0] == LIGHT_SPOT {
        f *= spot_factor(light, (-l).dot(xyz(light.direction)));
    }
    f * xyz(light.radiance) * surface_response(s, n, l, v)
}

pub fn light_contribution(s: &SceneParams, light: &LightData, p: Vec3, n: Vec3, v: Vec3) -> Vec3 {
    if light.kind[0] == LIGHT_DIRECTIONAL {
        return directional_contribution(s, light, n, v);
    }
    positional_contribution(s, light, p, n, v)
}

pub fn srgb_encode(x: f32) -> f32 {
    let c = x.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        return 12.92 * c;
    }
    1.055 * c.powf(1.0 / 2.4) - 0.055
}

pub fn apply_gamma(s: &SceneParams, c: Vec3) -> Vec3 {
    match s.modes[1] {
        GAMMA_POWER => {
            let g = s.gamma[0];
            s.gamma[1] * Vec3::new(pow0(c.x, g), pow0(c.y, g), pow0(c.z, g))
        }
        GAMMA_SRGB => Vec3::new(srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z)),
        _ => c,
    }
}

/// The lit, gamma-encoded color of point p with (unnormalized) normal n_raw.
pub fn shade_point(scene: &PackedScene, p: Vec3, n_raw: Vec3) -> Vec3 {
    let s = &scene.params;
    let n = safe_normalize(n_raw);
    let v = safe_normalize(xyz(s.camera) - p);
    let mut color = xyz(s.base);
    for light in &scene.lights {
        color += light_contribution(s, light, p, n, v);
    }
    apply_gamma(s, color)
}

/// Evaluates every point, in parallel over points.
pub fn evaluate(scene: &Scene, points: &Points) -> Vec<[f32; 3]> {
    evaluate_packed(&PackedScene::new(scene), points)
}

/// As [`evaluate`], for a scene already packed (so repeated runs pay for packing once).
pub fn evaluate_packed(scene: &PackedScene, points: &Points) -> Vec<[f32; 3]> {
    points
        .positions
        .par_iter()
        .zip(points.normals.par_iter())
        .with_min_len(1024)
        .map(|(p, n)| shade_point(scene, xyz(*p), xyz(*n)).to_array())
        .collect()
}

/// Per-texel, as `shade_texels` in texel.wgsl: background texels (w = 0) are black.
pub fn evaluate_texels(scene: &PackedScene, gbuffer: &GBuffer) -> Vec<[f32; 3]> {
    gbuffer
        .positions
        .par_iter()
        .zip(gbuffer.normals.par_iter())
        .with_min_len(1024)
        .map(|(p, n)| {
            if p[3] == 0.0 {
                return [0.0; 3];
            }
            shade_point(scene, xyz(*p), xyz(*n)).to_array()
        })
        .collect()
}
