//! Reading scene files, with field paths in every error.
//!
//! The JSON is walked by hand rather than through `#[derive(Deserialize)]` so that
//! every error names the exact field (`lights[2].attenuation.quadratic`), including
//! inside tagged variants, where serde's derived errors lose the path. Every number
//! is rounded to f32 when read, for every backend (the reference widens those f32
//! values to f64), so measured differences are the evaluators' alone.

use std::path::Path;

use serde_json::{Map, Value};

use crate::error::{clip, Error, Result};
use crate::scene::preset::{PresetModels, DEFAULT_RANGE};
use crate::scene::Preset;
use crate::scene::*;

impl Scene {
    /// Reads and validates a scene file. Errors name the file and the field.
    pub fn from_file(path: &Path) -> Result<Scene> {
        Scene::from_file_with_preset(path, None)
    }

    /// Parses and validates scene JSON; `file` is the name used in error messages.
    pub fn from_json(text: &str, file: &str) -> Result<Scene> {
        Scene::from_json_with_preset(text, file, None)
    }

    /// As [`Scene::from_json`], with `preset` (when given) in place of the file's
    /// `preset` field: the same scene the way another system would evaluate it.
    pub fn from_json_with_preset(text: &str, file: &str, preset: Option<Preset>) -> Result<Scene> {
        Scene::from_value(&json_value(text, file)?, file, preset)
    }

    /// A scene file's JSON, before validation (to merge imported lights into it).
    pub fn json_of_file(path: &Path) -> Result<Value> {
        let label = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| Error::io(&label, e))?;
        let text = String::from_utf8(bytes)
            .map_err(|e| Error::input(&label, "", format!("not valid UTF-8 ({e})")))?;
        json_value(&text, &label)
    }

    /// Validates scene JSON already parsed; `file` names it in errors.
    pub fn from_value(value: &Value, file: &str, preset: Option<Preset>) -> Result<Scene> {
        parse_scene(value, preset).map_err(|e| Error::input(file, e.path, e.message))
    }

    /// As [`Scene::from_file`], with `preset` in place of the file's.
    pub fn from_file_with_preset(path: &Path, preset: Option<Preset>) -> Result<Scene> {
        Scene::from_value(
            &Scene::json_of_file(path)?,
            &path.display().to_string(),
            preset,
        )
    }
}

impl Scene {
    /// As [`Scene::from_json`], with `origin` subtracted in f64 from every position
    /// (camera, look_at, point and spot light positions) before the values are
    /// rounded to f32: a scene far from the origin keeps its local precision.
    pub fn from_json_relative_to(text: &str, file: &str, origin: [f64; 3]) -> Result<Scene> {
        let mut value = json_value(text, file)?;
        shift_positions(&mut value, origin);
        Scene::from_value(&value, file, None)
    }

    /// The camera position as written, in f64 (the origin of camera-relative
    /// rebasing); `[0, 0, 0]` when absent or malformed (parsing reports the latter).
    pub fn camera_in_json(text: &str) -> [f64; 3] {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        serde_json::from_str::<Value>(text)
            .ok()
            .and_then(|v| numbers3(v.get("camera")?))
            .unwrap_or([0.0; 3])
    }
}

fn numbers3(v: &Value) -> Option<[f64; 3]> {
    let a = v.as_array()?;
    if a.len() < 3 {
        return None;
    }
    Some([a[0].as_f64()?, a[1].as_f64()?, a[2].as_f64()?])
}

/// Subtracts `origin` from the position fields that are well-formed; anything else
/// is left for `parse_scene` to report.
fn shift_positions(value: &mut Value, origin: [f64; 3]) {
    let shift = |v: &mut Value| {
        let Some(items) = v.as_array_mut() else {
            return;
        };
        if items.len() < 3 || items.iter().take(3).any(|x| !x.is_number()) {
            return;
        }
        for (c, item) in items.iter_mut().take(3).enumerate() {
            let x = item.as_f64().unwrap_or(0.0) - origin[c];
            if let Some(n) = serde_json::Number::from_f64(x) {
                *item = Value::Number(n);
            }
        }
    };
    let Some(root) = value.as_object_mut() else {
        return;
    };
    for key in ["camera", "look_at"] {
        if let Some(v) = root.get_mut(key) {
            shift(v);
        }
    }
    if let Some(Value::Array(lights)) = root.get_mut("lights") {
        for light in lights {
            let positioned = matches!(
                light.get("kind").and_then(Value::as_str),
                Some("point" | "spot")
            );
            if let (true, Some(p)) = (positioned, light.get_mut("position")) {
                shift(p);
            }
        }
    }
}

/// Scene-file text as JSON (a UTF-8 BOM allowed); syntax errors name the line.
fn json_value(text: &str, file: &str) -> Result<Value> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    serde_json::from_str(text).map_err(|e| json_syntax_error(file, &e))
}

fn json_syntax_error(file: &str, e: &serde_json::Error) -> Error {
    // serde_json appends " at line L column C"; move the position to the front.
    let text = e.to_string();
    let message = match text.rfind(" at line ") {
        Some(i) => text[..i].to_string(),
        None => text,
    };
    Error::input(
        file,
        format!("line {} column {}", e.line(), e.column()),
        format!("invalid JSON: {message}"),
    )
}

/// A validation failure before the file name is attached.
struct FieldError {
    path: String,
    message: String,
}

type FieldResult<T> = std::result::Result<T, FieldError>;

fn fail<T>(path: impl Into<String>, message: impl Into<String>) -> FieldResult<T> {
    Err(FieldError {
        path: path.into(),
        message: message.into(),
    })
}

/// Constraint on a number, checked after rounding to f32.
#[derive(Clone, Copy)]
enum Check {
    Finite,
    NonNegative,
    Positive,
    Range(f32, f32),
}

/// An object whose keys were checked against the allowed names.
struct Obj<'a> {
    map: &'a Map<String, Value>,
    path: String,
}

impl<'a> Obj<'a> {
    fn new(value: &'a Value, path: &str, allowed: &[&str]) -> FieldResult<Obj<'a>> {
        let Value::Object(map) = value else {
            return fail(
                path,
                format!("expected an object, found {}", describe(value)),
            );
        };
        let obj = Obj {
            map,
            path: path.to_string(),
        };
        if let Some(key) = map.keys().find(|k| !allowed.contains(&k.as_str())) {
            return fail(
                obj.child(key),
                format!("unknown field (expected one of: {})", allowed.join(", ")),
            );
        }
        Ok(obj)
    }

    fn child(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    fn get(&self, key: &str) -> Option<&'a Value> {
        self.map.get(key)
    }

    fn required(&self, key: &str) -> FieldResult<&'a Value> {
        match self.get(key) {
            Some(v) => Ok(v),
            None if self.path.is_empty() => fail(key, "missing required field"),
            None => fail(self.child(key), "missing required field"),
        }
    }

    fn number(&self, key: &str, default: f32, check: Check) -> FieldResult<f32> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => number(v, &self.child(key), check),
        }
    }

    fn vec3(&self, key: &str, default: [f32; 3], check: Check) -> FieldResult<[f32; 3]> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => vec3(v, &self.child(key), check),
        }
    }
}

fn describe(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

fn number(value: &Value, path: &str, check: Check) -> FieldResult<f32> {
    let Some(x) = value.as_f64() else {
        return fail(
            path,
            format!("expected a number, found {}", describe(value)),
        );
    };
    let v = x as f32;
    if !v.is_finite() {
        return fail(
            path,
            format!(
                "{x:e} is out of f32 range (magnitude must be <= {:e})",
                f32::MAX
            ),
        );
    }
    match check {
        Check::Finite => {}
        Check::NonNegative if v < 0.0 => return fail(path, "must be >= 0"),
        Check::Positive if v <= 0.0 => return fail(path, "must be > 0"),
        Check::Range(lo, hi) if !(lo..=hi).contains(&v) => {
            return fail(path, format!("must be in [{lo}, {hi}]"))
        }
        _ => {}
    }
    Ok(v)
}

/// Reads `n` numbers from an array, with element paths like `camera[1]`.
fn array(value: &Value, path: &str, lens: &[usize], check: Check) -> FieldResult<Vec<f32>> {
    let expected = match lens {
        [n] => format!("an array of {n} numbers"),
        _ => format!(
            "an array of {} numbers",
            lens.iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(" or ")
        ),
    };
    let Value::Array(items) = value else {
        return fail(
            path,
            format!("expected {expected}, found {}", describe(value)),
        );
    };
    if !lens.contains(&items.len()) {
        return fail(
            path,
            format!("expected {expected}, found {} elements", items.len()),
        );
    }
    items
        .iter()
        .enumerate()
        .map(|(i, v)| number(v, &format!("{path}[{i}]"), check))
        .collect()
}

fn vec3(value: &Value, path: &str, check: Check) -> FieldResult<[f32; 3]> {
    let v = array(value, path, &[3], check)?;
    Ok([v[0], v[1], v[2]])
}

fn nonzero_direction(value: &Value, path: &str) -> FieldResult<[f32; 3]> {
    let d = vec3(value, path, Check::Finite)?;
    if d.iter().all(|&c| c == 0.0) {
        return fail(path, "must not be zero-length");
    }
    Ok(d)
}

/// A point or spot light position: `[x, y, z]` or the lecture's homogeneous `[x, y, z, 1]`.
fn position(value: &Value, path: &str, kind: &str) -> FieldResult<[f32; 3]> {
    let v = array(value, path, &[3, 4], Check::Finite)?;
    if v.len() == 4 && v[3] != 1.0 {
        return fail(
            format!("{path}[3]"),
            format!(
                "w must be 1 for a {kind} light (w = 0 is a light at infinity: use kind \"directional\")"
            ),
        );
    }
    Ok([v[0], v[1], v[2]])
}

fn parse_scene(value: &Value, preset_override: Option<Preset>) -> FieldResult<Scene> {
    let root = Obj::new(
        value,
        "",
        &[
            "preset",
            "model",
            "camera",
            "look_at",
            "fov_deg",
            "ambient",
            "material",
            "specular_model",
            "gamma",
            "exposure",
            "near",
            "lights",
        ],
    )
    .map_err(|e| {
        if e.path.is_empty() {
            FieldError {
                path: String::new(),
                message: format!("the scene must be a JSON object ({})", e.message),
            }
        } else {
            e
        }
    })?;

    let file_preset = parse_preset(&root)?;
    let preset = preset_override.unwrap_or(file_preset);
    let models = preset.models();
    let model = match root.get("model") {
        None => None,
        Some(v) => parse_model_matrix(v, "model")?,
    };
    let (camera, look_at, fov_deg) = parse_view(&root)?;
    let ambient = root.vec3("ambient", [0.0; 3], Check::NonNegative)?;
    let material = match root.get("material") {
        None => Material::default(),
        Some(v) => parse_material(v, "material")?,
    };
    let specular_model = match root.get("specular_model") {
        None => models.specular_model,
        Some(Value::String(s)) if s == "phong" => SpecularModel::Phong,
        Some(Value::String(s)) if s == "blinn" => SpecularModel::Blinn,
        Some(v) => {
            return fail(
                "specular_model",
                format!("expected \"phong\" or \"blinn\", found {}", show(v)),
            )
        }
    };
    let gamma = match root.get("gamma") {
        None => models.gamma,
        Some(v) => parse_gamma(v, "gamma")?,
    };
    let exposure = match root.get("exposure") {
        None => None,
        Some(v) => Some(parse_exposure(v, "exposure")?),
    };
    let near = match root.get("near") {
        None => None,
        Some(v) => Some(number(v, "near", Check::Positive)?),
    };
    let lights = parse_lights(&root, preset, &models)?;
    if preset == Preset::OpenGl && material.shininess > 128.0 {
        // glMaterial GL_SHININESS accepts [0, 128].
        return fail(
            "material.shininess",
            "the opengl preset allows [0, 128] (glMaterial GL_SHININESS)",
        );
    }
    Ok(Scene {
        camera,
        look_at,
        fov_deg,
        ambient,
        material,
        specular_model,
        gamma,
        lights,
        preset,
        model_matrix: model,
        exposure,
        near,
    })
}

/// The file's `preset` (lecture when absent).
fn parse_preset(root: &Obj) -> FieldResult<Preset> {
    match root.get("preset") {
        None => Ok(Preset::default()),
        Some(Value::String(name)) => match Preset::parse(name) {
            Some(p) => Ok(p),
            None => fail(
                "preset",
                format!("unknown preset \"{name}\" (expected {})", Preset::names()),
            ),
        },
        Some(v) => fail(
            "preset",
            format!("expected one of {}, found {}", Preset::names(), show(v)),
        ),
    }
}

/// `camera`, `look_at` and `fov_deg`.
fn parse_view(root: &Obj) -> FieldResult<([f32; 3], Option<[f32; 3]>, f32)> {
    let camera = root.vec3("camera", [0.0; 3], Check::Finite)?;
    let look_at = match root.get("look_at") {
        None => None,
        Some(v) => Some(vec3(v, "look_at", Check::Finite)?),
    };
    if look_at == Some(camera) {
        return fail(
            "look_at",
            "must differ from camera (the view direction would be undefined)",
        );
    }
    let fov_deg = root.number("fov_deg", DEFAULT_FOV_DEG, Check::Finite)?;
    if !(fov_deg > 0.0 && fov_deg < 180.0) {
        return fail("fov_deg", "must be in (0, 180), exclusive");
    }
    Ok((camera, look_at, fov_deg))
}

/// `lights`, each under the preset's models.
fn parse_lights(root: &Obj, preset: Preset, models: &PresetModels) -> FieldResult<Vec<Light>> {
    Ok(match root.get("lights") {
        None => Vec::new(),
        Some(Value::Array(items)) => items
            .iter()
            .enumerate()
            .map(|(i, v)| parse_light(v, &format!("lights[{i}]"), preset, models))
            .collect::<FieldResult<Vec<_>>>()?,
        Some(v) => {
            return fail(
                "lights",
                format!("expected an array of lights, found {}", describe(v)),
            )
        }
    })
}

/// A column-major 4×4 affine matrix; `None` for the identity (left out of the
/// kernels). The upper 3×3 must be invertible (normals use its inverse-transpose).
fn parse_model_matrix(value: &Value, path: &str) -> FieldResult<Option<[f32; 16]>> {
    let v = array(value, path, &[16], Check::Finite)?;
    let m: [f32; 16] = std::array::from_fn(|i| v[i]);
    // Column-major: element (row r, column c) is m[4c + r]; the last row is m[3], m[7], m[11], m[15].
    for (i, want) in [(3, 0.0), (7, 0.0), (11, 0.0), (15, 1.0)] {
        if m[i] != want {
            return fail(
                format!("{path}[{i}]"),
                format!("must be {want} (an affine transform: the last row is 0 0 0 1; column-major order)"),
            );
        }
    }
    let identity: [f32; 16] = std::array::from_fn(|i| if i % 5 == 0 { 1.0 } else { 0.0 });
    if m == identity {
        return Ok(None);
    }
    let upper = glam::DMat3::from_cols_array(&[
        m[0].into(),
        m[1].into(),
        m[2].into(),
        m[4].into(),
        m[5].into(),
        m[6].into(),
        m[8].into(),
        m[9].into(),
        m[10].into(),
    ]);
    let det = upper.determinant();
    let normal = upper.inverse().transpose();
    if det == 0.0
        || !normal
            .to_cols_array()
            .iter()
            .all(|x| (*x as f32).is_finite())
    {
        return fail(
            path,
            format!("singular matrix (the upper 3x3 has determinant {det:e}): normals cannot be transformed"),
        );
    }
    Ok(Some(m))
}

/// A short rendering of a JSON value for messages.
fn show(value: &Value) -> String {
    clip(&value.to_string(), 40)
}

fn parse_material(value: &Value, path: &str) -> FieldResult<Material> {
    let m = Obj::new(
        value,
        path,
        &["ambient", "diffuse", "specular", "emissive", "shininess"],
    )?;
    let d = Material::default();
    Ok(Material {
        ambient: m.vec3("ambient", d.ambient, Check::NonNegative)?,
        diffuse: m.vec3("diffuse", d.diffuse, Check::NonNegative)?,
        specular: m.vec3("specular", d.specular, Check::NonNegative)?,
        emissive: m.vec3("emissive", d.emissive, Check::NonNegative)?,
        shininess: m.number("shininess", d.shininess, Check::NonNegative)?,
    })
}

fn parse_gamma(value: &Value, path: &str) -> FieldResult<Gamma> {
    match value {
        Value::String(s) if s == "none" => Ok(Gamma::None),
        Value::String(s) if s == "srgb" => Ok(Gamma::Srgb),
        Value::Object(_) => {
            let g = Obj::new(value, path, &["exponent", "scale"])?;
            let Gamma::Power { exponent, scale } = Gamma::default() else {
                unreachable!("the default gamma is a power law")
            };
            Ok(Gamma::Power {
                exponent: g.number("exponent", exponent, Check::Positive)?,
                scale: g.number("scale", scale, Check::Positive)?,
            })
        }
        v => fail(
            path,
            format!(
                "expected {{\"exponent\": g, \"scale\": A}}, \"none\" or \"srgb\", found {}",
                show(v)
            ),
        ),
    }
}

/// `{"ev100": E}` or `{"scale": S}`: exactly one, giving a positive, finite,
/// normal f32 factor (so neither an image of zeros nor of infinities).
fn parse_exposure(value: &Value, path: &str) -> FieldResult<Exposure> {
    let expected = "expected {\"ev100\": E} or {\"scale\": S}";
    let Value::Object(map) = value else {
        return fail(path, format!("{expected}, found {}", show(value)));
    };
    let e = Obj::new(value, path, &["ev100", "scale"])?;
    let exposure = match (e.get("ev100"), e.get("scale")) {
        (Some(v), None) => Exposure::Ev100(number(v, &e.child("ev100"), Check::Finite)?),
        (None, Some(v)) => Exposure::Scale(number(v, &e.child("scale"), Check::Positive)?),
        _ => {
            let found = if map.is_empty() { "neither" } else { "both" };
            return fail(path, format!("{expected}: one of the two, found {found}"));
        }
    };
    let scale = exposure.scale();
    if !scale.is_normal() {
        return fail(
            path,
            format!("gives the factor {scale:e}, outside f32's normal range (EV100 must lie within about ±125)"),
        );
    }
    Ok(exposure)
}

const ATTENUATION_MODELS: &str = "\"polynomial\", \"inverse_square\", \"windowed\" or \"threejs\"";

/// A light's attenuation. Without `model` the preset's model is used, and the
/// object may hold the parameters of every model (so one scene serves every
/// preset); with `model`, only that model's parameters are allowed.
fn parse_attenuation(obj: &Obj, key: &str, models: &PresetModels) -> FieldResult<Attenuation> {
    const ALL: [&str; 6] = ["model", "constant", "linear", "quadratic", "range", "decay"];
    let empty = Value::Object(Map::new());
    let value = obj.get(key).unwrap_or(&empty);
    let path = obj.child(key);
    let a = Obj::new(value, &path, &ALL)?;
    let (model, explicit) = match a.get("model") {
        None => (models.attenuation, false),
        Some(Value::String(s)) => match AttenuationModel::parse(s) {
            Some(m) => (m, true),
            None => {
                return fail(
                    a.child("model"),
                    format!(
                        "unknown attenuation model {} (expected {ATTENUATION_MODELS})",
                        show(value.get("model").unwrap_or(&Value::Null))
                    ),
                )
            }
        },
        Some(v) => {
            return fail(
                a.child("model"),
                format!("expected {ATTENUATION_MODELS}, found {}", show(v)),
            )
        }
    };
    if explicit {
        let used: &[&str] = match model {
            AttenuationModel::Polynomial => &["model", "constant", "linear", "quadratic"],
            AttenuationModel::ThreeJs => &["model", "range", "decay"],
            AttenuationModel::InverseSquare | AttenuationModel::Windowed => &["model", "range"],
        };
        Obj::new(value, &path, used)?;
    }
    let range = match a.get("range") {
        None => None,
        Some(v) => Some(number(v, &a.child("range"), Check::Positive)?),
    };
    match model {
        AttenuationModel::Polynomial => {
            let Attenuation::Polynomial {
                constant,
                linear,
                quadratic,
            } = Attenuation::default()
            else {
                unreachable!("the default attenuation is polynomial")
            };
            let constant = a.number("constant", constant, Check::NonNegative)?;
            let linear = a.number("linear", linear, Check::NonNegative)?;
            let quadratic = a.number("quadratic", quadratic, Check::NonNegative)?;
            if constant == 0.0 && linear == 0.0 && quadratic == 0.0 {
                return fail(
                    path,
                    "constant, linear and quadratic are all 0 (the light would be infinitely bright)",
                );
            }
            Ok(Attenuation::Polynomial {
                constant,
                linear,
                quadratic,
            })
        }
        AttenuationModel::InverseSquare => Ok(Attenuation::InverseSquare { range }),
        AttenuationModel::Windowed => Ok(Attenuation::Windowed {
            range: range.unwrap_or(DEFAULT_RANGE),
        }),
        AttenuationModel::ThreeJs => Ok(Attenuation::ThreeJs {
            distance: range.unwrap_or(0.0),
            decay: a.number("decay", 2.0, Check::Range(0.0, 16.0))?,
        }),
    }
}

/// A spot's edge profile: the light's `profile`, or the preset's.
fn parse_profile(obj: &Obj, models: &PresetModels) -> FieldResult<SpotProfile> {
    match obj.get("profile") {
        None => Ok(models.profile),
        Some(Value::String(name)) => SpotProfile::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .map_or_else(
                || {
                    fail(
                        obj.child("profile"),
                        format!("unknown spot profile \"{name}\" (expected \"hard\", \"smoothstep\", \"linear\", \"squared\" or \"exponent\")"),
                    )
                },
                Ok,
            ),
        Some(v) => fail(
            obj.child("profile"),
            format!("expected a profile name, found {}", show(v)),
        ),
    }
}

const KINDS: &str = "\"directional\", \"point\" or \"spot\"";

fn parse_light(
    value: &Value,
    path: &str,
    preset: Preset,
    models: &PresetModels,
) -> FieldResult<Light> {
    let kind = light_kind(value, path)?;
    const COMMON: [&str; 3] = ["kind", "color", "intensity"];
    let own: &[&str] = match kind {
        "directional" => &["direction", "position"],
        "point" => &["position", "attenuation"],
        _ => &[
            "position",
            "direction",
            "attenuation",
            "outer_deg",
            "inner_deg",
            "exponent",
            "profile",
            "min_width",
        ],
    };
    let obj = Obj::new(value, path, &[&COMMON[..], own].concat())?;
    let color = obj.vec3("color", [1.0; 3], Check::NonNegative)?;
    let intensity = obj.number("intensity", 1.0, Check::NonNegative)?;
    let source = match kind {
        "directional" => LightSource::Directional {
            direction: directional_direction(&obj, path)?,
        },
        "point" => LightSource::Point {
            position: position(obj.required("position")?, &obj.child("position"), kind)?,
            attenuation: parse_attenuation(&obj, "attenuation", models)?,
        },
        _ => parse_spot(&obj, preset, models)?,
    };
    let intensity = match source {
        LightSource::Directional { .. } => intensity,
        _ => intensity * models.positioned_intensity_scale,
    };
    Ok(Light {
        color,
        intensity,
        source,
    })
}

/// A light object's `kind`: "directional", "point" or "spot".
fn light_kind<'a>(value: &'a Value, path: &str) -> FieldResult<&'a str> {
    let Value::Object(map) = value else {
        return fail(
            path,
            format!("expected a light object, found {}", describe(value)),
        );
    };
    match map.get("kind") {
        Some(Value::String(s)) if ["directional", "point", "spot"].contains(&s.as_str()) => {
            Ok(s.as_str())
        }
        Some(Value::String(other)) => fail(
            format!("{path}.kind"),
            format!("unknown light kind \"{other}\" (expected {KINDS})"),
        ),
        Some(v) => fail(
            format!("{path}.kind"),
            format!("expected {KINDS}, found {}", show(v)),
        ),
        None => fail(
            format!("{path}.kind"),
            format!("missing (expected {KINDS})"),
        ),
    }
}

/// A directional light's travel direction: `direction`, or the lecture's
/// homogeneous `position` [x, y, z, 0] (the light at infinity toward (x, y, z)).
fn directional_direction(obj: &Obj, path: &str) -> FieldResult<[f32; 3]> {
    match (obj.get("direction"), obj.get("position")) {
        (Some(_), Some(_)) => fail(
            path,
            "give either `direction` or the homogeneous `position` [x, y, z, 0], not both",
        ),
        (Some(d), None) => nonzero_direction(d, &obj.child("direction")),
        (None, Some(p)) => {
            let p_path = obj.child("position");
            let v = array(p, &p_path, &[4], Check::Finite).map_err(|e| FieldError {
                message: format!(
                    "{} (a directional light's position is homogeneous: [x, y, z, 0])",
                    e.message
                ),
                ..e
            })?;
            if v[3] != 0.0 {
                return fail(
                    format!("{p_path}[3]"),
                    "w must be 0 for a directional light (w = 1 is a positioned light: use kind \"point\")",
                );
            }
            if v[..3].iter().all(|&c| c == 0.0) {
                return fail(p_path, "must not be zero-length");
            }
            // The light sits at infinity toward (x, y, z): it travels the other way.
            Ok([-v[0], -v[1], -v[2]])
        }
        (None, None) => fail(
            path,
            "a directional light needs `direction` or the homogeneous `position` [x, y, z, 0]",
        ),
    }
}

/// A spot light: position, axis, attenuation and cone, with the opengl preset's
/// ranges checked and the photometric presets' cone clamp applied.
fn parse_spot(obj: &Obj, preset: Preset, models: &PresetModels) -> FieldResult<LightSource> {
    let mut outer_deg = number(
        obj.required("outer_deg")?,
        &obj.child("outer_deg"),
        Check::Range(0.0, 180.0),
    )?;
    let mut inner_deg = match obj.get("inner_deg") {
        None => None,
        Some(v) => Some(number(
            v,
            &obj.child("inner_deg"),
            Check::Range(0.0, 180.0),
        )?),
    };
    let mut exponent = obj.number("exponent", 0.0, Check::NonNegative)?;
    if preset == Preset::OpenGl {
        // glLight: GL_SPOT_CUTOFF in [0, 90] or 180, GL_SPOT_EXPONENT in [0, 128].
        if !(outer_deg <= 90.0 || outer_deg == 180.0) {
            return fail(
                obj.child("outer_deg"),
                "the opengl preset allows [0, 90] or 180 (glLight GL_SPOT_CUTOFF)",
            );
        }
        if exponent > 128.0 {
            return fail(
                obj.child("exponent"),
                "the opengl preset allows [0, 128] (glLight GL_SPOT_EXPONENT)",
            );
        }
        if outer_deg == 180.0 {
            // OpenGL 2.1 §2.14.1: a cutoff of 180 makes the spot factor 1.
            exponent = 0.0;
        }
    }
    if models.clamp_cones {
        // glTF, Filament, Bevy and three.js clamp the cone to at most π/2
        // with inner <= outer before precomputing.
        outer_deg = outer_deg.min(90.0);
        inner_deg = inner_deg.map(|i| i.min(outer_deg));
    }
    Ok(LightSource::Spot {
        position: position(obj.required("position")?, &obj.child("position"), "spot")?,
        direction: nonzero_direction(obj.required("direction")?, &obj.child("direction"))?,
        attenuation: parse_attenuation(obj, "attenuation", models)?,
        cone: SpotCone {
            outer_deg,
            inner_deg,
            exponent,
            profile: parse_profile(obj, models)?,
            min_width: obj.number("min_width", models.min_width, Check::Range(0.0, 2.0))?,
        },
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn default_is_the_empty_file() {
        assert_eq!(Scene::from_json("{}", "s.json").unwrap(), Scene::default());
    }

    use super::*;

    fn err(json: &str) -> String {
        Scene::from_json(json, "s.json").unwrap_err().to_string()
    }

    #[test]
    fn defaults_match_the_documented_ones() {
        let s = Scene::from_json("{}", "s.json").unwrap();
        assert_eq!(s.camera, [0.0; 3]);
        assert_eq!(s.ambient, [0.0; 3]);
        assert_eq!(s.material, Material::default());
        assert_eq!(s.material.diffuse, [1.0; 3]);
        assert_eq!(s.material.specular, [0.0; 3]);
        assert_eq!(s.material.shininess, 32.0);
        assert_eq!(s.specular_model, SpecularModel::Phong);
        assert_eq!(
            s.gamma,
            Gamma::Power {
                // the f32 nearest 1/2.2, not 1/2.2 computed in f32
                exponent: (1.0f64 / 2.2) as f32,
                scale: 1.0
            }
        );
        assert!(s.lights.is_empty());
    }

    #[test]
    fn homogeneous_directional_position_points_away_from_the_light() {
        let s = Scene::from_json(
            r#"{"lights":[{"kind":"directional","position":[-1.0,0.5,0.5,0.0]}]}"#,
            "s.json",
        )
        .unwrap();
        assert_eq!(
            s.lights[0].source,
            LightSource::Directional {
                direction: [1.0, -0.5, -0.5]
            }
        );
        assert_eq!(s.lights[0].color, [1.0; 3]);
        assert_eq!(s.lights[0].intensity, 1.0);
    }

    #[test]
    fn messages_name_the_field_path() {
        assert_eq!(
            err(r#"{"lights":[{"kind":"point","position":[0,0,0],"attenuation":{"quadradic":1}}]}"#),
            "s.json: lights[0].attenuation.quadradic: unknown field (expected one of: model, constant, linear, quadratic, range, decay)"
        );
        assert_eq!(
            err(r#"{"camera":[0,"x",0]}"#),
            "s.json: camera[1]: expected a number, found a string"
        );
        assert_eq!(
            err(r#"{"lights":[{"kind":"spot","position":[0,0,0],"direction":[0,-1,0]}]}"#),
            "s.json: lights[0].outer_deg: missing required field"
        );
        assert_eq!(
            err("[1]"),
            "s.json: the scene must be a JSON object (expected an object, found an array)"
        );
        assert!(
            err("{\"camera\": [0,0,\n0,]}").starts_with("s.json: line 2 column 3: invalid JSON:")
        );
    }

    #[test]
    fn exposure_is_one_of_ev100_or_scale_and_a_normal_factor() {
        let scene = |j: &str| Scene::from_json(j, "s.json").unwrap();
        assert_eq!(scene("{}").exposure_scale(), 1.0);
        assert_eq!(
            scene(r#"{"exposure": {"scale": 0.5}}"#).exposure_scale(),
            0.5
        );
        // Bevy's arrangement of the formula, 2^-EV100 / 1.2: EV100 0 is 1/1.2, and
        // each stop halves it.
        let ev = |e: f64| scene(&format!(r#"{{"exposure": {{"ev100": {e}}}}}"#)).exposure_scale();
        assert_eq!(ev(0.0), (1.0 / 1.2) as f32);
        // EV100 is read as f32, as every scene number is.
        assert_eq!(ev(9.7), ((-f64::from(9.7f32)).exp2() / 1.2) as f32);
        assert_eq!(ev(-3.0), (8.0 / 1.2) as f32);
        assert_eq!(
            err(r#"{"exposure": {"ev100": 1, "scale": 2}}"#),
            r#"s.json: exposure: expected {"ev100": E} or {"scale": S}: one of the two, found both"#
        );
        assert_eq!(
            err(r#"{"exposure": {}}"#),
            r#"s.json: exposure: expected {"ev100": E} or {"scale": S}: one of the two, found neither"#
        );
        assert_eq!(
            err(r#"{"exposure": {"scale": 0}}"#),
            "s.json: exposure.scale: must be > 0"
        );
        assert_eq!(
            err(r#"{"exposure": 2}"#),
            r#"s.json: exposure: expected {"ev100": E} or {"scale": S}, found 2"#
        );
        assert!(err(r#"{"exposure": {"ev100": 200}}"#)
            .starts_with("s.json: exposure: gives the factor"));
        assert_eq!(err(r#"{"near": -1}"#), "s.json: near: must be > 0");
    }

    #[test]
    fn every_model_round_trips_through_to_json() {
        let text = r#"{"model": [2,0,0,0, 0,1,0,0, 0,0,1,0, 1,2,3,1], "gamma": "srgb", "exposure": {"ev100": 3}, "near": 0.5,
            "specular_model": "blinn", "lights": [
            {"kind": "point", "position": [0,1,0], "attenuation": {"model": "inverse_square"}},
            {"kind": "point", "position": [0,1,0], "attenuation": {"model": "inverse_square", "range": 3}},
            {"kind": "point", "position": [0,1,0], "attenuation": {"model": "windowed", "range": 4}},
            {"kind": "point", "position": [0,1,0], "attenuation": {"model": "threejs", "range": 5, "decay": 1.5}},
            {"kind": "point", "position": [0,1,0], "attenuation": {"model": "threejs", "decay": 2}},
            {"kind": "spot", "position": [0,1,0], "direction": [0,-1,0], "outer_deg": 30, "inner_deg": 20,
             "profile": "squared", "min_width": 0.001},
            {"kind": "spot", "position": [0,1,0], "direction": [0,-1,0], "outer_deg": 30, "profile": "exponent", "exponent": 4},
            {"kind": "spot", "position": [0,1,0], "direction": [0,-1,0], "outer_deg": 30, "inner_deg": 10, "profile": "linear"}
        ]}"#;
        let a = Scene::from_json(text, "a.json").unwrap();
        assert_eq!(Scene::from_json(&a.to_json(), "b.json").unwrap(), a);
        // A preset's scene reads back as the lecture's with the same lights.
        let bevy = Scene::from_json_with_preset(text, "a.json", Some(Preset::Bevy)).unwrap();
        let back = Scene::from_json(&bevy.to_json(), "b.json").unwrap();
        assert_eq!(back.lights, bevy.lights);
        assert_eq!(
            (back.gamma, back.specular_model),
            (bevy.gamma, bevy.specular_model)
        );
    }

    #[test]
    fn control_characters_in_a_file_stay_out_of_the_message() {
        // Found by tests/suite/fuzz.rs: a field name with a newline made a two-line error.
        assert_eq!(
            err("{\"lights\":[{\"kind\":\"point\",\"position\":[0,0,0],\"atten\\nuation\":1}]}"),
            "s.json: lights[0].atten\\nuation: unknown field (expected one of: kind, color, intensity, position, attenuation)"
        );
    }

    #[test]
    fn f32_overflow_is_rejected_after_rounding() {
        // 1e39 is a finite f64 but rounds to +inf in f32.
        assert!(err(r#"{"camera":[1e39,0,0]}"#)
            .starts_with("s.json: camera[0]: 1e39 is out of f32 range"));
    }
}
