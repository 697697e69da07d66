//! What the lighting model derives from a scene once, on the CPU, in f64: the
//! cone edges (shared by every evaluator, so all agree on which cones are hard) and
//! the packed per-light constants the f32 paths consume.

use glam::{DMat3, DVec3};

use crate::kernel::features::Features;
use crate::kernel::layout::*;
use crate::scene::cone::spot_edges;
use crate::scene::transform::normal_matrix;
use crate::scene::{Attenuation, Gamma, LightSource, Scene, SpecularModel};

fn dvec3(v: [f32; 3]) -> DVec3 {
    DVec3::new(v[0].into(), v[1].into(), v[2].into())
}

fn vec4(v: DVec3, w: f64) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w as f32]
}

/// The packed attenuation constants in f64 (see `LightData::attenuation`) and the
/// `ATTENUATION_*` model.
pub fn attenuation_constants(a: &Attenuation) -> ([f64; 4], u32) {
    match (*a, a.window_form()) {
        (
            Attenuation::Polynomial {
                constant,
                linear,
                quadratic,
            },
            _,
        ) => (
            [constant.into(), linear.into(), quadratic.into(), 0.0],
            ATTENUATION_POLYNOMIAL,
        ),
        (_, Some(w)) => (
            [
                w.range.map_or(0.0, |r| 1.0 / r),
                w.decay,
                if w.floor > 0.0 {
                    1.0 / w.floor
                } else {
                    // +inf: min() leaves 1/d² as it is, overflow included.
                    f64::INFINITY
                },
                w.window_power.into(),
            ],
            ATTENUATION_WINDOWED,
        ),
        (_, None) => unreachable!("every model but the polynomial has a window form"),
    }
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
    /// As `LightData::attenuation`.
    pub attenuation: [f64; 4],
    /// cos(outer), the edge scale (`SpotEdges::scale`), exponent
    pub cone: [f64; 3],
    pub kind: [u32; 4],
}

/// The kind code a light is packed under (`LIGHT_*`): lights are packed by it,
/// stably.
pub fn kind_order(source: &crate::scene::LightSource) -> u32 {
    match source {
        crate::scene::LightSource::Directional { .. } => LIGHT_DIRECTIONAL,
        crate::scene::LightSource::Point { .. } => LIGHT_POINT,
        crate::scene::LightSource::Spot { .. } => LIGHT_SPOT,
    }
}

impl ExactLight {
    fn new(light: &crate::scene::Light) -> ExactLight {
        let radiance = dvec3(light.color) * f64::from(light.intensity);
        let none = ExactLight {
            position: DVec3::ZERO,
            outer_deg: 0.0,
            direction: DVec3::ZERO,
            radiance,
            attenuation: [0.0; 4],
            cone: [0.0; 3],
            kind: [LIGHT_DIRECTIONAL, CONE_HARD, ATTENUATION_POLYNOMIAL, 0],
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
                let (k, model) = attenuation_constants(attenuation);
                ExactLight {
                    position: dvec3(*position),
                    attenuation: k,
                    kind: [LIGHT_POINT, CONE_HARD, model, packed_orders(attenuation)],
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
                let (k, model) = attenuation_constants(attenuation);
                ExactLight {
                    position: dvec3(*position),
                    outer_deg: cone.outer_deg.into(),
                    direction: dvec3(*direction).normalize(),
                    radiance,
                    attenuation: k,
                    cone: [edges.cos_outer, edges.scale, cone.exponent.into()],
                    kind: [
                        LIGHT_SPOT,
                        edges.profile as u32,
                        model,
                        packed_orders(attenuation),
                    ],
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
            attenuation: a.map(|x| x as f32),
            cone: [c[0] as f32, c[1] as f32, c[2] as f32, 0.0],
            kind: self.kind,
        }
    }
}

/// The orders packed in `kind.w`: (lowest, highest).
pub fn unpack_orders(w: u32) -> [u32; 2] {
    [w & 3, w >> 2]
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
    /// The normal matrix before rounding (with a model matrix).
    pub exact_normal_matrix: Option<DMat3>,
}

impl Features {
    /// The features of a scene: those of its packed constants ([`PackedScene::features`]),
    /// since `base` is judged as uploaded, in f32.
    pub fn of(scene: &Scene) -> Features {
        PackedScene::new(scene).features
    }
}

impl PackedScene {
    pub fn new(scene: &Scene) -> PackedScene {
        let m = &scene.material;
        let base = dvec3(m.emissive) + dvec3(scene.ambient) * dvec3(m.ambient);
        let exposure = scene.exposure_scale();
        let (gamma, gamma_mode) = match scene.gamma {
            Gamma::Power { exponent, scale } => ([exponent, scale, 1.0, exposure], GAMMA_POWER),
            Gamma::None => ([0.0, 0.0, 1.0, exposure], GAMMA_NONE),
            Gamma::Srgb => ([0.0, 0.0, 1.0, exposure], GAMMA_SRGB),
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
            model_x: [1.0, 0.0, 0.0, 0.0],
            model_y: [0.0, 1.0, 0.0, 0.0],
            model_z: [0.0, 0.0, 1.0, 0.0],
            model_w: [0.0, 0.0, 0.0, 1.0],
            normal_x: [1.0, 0.0, 0.0, 0.0],
            normal_y: [0.0, 1.0, 0.0, 0.0],
            normal_z: [0.0, 0.0, 1.0, 0.0],
        };
        let exact_normal_matrix = scene.model_matrix.map(|m| {
            let n = normal_matrix(&m);
            params.model_x = [m[0], m[1], m[2], 0.0];
            params.model_y = [m[4], m[5], m[6], 0.0];
            params.model_z = [m[8], m[9], m[10], 0.0];
            params.model_w = [m[12], m[13], m[14], 1.0];
            params.normal_x = vec4(n.x_axis, 0.0);
            params.normal_y = vec4(n.y_axis, 0.0);
            params.normal_z = vec4(n.z_axis, 0.0);
            n
        });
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
            exact_normal_matrix,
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
}
