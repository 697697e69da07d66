//! A spot cone's edges, derived once in f64 and shared by every evaluator, so all
//! agree on which cones are hard.

use crate::scene::{SpotCone, SpotProfile};

/// The edge profile an evaluator applies. The discriminants are the kernels'
/// `CONE_*` codes (`shaders/types.wgsl`; checked in `kernel::layout`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Edge {
    Hard = 0,
    Smoothstep = 1,
    Linear = 2,
    Squared = 3,
}

/// A spot cone's edges as cosines, and the profile the evaluators use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpotEdges {
    /// cos(outer): a point with cos_t >= this is inside a hard cone.
    pub cos_outer: f64,
    /// cos(inner) of a smooth edge (`None` for a hard one, and for a `squared`
    /// edge without an inner angle below the outer).
    pub cos_inner: Option<f64>,
    /// The edge as evaluated.
    pub profile: Edge,
    /// The edge's scale, t = clamp((cos_t − cos_outer)·scale, 0, 1): 1/(cos_inner −
    /// cos_outer), or for `squared` 1/max(min_width, cos_inner − cos_outer); 0 for hard.
    pub scale: f64,
}

/// The cone's edges. A smooth edge (smoothstep or linear) needs `inner_deg <
/// outer_deg`, and cosines far enough apart that `1 / (cos_inner - cos_outer)`
/// fits in f32 (only angles within about 1e-17 rad of 0° or 180° fail): such an
/// edge is sharper than f32 can resolve, and every evaluator treats it as hard,
/// so none divides by a degenerate width. A `squared` edge floors its width at
/// `min_width` as glTF, Filament and Bevy do, and is hard only when both are 0.
pub fn spot_edges(cone: &SpotCone) -> SpotEdges {
    let cos_outer = f64::from(cone.outer_deg).to_radians().cos();
    let cos_inner = cone
        .inner_deg
        .filter(|&inner| inner < cone.outer_deg)
        .map(|inner| f64::from(inner).to_radians().cos())
        .filter(|&ci| ci > cos_outer);
    let fits = |scale: f64| scale.is_finite() && scale <= f64::from(f32::MAX);
    let hard = SpotEdges {
        cos_outer,
        cos_inner: None,
        profile: Edge::Hard,
        scale: 0.0,
    };
    let smooth = |profile| match cos_inner {
        Some(ci) if fits(1.0 / (ci - cos_outer)) => SpotEdges {
            cos_outer,
            cos_inner: Some(ci),
            profile,
            scale: 1.0 / (ci - cos_outer),
        },
        _ => hard,
    };
    match cone.profile {
        SpotProfile::Hard | SpotProfile::Exponent => hard,
        SpotProfile::Smoothstep => smooth(Edge::Smoothstep),
        SpotProfile::Linear => smooth(Edge::Linear),
        SpotProfile::Squared => {
            let width = cos_inner
                .map_or(0.0, |ci| ci - cos_outer)
                .max(cone.min_width.into());
            if width > 0.0 && fits(1.0 / width) {
                SpotEdges {
                    cos_outer,
                    cos_inner,
                    profile: Edge::Squared,
                    scale: 1.0 / width,
                }
            } else {
                hard
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cone_edges_follow_inner_and_outer() {
        let cone = SpotCone::new;
        let hard = spot_edges(&cone(30.0, None));
        assert_eq!(hard.cos_outer, 30f64.to_radians().cos());
        assert_eq!(hard.cos_inner, None);
        // inner >= outer is a hard cone.
        assert_eq!(spot_edges(&cone(30.0, Some(30.0))).cos_inner, None);
        assert_eq!(spot_edges(&cone(30.0, Some(40.0))).cos_inner, None);
        assert_eq!(
            spot_edges(&cone(30.0, Some(25.0))).cos_inner,
            Some(25f64.to_radians().cos())
        );
        // Distinct f32 angles whose f64 cosines coincide (both round to 1.0) are hard.
        assert_eq!(spot_edges(&cone(1e-9, Some(0.0))).cos_inner, None);
    }
}
