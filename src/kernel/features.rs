//! What a scene uses, so that a specialized kernel contains only that code.
//!
//! [`Features::of`] (in `pack`, from the packed scene) reads a scene; [`Features::overrides`] turns it into the WGSL
//! `override` values of `shaders/features.wgsl`, which naga substitutes before
//! code generation. The overrides' defaults are the uber kernel: one loop over all
//! lights with a runtime branch on kind, and every model read at run time.

use crate::kernel::layout::*;
use crate::scene::cone::spot_edges;
use crate::scene::{Attenuation, Gamma, LightSource, Scene, SpecularModel};

/// Which kernel evaluates a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Kernel {
    /// One loop over every light, branching on its kind at run time; every feature
    /// compiled in. The baseline.
    Uber,
    /// Compiled for the scene's [`Features`]: a loop per light kind present and
    /// nothing the scene does not use.
    #[default]
    Specialized,
}

impl Kernel {
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Uber => "uber",
            Kernel::Specialized => "specialized",
        }
    }
}

/// How a kernel evaluates the formulas: the accuracy/speed trade-off (mirrors the
/// `NUMERICS` override and `NUMERICS_*` in types.wgsl).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub enum Numerics {
    /// The stable forms: scaled lengths, attenuation factored by its lowest and
    /// highest powers, cone tests on f64 cosines. Right for every finite input.
    #[default]
    Precise,
    /// The lecture's formulas as written: `length`, `w / d`, 1/(k0 + k1 d + k2 d²),
    /// the cone test on `degrees(acos(dot))` (clamped).
    Lecture,
    /// One `inverseSqrt` per vector, Horner attenuation with one division, pow as
    /// exp2(e·log2 x), gamma by a polynomial log2/exp2; no range handling.
    Fast,
    /// Precise, with a compensated (Kahan) sum over lights.
    Compensated,
}

impl Numerics {
    pub const ALL: [Numerics; 4] = [
        Numerics::Precise,
        Numerics::Lecture,
        Numerics::Fast,
        Numerics::Compensated,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Numerics::Precise => "precise",
            Numerics::Lecture => "lecture",
            Numerics::Fast => "fast",
            Numerics::Compensated => "compensated",
        }
    }

    /// The `NUMERICS` override value.
    pub fn code(self) -> u32 {
        match self {
            Numerics::Precise => NUMERICS_PRECISE,
            Numerics::Lecture => NUMERICS_LECTURE,
            Numerics::Fast => NUMERICS_FAST,
            Numerics::Compensated => NUMERICS_COMPENSATED,
        }
    }

    /// Whether the per-vertex kernel reads its normals as f16 (8 bytes a vertex
    /// instead of 16): the fast variant's. (Per texel the G-buffer's normal format
    /// is chosen separately.)
    pub fn f16_vertex_normals(self) -> bool {
        self == Numerics::Fast
    }

    /// Whether the variant claims every finite input. The others are bounded only
    /// where their intermediates stay finite, normal f32 (see `bounds`).
    pub fn full_range(self) -> bool {
        matches!(self, Numerics::Precise | Numerics::Compensated)
    }
}

/// A kernel shape and its numerics: what one pipeline (or CPU instantiation) runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Variant {
    pub kernel: Kernel,
    pub numerics: Numerics,
}

impl Variant {
    pub fn new(kernel: Kernel, numerics: Numerics) -> Variant {
        Variant { kernel, numerics }
    }

    /// e.g. `specialized/precise`.
    pub fn name(self) -> String {
        format!("{}/{}", self.kernel.name(), self.numerics.name())
    }
}

impl From<Kernel> for Variant {
    fn from(kernel: Kernel) -> Variant {
        Variant::new(kernel, Numerics::Precise)
    }
}

/// `lighting.wgsl`'s `whole_exponent`: e as a whole number in 1..=`MAX_WHOLE_POWER`,
/// else 0. A specialized kernel gets it as `SPECULAR_POWER`; the uber kernel
/// evaluates it at run time, so both raise the same exponents the same way.
pub fn whole_exponent(e: f32) -> u32 {
    if (1.0..=MAX_WHOLE_POWER).contains(&e) && e.fract() == 0.0 {
        e as u32
    } else {
        0
    }
}

/// The code paths a scene needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Features {
    pub directional: bool,
    pub point: bool,
    pub spot: bool,
    /// The spot edge profiles in use, indexed by `CONE_*` (hard, smoothstep,
    /// linear, squared).
    pub spot_profiles: [bool; 4],
    /// Some spot light has a non-zero GL_SPOT_EXPONENT.
    pub spot_exponent: bool,
    /// Some point or spot light has a polynomial attenuation other than (1, 0, 0).
    pub attenuation: bool,
    /// Some point or spot light has a polynomial attenuation of (1, 0, 0): 1 everywhere.
    pub unit_attenuation: bool,
    /// Some point or spot light has a windowed model (glTF, Filament, Bevy, three.js).
    pub windowed: bool,
    /// The polynomial's orders (`LightData.kind.w`) that every point and spot
    /// light with a polynomial attenuation shares, else `ORDERS_RUNTIME`.
    pub attenuation_orders: u32,
    /// The material's specular color is non-zero (else no specular term, no pow).
    pub specular: bool,
    pub specular_model: SpecularModel,
    /// `GAMMA_POWER`, `GAMMA_SRGB` or `GAMMA_SKIP` (none, or exponent 1 and scale 1).
    pub gamma: u32,
    /// emissive + ambient·material.ambient is non-zero.
    pub base: bool,
    /// Lights of each kind (directional, point, spot): the loop bounds.
    pub counts: [u32; 3],
    /// The material's shininess where it is a whole number in
    /// 1..=`MAX_WHOLE_POWER` (raised by binary powering), else 0.
    pub specular_power: u32,
    /// At most `UNIFORM_LIGHT_CAPACITY` lights: read them from the uniform array.
    pub uniform_lights: bool,
    /// The scene has a model matrix (per-vertex kernels transform their inputs).
    pub model_matrix: bool,
}

impl Features {
    /// From the scene and its packed constants (`base` as uploaded, in f32).
    pub(crate) fn from_packed(scene: &Scene, params: &SceneParams) -> Features {
        let specular = scene.material.specular.iter().any(|&c| c != 0.0);
        let mut f = Features {
            directional: false,
            point: false,
            spot: false,
            spot_profiles: [false; 4],
            spot_exponent: false,
            attenuation: false,
            unit_attenuation: false,
            windowed: false,
            attenuation_orders: ORDERS_RUNTIME,
            specular,
            specular_model: scene.specular_model,
            // The uploaded f32 exponent, which the uber kernel tests; without a
            // specular term none, so the shininess makes no second kernel.
            specular_power: if specular {
                whole_exponent(params.specular[3])
            } else {
                0
            },
            gamma: match scene.gamma {
                Gamma::Power { exponent, scale } if exponent == 1.0 && scale == 1.0 => GAMMA_SKIP,
                Gamma::None => GAMMA_SKIP,
                Gamma::Power { .. } => GAMMA_POWER,
                Gamma::Srgb => GAMMA_SRGB,
            },
            // What is uploaded, so "zero" means the f32 value is 0.
            base: params.base[..3].iter().any(|&c| c != 0.0),
            counts: [params.counts[0], params.counts[1], params.counts[2]],
            uniform_lights: scene.lights.len() <= UNIFORM_LIGHT_CAPACITY,
            model_matrix: scene.model_matrix.is_some(),
        };
        let mut orders: Vec<u32> = Vec::new();
        let mut note = |a: &Attenuation| match *a {
            Attenuation::Polynomial {
                constant,
                linear,
                quadratic,
            } => {
                let o = packed_orders(a);
                if !orders.contains(&o) {
                    orders.push(o);
                }
                if (constant, linear, quadratic) == (1.0, 0.0, 0.0) {
                    f.unit_attenuation = true;
                } else {
                    f.attenuation = true;
                }
            }
            _ => f.windowed = true,
        };
        let mut profiles = [false; 4];
        let mut exponent = false;
        let (mut directional, mut point, mut spot) = (false, false, false);
        for light in &scene.lights {
            match &light.source {
                LightSource::Directional { .. } => directional = true,
                LightSource::Point { attenuation, .. } => {
                    point = true;
                    note(attenuation);
                }
                LightSource::Spot {
                    attenuation, cone, ..
                } => {
                    spot = true;
                    note(attenuation);
                    profiles[spot_edges(cone).profile as usize] = true;
                    exponent |= cone.exponent != 0.0;
                }
            }
        }
        f.directional = directional;
        f.point = point;
        f.spot = spot;
        f.spot_profiles = profiles;
        f.spot_exponent = exponent;
        if let [one] = orders[..] {
            f.attenuation_orders = one;
        }
        f
    }

    /// The `ATTENUATION_MODEL` override: the one model every positioned light
    /// uses, `ATTENUATION_SKIP` where all are 1, else `ATTENUATION_RUNTIME`.
    pub fn attenuation_model(&self) -> u32 {
        match (self.attenuation, self.windowed, self.unit_attenuation) {
            (false, false, _) => ATTENUATION_SKIP,
            (true, false, _) => ATTENUATION_POLYNOMIAL,
            (false, true, false) => ATTENUATION_WINDOWED,
            _ => ATTENUATION_RUNTIME,
        }
    }

    /// The `SPOT_PROFILE` override: the one profile every spot uses, else
    /// `CONE_RUNTIME`.
    pub fn spot_profile(&self) -> u32 {
        let used: Vec<u32> = (0..4).filter(|&i| self.spot_profiles[i as usize]).collect();
        match used[..] {
            [one] => one,
            [] => CONE_HARD,
            _ => CONE_RUNTIME,
        }
    }

    /// The `override` values (name, value) that compile this scene's kernel.
    pub fn overrides(&self) -> Vec<(&'static str, f64)> {
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        vec![
            ("SPECIALIZED", 1.0),
            ("HAS_DIRECTIONAL", b(self.directional)),
            ("HAS_POINT", b(self.point)),
            ("HAS_SPOT", b(self.spot)),
            ("SPOT_PROFILE", f64::from(self.spot_profile())),
            ("SPOT_EXPONENT", b(self.spot_exponent)),
            ("ATTENUATION_MODEL", f64::from(self.attenuation_model())),
            ("ATTENUATION_ORDERS", f64::from(self.attenuation_orders)),
            ("SPECULAR", b(self.specular)),
            ("BASE", b(self.base)),
            (
                "SPECULAR_MODEL",
                f64::from(match self.specular_model {
                    SpecularModel::Phong => SPECULAR_PHONG,
                    SpecularModel::Blinn => SPECULAR_BLINN,
                }),
            ),
            ("SPECULAR_POWER", f64::from(self.specular_power)),
            ("GAMMA_MODE", f64::from(self.gamma)),
            ("UNIFORM_LIGHTS", b(self.uniform_lights)),
            ("HAS_MODEL_MATRIX", b(self.model_matrix)),
            ("N_DIRECTIONAL", f64::from(self.counts[0])),
            ("N_POINT", f64::from(self.counts[1])),
            ("N_SPOT", f64::from(self.counts[2])),
        ]
    }

    /// One line for reports, e.g. `point+spot(smooth) attenuation specular:phong gamma:power`.
    pub fn describe(&self) -> String {
        let mut kinds = Vec::new();
        if self.directional {
            kinds.push("directional".to_string());
        }
        if self.point {
            kinds.push("point".into());
        }
        if self.spot {
            let mut profiles: Vec<&str> = ["hard", "smooth", "linear", "squared"]
                .into_iter()
                .zip(self.spot_profiles)
                .filter_map(|(name, used)| used.then_some(name))
                .collect();
            if self.spot_exponent {
                profiles.push("exponent");
            }
            kinds.push(format!("spot({})", profiles.join(",")));
        }
        let mut s = if kinds.is_empty() {
            "no lights".to_string()
        } else {
            kinds.join("+")
        };
        if self.attenuation {
            s.push_str(" attenuation");
        }
        if self.windowed {
            s.push_str(" windowed");
        }
        if self.specular {
            s.push_str(match self.specular_model {
                SpecularModel::Phong => " specular:phong",
                SpecularModel::Blinn => " specular:blinn",
            });
            if self.specular_power > 0 {
                s.push_str(&format!("^{}", self.specular_power));
            }
        }
        s.push_str(match self.gamma {
            GAMMA_POWER => " gamma:power",
            GAMMA_SRGB => " gamma:srgb",
            _ => " gamma:skip",
        });
        if !self.base {
            s.push_str(" no-ambient");
        }
        let [d, p, sp] = self.counts;
        s.push_str(&format!(" lights:{d}/{p}/{sp}"));
        if self.uniform_lights {
            s.push_str(" uniform");
        }
        if self.model_matrix {
            s.push_str(" model");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin::default_scene;

    #[test]
    fn default_scene_uses_everything_but_the_exponent() {
        let f = Features::of(&default_scene());
        assert!(f.directional && f.point && f.spot);
        assert_eq!(f.spot_profiles, [true, true, false, false]);
        assert_eq!(f.spot_profile(), CONE_RUNTIME);
        assert!(!f.spot_exponent && f.attenuation && f.specular && f.base);
        assert_eq!(f.gamma, GAMMA_POWER);
    }

    #[test]
    fn trivial_parts_are_left_out() {
        let s = Scene::from_json(
            r#"{"material":{"specular":[0,0,0]},"gamma":{"exponent":1,"scale":1},
                "lights":[{"kind":"point","position":[0,0,1]}]}"#,
            "s.json",
        )
        .unwrap();
        let f = Features::of(&s);
        assert!(f.point && !f.directional && !f.spot);
        assert!(!f.attenuation && !f.windowed && !f.specular && !f.base);
        assert_eq!(f.attenuation_model(), ATTENUATION_SKIP);
        assert_eq!(f.gamma, GAMMA_SKIP);
        assert_eq!(
            f.describe(),
            "point gamma:skip no-ambient lights:0/1/0 uniform"
        );
    }

    fn orders_of(lights: &str) -> u32 {
        let json = format!(r#"{{"lights":[{lights}]}}"#);
        Features::of(&Scene::from_json(&json, "s.json").unwrap()).attenuation_orders
    }

    #[test]
    fn shared_polynomial_orders_are_compiled_in_and_mixed_ones_read_per_light() {
        let near_far = r#"{"kind":"point","position":[0,0,1],"attenuation":{"constant":1,"linear":0.1,"quadratic":0.01}}"#;
        let quadratic = r#"{"kind":"spot","position":[0,0,1],"direction":[0,0,-1],"outer_deg":30,"attenuation":{"constant":0,"linear":0,"quadratic":2}}"#;
        let unit = r#"{"kind":"point","position":[1,0,1]}"#;
        let windowed =
            r#"{"kind":"point","position":[1,0,1],"attenuation":{"model":"windowed","range":4}}"#;
        let directional = r#"{"kind":"directional","direction":[0,0,-1]}"#;
        // lowest | highest << 2, as LightData.kind.w
        assert_eq!(orders_of(&format!("{near_far},{near_far}")), 2 << 2);
        assert_eq!(orders_of(&format!("{near_far},{directional}")), 2 << 2);
        assert_eq!(orders_of(quadratic), 2 | 2 << 2);
        assert_eq!(orders_of(unit), 0);
        // The windowed model has no orders: it does not mix.
        assert_eq!(orders_of(&format!("{near_far},{windowed}")), 2 << 2);
        assert_eq!(
            orders_of(&format!("{near_far},{quadratic}")),
            ORDERS_RUNTIME
        );
        assert_eq!(orders_of(&format!("{near_far},{unit}")), ORDERS_RUNTIME);
        assert_eq!(orders_of(directional), ORDERS_RUNTIME);
        assert_eq!(orders_of(windowed), ORDERS_RUNTIME);
    }
}
