//! Real inputs: meshes from OBJ (tobj) and glTF 2.0 (gltf, with KHR_lights_punctual
//! lights and the first camera), and the lit mesh written back as PLY or glTF with
//! vertex colors, for a viewer.
//!
//! Per-vertex lighting needs positions and normals only; faces are kept to compute
//! missing normals (area-weighted: each face adds its cross product, whose length
//! is twice its area) and to write a surface a viewer can show.

use std::collections::HashSet;
use std::io::Write;
use std::path::Path;

use base64::Engine;
use glam::{DMat3, DMat4, DVec3};
use serde_json::{json, Value};

use crate::error::{Error, Result};
use crate::input::points::Points;
use crate::report::files::write_atomically;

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

fn to_f32(v: DVec3) -> [f32; 3] {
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

    /// Reads the vertices of every object of an OBJ file: positions, and each
    /// vertex's normal from the first face corner that names one (`f v//vn`);
    /// vertices without one get area-weighted normals from the faces. The vertices
    /// are tobj's: those the faces use, in the order the faces first use them (a
    /// `v` no face uses is not read, so a point cloud belongs in a points CSV).
    pub fn from_obj(path: &Path) -> Result<Mesh> {
        let label = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| Error::io(&label, e))?;
        Mesh::from_obj_reader(&mut std::io::BufReader::new(file), path)
    }

    /// As [`Mesh::from_obj`], from a reader; `path` names it in errors.
    pub fn from_obj_reader(reader: &mut impl std::io::BufRead, path: &Path) -> Result<Mesh> {
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .map_err(|e| Error::io(path.display().to_string(), e))?;
        check_obj_indices(&bytes)
            .map_err(|(line, message)| bad(path, format!("line {line}"), message))?;
        let reader = &mut std::io::Cursor::new(bytes);
        let options = tobj::LoadOptions {
            single_index: false,
            triangulate: true,
            ignore_points: true,
            ignore_lines: true,
        };
        // Materials do not matter to lighting here: an unreadable .mtl is skipped.
        let (models, _) =
            tobj::load_obj_buf(reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
                .map_err(|e| bad(path, "", format!("not a readable OBJ file ({e})")))?;
        let (mut positions, mut normals, mut triangles) = (Vec::new(), Vec::new(), Vec::new());
        let mut missing = Vec::new();
        for model in &models {
            let m = &model.mesh;
            let base = positions.len();
            let count = m.positions.len() / 3;
            let v3 = |c: &[f32]| DVec3::new(c[0].into(), c[1].into(), c[2].into());
            positions.extend(m.positions.chunks_exact(3).map(v3));
            let file_normals: Vec<DVec3> = m.normals.chunks_exact(3).map(v3).collect();
            let mut own: Vec<Option<DVec3>> = vec![None; count];
            for (corner, &i) in m.indices.iter().enumerate() {
                if i as usize >= count {
                    return Err(bad(
                        path,
                        model.name.clone(),
                        "a face refers to a vertex that does not exist",
                    ));
                }
                if let Some(&ni) = m.normal_indices.get(corner) {
                    let Some(&n) = file_normals.get(ni as usize) else {
                        return Err(bad(
                            path,
                            model.name.clone(),
                            "a face refers to a normal that does not exist",
                        ));
                    };
                    own[i as usize].get_or_insert(n);
                }
            }
            for t in m.indices.chunks_exact(3) {
                let off = |i: u32| (base + i as usize) as u32;
                triangles.push([off(t[0]), off(t[1]), off(t[2])]);
            }
            for (k, n) in own.into_iter().enumerate() {
                if n.is_none() {
                    missing.push(base + k);
                }
                normals.push(n.unwrap_or(DVec3::ZERO));
            }
        }
        if !missing.is_empty() {
            let computed = area_weighted_normals(&positions, &triangles);
            for i in missing {
                normals[i] = computed[i];
            }
        }
        Mesh::from_parts(path, positions, Some(normals), triangles)
    }

    /// The mesh as a scene's model matrix places it (for lit-mesh output).
    pub fn in_world(&self, scene: &crate::scene::Scene) -> Mesh {
        Mesh {
            points: crate::kernel::pack::to_world(scene, &self.points).1,
            triangles: self.triangles.clone(),
        }
    }
}

/// Element indices an OBJ face, line or point may use: tobj 4.0 resolves them
/// with unchecked arithmetic (`index * 3 + 2` overflows, a panic in debug builds
/// and a misread in release, for indices near the integer limits), so each is
/// checked first: non-zero, a relative one within the elements read so far, an
/// absolute one at most u32::MAX. Returns the line and the reason.
fn check_obj_indices(bytes: &[u8]) -> std::result::Result<(), (usize, String)> {
    let mut counts = [0i64; 3]; // v, vt, vn read so far
    for (n, line) in String::from_utf8_lossy(bytes).lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f" | "l" | "p") => {
                for word in words {
                    for (k, part) in word.split('/').enumerate().take(3) {
                        if part.is_empty() {
                            continue;
                        }
                        let Ok(x) = part.parse::<i64>() else {
                            return Err((n + 1, format!("{part:?} is not an element index")));
                        };
                        let ok = match x {
                            0 => false,
                            x if x < 0 => counts[k] + x >= 0,
                            x => x <= i64::from(u32::MAX),
                        };
                        if !ok {
                            return Err((n + 1, format!("index {x} is out of range")));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// The data of every buffer of a glTF document: the GLB binary chunk, a base64
/// `data:` URI, or a file next to the glTF.
fn buffer_data(path: &Path, gltf: &gltf::Gltf) -> Result<Vec<Vec<u8>>> {
    let dir = path.parent().unwrap_or(Path::new("."));
    gltf.buffers()
        .map(|buffer| {
            let what = format!("buffers[{}]", buffer.index());
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
                    bad(
                        path,
                        &what,
                        "refers to the GLB binary chunk, which is missing",
                    )
                })?,
                gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                    let Some((_, payload)) = uri.split_once(";base64,") else {
                        return Err(bad(path, &what, "only base64 data URIs are supported"));
                    };
                    base64::engine::general_purpose::STANDARD
                        .decode(payload)
                        .map_err(|e| bad(path, &what, format!("invalid base64 data URI ({e})")))?
                }
                gltf::buffer::Source::Uri(uri) => {
                    let file = dir.join(uri);
                    std::fs::read(&file).map_err(|e| {
                        bad(path, &what, format!("cannot read {} ({e})", file.display()))
                    })?
                }
            };
            if data.len() < buffer.length() {
                return Err(bad(
                    path,
                    &what,
                    format!(
                        "holds {} bytes, the file declares {}",
                        data.len(),
                        buffer.length()
                    ),
                ));
            }
            Ok(data)
        })
        .collect()
}

/// Checks what the accessor reader relies on, so a malformed file is an error
/// rather than a panic or a silent misread: the element type, a stride of at
/// least the element, at least one element, and no sparse storage.
fn check_accessor(
    path: &Path,
    what: &str,
    a: &gltf::Accessor,
    types: &[gltf::accessor::DataType],
    dims: gltf::accessor::Dimensions,
) -> Result<()> {
    let name = format!("{what} (accessors[{}])", a.index());
    if a.count() == 0 {
        return Err(bad(path, name, "has no elements"));
    }
    if a.sparse().is_some() {
        return Err(bad(path, name, "sparse accessors are not supported"));
    }
    if !types.contains(&a.data_type()) || a.dimensions() != dims {
        return Err(bad(
            path,
            name,
            format!(
                "is {:?} {:?}, expected {:?} of {:?}",
                a.dimensions(),
                a.data_type(),
                dims,
                types
            ),
        ));
    }
    let Some(view) = a.view() else {
        return Err(bad(path, name, "has no buffer view"));
    };
    let size = a.size();
    let stride = view.stride().unwrap_or(size);
    if stride < size {
        return Err(bad(
            path,
            name,
            format!("stride {stride} is smaller than its element ({size} bytes)"),
        ));
    }
    // Checked: a count claimed by a small file may be anything (10^12 elements).
    let end = stride
        .checked_mul(a.count() - 1)
        .and_then(|x| x.checked_add(a.offset()))
        .and_then(|x| x.checked_add(size));
    let view_end = view.offset().checked_add(view.length());
    if end.is_none_or(|e| e > view.length()) || view_end.is_none_or(|e| e > view.buffer().length())
    {
        return Err(bad(
            path,
            name,
            "reaches past the end of its buffer view or buffer",
        ));
    }
    Ok(())
}

fn node_matrix(node: &gltf::Node) -> DMat4 {
    let m = node.transform().matrix();
    DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from)))
}

/// Reads a glTF 2.0 file (.gltf with its buffers, or .glb): every mesh primitive
/// of the default scene (or the first) in world space, its KHR_lights_punctual
/// lights and its first camera.
pub fn load_gltf(path: &Path) -> Result<GltfImport> {
    let label = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| Error::io(&label, e))?;
    load_gltf_bytes(&bytes, path)
}

/// As [`load_gltf`], from the file's bytes; `path` names it in errors and locates
/// external buffers.
pub fn load_gltf_bytes(bytes: &[u8], path: &Path) -> Result<GltfImport> {
    // gltf 1.4 subtracts the 12-byte header from the GLB's declared length
    // unchecked (an overflow panic for a length below 12): refuse that first.
    if let Some(length) = bytes
        .strip_prefix(b"glTF")
        .and_then(|rest| rest.get(4..8))
        .map(|l| u32::from_le_bytes([l[0], l[1], l[2], l[3]]))
    {
        if length < 12 {
            return Err(bad(
                path,
                "GLB header",
                format!("declares {length} bytes, less than the header itself"),
            ));
        }
    }
    let invalid = |e: gltf::Error| bad(path, "", format!("not a valid glTF 2.0 file ({e})"));
    // Parsed without validation first: gltf-json 1.4's validation indexes a
    // primitive's POSITION accessor without a bounds check (a panic on a bad
    // index), so that index is checked here before the crate validates the rest.
    let raw = gltf::Gltf::from_slice_without_validation(bytes).map_err(invalid)?;
    let root = raw.document.into_json();
    for (mi, m) in root.meshes.iter().enumerate() {
        for (pi, prim) in m.primitives.iter().enumerate() {
            if prim
                .attributes
                .values()
                .any(|a| a.value() >= root.accessors.len())
            {
                return Err(bad(
                    path,
                    format!("meshes[{mi}].primitives[{pi}].attributes"),
                    "refers to an accessor that does not exist",
                ));
            }
        }
    }
    let gltf = gltf::Gltf {
        document: gltf::Document::from_json(root).map_err(invalid)?,
        blob: raw.blob,
    };
    let data = buffer_data(path, &gltf)?;
    let roots: Vec<gltf::Node> = match gltf.default_scene().or_else(|| gltf.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            // No scene: every node that is nobody's child.
            let children: HashSet<usize> = gltf
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()).collect::<Vec<_>>())
                .collect();
            gltf.nodes()
                .filter(|n| !children.contains(&n.index()))
                .collect()
        }
    };
    let mut out = GltfImport::default();
    let (mut positions, mut normals, mut triangles) = (Vec::new(), Vec::new(), Vec::new());
    let mut missing_normals = Vec::new();
    let mut stack: Vec<(gltf::Node, DMat4, usize)> =
        roots.into_iter().map(|n| (n, DMat4::IDENTITY, 0)).collect();
    let mut visited = HashSet::new();
    while let Some((node, parent, depth)) = stack.pop() {
        // glTF forbids cycles and shared children; refuse them instead of looping.
        if !visited.insert(node.index()) || depth > 256 {
            return Err(bad(
                path,
                format!("nodes[{}]", node.index()),
                "is reached twice (a cycle or a shared child)",
            ));
        }
        let world = parent * node_matrix(&node);
        let where_ = format!("nodes[{}]", node.index());
        if world.determinant() == 0.0 || !world.is_finite() {
            return Err(bad(
                path,
                where_,
                "its world transform is singular or not finite",
            ));
        }
        if let Some(mesh) = node.mesh() {
            let normal_matrix = DMat3::from_mat4(world).inverse().transpose();
            for prim in mesh.primitives() {
                let what = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
                let Some(pos) = prim.get(&gltf::Semantic::Positions) else {
                    return Err(bad(path, what, "has no POSITION"));
                };
                use gltf::accessor::{DataType, Dimensions};
                check_accessor(
                    path,
                    &format!("{what}.POSITION"),
                    &pos,
                    &[DataType::F32],
                    Dimensions::Vec3,
                )?;
                let nrm = prim.get(&gltf::Semantic::Normals);
                if let Some(n) = &nrm {
                    check_accessor(
                        path,
                        &format!("{what}.NORMAL"),
                        n,
                        &[DataType::F32],
                        Dimensions::Vec3,
                    )?;
                    if n.count() != pos.count() {
                        return Err(bad(path, what, "NORMAL and POSITION have different counts"));
                    }
                }
                if let Some(ix) = prim.indices() {
                    check_accessor(
                        path,
                        &format!("{what}.indices"),
                        &ix,
                        &[DataType::U8, DataType::U16, DataType::U32],
                        Dimensions::Scalar,
                    )?;
                }
                let reader = prim.reader(|b| data.get(b.index()).map(Vec::as_slice));
                let base = positions.len();
                let count = pos.count();
                let read_err = || bad(path, what.clone(), "its data could not be read");
                positions.extend(
                    reader
                        .read_positions()
                        .ok_or_else(read_err)?
                        .map(|p| world.transform_point3(DVec3::from_array(p.map(f64::from)))),
                );
                match reader.read_normals() {
                    Some(ns) => normals
                        .extend(ns.map(|n| normal_matrix * DVec3::from_array(n.map(f64::from)))),
                    None => {
                        missing_normals.extend(base..base + count);
                        normals.extend(std::iter::repeat_n(DVec3::ZERO, count));
                    }
                }
                if positions.len() != base + count || normals.len() != base + count {
                    return Err(read_err());
                }
                let indices: Vec<u32> = match reader.read_indices() {
                    Some(ix) => ix.into_u32().collect(),
                    None => (0..count as u32).collect(),
                };
                if prim.mode() == gltf::mesh::Mode::Triangles {
                    for t in indices.chunks_exact(3) {
                        if t.iter().any(|&i| i as usize >= count) {
                            return Err(bad(
                                path,
                                what,
                                "an index refers to a vertex that does not exist",
                            ));
                        }
                        let at = |k: usize| (base + t[k] as usize) as u32;
                        triangles.push([at(0), at(1), at(2)]);
                    }
                }
            }
        }
        if let Some(light) = node.light() {
            out.lights.push(light_json(&light, &world));
        }
        if let (None, Some(camera)) = (&out.camera, node.camera()) {
            let p = world.transform_point3(DVec3::ZERO);
            let d = world.transform_vector3(DVec3::NEG_Z).normalize();
            out.camera = Some(GltfCamera {
                position: p.to_array(),
                direction: d.to_array(),
                fov_deg: match camera.projection() {
                    gltf::camera::Projection::Perspective(pp) => {
                        Some(f64::from(pp.yfov()).to_degrees())
                    }
                    gltf::camera::Projection::Orthographic(_) => None,
                },
            });
        }
        for child in node.children() {
            stack.push((child, world, depth + 1));
        }
    }
    if !missing_normals.is_empty() {
        let computed = area_weighted_normals(&positions, &triangles);
        for i in missing_normals {
            normals[i] = computed[i];
        }
    }
    if positions.is_empty() && out.lights.is_empty() {
        return Err(bad(
            path,
            "",
            "the file has no mesh and no lights in its scene",
        ));
    }
    out.mesh = if positions.is_empty() {
        Mesh::default()
    } else {
        Mesh::from_parts(path, positions, Some(normals), triangles)?
    };
    Ok(out)
}

/// A KHR_lights_punctual light under a node as a scene-file light: at the node's
/// origin, pointing down its −Z. Units: the glTF intensity (candela for point and
/// spot, lux for directional) becomes the scene intensity unchanged, so under the
/// inverse-square law a point light of I cd gives I/d² lux at d meters (README).
fn light_json(light: &gltf::khr_lights_punctual::Light, world: &DMat4) -> Value {
    use gltf::khr_lights_punctual::Kind;
    let p = world.transform_point3(DVec3::ZERO);
    let d = world.transform_vector3(DVec3::NEG_Z).normalize();
    let mut o = json!({"color": light.color(), "intensity": light.intensity()});
    let attenuation = match light.range() {
        Some(r) => json!({"range": r}),
        None => json!({}),
    };
    match light.kind() {
        Kind::Directional => {
            o["kind"] = json!("directional");
            o["direction"] = json!(d.to_array());
        }
        Kind::Point => {
            o["kind"] = json!("point");
            o["position"] = json!(p.to_array());
            o["attenuation"] = attenuation;
        }
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            o["kind"] = json!("spot");
            o["position"] = json!(p.to_array());
            o["direction"] = json!(d.to_array());
            o["outer_deg"] = json!(f64::from(outer_cone_angle).to_degrees());
            o["inner_deg"] = json!(f64::from(inner_cone_angle).to_degrees());
            o["attenuation"] = attenuation;
        }
    }
    o
}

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

/// The scene a glTF file describes, on top of an optional scene file: the file's
/// material, transfer and lights, then the glTF's lights (world space), its first
/// camera in place of the file's, and the `gltf` preset unless the file or
/// `preset` names another. Errors name both files (`scene.json + model.gltf`).
pub fn scene_with_gltf(
    scene_file: Option<&Path>,
    import: &GltfImport,
    gltf_path: &Path,
    preset: Option<crate::scene::preset::Preset>,
) -> Result<crate::scene::Scene> {
    let (mut root, label) = match scene_file {
        Some(p) => (
            crate::scene::Scene::json_of_file(p)?,
            format!("{} + {}", p.display(), gltf_path.display()),
        ),
        None => (json!({}), gltf_path.display().to_string()),
    };
    if let Value::Object(map) = &mut root {
        let lights = map.entry("lights").or_insert_with(|| json!([]));
        if let Value::Array(list) = lights {
            list.extend(import.lights.iter().cloned());
        }
        if let Some(c) = &import.camera {
            let p = DVec3::from_array(c.position);
            map.insert("camera".into(), json!(c.position));
            map.insert(
                "look_at".into(),
                json!((p + DVec3::from_array(c.direction)).to_array()),
            );
            if let Some(fov) = c.fov_deg.filter(|f| *f > 0.0 && *f < 180.0) {
                map.insert("fov_deg".into(), json!(fov));
            }
        }
        map.entry("preset").or_insert_with(|| json!("gltf"));
    }
    crate::scene::Scene::from_value(&root, &label, preset)
}
