//! Presets: one scene field that selects a system's combination of light models,
//! so a scene written once evaluates the way each system would. The facts behind
//! each row are the systems' own sources and specifications (README, "Light
//! models", which names them); the preset only fills what the scene leaves out.

use std::f32::consts::PI;

use crate::scene::{Gamma, SpecularModel, SpotProfile};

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

/// The range a windowed model uses when a light gives none (Bevy's `PointLight`
/// default; Filament's falloff radius is always set by its users, and we use the
/// same value so one scene compares under both).
pub const DEFAULT_RANGE: f32 = 20.0;

/// What a preset supplies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PresetModels {
    /// The attenuation model name used when a light's attenuation has no `model`.
    pub attenuation: &'static str,
    pub profile: SpotProfile,
    /// `squared` profile's width floor.
    pub min_width: f32,
    /// Cones clamped to at most 90° with inner <= outer, as the system does.
    pub clamp_cones: bool,
    pub specular_model: SpecularModel,
    pub gamma: Gamma,
    /// Multiplies point and spot intensities.
    pub positioned_intensity_scale: f32,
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

    pub fn models(self) -> PresetModels {
        let srgb = Gamma::Srgb;
        let base = PresetModels {
            attenuation: "polynomial",
            profile: SpotProfile::Smoothstep,
            min_width: 0.0,
            clamp_cones: false,
            specular_model: SpecularModel::Phong,
            gamma: Gamma::None,
            positioned_intensity_scale: 1.0,
        };
        match self {
            Preset::Lecture => PresetModels {
                gamma: Gamma::default(),
                ..base
            },
            Preset::OpenGl => PresetModels {
                profile: SpotProfile::Exponent,
                specular_model: SpecularModel::Blinn,
                ..base
            },
            Preset::LearnOpenGl => PresetModels {
                profile: SpotProfile::Linear,
                ..base
            },
            Preset::Gltf => PresetModels {
                attenuation: "inverse_square",
                profile: SpotProfile::Squared,
                min_width: 0.001,
                clamp_cones: true,
                specular_model: SpecularModel::Blinn,
                ..base
            },
            Preset::Filament => PresetModels {
                attenuation: "windowed",
                profile: SpotProfile::Squared,
                min_width: 1.0 / 1024.0,
                clamp_cones: true,
                specular_model: SpecularModel::Blinn,
                gamma: srgb,
                ..base
            },
            Preset::Bevy => PresetModels {
                attenuation: "windowed",
                profile: SpotProfile::Squared,
                min_width: 1e-4,
                clamp_cones: true,
                specular_model: SpecularModel::Blinn,
                gamma: srgb,
                positioned_intensity_scale: 1.0 / (4.0 * PI),
            },
            Preset::ThreeJs => PresetModels {
                attenuation: "threejs",
                clamp_cones: true,
                specular_model: SpecularModel::Blinn,
                gamma: srgb,
                ..base
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for p in Preset::ALL {
            assert_eq!(Preset::parse(p.name()), Some(p));
        }
        assert_eq!(Preset::parse("unreal"), None);
    }
}
