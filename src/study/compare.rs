//! How far the presets' light models differ on one scene: each preset's scene
//! evaluated by the f64 reference (the differences are the models', not the
//! evaluators'), compared pair by pair, as displayed (each preset's output
//! transfer, clamped to [0, 1]) and in linear light (no transfer).

use serde::Serialize;

use crate::error::Result;
use crate::eval::reference;
use crate::input::points::Points;
use crate::scene::Preset;
use crate::scene::{Gamma, Scene};

/// One pair of presets.
#[derive(Debug, Clone, Serialize)]
pub struct PairDifference {
    pub a: &'static str,
    pub b: &'static str,
    /// Displayed values: max and mean over points and channels of |a − b|.
    pub displayed_max: f64,
    pub displayed_mean: f64,
    /// The point where the displayed difference is largest.
    pub displayed_at: usize,
    /// Linear light, no transfer.
    pub linear_max: f64,
    pub linear_mean: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct CompareReport {
    pub points: usize,
    /// Each preset's models as `Features::describe` words, in order.
    pub presets: Vec<(&'static str, String)>,
    pub pairs: Vec<PairDifference>,
}

/// Each preset's displayed colors (clamped transfer output), for images and meshes.
pub struct PresetColors {
    pub preset: Preset,
    pub scene: Scene,
    pub displayed: Vec<[f64; 3]>,
    pub linear: Vec<[f64; 3]>,
}

/// Evaluates `points` under each preset; `scene_for` builds the scene the way
/// that preset reads it (the scene file re-read with the preset in place of its own).
pub fn evaluate_presets(
    presets: &[Preset],
    points: &Points,
    scene_for: impl Fn(Preset) -> Result<Scene>,
) -> Result<Vec<PresetColors>> {
    presets
        .iter()
        .map(|&preset| {
            let scene = scene_for(preset)?;
            let displayed = reference::evaluate(&scene, points)
                .into_iter()
                .map(|c| c.map(|x| x.clamp(0.0, 1.0)))
                .collect();
            let linear_scene = Scene {
                gamma: Gamma::None,
                ..scene.clone()
            };
            let linear = reference::evaluate(&linear_scene, points);
            Ok(PresetColors {
                preset,
                scene,
                displayed,
                linear,
            })
        })
        .collect()
}

fn differences(a: &[[f64; 3]], b: &[[f64; 3]]) -> (f64, f64, usize) {
    let (mut max, mut sum, mut at, mut n) = (0.0f64, 0.0, 0, 0usize);
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        for c in 0..3 {
            let d = (x[c] - y[c]).abs();
            // Two infinities (a light at a point, 1/d²) are the same value.
            let d = if d.is_nan() { 0.0 } else { d };
            if d > max {
                max = d;
                at = i;
            }
            if d.is_finite() {
                sum += d;
                n += 1;
            }
        }
    }
    (max, if n > 0 { sum / n as f64 } else { 0.0 }, at)
}

/// Every pair of `colors`, in order.
pub fn compare(colors: &[PresetColors]) -> CompareReport {
    let mut pairs = Vec::new();
    for (i, a) in colors.iter().enumerate() {
        for b in &colors[i + 1..] {
            let (dmax, dmean, at) = differences(&a.displayed, &b.displayed);
            let (lmax, lmean, _) = differences(&a.linear, &b.linear);
            pairs.push(PairDifference {
                a: a.preset.name(),
                b: b.preset.name(),
                displayed_max: dmax,
                displayed_mean: dmean,
                displayed_at: at,
                linear_max: lmax,
                linear_mean: lmean,
            });
        }
    }
    CompareReport {
        points: colors.first().map_or(0, |c| c.displayed.len()),
        presets: colors
            .iter()
            .map(|c| {
                (
                    c.preset.name(),
                    crate::kernel::features::Features::of(&c.scene).describe(),
                )
            })
            .collect(),
        pairs,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_take_max_mean_and_where() {
        let a = [[0.0, 0.5, 1.0], [0.2, 0.2, 0.2]];
        let b = [[0.0, 0.25, 1.0], [0.2, 0.2, 0.9]];
        let (max, mean, at) = differences(&a, &b);
        assert_eq!(at, 1);
        assert!((max - 0.7).abs() < 1e-15);
        assert!((mean - (0.25 + 0.7) / 6.0).abs() < 1e-15);
    }
}
