//! Scenes written as scene-file JSON (the city generator's output, round trips).

use serde_json::{json, Value};

use crate::scene::*;

impl Scene {
    /// The scene as scene-file JSON; [`Scene::from_json`] reads it back to an equal
    /// scene (f32 values print as their shortest round-trip decimals). Every model
    /// is written out, so the JSON names no preset and reads back as `lecture`'s
    /// with the same lights.
    pub fn to_json(&self) -> String {
        let v3 = |v: [f32; 3]| json!(v);
        let attenuation = |a: &Attenuation| match *a {
            Attenuation::Polynomial {
                constant,
                linear,
                quadratic,
            } => {
                json!({"model": "polynomial", "constant": constant, "linear": linear, "quadratic": quadratic})
            }
            Attenuation::InverseSquare { range } => match range {
                Some(r) => json!({"model": "inverse_square", "range": r}),
                None => json!({"model": "inverse_square"}),
            },
            Attenuation::Windowed { range } => json!({"model": "windowed", "range": range}),
            Attenuation::ThreeJs { distance, decay } if distance > 0.0 => {
                json!({"model": "threejs", "range": distance, "decay": decay})
            }
            Attenuation::ThreeJs { decay, .. } => json!({"model": "threejs", "decay": decay}),
        };
        let lights: Vec<Value> = self
            .lights
            .iter()
            .map(|l| {
                let mut o = match &l.source {
                    LightSource::Directional { direction } => {
                        json!({"kind": "directional", "direction": v3(*direction)})
                    }
                    LightSource::Point {
                        position,
                        attenuation: a,
                    } => json!({"kind": "point", "position": v3(*position), "attenuation": attenuation(a)}),
                    LightSource::Spot {
                        position,
                        direction,
                        attenuation: a,
                        cone,
                    } => {
                        let mut o = json!({"kind": "spot", "position": v3(*position),
                            "direction": v3(*direction), "attenuation": attenuation(a),
                            "outer_deg": cone.outer_deg, "exponent": cone.exponent,
                            "profile": cone.profile.name(), "min_width": cone.min_width});
                        if let Some(inner) = cone.inner_deg {
                            o["inner_deg"] = json!(inner);
                        }
                        o
                    }
                };
                o["color"] = v3(l.color);
                o["intensity"] = json!(l.intensity);
                o
            })
            .collect();
        let m = &self.material;
        let gamma = match self.gamma {
            Gamma::Power { exponent, scale } => json!({"exponent": exponent, "scale": scale}),
            Gamma::None => json!("none"),
            Gamma::Srgb => json!("srgb"),
        };
        let mut root = json!({
            "camera": v3(self.camera),
            "fov_deg": self.fov_deg,
            "ambient": v3(self.ambient),
            "material": {"ambient": v3(m.ambient), "diffuse": v3(m.diffuse),
                "specular": v3(m.specular), "emissive": v3(m.emissive), "shininess": m.shininess},
            "specular_model": match self.specular_model {
                SpecularModel::Phong => "phong",
                SpecularModel::Blinn => "blinn",
            },
            "gamma": gamma,
            "lights": lights,
        });
        if let Some(l) = self.look_at {
            root["look_at"] = v3(l);
        }
        if let Some(m) = self.model_matrix {
            root["model"] = json!(m);
        }
        match self.exposure {
            Some(Exposure::Ev100(e)) => root["exposure"] = json!({"ev100": e}),
            Some(Exposure::Scale(s)) => root["exposure"] = json!({"scale": s}),
            None => {}
        }
        if let Some(n) = self.near {
            root["near"] = json!(n);
        }
        serde_json::to_string_pretty(&root).expect("a JSON value serializes")
    }
}
