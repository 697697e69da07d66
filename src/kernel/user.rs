//! A user's WGSL light function: the interface's Rust mirror
//! (`shaders/user_types.wgsl`), its packing from a scene, and reading the user's
//! file, checked by naga before any device work so that a mistake names the
//! user's own line and column, or the missing or misdeclared function.

use bytemuck::{Pod, Zeroable};

use crate::error::{Error, Result};
use crate::kernel::wgsl;
use crate::scene::cone::spot_edges;
use crate::scene::{Attenuation, LightSource, Scene, SpecularModel};

/// `UserLight.kind.z` codes (shaders/user_types.wgsl).
pub const USER_POLYNOMIAL: u32 = 0;
pub const USER_INVERSE_SQUARE: u32 = 1;
pub const USER_WINDOWED: u32 = 2;
pub const USER_THREEJS: u32 = 3;

/// `UserLight` in shaders/user_types.wgsl, field for field.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct UserLight {
    pub position: [f32; 4],
    pub direction: [f32; 4],
    pub radiance: [f32; 4],
    pub attenuation: [f32; 4],
    pub cone: [f32; 4],
    pub spot: [f32; 4],
    pub kind: [u32; 4],
}

/// `UserMaterial` in shaders/user_types.wgsl, field for field.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct UserMaterial {
    pub ambient: [f32; 4],
    pub diffuse: [f32; 4],
    pub specular: [f32; 4],
    pub emissive: [f32; 4],
    pub model: [u32; 4],
}

/// `v` normalized in f64 and rounded, as `PackedScene` packs the kernels' own
/// directions (a scene's directions are non-zero: the parser refuses zero).
fn unit(v: [f32; 3]) -> [f32; 4] {
    let u = glam::DVec3::from(v.map(f64::from)).normalize();
    [u.x as f32, u.y as f32, u.z as f32, 0.0]
}

fn xyz0(v: [f32; 3]) -> [f32; 4] {
    [v[0], v[1], v[2], 0.0]
}

/// The model code and the four numbers of `UserLight.attenuation`.
fn attenuation(a: &Attenuation) -> (u32, [f32; 4]) {
    match *a {
        Attenuation::Polynomial {
            constant,
            linear,
            quadratic,
        } => (USER_POLYNOMIAL, [constant, linear, quadratic, 0.0]),
        Attenuation::InverseSquare { range } => {
            (USER_INVERSE_SQUARE, [range.unwrap_or(0.0), 0.0, 0.0, 0.0])
        }
        Attenuation::Windowed { range } => (USER_WINDOWED, [range, 0.0, 0.0, 0.0]),
        Attenuation::ThreeJs { distance, decay } => (USER_THREEJS, [distance, decay, 0.0, 0.0]),
    }
}

/// The scene's lights in the kernels' order (directional, point, spot; each kind
/// in scene order), as the user's function receives them.
pub fn user_lights(scene: &Scene) -> Vec<UserLight> {
    let mut lights: Vec<UserLight> = scene
        .lights
        .iter()
        .map(|l| {
            let radiance = l.color.map(|c| c * l.intensity);
            let mut u = UserLight {
                radiance: [radiance[0], radiance[1], radiance[2], 0.0],
                ..UserLight::zeroed()
            };
            match &l.source {
                LightSource::Directional { direction } => {
                    u.direction = unit(*direction);
                    u.kind[0] = 0;
                }
                LightSource::Point {
                    position,
                    attenuation: a,
                } => {
                    u.position = xyz0(*position);
                    (u.kind[2], u.attenuation) = attenuation(a);
                    u.kind[0] = 1;
                }
                LightSource::Spot {
                    position,
                    direction,
                    attenuation: a,
                    cone,
                } => {
                    let edges = spot_edges(cone);
                    let inner = cone.inner_deg.unwrap_or(cone.outer_deg);
                    u.position = xyz0(*position);
                    u.direction = unit(*direction);
                    (u.kind[2], u.attenuation) = attenuation(a);
                    u.cone = [
                        cone.outer_deg,
                        inner,
                        edges.cos_outer as f32,
                        f64::from(inner).to_radians().cos() as f32,
                    ];
                    u.spot = [cone.exponent, cone.min_width, 0.0, 0.0];
                    u.kind[0] = 2;
                    u.kind[1] = edges.profile as u32;
                }
            }
            u
        })
        .collect();
    lights.sort_by_key(|l| l.kind[0]);
    lights
}

pub fn user_material(scene: &Scene) -> UserMaterial {
    let m = &scene.material;
    UserMaterial {
        ambient: xyz0(m.ambient),
        diffuse: xyz0(m.diffuse),
        specular: [m.specular[0], m.specular[1], m.specular[2], m.shininess],
        emissive: xyz0(m.emissive),
        model: [
            match scene.specular_model {
                SpecularModel::Phong => 0,
                SpecularModel::Blinn => 1,
            },
            0,
            0,
            0,
        ],
    }
}

/// A user's light function, checked and assembled into the harness module.
#[derive(Debug, Clone)]
pub struct LightFn {
    /// The file, for messages.
    pub path: String,
    /// The whole module: [`wgsl::USER_PREFIX`], the user's text, the harness.
    pub source: String,
}

impl LightFn {
    /// Reads and checks `path`: naga must parse and validate the assembled
    /// module (an error names the user's line and column), and `user_light` must
    /// have the interface's signature. Bad input (exit 2) otherwise.
    pub fn load(path: &std::path::Path) -> Result<LightFn> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(&label, e))?;
        LightFn::from_source(&text, &label)
    }

    /// As [`LightFn::load`], from the text itself; `label` names it in errors.
    pub fn from_source(text: &str, label: &str) -> Result<LightFn> {
        // The user's file after the interface alone first: its own mistakes, and
        // a missing `user_light`, before the harness that calls it.
        let own = format!("{}\n{text}\n", wgsl::USER_PREFIX);
        // The user's line 1 is this line of the assembled module.
        let first = wgsl::USER_PREFIX.lines().count() + 2;
        let last = first + text.lines().count().max(1) - 1;
        let place = |loc: Option<naga::SourceLocation>| match loc {
            Some(l) if (first..=last).contains(&(l.line_number as usize)) => format!(
                "line {}, column {}",
                l.line_number as usize + 1 - first,
                l.line_position
            ),
            _ => "the file as a whole".to_string(),
        };
        let parse = |source: &str| {
            naga::front::wgsl::parse_str(source)
                .map_err(|e| Error::input(label, place(e.location(source)), one_line(e.message())))
        };
        let module = parse(&own)?;
        check_signature(&module).map_err(|m| Error::input(label, wgsl::USER_FUNCTION, m))?;
        let source = format!("{own}{}", wgsl::USER_HARNESS);
        let module = parse(&source)?;
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .map_err(|e| {
            Error::input(
                label,
                place(e.location(&source)),
                one_line(&e.emit_to_string(&source)),
            )
        })?;
        Ok(LightFn {
            path: label.to_string(),
            source,
        })
    }
}

/// The first line of a multi-line message, trimmed.
fn one_line(s: &str) -> String {
    s.lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .unwrap_or("")
        .trim_start_matches("error: ")
        .to_string()
}

/// `fn user_light(light: UserLight, material: UserMaterial, p: vec3<f32>,
/// n: vec3<f32>, v: vec3<f32>) -> vec3<f32>`, or what is wrong with it.
fn check_signature(module: &naga::Module) -> std::result::Result<(), String> {
    let want = "fn user_light(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32>";
    let Some((_, f)) = module
        .functions
        .iter()
        .find(|(_, f)| f.name.as_deref() == Some(wgsl::USER_FUNCTION))
    else {
        let near: Vec<&str> = module
            .functions
            .iter()
            .filter_map(|(_, f)| f.name.as_deref())
            .filter(|n| n.contains("light") && n.contains("user") || n.starts_with("user"))
            .collect();
        let hint = near
            .first()
            .map_or(String::new(), |n| format!(" (there is a `{n}`)"));
        return Err(format!(
            "the file defines no `user_light`{hint}; expected {want}"
        ));
    };
    let is_named =
        |ty: naga::Handle<naga::Type>, name: &str| module.types[ty].name.as_deref() == Some(name);
    let is_vec3f = |ty: naga::Handle<naga::Type>| {
        matches!(
            module.types[ty].inner,
            naga::TypeInner::Vector {
                size: naga::VectorSize::Tri,
                scalar: naga::Scalar::F32,
            }
        )
    };
    let args = &f.arguments;
    let ok = args.len() == 5
        && is_named(args[0].ty, "UserLight")
        && is_named(args[1].ty, "UserMaterial")
        && args[2..].iter().all(|a| is_vec3f(a.ty))
        && f.result.as_ref().is_some_and(|r| is_vec3f(r.ty));
    if ok {
        Ok(())
    } else {
        Err(format!("has another signature; expected {want}"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LECTURE: &str = "fn user_light(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {\n    return vec3<f32>(0.0);\n}\n";

    fn err(text: &str) -> String {
        LightFn::from_source(text, "f.wgsl")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn a_correct_function_assembles() {
        let f = LightFn::from_source(LECTURE, "f.wgsl").unwrap();
        assert!(f.source.contains(wgsl::USER_ENTRY));
    }

    #[test]
    fn errors_name_the_users_line_and_column() {
        let e = err("fn user_light(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {\n    return vec3<f32>(0.0) +;\n}\n");
        assert!(e.starts_with("f.wgsl: line 2, column "), "{e}");
        let e = err("fn user_lite(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {\n    return vec3<f32>(0.0);\n}\n");
        assert!(
            e.starts_with("f.wgsl: user_light: the file defines no `user_light`"),
            "{e}"
        );
        let e =
            err("fn user_light(light: UserLight, p: vec3<f32>) -> vec3<f32> {\n    return p;\n}\n");
        assert!(
            e.contains("has another signature; expected fn user_light("),
            "{e}"
        );
        // A validation error (a type mismatch) also points into the user's file.
        let e = err("fn user_light(light: UserLight, material: UserMaterial, p: vec3<f32>, n: vec3<f32>, v: vec3<f32>) -> vec3<f32> {\n    let x: f32 = 1u;\n    return vec3<f32>(x);\n}\n");
        assert!(e.starts_with("f.wgsl: line 2, column "), "{e}");
    }
}
