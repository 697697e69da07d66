//! Reading scenes and meshes, and writing lit meshes, for every command.

use super::*;
use lightbench::eval::Backend;
use lightbench::input::mesh::{self, Mesh};
use lightbench::input::view::ViewSource;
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
    let (scene, mesh, _) = load_scene_mesh_view(scene, m)?;
    Ok((scene, mesh))
}

/// As [`load_scene_mesh`], and where a picture's camera comes from: the scene's
/// when the scene file names `camera` or `look_at` or the glTF file has a
/// camera, else the default framing.
pub(crate) fn load_scene_mesh_view(
    scene: Option<&Path>,
    m: &MeshArgs,
) -> anyhow::Result<(Scene, Option<Mesh>, ViewSource)> {
    if let Some(path) = &m.gltf {
        let import = mesh::load_gltf(path)?;
        let lit = mesh::scene_with_gltf(scene, &import, path, m.preset)?;
        if import.mesh.points.is_empty() {
            return Err(Error::Input(lightbench::InputError {
                file: path.display().to_string(),
                location: String::new(),
                message: "the file has lights but no mesh vertices to light".into(),
            })
            .into());
        }
        let source = view_source(scene, import.camera.is_some())?;
        return Ok((lit, Some(import.mesh), source));
    }
    let path = scene.ok_or_else(no_scene)?;
    let lit = Scene::from_file_with_preset(path, m.preset)?;
    let mesh = match &m.mesh {
        Some(path) => Some(Mesh::from_obj(path)?),
        None => None,
    };
    Ok((lit, mesh, view_source(Some(path), false)?))
}

/// Where a mesh picture's camera comes from: the scene's when the scene file
/// names `camera` or `look_at`, or the glTF file has a camera; else the
/// default framing.
pub(crate) fn view_source(scene: Option<&Path>, gltf_camera: bool) -> anyhow::Result<ViewSource> {
    let named = match scene {
        Some(p) => {
            let v = Scene::json_of_file(p)?;
            v.get("camera").is_some() || v.get("look_at").is_some()
        }
        None => false,
    };
    Ok(if named || gltf_camera {
        ViewSource::Scene
    } else {
        ViewSource::Framed
    })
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

/// A missing adapter, said in terms of a mesh picture (which needs the GPU).
pub(crate) fn no_raster_gpu(e: Error) -> Error {
    match e {
        Error::NoAdapter { detail } => Error::NoAdapter {
            detail: format!(
                "{detail} (a picture of a mesh is rasterized on the GPU; a lit mesh, .ply or .gltf, needs none)"
            ),
        },
        other => other,
    }
}

/// The GPU that rasterizes a mesh picture: the default adapter (WGPU_BACKEND
/// and WGPU_ADAPTER_NAME choose), or exit 3 saying why it is needed.
pub(crate) fn mesh_gpu() -> anyhow::Result<lightbench::gpu::Gpu> {
    Ok(lightbench::gpu::Gpu::new().map_err(no_raster_gpu)?)
}
