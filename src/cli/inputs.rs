//! Reading scenes and meshes, and writing lit meshes, for every command.

use super::*;
use lightbench::eval::Backend;
use lightbench::input::mesh::{self, Mesh};
use lightbench::kernel::features::Variant;
use lightbench::report::lit_mesh;
use lightbench::Error;
use lightbench::Points;
use lightbench::Scene;
use std::path::Path;

/// The scene (read with `--preset` when given) and, with --mesh or --gltf, the
/// mesh whose vertices are the points.
pub(crate) fn load_scene_mesh(
    scene: Option<&Path>,
    m: &MeshArgs,
) -> anyhow::Result<(Scene, Option<Mesh>)> {
    if let Some(path) = &m.gltf {
        let import = mesh::load_gltf(path)?;
        let scene = mesh::scene_with_gltf(scene, &import, path, m.preset)?;
        if import.mesh.points.is_empty() {
            return Err(Error::Input(lightbench::InputError {
                file: path.display().to_string(),
                location: String::new(),
                message: "the file has lights but no mesh vertices to light".into(),
            })
            .into());
        }
        return Ok((scene, Some(import.mesh)));
    }
    let scene = Scene::from_file_with_preset(scene.ok_or_else(no_scene)?, m.preset)?;
    let mesh = match &m.mesh {
        Some(path) => Some(Mesh::from_obj(path)?),
        None => None,
    };
    Ok((scene, mesh))
}

/// 8-bit displayed colors of per-vertex results, for a lit mesh.
pub(crate) fn displayed_8bit(colors: &[[f64; 3]]) -> Vec<[u8; 3]> {
    colors
        .iter()
        .map(|c| c.map(lightbench::eval::display::quantize))
        .collect()
}

/// Writes a lit mesh as PLY or glTF by the file's extension.
pub(crate) fn write_lit_mesh(path: &Path, mesh: &Mesh, colors: &[[u8; 3]]) -> anyhow::Result<()> {
    match lit_mesh_format(path)? {
        LitMesh::Ply => lit_mesh::write_ply(path, mesh, colors)?,
        LitMesh::Gltf => lit_mesh::write_gltf(path, mesh, colors)?,
    }
    println!(
        "wrote {} ({} lit vertices)",
        path.display(),
        mesh.points.len()
    );
    Ok(())
}

pub(crate) enum LitMesh {
    Ply,
    Gltf,
}

pub(crate) fn lit_mesh_format(path: &Path) -> anyhow::Result<LitMesh> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("ply") => Ok(LitMesh::Ply),
        Some(e) if e.eq_ignore_ascii_case("gltf") => Ok(LitMesh::Gltf),
        _ => Err(Error::Input(lightbench::InputError {
            file: path.display().to_string(),
            location: String::new(),
            message: "a lit mesh is written as .ply or .gltf".into(),
        })
        .into()),
    }
}

/// Per-vertex colors by one backend, widened to f64.
pub(crate) fn vertex_colors(
    ev: Backend,
    scene: &Scene,
    points: &Points,
    variant: Variant,
) -> anyhow::Result<Vec<[f64; 3]>> {
    Ok(ev.evaluate(scene, points, variant)?.to_f64())
}

/// `--points FILE`: a points CSV. A vertex count there was the old form of
/// `--vertices N`: said so, unless a file of that name exists.
pub(crate) fn read_points(path: &Path) -> anyhow::Result<Points> {
    let name = path.to_string_lossy();
    let count = !name.is_empty() && name.bytes().all(|b| b.is_ascii_digit());
    if count && !path.exists() {
        return Err(cli_error(
            "--points",
            &format!("takes a points CSV file (there is no file {name}); for {name} vertices of the procedural mesh give --vertices {name}"),
        )
        .into());
    }
    Ok(Points::from_csv_file(path)?)
}
