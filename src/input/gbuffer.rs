//! G-buffers for per-texel lighting: world position and normal per texel, as a
//! deferred renderer's lighting pass reads them.
//!
//! Two producers: [`GBuffer::procedural`], a built-in view (a ground plane and
//! four spheres) ray-cast analytically in f64 per texel, and
//! [`GBuffer::from_points`], a points file laid out row-major.

use glam::DVec3;

use crate::error::{Error, Result};
use crate::input::points::Points;
use crate::input::view::View;
use crate::scene::Scene;

/// Largest image side `render` accepts; tiling handles anything up to it.
pub const MAX_SIDE: u32 = 65536;
/// Largest texel count accepted (about 1.6 GiB per f32 RGBA plane).
pub const MAX_TEXELS: u64 = 1 << 27;

/// A row-major G-buffer. `positions[i].w` is 1 where a surface was hit and 0 for
/// background, which every evaluator leaves black.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GBuffer {
    pub width: u32,
    pub height: u32,
    pub positions: Vec<[f32; 4]>,
    pub normals: Vec<[f32; 4]>,
}

/// Checks requested image dimensions; `what` names the source in the error.
pub fn check_size(width: u32, height: u32, what: &str) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::input(
            what,
            "",
            format!("image size {width}x{height}: width and height must be at least 1"),
        ));
    }
    if width > MAX_SIDE || height > MAX_SIDE || u64::from(width) * u64::from(height) > MAX_TEXELS {
        return Err(Error::input(
            what,
            "",
            format!(
                "image size {width}x{height} is too large (at most {MAX_SIDE} a side and {MAX_TEXELS} texels)"
            ),
        ));
    }
    Ok(())
}

/// An analytic sphere of the ray-cast view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    pub center: DVec3,
    pub radius: f64,
}

/// The procedural view's geometry: a ground plane at y = −1 and four spheres on it.
const GROUND_Y: f64 = -1.0;
/// The ground ends this far from the camera (a far plane), so no texel holds an
/// absurdly distant point.
const FAR: f64 = crate::input::view::PROCEDURAL_FAR;

fn spheres() -> [Sphere; 4] {
    let s = |x, y, z, radius| Sphere {
        center: DVec3::new(x, y, z),
        radius,
    };
    [
        s(0.0, 0.0, 0.0, 1.0),
        s(-2.3, -0.4, -0.6, 0.6),
        s(2.1, -0.3, 0.7, 0.7),
        s(0.9, -0.7, 2.0, 0.3),
    ]
}

/// Nearest hit distance along a unit ray, if any.
fn hit_sphere(s: &Sphere, origin: DVec3, dir: DVec3) -> Option<f64> {
    let oc = origin - s.center;
    let b = oc.dot(dir);
    let c = oc.length_squared() - s.radius * s.radius;
    let disc = b * b - c;
    if disc < 0.0 {
        return None;
    }
    let root = disc.sqrt();
    [-b - root, -b + root].into_iter().find(|&t| t > 1e-9)
}

impl GBuffer {
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// A `width` × `height` G-buffer of background only.
    pub fn background(width: u32, height: u32) -> GBuffer {
        let n = width as usize * height as usize;
        GBuffer {
            width,
            height,
            positions: vec![[0.0; 4]; n],
            normals: vec![[0.0; 4]; n],
        }
    }

    /// Texels where a surface was hit.
    pub fn covered(&self) -> usize {
        self.positions.iter().filter(|p| p[3] != 0.0).count()
    }

    /// The built-in view from the scene's camera toward `look_at` with `fov_deg`
    /// (vertical), square pixels, rays through texel centres ([`View::ray`]).
    pub fn procedural(scene: &Scene, width: u32, height: u32) -> GBuffer {
        GBuffer::ray_cast(
            &View::of_scene(scene),
            &spheres(),
            Some(GROUND_Y),
            width,
            height,
        )
    }

    /// Spheres (and a ground plane at `ground_y`, up to [`FAR`]) ray-cast in f64
    /// from `view`: the analytic G-buffer.
    pub fn ray_cast(
        view: &View,
        spheres: &[Sphere],
        ground_y: Option<f64>,
        width: u32,
        height: u32,
    ) -> GBuffer {
        let eye = view.eye;
        let mut g = GBuffer::background(width, height);
        use rayon::prelude::*;
        g.positions
            .par_chunks_mut(width as usize)
            .zip(g.normals.par_chunks_mut(width as usize))
            .enumerate()
            .for_each(|(j, (prow, nrow))| {
                for (i, (p, nn)) in prow.iter_mut().zip(nrow.iter_mut()).enumerate() {
                    let dir = view.ray(i as u32, j as u32, width, height);
                    let mut best: Option<(f64, DVec3)> = None;
                    for s in spheres {
                        if let Some(t) = hit_sphere(s, eye, dir) {
                            if best.is_none_or(|(bt, _)| t < bt) {
                                best = Some((t, (eye + t * dir - s.center) / s.radius));
                            }
                        }
                    }
                    if let Some(ground) = ground_y.filter(|_| dir.y < 0.0) {
                        let t = (ground - eye.y) / dir.y;
                        if t > 0.0 && t < FAR && best.is_none_or(|(bt, _)| t < bt) {
                            best = Some((t, DVec3::Y));
                        }
                    }
                    if let Some((t, normal)) = best {
                        let hit = eye + t * dir;
                        *p = [hit.x as f32, hit.y as f32, hit.z as f32, 1.0];
                        *nn = [normal.x as f32, normal.y as f32, normal.z as f32, 0.0];
                    }
                }
            });
        g
    }

    /// The points laid out row-major as a `width` × ⌈N/width⌉ G-buffer; texels past
    /// the last point are background.
    pub fn from_points(points: &Points, width: u32) -> GBuffer {
        let width = width.max(1);
        let n = points.len();
        let height = n.div_ceil(width as usize) as u32;
        let total = width as usize * height as usize;
        let mut positions: Vec<[f32; 4]> = points
            .positions
            .iter()
            .map(|p| [p[0], p[1], p[2], 1.0])
            .collect();
        let mut normals = points.normals.clone();
        positions.resize(total, [0.0; 4]);
        normals.resize(total, [0.0; 4]);
        GBuffer {
            width,
            height,
            positions,
            normals,
        }
    }

    /// The rectangle `[x0, x0+w) × [y0, y0+h)` as its own G-buffer.
    pub fn tile(&self, x0: u32, y0: u32, w: u32, h: u32) -> GBuffer {
        let mut t = GBuffer {
            width: w,
            height: h,
            positions: Vec::with_capacity(w as usize * h as usize),
            normals: Vec::with_capacity(w as usize * h as usize),
        };
        for y in y0..y0 + h {
            let start = y as usize * self.width as usize + x0 as usize;
            t.positions
                .extend_from_slice(&self.positions[start..start + w as usize]);
            t.normals
                .extend_from_slice(&self.normals[start..start + w as usize]);
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::builtin::default_scene;

    #[test]
    fn procedural_view_sees_spheres_ground_and_sky() {
        let g = GBuffer::procedural(&default_scene(), 160, 90);
        assert_eq!(g.len(), 160 * 90);
        let covered = g.covered();
        assert!(
            covered > g.len() / 2 && covered < g.len(),
            "covered {covered}"
        );
        // The centre texel looks at the big sphere: a unit normal facing the camera.
        let c = g.normals[45 * 160 + 80];
        let len = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        assert!((len - 1.0).abs() < 1e-6 && c[2] > 0.5, "{c:?}");
        // The top row is sky (the camera looks down at the ground).
        assert!(g.positions[..160].iter().all(|p| p[3] == 0.0));
        // The bottom row is ground.
        assert!(g.normals[(89 * 160)..]
            .iter()
            .all(|n| *n == [0.0, 1.0, 0.0, 0.0]));
    }

    #[test]
    fn points_layout_is_row_major_with_background_padding() {
        let mut p = Points::default();
        for i in 0..5 {
            p.push([i as f32, 0.0, 0.0], [0.0, 0.0, 1.0]);
        }
        let g = GBuffer::from_points(&p, 2);
        assert_eq!((g.width, g.height), (2, 3));
        assert_eq!(g.positions[4], [4.0, 0.0, 0.0, 1.0]);
        assert_eq!(g.positions[5], [0.0; 4]);
        let t = g.tile(1, 1, 1, 2);
        assert_eq!(t.positions, vec![[3.0, 0.0, 0.0, 1.0], [0.0; 4]]);
    }

    #[test]
    fn sizes_are_checked() {
        assert!(check_size(0, 10, "x").is_err());
        assert!(check_size(70000, 10, "x").is_err());
        assert!(check_size(65536, 65536, "x").is_err());
        assert!(check_size(8192, 8192, "x").is_ok());
    }
}
