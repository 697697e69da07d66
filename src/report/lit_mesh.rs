//! Lit meshes for a viewer: binary PLY, or glTF with COLOR_0 vertex colors.

use std::io::Write;
use std::path::Path;

use base64::Engine;
use serde_json::json;

use glam::DVec3;

use crate::error::Result;
use crate::input::mesh::{to_f32, Mesh};
use crate::report::files::write_atomically;

/// Writes the lit mesh as binary PLY: float x y z nx ny nz, uchar red green blue
/// (the displayed 8-bit values), and its triangles.
pub fn write_ply(path: &Path, mesh: &Mesh, colors: &[[u8; 3]]) -> Result<()> {
    assert_eq!(colors.len(), mesh.points.len(), "one color per vertex");
    write_atomically(path, |out| {
        write!(
            out,
            "ply\nformat binary_little_endian 1.0\ncomment lit by lightbench\nelement vertex {}\n\
             property float x\nproperty float y\nproperty float z\n\
             property float nx\nproperty float ny\nproperty float nz\n\
             property uchar red\nproperty uchar green\nproperty uchar blue\n\
             element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
            mesh.points.len(),
            mesh.triangles.len()
        )?;
        for ((p, n), c) in mesh
            .points
            .positions
            .iter()
            .zip(&mesh.points.normals)
            .zip(colors)
        {
            for v in p[..3].iter().chain(&n[..3]) {
                out.write_all(&v.to_le_bytes())?;
            }
            out.write_all(c)?;
        }
        for t in &mesh.triangles {
            out.write_all(&[3])?;
            for i in t {
                out.write_all(&i.to_le_bytes())?;
            }
        }
        Ok(())
    })
}

/// IEC 61966-2-1 decoding of an encoded value in [0, 1].
fn srgb_decode(v: f64) -> f64 {
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Writes the lit mesh as a self-contained glTF 2.0 file (.gltf, buffers as a data
/// URI): POSITION, NORMAL, COLOR_0 and the triangles, with an unlit material
/// (KHR_materials_unlit) so a viewer shows the vertex colors as they are. `colors`
/// are the displayed 8-bit values; COLOR_0 is linear in glTF, so they are stored
/// sRGB-decoded and a viewer's sRGB output shows them unchanged.
pub fn write_gltf(path: &Path, mesh: &Mesh, colors: &[[u8; 3]]) -> Result<()> {
    assert_eq!(colors.len(), mesh.points.len(), "one color per vertex");
    let n = mesh.points.len();
    let mut bin = Vec::with_capacity(n * 36 + mesh.triangles.len() * 12);
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in &mesh.points.positions {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
            bin.extend_from_slice(&p[c].to_le_bytes());
        }
    }
    for nn in &mesh.points.normals {
        // glTF requires unit normals.
        let v = DVec3::new(nn[0].into(), nn[1].into(), nn[2].into());
        let u = if v.length() > 0.0 {
            v.normalize()
        } else {
            DVec3::Z
        };
        for c in to_f32(u) {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for c in colors {
        for &v in c {
            bin.extend_from_slice(&(srgb_decode(f64::from(v) / 255.0) as f32).to_le_bytes());
        }
    }
    for t in &mesh.triangles {
        for i in t {
            bin.extend_from_slice(&i.to_le_bytes());
        }
    }
    let vec3 = n * 12;
    let mut views = vec![
        json!({"buffer": 0, "byteOffset": 0, "byteLength": vec3}),
        json!({"buffer": 0, "byteOffset": vec3, "byteLength": vec3}),
        json!({"buffer": 0, "byteOffset": 2 * vec3, "byteLength": vec3}),
    ];
    let mut accessors = vec![
        json!({"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi}),
        json!({"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"}),
        json!({"bufferView": 2, "componentType": 5126, "count": n, "type": "VEC3"}),
    ];
    let mut primitive = json!({
        "attributes": {"POSITION": 0, "NORMAL": 1, "COLOR_0": 2},
        "material": 0,
        "mode": if mesh.triangles.is_empty() { 0 } else { 4 },
    });
    if !mesh.triangles.is_empty() {
        views.push(
            json!({"buffer": 0, "byteOffset": 3 * vec3, "byteLength": mesh.triangles.len() * 12}),
        );
        accessors.push(json!({"bufferView": 3, "componentType": 5125, "count": mesh.triangles.len() * 3, "type": "SCALAR"}));
        primitive["indices"] = json!(3);
    }
    let doc = json!({
        "asset": {"version": "2.0", "generator": "lightbench"},
        "extensionsUsed": ["KHR_materials_unlit"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [primitive]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0, "roughnessFactor": 1},
                       "extensions": {"KHR_materials_unlit": {}}}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin))}],
        "bufferViews": views,
        "accessors": accessors,
    });
    write_atomically(path, |out| {
        serde_json::to_writer(&mut *out, &doc).map_err(std::io::Error::other)?;
        out.write_all(b"\n")
    })
}
