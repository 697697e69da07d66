//! Real inputs: meshes from OBJ (tobj, `obj`) and glTF 2.0 (gltf, with
//! KHR_lights_punctual lights and the first camera, `gltf`). Lit meshes are
//! written back by `report::lit_mesh`.
//!
//! Per-vertex lighting needs positions and normals only; faces are kept to compute
//! missing normals (area-weighted: each face adds its cross product, whose length
//! is twice its area) and to write a surface a viewer can show.

mod gltf;
mod obj;

pub use self::gltf::{load_gltf, load_gltf_bytes, scene_with_gltf};

use std::path::Path;

use glam::DVec3;
use serde_json::Value;

use crate::error::{Error, Result};
use crate::input::points::Points;

/// Vertices (positions and normals) and the triangles over them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    pub points: Points,
    pub triangles: Vec<[u32; 3]>,
}

/// What a glTF file brings besides its meshes: its lights as scene-file light
/// objects (world space, the preset supplies the models) and its first camera.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GltfImport {
    pub mesh: Mesh,
    pub lights: Vec<Value>,
    pub camera: Option<GltfCamera>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GltfCamera {
    pub position: [f64; 3],
    /// The way it looks (its node's −Z), unit length.
    pub direction: [f64; 3],
    /// Vertical field of view of a perspective camera, degrees.
    pub fov_deg: Option<f64>,
    /// Its near plane (`perspective.znear`), > 0.
    pub znear: Option<f64>,
}

fn bad(file: &Path, what: impl Into<String>, message: impl Into<String>) -> Error {
    Error::input(file.display().to_string(), what, message)
}

/// Area-weighted vertex normals: the sum of the (unnormalized) cross products of
/// the triangles around each vertex. A vertex on no triangle gets a zero normal
/// (it is lit by emissive and ambient only).
pub fn area_weighted_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; positions.len()];
    for t in triangles {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let face = (b - a).cross(c - a);
        for &i in t {
            n[i as usize] += face;
        }
    }
    n
}

pub(crate) fn to_f32(v: DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn finite_f32(v: DVec3) -> bool {
    to_f32(v).iter().all(|c| c.is_finite())
}

impl Mesh {
    fn from_parts(
        file: &Path,
        positions: Vec<DVec3>,
        normals: Option<Vec<DVec3>>,
        triangles: Vec<[u32; 3]>,
    ) -> Result<Mesh> {
        if positions.is_empty() {
            return Err(bad(file, "", "the file has no vertices that a face uses"));
        }
        let normals = normals.unwrap_or_else(|| area_weighted_normals(&positions, &triangles));
        let mut points = Points::with_capacity(positions.len());
        for (i, (p, n)) in positions.iter().zip(&normals).enumerate() {
            if !finite_f32(*p) || !finite_f32(*n) {
                return Err(bad(
                    file,
                    format!("vertex {i}"),
                    "a position or normal is not a finite f32",
                ));
            }
            points.push(to_f32(*p), to_f32(*n));
        }
        Ok(Mesh { points, triangles })
    }

    /// The mesh as a scene's model matrix places it (for lit-mesh output).
    /// The axis-aligned box around the vertices of its triangles (f64), or `None`
    /// without triangles.
    pub fn triangle_bounds(&self) -> Option<(DVec3, DVec3)> {
        let mut corners = self.triangles.iter().flatten().map(|&i| {
            let p = self.points.positions[i as usize];
            DVec3::new(p[0].into(), p[1].into(), p[2].into())
        });
        let first = corners.next()?;
        Some(corners.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    pub fn in_world(&self, scene: &crate::scene::Scene) -> Mesh {
        Mesh {
            points: crate::input::points::to_world(scene, &self.points).1,
            triangles: self.triangles.clone(),
        }
    }
}
