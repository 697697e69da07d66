//! What the lighting model derives from a scene once, on the CPU, in f64: the
//! cone edges (shared by every evaluator, so all agree on which cones are hard) and
//! the packed per-light constants the f32 paths consume.

use glam::DVec3;

use crate::features::Features;
use crate::gpu_types::*;
use crate::scene::{Attenuation, Gamma, LightSource, Scene, SpecularModel, SpotCone};

/// A spot cone's edges as cosines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpotEdges {
    /// cos(outer): a point with cos_t >= this is inside a hard cone.
    pub cos_outer: f64,
    /// cos(inner) for a smooth edge, `None` for a hard one.
    pub cos_inner: Option<f64>,
}

/// The cone's edges. The edge is smooth when `inner_deg < outer_deg`, unless the
/// two cosines are so close that `1 / (cos_inner - cos_outer)` does not fit in f32
/// (only angles within about 1e-17 rad of 0° or 180°): such an edge is sharper than
/// f32 can resolve, and every evaluator treats it as hard, so none divides by a
/// degenerate width.
pub fn spot_edges(cone: &SpotCone) -> SpotEdges {
    let cos_outer = f64::from(cone.outer_deg).to_radians().cos();
    let cos_inner = cone
        .inner_deg
        .filter(|&inner| inner < cone.outer_deg)
        .map(|inner| f64::from(inner).to_radians().cos())
        .filter(|&ci| ci > cos_outer && 1.0 / (ci - cos_outer) <= f64::from(f32::MAX));
    SpotEdges {
        cos_outer,
        cos_inner,
    }
}

fn dvec3(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0].into(), v[1].into(), v[2].into())
}

fn vec4(v: DVec3, w: f64) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w as f32]
}

/// The lowest and the highest power of d with a non-zero coefficient (0, 1 or 2).
/// The kernels divide by the polynomial only after factoring these out, so no
/// denominator can vanish or overflow: 1/(k_s d^s + …) near 0 and
/// r^q/(k_q + …) with r = 1/d far away.
pub fn attenuation_orders(a: &Attenuation) -> (u32, u32) {
    let Attenuation::Polynomial {
        constant,
        linear,
        quadratic,
    } = *a;
    let k = [constant, linear, quadratic];
    let lowest = k.iter().position(|&c| c != 0.0).unwrap_or(0) as u32;
    let highest = k.iter().rposition(|&c| c != 0.0).unwrap_or(0) as u32;
    (lowest, highest)
}

/// One light's constants in f64, before rounding to [`LightData`]: what the
/// f32 paths would use with exact arithmetic (kept for `bounds`, which needs both).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactLight {
    pub position: DVec3,
    /// Spot: the outer angle in degrees.
    pub outer_deg: f64,
    pub direction: DVec3,
    pub radiance: DVec3,
    /// constant, linear, quadratic
    pub attenuation: [f64; 3],
    /// cos(outer), 1 / (cos(inner) - cos(outer)) or 0, exponent
    pub cone: [f64; 3],
    pub kind: [u32; 4],
}

impl ExactLight {
    fn new(light: &crate::scene::Light) -> ExactLight {
        let radiance = dvec3(light.color) * f64::from(light.intensity);
        let none = ExactLight {
            position: DVec3::ZERO,
            outer_deg: 0.0,
            direction: DVec3::ZERO,
            radiance,
            attenuation: [0.0; 3],
            cone: [0.0; 3],
            kind: [LIGHT_DIRECTIONAL, CONE_HARD, 0, 0],
        };
        match &light.source {
            LightSource::Directional { direction } => ExactLight {
                direction: -dvec3(*direction).normalize(),
                ..none
            },
            LightSource::Point {
                position,
                attenuation,
            } => {
                let (lo, hi) = attenuation_orders(attenuation);
                ExactLight {
                    position: dvec3(*position),
                    attenuation: attenuation3(attenuation),
                    kind: [LIGHT_POINT, CONE_HARD, lo, hi],
                    ..none
                }
            }
            LightSource::Spot {
                position,
                direction,
                attenuation,
                cone,
            } => {
                let edges = spot_edges(cone);
                let (inv_width, profile) = match edges.cos_inner {
                    Some(ci) => (1.0 / (ci - edges.cos_outer), CONE_SMOOTH),
                    None => (0.0, CONE_HARD),
                };
                let (lo, hi) = attenuation_orders(attenuation);
                ExactLight {
                    position: dvec3(*position),
                    outer_deg: cone.outer_deg.into(),
                    direction: dvec3(*direction).normalize(),
                    radiance,
                    attenuation: attenuation3(attenuation),
                    cone: [edges.cos_outer, inv_width, cone.exponent.into()],
                    kind: [LIGHT_SPOT, profile, lo, hi],
                }
            }
        }
    }

    /// Rounded to f32: what the kernels read.
    pub fn packed(&self) -> LightData {
        let a = self.attenuation;
        let c = self.cone;
        LightData {
            position: vec4(self.position, self.outer_deg),
            direction: vec4(self.direction, 0.0),
            radiance: vec4(self.radiance, 0.0),
            attenuation: [a[0] as f32, a[1] as f32, a[2] as f32, 0.0],
            cone: [c[0] as f32, c[1] as f32, c[2] as f32, 0.0],
            kind: self.kind,
        }
    }
}

fn attenuation3(a: &Attenuation) -> [f64; 3] {
    let Attenuation::Polynomial {
        constant,
        linear,
        quadratic,
    } = *a;
    [constant.into(), linear.into(), quadratic.into()]
}

/// The scene as the f32 evaluators (cpu and gpu) see it: the same bytes for both.
#[derive(Debug, Clone, PartialEq)]
pub struct PackedScene {
    pub params: SceneParams,
    /// What the scene uses: selects the specialized kernel.
    pub features: Features,
    /// One entry per scene light, packed by kind (directional, point, spot), each
    /// kind in scene order.
    pub lights: Vec<LightData>,
    /// `lights` before rounding, in the same order.
    pub exact_lights: Vec<ExactLight>,
    /// `params.base` before rounding.
    pub exact_base: DVec3,
}

impl PackedScene {
    pub fn new(scene: &Scene) -> PackedScene {
        let m = &scene.material;
        let base = dvec3(m.emissive) + dvec3(scene.ambient) * dvec3(m.ambient);
        let (gamma, gamma_mode) = match scene.gamma {
            Gamma::Power { exponent, scale } => ([exponent, scale, 1.0, 0.0], GAMMA_POWER),
            Gamma::None => ([0.0, 0.0, 1.0, 0.0], GAMMA_NONE),
            Gamma::Srgb => ([0.0, 0.0, 1.0, 0.0], GAMMA_SRGB),
        };
        let specular_mode = match scene.specular_model {
            SpecularModel::Phong => SPECULAR_PHONG,
            SpecularModel::Blinn => SPECULAR_BLINN,
        };
        let mut params = SceneParams {
            camera: vec4(dvec3(scene.camera), 0.0),
            base: vec4(base, 0.0),
            diffuse: vec4(dvec3(m.diffuse), 0.0),
            specular: vec4(dvec3(m.specular), m.shininess.into()),
            gamma,
            modes: [
                specular_mode,
                gamma_mode,
                u32::try_from(scene.lights.len()).unwrap_or(u32::MAX),
                0,
            ],
            counts: [0; 4],
        };
        let mut exact_lights: Vec<ExactLight> = scene.lights.iter().map(ExactLight::new).collect();
        // Packed by kind (stable): the specialized kernels loop over each kind's
        // range, and the uber kernel walks the same order, so both sum alike.
        exact_lights.sort_by_key(|l| l.kind[0]);
        let lights: Vec<LightData> = exact_lights.iter().map(ExactLight::packed).collect();
        for kind in [LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT] {
            let n = lights.iter().filter(|l| l.kind[0] == kind).count();
            params.counts[kind as usize] = u32::try_from(n).unwrap_or(u32::MAX);
        }
        let features = Features::from_packed(scene, &params);
        PackedScene {
            params,
            features,
            lights,
            exact_lights,
            exact_base: base,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attenuation_orders_name_the_lowest_and_highest_nonzero_powers() {
        let a = |constant, linear, quadratic| Attenuation::Polynomial {
            constant,
            linear,
            quadratic,
        };
        assert_eq!(attenuation_orders(&a(1.0, 0.0, 0.0)), (0, 0));
        assert_eq!(attenuation_orders(&a(1.0, 0.1, 0.01)), (0, 2));
        assert_eq!(attenuation_orders(&a(0.0, 0.0, 1.0)), (2, 2));
        assert_eq!(attenuation_orders(&a(0.0, 1.0, 0.0)), (1, 1));
        assert_eq!(attenuation_orders(&a(1.0, 1.0, 0.0)), (0, 1));
    }

    #[test]
    fn cone_edges_follow_inner_and_outer() {
        let cone = |outer_deg, inner_deg| SpotCone {
            outer_deg,
            inner_deg,
            exponent: 0.0,
        };
        let hard = spot_edges(&cone(30.0, None));
        assert_eq!(hard.cos_outer, 30f64.to_radians().cos());
        assert_eq!(hard.cos_inner, None);
        // inner >= outer is a hard cone.
        assert_eq!(spot_edges(&cone(30.0, Some(30.0))).cos_inner, None);
        assert_eq!(spot_edges(&cone(30.0, Some(40.0))).cos_inner, None);
        assert_eq!(
            spot_edges(&cone(30.0, Some(25.0))).cos_inner,
            Some(25f64.to_radians().cos())
        );
        // Distinct f32 angles whose f64 cosines coincide (both round to 1.0) are hard.
        assert_eq!(spot_edges(&cone(1e-9, Some(0.0))).cos_inner, None);
    }
}
