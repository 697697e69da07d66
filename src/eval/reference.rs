//! The f64 reference evaluator: the oracle every other path is measured against.
//!
//! Written for clarity, straight from the formulas (README, "The lighting model"),
//! from the scene types rather than the packed f32 constants. Inputs are the f32
//! values read from the files, widened to f64, so a measured difference is the
//! other evaluator's error alone. The function names match `shaders/lighting.wgsl`.

use glam::DVec3;
use rayon::prelude::*;

use crate::input::gbuffer::GBuffer;
use crate::input::points::Points;
use crate::scene::cone::{spot_edges, Edge};
use crate::scene::transform::model_point;
use crate::scene::transform::normal_matrix;
use crate::scene::{Attenuation, Gamma, Light, LightSource, Scene, SpecularModel, SpotCone};

fn dvec3(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0].into(), v[1].into(), v[2].into())
}

/// x / |x|, or zero for the zero vector.
pub fn safe_normalize(x: DVec3) -> DVec3 {
    let len = x.length();
    if len > 0.0 {
        x / len
    } else {
        DVec3::ZERO
    }
}

/// x^e with 0^0 = 1 and x <= 0 giving 0 for e > 0.
pub fn pow0(x: f64, e: f64) -> f64 {
    if e == 0.0 {
        1.0
    } else if x <= 0.0 {
        0.0
    } else {
        x.powf(e)
    }
}

/// The light's attenuation at distance d > 0, straight from each system's formula.
pub fn attenuation(a: &Attenuation, d: f64) -> f64 {
    // The range window clamp(1 − (d/range)⁴, 0, 1), 1 without a range.
    let window =
        |range: Option<f64>| range.map_or(1.0, |r| (1.0 - (d / r).powi(4)).clamp(0.0, 1.0));
    let positive = |r: f32| (r > 0.0).then_some(f64::from(r));
    match *a {
        // 1 / (k_c + k_l·d + k_q·d²): the lecture, OpenGL, LearnOpenGL.
        Attenuation::Polynomial {
            constant,
            linear,
            quadratic,
        } => {
            let (kc, kl, kq) = (f64::from(constant), f64::from(linear), f64::from(quadratic));
            1.0 / (kc + kl * d + kq * d * d)
        }
        // glTF KHR_lights_punctual: clamp(1 − (d/range)⁴, 0, 1) / d².
        Attenuation::InverseSquare { range } => window(range.and_then(positive)) / (d * d),
        // Filament/Bevy: clamp(1 − (d²/r²)², 0, 1)² / max(d², 1e-4).
        Attenuation::Windowed { range } => {
            let r2 = f64::from(range).powi(2);
            let w = (1.0 - (d * d / r2).powi(2)).clamp(0.0, 1.0);
            w * w / (d * d).max(1e-4)
        }
        // three.js: 1/max(d^decay, 0.01) · clamp(1 − (d/distance)⁴, 0, 1)² (distance > 0).
        Attenuation::ThreeJs { distance, decay } => {
            let w = window(positive(distance));
            w * w / d.powf(decay.into()).max(0.01)
        }
    }
}

/// GLSL/WGSL smoothstep: t²(3 − 2t), t = clamp((x − e0)/(e1 − e0), 0, 1).
pub fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The cone factor for cos_t = cos(angle between the cone axis and the ray to the
/// point). Which edges are degenerate (hard) comes from `spot_edges`, shared by all
/// evaluators; the formulas are each system's.
pub fn spot_factor(cone: &SpotCone, cos_t: f64) -> f64 {
    let edges = spot_edges(cone);
    let co = edges.cos_outer;
    let f = match (edges.profile, edges.cos_inner) {
        (Edge::Smoothstep, Some(ci)) => smoothstep(co, ci, cos_t),
        // LearnOpenGL: clamp((θ − γ)/ε, 0, 1), ε = cos_inner − cos_outer.
        (Edge::Linear, Some(ci)) => ((cos_t - co) / (ci - co)).clamp(0.0, 1.0),
        // glTF: clamp(cd·scale + offset, 0, 1)², scale = 1/max(ε, ci − co), offset = −co·scale.
        (Edge::Squared, ci) => {
            let scale = 1.0 / (ci.unwrap_or(co) - co).max(cone.min_width.into());
            let t = (cos_t * scale - co * scale).clamp(0.0, 1.0);
            t * t
        }
        // On the cone itself the point is lit.
        _ if cos_t >= co => 1.0,
        _ => 0.0,
    };
    let e = f64::from(cone.exponent);
    if e != 0.0 {
        f * pow0(cos_t.max(0.0), e)
    } else {
        f
    }
}

/// The specular factor s (used only where n·l > 0).
pub fn specular_term(scene: &Scene, n: DVec3, l: DVec3, v: DVec3) -> f64 {
    let x = match scene.specular_model {
        // reflect(−l, n) = −l − 2 (n·(−l)) n
        SpecularModel::Phong => (-l + 2.0 * n.dot(l) * n).dot(v),
        SpecularModel::Blinn => n.dot(safe_normalize(l + v)),
    };
    pow0(x.max(0.0), scene.material.shininess.into())
}

/// diffuse·max(n·l, 0) + specular·s, zero where n·l <= 0.
pub fn surface_response(scene: &Scene, n: DVec3, l: DVec3, v: DVec3) -> DVec3 {
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return DVec3::ZERO;
    }
    let m = &scene.material;
    dvec3(m.diffuse) * ndl + dvec3(m.specular) * specular_term(scene, n, l, v)
}

/// att · spot · color · intensity · (diffuse·max(n·l,0) + specular·s).
pub fn light_contribution(scene: &Scene, light: &Light, p: DVec3, n: DVec3, v: DVec3) -> DVec3 {
    let radiance = dvec3(light.color) * f64::from(light.intensity);
    let (l, att, spot) = match &light.source {
        LightSource::Directional { direction } => (-dvec3(*direction).normalize(), 1.0, 1.0),
        LightSource::Point {
            position,
            attenuation: a,
        } => {
            let w = dvec3(*position) - p;
            let d = w.length();
            if d == 0.0 {
                return DVec3::ZERO;
            }
            (w / d, attenuation(a, d), 1.0)
        }
        LightSource::Spot {
            position,
            direction,
            attenuation: a,
            cone,
        } => {
            let w = dvec3(*position) - p;
            let d = w.length();
            if d == 0.0 {
                return DVec3::ZERO;
            }
            let l = w / d;
            let cos_t = (-l).dot(dvec3(*direction).normalize());
            (l, attenuation(a, d), spot_factor(cone, cos_t))
        }
    };
    att * spot * radiance * surface_response(scene, n, l, v)
}

/// IEC 61966-2-1 encoding of x clamped to [0, 1].
pub fn srgb_encode(x: f64) -> f64 {
    let c = x.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

pub fn apply_gamma(gamma: &Gamma, c: DVec3) -> DVec3 {
    match *gamma {
        Gamma::Power { exponent, scale } => {
            let (g, a) = (f64::from(exponent), f64::from(scale));
            a * DVec3::new(pow0(c.x, g), pow0(c.y, g), pow0(c.z, g))
        }
        Gamma::None => c,
        Gamma::Srgb => DVec3::new(srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z)),
    }
}

/// The lit, gamma-encoded color of point p with (unnormalized) normal n_raw.
pub fn shade_point(scene: &Scene, p: DVec3, n_raw: DVec3) -> DVec3 {
    let m = &scene.material;
    let n = safe_normalize(n_raw);
    let v = safe_normalize(dvec3(scene.camera) - p);
    let mut color = dvec3(m.emissive) + dvec3(scene.ambient) * dvec3(m.ambient);
    for light in &scene.lights {
        color += light_contribution(scene, light, p, n, v);
    }
    apply_gamma(&scene.gamma, color * f64::from(scene.exposure_scale()))
}

fn xyz(v: [f32; 4]) -> DVec3 {
    DVec3::new(v[0].into(), v[1].into(), v[2].into())
}

/// A vertex and its normal in world space: by the scene's model matrix M and the
/// inverse-transpose of its upper 3×3, in f64.
pub fn world_vertex(scene: &Scene, p: DVec3, n: DVec3) -> (DVec3, DVec3) {
    match &scene.model_matrix {
        Some(m) => (model_point(m, p), normal_matrix(m) * n),
        None => (p, n),
    }
}

/// The reference color of vertex `i` (transformed by the model matrix).
pub fn shade_index(scene: &Scene, points: &Points, i: usize) -> [f64; 3] {
    let (p, n) = world_vertex(scene, xyz(points.positions[i]), xyz(points.normals[i]));
    shade_point(scene, p, n).to_array()
}

/// Evaluates every point (in parallel over points; each point is scalar f64).
pub fn evaluate(scene: &Scene, points: &Points) -> Vec<[f64; 3]> {
    (0..points.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|i| shade_index(scene, points, i))
        .collect()
}

/// Per-texel: background texels (w = 0) are black.
pub fn evaluate_texels(scene: &Scene, gbuffer: &GBuffer) -> Vec<[f64; 3]> {
    gbuffer
        .positions
        .par_iter()
        .zip(gbuffer.normals.par_iter())
        .with_min_len(256)
        .map(|(p, n)| {
            if p[3] == 0.0 {
                return [0.0; 3];
            }
            shade_point(scene, xyz(*p), xyz(*n)).to_array()
        })
        .collect()
}
