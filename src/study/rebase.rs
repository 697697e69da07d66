//! The large-world-coordinates study: the error at growing offsets with the inputs
//! rounded in world coordinates, and rebased to the camera first.

use serde::Serialize;

use crate::error::Result;
use crate::eval::{cpu, reference};
use crate::gpu::Gpu;
use crate::input::points::Points;
use crate::kernel::pack::PackedScene;
use crate::scene::Scene;

/// The rebasing study at one world offset: max relative error against f64 of the
/// specialized precise kernel, with the scene and points rounded to f32 in world
/// coordinates (`[0]`) and rebased to the camera first (`[1]`).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct RebaseRow {
    pub offset: f64,
    pub cpu: [f64; 2],
    pub gpu: Option<[f64; 2]>,
}

/// World offsets of the study.
pub const REBASE_OFFSETS: [f64; 4] = [0.0, 1e5, 1e6, 1e7];

/// A local scene (camera 2 above, a point light 0.5 from the middle, specular),
/// as JSON with every position moved by `offset` in x and y (written with f64's
/// shortest round-trip digits), and 256 points on a 0.4-wide patch at z = 0.
fn study_case(offset: f64) -> (String, Vec<[f64; 6]>) {
    let o = |x: f64| x + offset;
    let json = format!(
        r#"{{"camera": [{}, {}, 2], "ambient": [0.05, 0.05, 0.05],
            "material": {{"specular": [0.5, 0.5, 0.5], "shininess": 32}}, "gamma": "none",
            "lights": [{{"kind": "point", "position": [{}, {}, 0.4],
                         "attenuation": {{"constant": 1, "linear": 0.1, "quadratic": 0.01}}}}]}}"#,
        o(0.05),
        o(0.0),
        o(0.3),
        o(0.0)
    );
    let mut rows = Vec::new();
    for i in 0..16 {
        for j in 0..16 {
            // Coordinates with many digits, so rounding to f32 loses some.
            let x = -0.2 + 0.4 * (f64::from(i) + 0.37) / 16.0;
            let y = -0.2 + 0.4 * (f64::from(j) + 0.61) / 16.0;
            rows.push([o(x), o(y), 0.0, 0.1 * x, -0.1 * y, 1.0]);
        }
    }
    (json, rows)
}

/// Measures what rebasing removes at each offset: the truth is the f64 reference
/// of the local scene (offset 0), since lighting is translation invariant.
pub fn rebase_study(gpu: Option<&Gpu>, offsets: &[f64]) -> Result<Vec<RebaseRow>> {
    let (local_json, local_rows) = study_case(0.0);
    let local_scene = Scene::from_json(&local_json, "study")?;
    let local = Points::from_world_rows(&local_rows, [0.0; 3], "study")?;
    let truth = reference::evaluate(&local_scene, &local);
    let rel = |v: &[[f32; 3]]| {
        v.iter()
            .zip(&truth)
            .flat_map(|(v, t)| (0..3).map(move |c| (f64::from(v[c]) - t[c]).abs() / t[c].abs()))
            .fold(0.0, f64::max)
    };
    offsets
        .iter()
        .map(|&offset| {
            let (json, rows) = study_case(offset);
            let world = (
                Scene::from_json(&json, "study")?,
                Points::from_world_rows(&rows, [0.0; 3], "study")?,
            );
            let camera = Scene::camera_in_json(&json);
            let rebased = (
                Scene::from_json_relative_to(&json, "study", camera)?,
                Points::from_world_rows(&rows, camera, "study")?,
            );
            let cpu_err = |(s, p): &(Scene, Points)| {
                rel(&cpu::evaluate_packed(
                    &PackedScene::new(s),
                    p,
                    crate::kernel::features::Kernel::Specialized,
                ))
            };
            let gpu_err =
                |g: &Gpu, (s, p): &(Scene, Points)| -> Result<f64> { Ok(rel(&g.evaluate(s, p)?)) };
            Ok(RebaseRow {
                offset,
                cpu: [cpu_err(&world), cpu_err(&rebased)],
                gpu: match gpu {
                    Some(g) => Some([gpu_err(g, &world)?, gpu_err(g, &rebased)?]),
                    None => None,
                },
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rebasing_removes_the_large_coordinate_error_on_the_cpu() {
        let rows = rebase_study(None, &[0.0, 1e6]).unwrap();
        // At the origin both are the f32 evaluation's own error.
        assert!(
            rows[0].cpu[0] < 1e-5 && rows[0].cpu[1] < 1e-5,
            "{:?}",
            rows[0]
        );
        // At 1e6 rounding moves the light by up to 1/32 of its 0.5 distance.
        assert!(rows[1].cpu[0] > 1e-3, "{:?}", rows[1]);
        assert!(rows[1].cpu[1] < 1e-5, "{:?}", rows[1]);
    }
}
