//! Large world coordinates: positions rebased to a local origin in f64 on the CPU
//! before they are rounded to f32 and uploaded.
//!
//! f32 spacing is 1/128 at 1e5, 1/16 at 1e6 and 1 at 1e7, so a light 0.5 away from
//! a point at 1e6 is placed to ~6% of that distance once rounded; rebasing first
//! keeps the local precision (lighting is translation invariant, so the colors are
//! the same function of the rebased inputs).

use std::path::Path;

use crate::error::{Error, Result};
use crate::input::points::Points;
use crate::scene::Scene;

/// Where the local origin is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// The camera position as written in the scene file.
    Camera,
    /// The mean of the points' positions.
    Centroid,
}

/// The mean position of f64 rows (`[x, y, z, ...]`); the origin for an empty set.
pub fn centroid(rows: &[[f64; 6]]) -> [f64; 3] {
    if rows.is_empty() {
        return [0.0; 3];
    }
    let mut sum = [0.0; 3];
    for r in rows {
        for c in 0..3 {
            sum[c] += r[c];
        }
    }
    sum.map(|s| s / rows.len() as f64)
}

/// Reads a scene and points with every position relative to `origin`, subtracted
/// in f64 before rounding to f32; returns them and the origin used.
pub fn load_rebased(
    scene_path: &Path,
    points_path: &Path,
    origin: Origin,
) -> Result<(Scene, Points, [f64; 3])> {
    let label = scene_path.display().to_string();
    let bytes = std::fs::read(scene_path).map_err(|e| Error::io(&label, e))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| Error::input(&label, "", format!("not valid UTF-8 ({e})")))?;
    let rows = Points::world_rows_from_csv_file(points_path)?;
    let o = match origin {
        Origin::Camera => Scene::camera_in_json(&text),
        Origin::Centroid => centroid(&rows),
    };
    let scene = Scene::from_json_relative_to(&text, &label, o)?;
    let points = Points::from_world_rows(&rows, o, &points_path.display().to_string())?;
    Ok((scene, points, o))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rebasing_subtracts_in_f64_before_rounding() {
        let json = r#"{"camera": [1000000.03, 0, 0], "look_at": [1000001.03, 0, 0],
            "lights": [{"kind": "point", "position": [1000000.53, 2, 3]},
                       {"kind": "directional", "position": [1, 0, 0, 0]}]}"#;
        let o = Scene::camera_in_json(json);
        assert_eq!(o, [1000000.03, 0.0, 0.0]);
        let s = Scene::from_json_relative_to(json, "s.json", o).unwrap();
        assert_eq!(s.camera, [0.0, 0.0, 0.0]);
        assert_eq!(s.look_at.unwrap()[0], 1.0);
        let crate::scene::LightSource::Point { position, .. } = s.lights[0].source else {
            panic!("a point light");
        };
        // 0.5 exactly, where rounding 1000000.53 to f32 first would give 0.5 ± 1/32.
        assert!((position[0] - 0.5).abs() < 1e-6, "{position:?}");
        // A directional light has no position to move.
        assert_eq!(
            s.lights[1].source,
            crate::scene::LightSource::Directional {
                direction: [-1.0, 0.0, 0.0]
            }
        );
    }
}
