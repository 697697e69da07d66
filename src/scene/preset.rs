//! Presets: one scene field that selects a system's combination of light models,
//! so a scene written once evaluates the way each system would. The facts behind
//! each row are the systems' own sources and specifications (README, "Light
//! models", which names them); the preset only fills what the scene leaves out.

use std::f32::consts::PI;

use crate::scene::{AttenuationModel, Gamma, Preset, SpecularModel, SpotProfile};

/// The range a windowed model uses when a light gives none (Bevy's `PointLight`
/// default; Filament's falloff radius is always set by its users, and we use the
/// same value so one scene compares under both).
pub const DEFAULT_RANGE: f32 = 20.0;

/// What a preset supplies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PresetModels {
    /// The attenuation model name used when a light's attenuation has no `model`.
    pub attenuation: AttenuationModel,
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
    pub fn models(self) -> PresetModels {
        let srgb = Gamma::Srgb;
        let base = PresetModels {
            attenuation: AttenuationModel::Polynomial,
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
                attenuation: AttenuationModel::InverseSquare,
                profile: SpotProfile::Squared,
                min_width: 0.001,
                clamp_cones: true,
                specular_model: SpecularModel::Blinn,
                ..base
            },
            Preset::Filament => PresetModels {
                attenuation: AttenuationModel::Windowed,
                profile: SpotProfile::Squared,
                min_width: 1.0 / 1024.0,
                clamp_cones: true,
                specular_model: SpecularModel::Blinn,
                gamma: srgb,
                ..base
            },
            Preset::Bevy => PresetModels {
                attenuation: AttenuationModel::Windowed,
                profile: SpotProfile::Squared,
                min_width: 1e-4,
                clamp_cones: true,
                specular_model: SpecularModel::Blinn,
                gamma: srgb,
                positioned_intensity_scale: 1.0 / (4.0 * PI),
            },
            Preset::ThreeJs => PresetModels {
                attenuation: AttenuationModel::ThreeJs,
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
