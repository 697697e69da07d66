//! glTF 2.0 (.gltf and .glb) through the gltf crate: mesh primitives in world
//! space, KHR_lights_punctual lights and the first camera.

use std::collections::HashSet;
use std::path::Path;

use base64::Engine;
use glam::{DMat3, DMat4, DVec3};
use serde_json::{json, Value};

use super::{area_weighted_normals, bad, GltfCamera, GltfImport, Mesh};
use crate::error::{Error, Result};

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
///
/// Nodes are visited in document order: the default scene's roots in order, each
/// depth first with its children in order. Rows (the mesh's vertices) follow that
/// order, a node's primitives in order; the lights are appended in it; the camera
/// is the first node's in it that has one.
pub fn load_gltf_bytes(bytes: &[u8], path: &Path) -> Result<GltfImport> {
    check_glb_header(bytes, path)?;
    let gltf = parse_checked(bytes, path)?;
    let data = buffer_data(path, &gltf)?;
    let mut walk = Walk::default();
    for (node, world) in document_order(&gltf, path)? {
        walk.node(path, &data, &node, &world)?;
    }
    walk.finish(path)
}

/// gltf 1.4 subtracts the 12-byte header from the GLB's declared length
/// unchecked (an overflow panic for a length below 12): refuse that first.
fn check_glb_header(bytes: &[u8], path: &Path) -> Result<()> {
    let length = bytes
        .strip_prefix(b"glTF")
        .and_then(|rest| rest.get(4..8))
        .map(|l| u32::from_le_bytes([l[0], l[1], l[2], l[3]]));
    match length {
        Some(length) if length < 12 => Err(bad(
            path,
            "GLB header",
            format!("declares {length} bytes, less than the header itself"),
        )),
        _ => Ok(()),
    }
}

/// The document, parsed and validated. It is parsed without validation first:
/// gltf-json 1.4's validation indexes a primitive's POSITION accessor without a
/// bounds check (a panic on a bad index), and names a bad light index by its
/// serde field; those and the lights' own rules are checked here, in the file's
/// terms, before the crate validates the rest.
fn parse_checked(bytes: &[u8], path: &Path) -> Result<gltf::Gltf> {
    let invalid = |e: gltf::Error| bad(path, "", format!("not a valid glTF 2.0 file ({e})"));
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
    check_lights(&root, path)?;
    Ok(gltf::Gltf {
        document: gltf::Document::from_json(root).map_err(invalid)?,
        blob: raw.blob,
    })
}

/// KHR_lights_punctual's rules: every node's light index exists; color in
/// [0, 1], intensity >= 0, range > 0; a spot's 0 <= innerConeAngle <
/// outerConeAngle <= π/2 (as the Khronos validator checks them).
fn check_lights(root: &gltf::json::Root, path: &Path) -> Result<()> {
    const EXT: &str = "extensions.KHR_lights_punctual";
    let lights = root
        .extensions
        .as_ref()
        .and_then(|e| e.khr_lights_punctual.as_ref())
        .map_or(&[][..], |k| k.lights.as_slice());
    for (i, node) in root.nodes.iter().enumerate() {
        let light = node
            .extensions
            .as_ref()
            .and_then(|e| e.khr_lights_punctual.as_ref());
        if let Some(l) = light.filter(|l| l.light.value() >= lights.len()) {
            return Err(bad(
                path,
                format!("nodes[{i}].{EXT}.light"),
                format!(
                    "light {} does not exist (the file defines {})",
                    l.light.value(),
                    lights.len()
                ),
            ));
        }
    }
    // JSON has no NaN or infinity, so these numbers are finite f32 values.
    for (i, light) in lights.iter().enumerate() {
        let at = |field: &str| format!("{EXT}.lights[{i}].{field}");
        if !light.color.iter().all(|c| (0.0..=1.0).contains(c)) {
            return Err(bad(path, at("color"), "each channel must be in [0, 1]"));
        }
        if !(light.intensity >= 0.0 && light.intensity.is_finite()) {
            return Err(bad(path, at("intensity"), "must be finite and >= 0"));
        }
        if let Some(r) = light.range.filter(|r| !(*r > 0.0 && r.is_finite())) {
            return Err(bad(path, at("range"), format!("must be > 0 (is {r})")));
        }
        if let Some(spot) = &light.spot {
            let (inner, outer) = (spot.inner_cone_angle, spot.outer_cone_angle);
            if inner < 0.0 {
                return Err(bad(
                    path,
                    at("spot.innerConeAngle"),
                    format!("must be >= 0 (is {inner})"),
                ));
            }
            if outer > std::f32::consts::FRAC_PI_2 {
                return Err(bad(
                    path,
                    at("spot.outerConeAngle"),
                    format!("must be at most π/2 (is {outer})"),
                ));
            }
            if inner >= outer {
                return Err(bad(
                    path,
                    at("spot.innerConeAngle"),
                    format!("must be less than outerConeAngle ({inner} >= {outer})"),
                ));
            }
        }
    }
    Ok(())
}

/// Every node of the default scene (or the first; without a scene, every node
/// that is nobody's child) with its world matrix, in document order: roots in
/// order, each depth first, children in order.
fn document_order<'a>(gltf: &'a gltf::Gltf, path: &Path) -> Result<Vec<(gltf::Node<'a>, DMat4)>> {
    let roots: Vec<gltf::Node> = match gltf.default_scene().or_else(|| gltf.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            let children: HashSet<usize> = gltf
                .nodes()
                .flat_map(|n| n.children().map(|c| c.index()).collect::<Vec<_>>())
                .collect();
            gltf.nodes()
                .filter(|n| !children.contains(&n.index()))
                .collect()
        }
    };
    // A stack holding the next nodes in reverse, so they are popped in order.
    let mut stack: Vec<(gltf::Node, DMat4, usize)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, DMat4::IDENTITY, 0))
        .collect();
    let mut visited = HashSet::new();
    let mut order = Vec::new();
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
        if world.determinant() == 0.0 || !world.is_finite() {
            return Err(bad(
                path,
                format!("nodes[{}]", node.index()),
                "its world transform is singular or not finite",
            ));
        }
        let children: Vec<gltf::Node> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world, depth + 1)));
        order.push((node, world));
    }
    Ok(order)
}

/// What the walk over the nodes has gathered.
#[derive(Default)]
struct Walk {
    out: GltfImport,
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    /// Vertices whose primitive has no NORMAL (area-weighted at the end).
    missing_normals: Vec<usize>,
}

impl Walk {
    fn node(
        &mut self,
        path: &Path,
        data: &[Vec<u8>],
        node: &gltf::Node,
        world: &DMat4,
    ) -> Result<()> {
        if let Some(mesh) = node.mesh() {
            let normal_matrix = DMat3::from_mat4(*world).inverse().transpose();
            for prim in mesh.primitives() {
                self.primitive(path, data, &mesh, &prim, world, &normal_matrix)?;
            }
        }
        let fits = |v: DVec3| v.abs().max_element() <= f64::from(f32::MAX);
        let origin = world.transform_point3(DVec3::ZERO);
        if (node.light().is_some() || node.camera().is_some()) && !fits(origin) {
            return Err(bad(
                path,
                format!("nodes[{}]", node.index()),
                "its world position does not fit in f32",
            ));
        }
        if let Some(light) = node.light() {
            self.out.lights.push(light_json(&light, world));
        }
        if let (None, Some(camera)) = (&self.out.camera, node.camera()) {
            self.out.camera = Some(gltf_camera(path, node, &camera, world)?);
        }
        Ok(())
    }

    /// One mesh primitive's vertices (in world space) and triangles.
    fn primitive(
        &mut self,
        path: &Path,
        data: &[Vec<u8>],
        mesh: &gltf::Mesh,
        prim: &gltf::Primitive,
        world: &DMat4,
        normal_matrix: &DMat3,
    ) -> Result<()> {
        let what = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
        let count = check_primitive(path, &what, prim)?;
        let reader = prim.reader(|b| data.get(b.index()).map(Vec::as_slice));
        let base = self.positions.len();
        let read_err = || bad(path, what.clone(), "its data could not be read");
        self.positions.extend(
            reader
                .read_positions()
                .ok_or_else(read_err)?
                .map(|p| world.transform_point3(DVec3::from_array(p.map(f64::from)))),
        );
        match reader.read_normals() {
            Some(ns) => self
                .normals
                .extend(ns.map(|n| *normal_matrix * DVec3::from_array(n.map(f64::from)))),
            None => {
                self.missing_normals.extend(base..base + count);
                self.normals.extend(std::iter::repeat_n(DVec3::ZERO, count));
            }
        }
        if self.positions.len() != base + count || self.normals.len() != base + count {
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
                self.triangles.push([at(0), at(1), at(2)]);
            }
        }
        Ok(())
    }

    fn finish(mut self, path: &Path) -> Result<GltfImport> {
        if !self.missing_normals.is_empty() {
            let computed = area_weighted_normals(&self.positions, &self.triangles);
            for &i in &self.missing_normals {
                self.normals[i] = computed[i];
            }
        }
        if self.positions.is_empty() && self.out.lights.is_empty() {
            return Err(bad(
                path,
                "",
                "the file has no mesh and no lights in its scene",
            ));
        }
        if !self.positions.is_empty() {
            self.out.mesh =
                Mesh::from_parts(path, self.positions, Some(self.normals), self.triangles)?;
        }
        Ok(self.out)
    }
}

/// A primitive's accessors as the reader needs them: POSITION and NORMAL f32
/// vec3 of one count, integer scalar indices. Returns the vertex count.
fn check_primitive(path: &Path, what: &str, prim: &gltf::Primitive) -> Result<usize> {
    use gltf::accessor::{DataType, Dimensions};
    let Some(pos) = prim.get(&gltf::Semantic::Positions) else {
        return Err(bad(path, what, "has no POSITION"));
    };
    check_accessor(
        path,
        &format!("{what}.POSITION"),
        &pos,
        &[DataType::F32],
        Dimensions::Vec3,
    )?;
    if let Some(n) = &prim.get(&gltf::Semantic::Normals) {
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
    Ok(pos.count())
}

/// The first camera: its node's origin, looking down its −Z. lightbench lights
/// with a viewer position, so an orthographic camera (whose view direction is one
/// constant vector, with no eye point) is refused rather than misread.
fn gltf_camera(
    path: &Path,
    node: &gltf::Node,
    camera: &gltf::Camera,
    world: &DMat4,
) -> Result<GltfCamera> {
    let (fov_deg, znear) = match camera.projection() {
        gltf::camera::Projection::Perspective(pp) => {
            let znear = f64::from(pp.znear());
            // glTF 2.0 (5.13, camera.perspective.znear): "MUST be greater than zero".
            if !(znear > 0.0 && znear.is_finite()) {
                return Err(bad(
                    path,
                    format!("cameras[{}].perspective.znear", camera.index()),
                    format!("is {znear}; glTF requires a near plane greater than zero"),
                ));
            }
            (f64::from(pp.yfov()).to_degrees(), znear)
        }
        gltf::camera::Projection::Orthographic(_) => {
            return Err(bad(
                path,
                format!("nodes[{}].camera", node.index()),
                format!(
                    "cameras[{}] is orthographic, and the first camera in document order; lightbench lights with a viewer position (perspective cameras only): put a perspective camera first, or give the view in a scene file",
                    camera.index()
                ),
            ));
        }
    };
    Ok(GltfCamera {
        position: world.transform_point3(DVec3::ZERO).to_array(),
        direction: world.transform_vector3(DVec3::NEG_Z).normalize().to_array(),
        fov_deg: Some(fov_deg),
        znear: Some(znear),
    })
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

/// The scene a glTF file describes, on top of an optional scene file: the file's
/// material, transfer and lights, then the glTF's lights (world space), its first
/// camera in place of the file's, and the `gltf` preset unless the file or
/// `preset` names another. Errors name both files (`scene.json + model.gltf`).
pub fn scene_with_gltf(
    scene_file: Option<&Path>,
    import: &GltfImport,
    gltf_path: &Path,
    preset: Option<crate::scene::Preset>,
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
            if let Some(znear) = c.znear {
                map.entry("near").or_insert_with(|| json!(znear));
            }
        }
        map.entry("preset").or_insert_with(|| json!("gltf"));
    }
    crate::scene::Scene::from_value(&root, &label, preset)
}
