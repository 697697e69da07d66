//! The pinhole camera of rendered views: the basis every G-buffer producer uses
//! (the analytic ray caster and the rasterizer), its projection, and the default
//! view of a mesh whose scene gives none.

use glam::{DMat4, DVec3, DVec4};

use crate::error::{Error, Result};
use crate::scene::Scene;

/// A perspective camera: eye, orthonormal basis, vertical field of view and the
/// depth range a rasterizer keeps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub eye: DVec3,
    /// Unit view direction.
    pub forward: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    pub fov_deg: f64,
    pub near: f64,
    pub far: f64,
}

/// Where a mesh picture's camera came from, for messages and reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewSource {
    /// The scene's `camera`, `look_at` and `fov_deg` (a glTF file's first camera
    /// becomes these).
    Scene,
    /// The default: see [`View::framing`].
    Framed,
}

/// The far plane of the analytic view (the ground ends there).
pub const PROCEDURAL_FAR: f64 = 200.0;
/// Beyond this far/near ratio a 24-bit-mantissa depth buffer cannot order
/// surfaces a near-plane's distance apart at the far end (depth32float).
pub const MAX_DEPTH_RATIO: f64 = 1e7;
/// The default view's elevation above the model's centre, degrees.
pub const FRAMING_ELEVATION_DEG: f64 = 20.0;

impl View {
    /// A camera at `eye` looking along `forward` (any length > 0). Right is
    /// forward × world up (y; −z when looking straight up or down), up is
    /// right × forward: OpenGL's and glam's `look_at_rh` convention.
    pub fn looking(eye: DVec3, forward: DVec3, fov_deg: f64, near: f64, far: f64) -> View {
        let forward = forward.normalize();
        let up_hint = if forward.cross(DVec3::Y).length_squared() < 1e-12 {
            DVec3::NEG_Z
        } else {
            DVec3::Y
        };
        let right = forward.cross(up_hint).normalize();
        View {
            eye,
            forward,
            right,
            up: right.cross(forward),
            fov_deg,
            near,
            far,
        }
    }

    /// The scene's camera toward `look_at` (or −z), with the analytic view's
    /// depth range.
    pub fn of_scene(scene: &Scene) -> View {
        let eye = DVec3::from_array(scene.camera.map(f64::from));
        View::looking(
            eye,
            scene.view_direction(),
            scene.fov_deg.into(),
            scene.near.map_or(1e-3, f64::from),
            PROCEDURAL_FAR,
        )
    }

    /// The default view of a model with bounding box `[lo, hi]`: from +z and
    /// [`FRAMING_ELEVATION_DEG`] above, looking at the box's centre, at the
    /// distance where the box's bounding sphere just fits the vertical field of
    /// view `fov_deg` (and, for a picture narrower than tall, the horizontal one).
    pub fn framing(lo: DVec3, hi: DVec3, fov_deg: f64, aspect: f64) -> View {
        let centre = (lo + hi) / 2.0;
        let radius = ((hi - lo).length() / 2.0).max(f64::MIN_POSITIVE.sqrt());
        let half_v = (fov_deg.to_radians() / 2.0).tan();
        let half = half_v.min(half_v * aspect).atan();
        let distance = radius / half.sin();
        let e = FRAMING_ELEVATION_DEG.to_radians();
        let back = DVec3::new(0.0, e.sin(), e.cos());
        // distance > radius (sin < 1): the near plane halfway to the sphere.
        View::looking(
            centre + distance * back,
            -back,
            fov_deg,
            (distance - radius) / 2.0,
            (distance + radius) * (1.0 + 1e-3),
        )
    }

    fn with_depth(self, near: f64, far: f64) -> View {
        View { near, far, ..self }
    }

    /// The unit ray through the centre of texel (i, j) of a `width` × `height`
    /// image (row 0 at the top).
    pub fn ray(&self, i: u32, j: u32, width: u32, height: u32) -> DVec3 {
        let half = (self.fov_deg.to_radians() / 2.0).tan();
        let aspect = f64::from(width) / f64::from(height);
        let y = (1.0 - 2.0 * (f64::from(j) + 0.5) / f64::from(height)) * half;
        let x = (2.0 * (f64::from(i) + 0.5) / f64::from(width) - 1.0) * half * aspect;
        (self.forward + x * self.right + y * self.up).normalize()
    }

    /// World to clip space for the tile `[x0, x0 + w) × [y0, y0 + h)` of a
    /// `width` × `height` picture: the whole picture's projection (wgpu's depth
    /// range [0, 1]) followed by the scale and shift that map the tile's texels to
    /// the whole of NDC, so a texel's centre samples the same ray as in the whole.
    pub fn clip_from_world(&self, width: u32, height: u32, tile: [u32; 4]) -> DMat4 {
        let aspect = f64::from(width) / f64::from(height);
        let (n, f) = (self.near, self.far);
        let cot = 1.0 / (self.fov_deg.to_radians() / 2.0).tan();
        // Right-handed, looking down −z, depth 0 at the near plane and 1 at the far
        // (wgpu's range): z_clip = f/(n−f)·z + n·f/(n−f), w_clip = −z.
        let projection = DMat4::from_cols(
            DVec4::new(cot / aspect, 0.0, 0.0, 0.0),
            DVec4::new(0.0, cot, 0.0, 0.0),
            DVec4::new(0.0, 0.0, f / (n - f), -1.0),
            DVec4::new(0.0, 0.0, n * f / (n - f), 0.0),
        );
        // Rows right, up, −forward; the eye to the origin.
        let (r, u, b) = (self.right, self.up, -self.forward);
        let view = DMat4::from_cols(
            DVec4::new(r.x, u.x, b.x, 0.0),
            DVec4::new(r.y, u.y, b.y, 0.0),
            DVec4::new(r.z, u.z, b.z, 0.0),
            DVec4::new(-r.dot(self.eye), -u.dot(self.eye), -b.dot(self.eye), 1.0),
        );
        let [x0, y0, w, h] = tile.map(f64::from);
        let (fw, fh) = (f64::from(width), f64::from(height));
        // x_tile = x · W/w + (W − 2·x0)/w − 1; y_tile = y · H/h + 1 − (H − 2·y0)/h.
        let to_tile = DMat4::from_cols(
            DVec4::new(fw / w, 0.0, 0.0, 0.0),
            DVec4::new(0.0, fh / h, 0.0, 0.0),
            DVec4::new(0.0, 0.0, 1.0, 0.0),
            DVec4::new(
                (fw - 2.0 * x0) / w - 1.0,
                1.0 - (fh - 2.0 * y0) / h,
                0.0,
                1.0,
            ),
        );
        to_tile * projection * view
    }

    /// The checks a rasterized picture needs, naming `what` (the scene's file and
    /// field): a near plane > 0, a far plane beyond it within [`MAX_DEPTH_RATIO`],
    /// and a finite, invertible projection.
    pub fn check(&self, width: u32, height: u32, what: &str) -> Result<()> {
        let bad = |field: &str, message: String| Err(Error::input(what, field, message));
        if !(self.near > 0.0 && self.near.is_finite()) {
            return bad(
                "near",
                format!("the near plane is {}: it must be > 0", self.near),
            );
        }
        // NaN fails too.
        if self.far.partial_cmp(&self.near) != Some(std::cmp::Ordering::Greater) {
            return bad(
                "near",
                format!(
                    "the near plane ({}) lies beyond the whole model (farthest at {}): nothing would be drawn",
                    self.near, self.far
                ),
            );
        }
        if self.far / self.near > MAX_DEPTH_RATIO {
            return bad(
                "near",
                format!(
                    "the near plane {:e} is {:.1e} times nearer than the far end of the model ({:e}); a depth buffer cannot order surfaces beyond {MAX_DEPTH_RATIO:e}: raise `near`",
                    self.near,
                    self.far / self.near,
                    self.far
                ),
            );
        }
        let m = self.clip_from_world(width, height, [0, 0, width, height]);
        let det = m.determinant();
        if !(m.is_finite() && det.is_finite() && det != 0.0 && self.forward.is_finite()) {
            return bad(
                "camera",
                "the projection is degenerate (not finite or not invertible)".to_string(),
            );
        }
        Ok(())
    }
}

/// The view of a mesh picture with bounding box `[lo, hi]`: the scene's when it
/// gives one (`camera` or `look_at`, or a glTF camera), else [`View::framing`].
/// The scene's `near` applies to either; without it the near plane is half the
/// distance from the eye to the box, which needs an eye outside it. `what`
/// names the scene in errors.
pub fn mesh_view(
    scene: &Scene,
    source: ViewSource,
    (lo, hi): (DVec3, DVec3),
    (width, height): (u32, u32),
    what: &str,
) -> Result<View> {
    let aspect = f64::from(width) / f64::from(height);
    let framed = View::framing(lo, hi, scene.fov_deg.into(), aspect);
    let mut view = match source {
        ViewSource::Framed => framed,
        ViewSource::Scene => {
            let s = View::of_scene(scene);
            let corners = (0..8).map(|k| {
                DVec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                )
            });
            let far = corners
                .map(|c| (c - s.eye).dot(s.forward))
                .fold(0.0, f64::max);
            let nearest = s.eye.clamp(lo, hi).distance(s.eye);
            // The far plane sits just past the farthest corner, so f32 rounding of
            // the projection cannot clip the model's last texels.
            s.with_depth(nearest / 2.0, far * (1.0 + 1e-3) + 1e-6)
        }
    };
    if let Some(near) = scene.near {
        view.near = near.into();
    } else if view.near <= 0.0 {
        return Err(Error::input(
            what,
            "camera",
            format!(
                "the camera ({}, {}, {}) is inside the model's bounding box ({:?} to {:?}): give the scene a `near` plane to render from inside, or move the camera",
                view.eye.x, view.eye.y, view.eye.z, lo.to_array(), hi.to_array()
            ),
        ));
    }
    view.check(width, height, what)?;
    Ok(view)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tile_projection_maps_texel_centres_as_the_whole_picture_does() {
        let v = View::looking(
            DVec3::new(0.3, 1.0, 5.0),
            DVec3::new(0.0, -0.2, -1.0),
            50.0,
            0.5,
            20.0,
        );
        let (w, h) = (64, 48);
        let whole = v.clip_from_world(w, h, [0, 0, w, h]);
        let tile = [40, 16, 24, 20];
        let part = v.clip_from_world(w, h, tile);
        for (i, j) in [(40, 16), (63, 35), (50, 20)] {
            let p = v.eye + 3.0 * v.ray(i, j, w, h);
            let ndc = |m: DMat4| {
                let c = m * p.extend(1.0);
                (c.x / c.w, c.y / c.w)
            };
            // Pixel coordinates from NDC, as a rasterizer computes them.
            let (x, y) = ndc(whole);
            let (px, py) = (
                (x + 1.0) / 2.0 * f64::from(w),
                (1.0 - y) / 2.0 * f64::from(h),
            );
            assert!(
                (px - (f64::from(i) + 0.5)).abs() < 1e-9
                    && (py - (f64::from(j) + 0.5)).abs() < 1e-9
            );
            let (x, y) = ndc(part);
            let (tx, ty) = (
                (x + 1.0) / 2.0 * f64::from(tile[2]),
                (1.0 - y) / 2.0 * f64::from(tile[3]),
            );
            assert!((tx - (px - f64::from(tile[0]))).abs() < 1e-9, "{tx} {px}");
            assert!((ty - (py - f64::from(tile[1]))).abs() < 1e-9, "{ty} {py}");
        }
    }

    #[test]
    fn a_degenerate_projection_is_refused() {
        // A zero field of view: cot(0) is infinite.
        let v = View::looking(DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 0.0, 1.0, 10.0);
        let e = v.check(8, 8, "s.json").unwrap_err().to_string();
        assert_eq!(
            e,
            "s.json: camera: the projection is degenerate (not finite or not invertible)"
        );
        let v = View::looking(DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 60.0, 1.0, 10.0);
        assert!(v.check(8, 8, "s.json").is_ok());
    }

    #[test]
    fn depth_is_zero_at_the_near_plane_and_one_at_the_far() {
        let v = View::looking(
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::new(1.0, -1.0, -2.0),
            40.0,
            0.25,
            9.0,
        );
        let m = v.clip_from_world(10, 10, [0, 0, 10, 10]);
        for (d, depth) in [(0.25, 0.0), (9.0, 1.0)] {
            let c = m * (v.eye + d * v.forward).extend(1.0);
            assert!(
                (c.z / c.w - depth).abs() < 1e-12 && (c.w - d).abs() < 1e-12,
                "{c}"
            );
        }
    }

    #[test]
    fn framing_fits_the_bounding_sphere_and_refuses_an_eye_inside_the_box() {
        let (lo, hi) = (DVec3::splat(-1.0), DVec3::new(1.0, 2.0, 1.0));
        let v = View::framing(lo, hi, 60.0, 16.0 / 9.0);
        let centre = (lo + hi) / 2.0;
        let radius = (hi - lo).length() / 2.0;
        // The sphere's tangent cone from the eye has half-angle fov/2.
        let d = v.eye.distance(centre);
        assert!(((radius / d).asin().to_degrees() - 30.0).abs() < 1e-9);
        assert!(v.near > 0.0 && v.near < d - radius && v.far >= d + radius);
        let mut scene = Scene {
            camera: [0.0, 0.5, 0.0],
            ..Scene::default()
        };
        let e = mesh_view(&scene, ViewSource::Scene, (lo, hi), (8, 8), "s.json").unwrap_err();
        assert!(
            e.to_string().contains("inside the model's bounding box"),
            "{e}"
        );
        scene.near = Some(0.01);
        assert!(mesh_view(&scene, ViewSource::Scene, (lo, hi), (8, 8), "s.json").is_ok());
        scene.near = Some(1e-9);
        let e = mesh_view(&scene, ViewSource::Scene, (lo, hi), (8, 8), "s.json").unwrap_err();
        assert!(e.to_string().contains("raise `near`"), "{e}");
    }
}
