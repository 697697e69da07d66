//! The scene: its types and defaults. Reading scene files (with field paths in
//! every error) is `parse`, writing them `json`, other engines' defaults
//! `preset`; spot-cone edges are `cone` and the model matrix `transform`.

pub mod cone;
pub mod json;
pub mod parse;
pub mod preset;
pub mod transform;

/// A system whose light models a scene can be evaluated with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Preset {
    /// The lecture: polynomial attenuation, smoothstep (or hard) cones, Phong, A·x^γ.
    #[default]
    Lecture,
    /// OpenGL 1.x fixed function: polynomial attenuation, hard cutoff with
    /// GL_SPOT_EXPONENT, Blinn with a local viewer, no transfer (clamp when comparing).
    OpenGl,
    /// LearnOpenGL's light casters: polynomial attenuation, linear cone edge, Phong.
    LearnOpenGl,
    /// glTF KHR_lights_punctual (sample viewer): inverse square with the range
    /// window, squared cone edge (width floor 0.001), linear output.
    Gltf,
    /// Filament: windowed 1/d² with the 1 cm near clamp, squared edge (1/1024), sRGB.
    Filament,
    /// Bevy: Filament's window, squared edge (1e-4), sRGB, point and spot
    /// intensity divided by 4π (Bevy's lumens to candela).
    Bevy,
    /// three.js r155+: 1/max(d^decay, 0.01) with the distance window, smoothstep
    /// penumbra, Blinn-Phong, sRGB.
    ThreeJs,
}

impl Preset {
    pub const ALL: [Preset; 7] = [
        Preset::Lecture,
        Preset::OpenGl,
        Preset::LearnOpenGl,
        Preset::Gltf,
        Preset::Filament,
        Preset::Bevy,
        Preset::ThreeJs,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Preset::Lecture => "lecture",
            Preset::OpenGl => "opengl",
            Preset::LearnOpenGl => "learnopengl",
            Preset::Gltf => "gltf",
            Preset::Filament => "filament",
            Preset::Bevy => "bevy",
            Preset::ThreeJs => "threejs",
        }
    }

    /// Whether the preset's lights are in photometric units (candela and lux),
    /// whose pictures need an exposure to be anything but white.
    pub fn photometric(self) -> bool {
        matches!(
            self,
            Preset::Gltf | Preset::Filament | Preset::Bevy | Preset::ThreeJs
        )
    }

    pub fn parse(s: &str) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.name() == s)
    }

    /// The names, for messages: `"lecture", "opengl", …`.
    pub fn names() -> String {
        Preset::ALL
            .iter()
            .map(|p| format!("\"{}\"", p.name()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Default vertical field of view, degrees.
pub const DEFAULT_FOV_DEG: f32 = 60.0;

/// A scene: camera, material, lights and output transfer.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Eye position; the view vector is `normalize(camera - p)`.
    pub camera: [f32; 3],
    /// Where the camera looks, for rendered views (per-texel G-buffers); absent, it
    /// looks down −z (OpenGL's convention). See [`Scene::view_direction`].
    pub look_at: Option<[f32; 3]>,
    /// Vertical field of view of rendered views, in degrees, in (0, 180).
    pub fov_deg: f32,
    /// Scene ambient light, multiplied by `material.ambient`.
    pub ambient: [f32; 3],
    pub material: Material,
    pub specular_model: SpecularModel,
    pub gamma: Gamma,
    pub lights: Vec<Light>,
    /// The system whose models filled what the file left out (informational once
    /// parsed: every light carries its resolved models).
    pub preset: Preset,
    /// The `model` matrix, column-major: positions by M, normals by the
    /// inverse-transpose of its upper 3×3. `None` is the identity.
    pub model_matrix: Option<[f32; 16]>,
    /// Scales linear radiance before the output transfer; `None` (the file has no
    /// `exposure`) is a scale of 1. See [`Exposure`].
    pub exposure: Option<Exposure>,
    /// Near clipping plane of rendered meshes (scene units, > 0); `None` lets
    /// the renderer choose one from the model's bounding box.
    pub near: Option<f32>,
}

/// A camera's exposure: linear radiance times [`Exposure::scale`], before the
/// output transfer, in every evaluator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exposure {
    /// Photometric exposure at ISO 100, as Filament (`Exposure::exposure` in
    /// filament/src/Exposure.cpp) and Bevy (`Exposure::exposure` in bevy_render's
    /// camera) define it: scale = 1 / (1.2 · 2^EV100), 1.2 · 2^EV100 being the
    /// luminance that saturates the sensor.
    Ev100(f32),
    /// A plain factor (three.js's `toneMappingExposure` without tone mapping).
    Scale(f32),
}

impl Exposure {
    /// The factor the evaluators multiply by: computed in f64, rounded to f32 once,
    /// so the reference and the f32 paths apply the same number.
    pub fn scale(self) -> f32 {
        match self {
            Exposure::Ev100(ev) => (1.0 / (1.2 * f64::from(ev).exp2())) as f32,
            Exposure::Scale(s) => s,
        }
    }
}

/// The defaults of an empty scene file (`{}`).
impl Default for Scene {
    fn default() -> Self {
        Scene {
            camera: [0.0; 3],
            look_at: None,
            fov_deg: DEFAULT_FOV_DEG,
            ambient: [0.0; 3],
            material: Material::default(),
            specular_model: SpecularModel::default(),
            gamma: Gamma::default(),
            lights: Vec::new(),
            preset: Preset::default(),
            model_matrix: None,
            exposure: None,
            near: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub ambient: [f32; 3],
    pub diffuse: [f32; 3],
    pub specular: [f32; 3],
    pub emissive: [f32; 3],
    /// Phong/Blinn exponent; 0 means the specular term is 1 wherever n·l > 0.
    pub shininess: f32,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ambient: [1.0; 3],
            diffuse: [1.0; 3],
            specular: [0.0; 3],
            emissive: [0.0; 3],
            shininess: 32.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SpecularModel {
    /// The lecture's: `max(reflect(-l, n)·v, 0)^shininess`.
    #[default]
    Phong,
    /// OpenGL fixed-function with a local viewer: `max(n·normalize(l + v), 0)^shininess`.
    Blinn,
}

/// Output transfer applied per channel to the linear color.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Gamma {
    /// The lecture's `I_out = A·I_in^γ`.
    Power { exponent: f32, scale: f32 },
    /// Linear output.
    None,
    /// The IEC 61966-2-1 piecewise curve on x clamped to [0, 1].
    Srgb,
}

impl Default for Gamma {
    fn default() -> Self {
        Gamma::Power {
            exponent: (1.0 / 2.2) as f32,
            scale: 1.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    pub color: [f32; 3],
    pub intensity: f32,
    pub source: LightSource,
}

/// What kind of light, with its geometry. New kinds are new variants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightSource {
    /// `direction` is the way the light travels (as in glTF); not necessarily unit length.
    Directional { direction: [f32; 3] },
    Point {
        position: [f32; 3],
        attenuation: Attenuation,
    },
    Spot {
        position: [f32; 3],
        /// The cone axis, the way the light travels; not necessarily unit length.
        direction: [f32; 3],
        attenuation: Attenuation,
        cone: SpotCone,
    },
}

impl LightSource {
    /// The scene-file name of this kind.
    pub fn kind_name(&self) -> &'static str {
        match self {
            LightSource::Directional { .. } => "directional",
            LightSource::Point { .. } => "point",
            LightSource::Spot { .. } => "spot",
        }
    }
}

/// Distance attenuation. A tagged value (`"model"`, default `polynomial`, or the
/// preset's) so that other models can be added without breaking existing files.
/// The engine models (README, "Light models") all share one form,
/// `window(d)^p / max(d^decay, floor)` with `window = clamp(1 − (d/range)⁴, 0, 1)`;
/// [`Attenuation::window_form`] gives its constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Attenuation {
    /// `1 / (constant + linear·d + quadratic·d²)`: the lecture, OpenGL 1.x, LearnOpenGL.
    Polynomial {
        constant: f32,
        linear: f32,
        quadratic: f32,
    },
    /// glTF KHR_lights_punctual: `1/d²`, times the recommended window
    /// `clamp(1 − (d/range)⁴, 0, 1)` when `range` is given. Infinite at d = 0.
    InverseSquare { range: Option<f32> },
    /// Filament and Bevy: `clamp(1 − (d²/range²)², 0, 1)² / max(d², 1e-4)` (the
    /// near-field clamp: "a punctual light occupies 1 cm").
    Windowed { range: f32 },
    /// three.js r155+: `clamp(1 − (d/distance)⁴, 0, 1)² / max(d^decay, 0.01)`, the
    /// window only for `distance > 0`.
    ThreeJs { distance: f32, decay: f32 },
}

impl Default for Attenuation {
    fn default() -> Self {
        Attenuation::Polynomial {
            constant: 1.0,
            linear: 0.0,
            quadratic: 0.0,
        }
    }
}

/// The shared form of the windowed models:
/// `clamp(1 − (d/range)⁴, 0, 1)^window_power / max(d^decay, floor)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowForm {
    /// `None`: no window (the factor is 1).
    pub range: Option<f64>,
    /// 1 (glTF) or 2 (Filament, Bevy, three.js).
    pub window_power: u32,
    pub decay: f64,
    /// The near-field floor under `d^decay` (0: none).
    pub floor: f64,
}

/// The attenuation models a scene file names (`attenuation.model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AttenuationModel {
    Polynomial,
    InverseSquare,
    Windowed,
    ThreeJs,
}

impl AttenuationModel {
    pub const ALL: [AttenuationModel; 4] = [
        AttenuationModel::Polynomial,
        AttenuationModel::InverseSquare,
        AttenuationModel::Windowed,
        AttenuationModel::ThreeJs,
    ];

    /// The scene-file name.
    pub fn name(self) -> &'static str {
        match self {
            AttenuationModel::Polynomial => "polynomial",
            AttenuationModel::InverseSquare => "inverse_square",
            AttenuationModel::Windowed => "windowed",
            AttenuationModel::ThreeJs => "threejs",
        }
    }

    pub fn parse(name: &str) -> Option<AttenuationModel> {
        AttenuationModel::ALL.into_iter().find(|m| m.name() == name)
    }
}

impl Attenuation {
    /// The windowed models' constants; `None` for the polynomial.
    pub fn window_form(&self) -> Option<WindowForm> {
        let positive = |r: f32| (r > 0.0).then_some(f64::from(r));
        match *self {
            Attenuation::Polynomial { .. } => None,
            Attenuation::InverseSquare { range } => Some(WindowForm {
                range: range.and_then(positive),
                window_power: 1,
                decay: 2.0,
                floor: 0.0,
            }),
            Attenuation::Windowed { range } => Some(WindowForm {
                range: positive(range),
                window_power: 2,
                decay: 2.0,
                floor: 1e-4,
            }),
            Attenuation::ThreeJs { distance, decay } => Some(WindowForm {
                range: positive(distance),
                window_power: 2,
                decay: decay.into(),
                floor: 0.01,
            }),
        }
    }
}

/// How a spot light's factor falls from 1 inside the inner cone to 0 outside the
/// outer one (peers.md, "Spot cone"). Every profile is 0 outside the outer cone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SpotProfile {
    /// The lecture's hard cutoff at the outer angle.
    Hard,
    /// The lecture's smooth spotlight and three.js: smoothstep between the cosines;
    /// hard when `inner_deg` is absent or not below `outer_deg`. The default.
    #[default]
    Smoothstep,
    /// LearnOpenGL: `clamp((cos − cos_outer)/(cos_inner − cos_outer), 0, 1)`; hard
    /// where LearnOpenGL would divide by 0 (inner == outer).
    Linear,
    /// glTF, Filament, Bevy: `clamp(cos·scale + offset, 0, 1)²` with
    /// `scale = 1/max(min_width, cos_inner − cos_outer)`.
    Squared,
    /// OpenGL's GL_SPOT_EXPONENT: a hard cutoff, times `max(cos, 0)^exponent`.
    Exponent,
}

impl SpotProfile {
    pub const ALL: [SpotProfile; 5] = [
        SpotProfile::Hard,
        SpotProfile::Smoothstep,
        SpotProfile::Linear,
        SpotProfile::Squared,
        SpotProfile::Exponent,
    ];

    pub fn name(self) -> &'static str {
        match self {
            SpotProfile::Hard => "hard",
            SpotProfile::Smoothstep => "smoothstep",
            SpotProfile::Linear => "linear",
            SpotProfile::Squared => "squared",
            SpotProfile::Exponent => "exponent",
        }
    }
}

/// A spot light's cone, in degrees from the axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpotCone {
    pub outer_deg: f32,
    /// The inner edge of a smooth profile; absent (or `>= outer_deg`), the edge is
    /// hard, except for `squared`, whose width is floored at `min_width`.
    pub inner_deg: Option<f32>,
    /// OpenGL's GL_SPOT_EXPONENT: `spot *= max(cos_t, 0)^exponent` when non-zero
    /// (any profile; the `exponent` profile is the hard cone with it).
    pub exponent: f32,
    pub profile: SpotProfile,
    /// `squared`: the floor under `cos_inner − cos_outer` (glTF 0.001, Filament
    /// 1/1024, Bevy 1e-4); 0 elsewhere.
    pub min_width: f32,
}

impl SpotCone {
    /// A cone with the lecture's defaults: smooth when `inner_deg < outer_deg`.
    pub fn new(outer_deg: f32, inner_deg: Option<f32>) -> SpotCone {
        SpotCone {
            outer_deg,
            inner_deg,
            exponent: 0.0,
            profile: SpotProfile::default(),
            min_width: 0.0,
        }
    }
}

impl Scene {
    /// The exposure's factor: 1 without `exposure`.
    pub fn exposure_scale(&self) -> f32 {
        self.exposure.map_or(1.0, Exposure::scale)
    }

    /// The unit view direction of rendered views: toward `look_at`, or −z.
    pub fn view_direction(&self) -> glam::DVec3 {
        let c = glam::DVec3::from_array(self.camera.map(f64::from));
        match self.look_at {
            // Distinct f32 points differ in f64 too, so this is never zero.
            Some(t) => (glam::DVec3::from_array(t.map(f64::from)) - c).normalize(),
            None => glam::DVec3::NEG_Z,
        }
    }
}
