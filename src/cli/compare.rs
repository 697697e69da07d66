//! `lightbench compare`: how far the presets differ on one scene.

use super::*;
use clap::Args;
use lightbench::eval::display::image_scene;
use lightbench::eval::Backend;
use lightbench::gpu::TexelOptions;
use lightbench::input::gbuffer::GBuffer;
use lightbench::input::mesh::{self, Mesh};
use lightbench::input::view::ViewSource;
use lightbench::kernel::features::Variant;
use lightbench::report::files::check_writable;
use lightbench::report::image::write_png_with_text;
use lightbench::report::lit_mesh;
use lightbench::scene::Preset;
use lightbench::study::picture::{light_picture, mesh_gbuffer};
use lightbench::Points;
use lightbench::Scene;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub(crate) struct CompareArgs {
    /// Scene file (JSON); re-read under each preset (optional with --gltf).
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// Presets to compare, comma-separated [default: all seven].
    #[arg(long, value_delimiter = ',', value_parser = lightbench::input::args::preset)]
    pub(crate) presets: Vec<Preset>,
    /// Points CSV [default: the texels of the built-in view, 320x180, or the mesh].
    #[arg(long, conflicts_with_all = ["mesh", "gltf"])]
    pub(crate) points: Option<PathBuf>,
    #[arg(long, conflicts_with = "gltf")]
    pub(crate) mesh: Option<PathBuf>,
    #[arg(long)]
    pub(crate) gltf: Option<PathBuf>,
    /// Folder for a picture per preset (640x360 PNG: the built-in view, or with a
    /// mesh the mesh rasterized on the GPU) and, with a mesh, the lit mesh per
    /// preset (PLY). Photometric presets get an automatic exposure.
    #[arg(long)]
    pub(crate) render: Option<PathBuf>,
    /// Also write the comparison as JSON.
    #[arg(long)]
    pub(crate) json: Option<PathBuf>,
}

pub(crate) fn run(args: &CompareArgs) -> anyhow::Result<()> {
    use lightbench::study::compare;
    if let Some(json) = &args.json {
        check_writable(json)?;
    }
    if let Some(dir) = &args.render {
        let names = compare_files();
        let ours: Vec<&str> = names.iter().map(String::as_str).collect();
        lightbench::report::files::check_replaceable(dir, &ours)?;
    }
    let presets = if args.presets.is_empty() {
        Preset::ALL.to_vec()
    } else {
        args.presets.clone()
    };
    let import = match &args.gltf {
        Some(path) => Some(mesh::load_gltf(path)?),
        None => None,
    };
    let scene_for = |preset: Preset| -> lightbench::Result<Scene> {
        match (&import, &args.gltf) {
            (Some(import), Some(path)) => {
                mesh::scene_with_gltf(args.scene.as_deref(), import, path, Some(preset))
            }
            _ => Scene::from_file_with_preset(
                args.scene.as_deref().ok_or_else(no_scene)?,
                Some(preset),
            ),
        }
    };
    // Fail on a bad scene before anything else.
    let first = scene_for(presets[0])?;
    let mesh = match (&import, &args.mesh) {
        (Some(i), _) => Some(i.mesh.clone()),
        (None, Some(path)) => Some(Mesh::from_obj(path)?),
        _ => None,
    };
    let points = match (&mesh, &args.points) {
        (Some(m), _) => m.points.clone(),
        (None, Some(p)) => Points::from_csv_file(p)?,
        (None, None) => {
            let (view, _) = image_scene(&first);
            let g = GBuffer::procedural(&view, 320, 180);
            lightbench::cull::gbuffer_points(&g).0
        }
    };
    if points.is_empty() {
        return Err(cli_error("--points", "no points to compare").into());
    }
    let colors = compare::evaluate_presets(&presets, &points, scene_for)?;
    let report = compare::compare(&colors);
    print!("{report}");
    if let Some(final_dir) = &args.render {
        let drawn = match &mesh {
            None => Drawn::BuiltIn,
            Some(mesh) => Drawn::Mesh {
                mesh,
                gpu: Box::new(mesh_gpu()?),
                source: view_source(
                    args.scene.as_deref(),
                    import.as_ref().is_some_and(|i| i.camera.is_some()),
                )?,
                what: args
                    .gltf
                    .as_ref()
                    .or(args.mesh.as_ref())
                    .map(|p| p.display().to_string())
                    .unwrap_or_default(),
            },
        };
        let names = compare_files();
        let ours: Vec<&str> = names.iter().map(String::as_str).collect();
        lightbench::report::files::write_dir_atomically(final_dir, &ours, |dir| {
            render_presets(dir, final_dir, &colors, &drawn)
        })?;
    }
    if let Some(json) = &args.json {
        write_json(json, &report)?;
    }
    Ok(())
}

/// Every file `compare --render` may write.
pub(crate) fn compare_files() -> Vec<String> {
    Preset::ALL
        .iter()
        .flat_map(|p| [format!("{}.png", p.name()), format!("{}.ply", p.name())])
        .collect()
}

/// What `compare --render` draws: the built-in view, or a mesh rasterized on
/// the GPU from the view its inputs give.
pub(crate) enum Drawn<'a> {
    BuiltIn,
    Mesh {
        mesh: &'a Mesh,
        gpu: Box<lightbench::gpu::Gpu>,
        source: ViewSource,
        what: String,
    },
}

/// `compare --render`: a picture per preset (the built-in view, or the mesh)
/// lit by the reference, with each preset's exposure, and with a mesh the lit
/// mesh per preset (PLY), into `dir` (which becomes `final_dir`).
pub(crate) fn render_presets(
    dir: &Path,
    final_dir: &Path,
    colors: &[lightbench::study::compare::PresetColors],
    drawn: &Drawn,
) -> anyhow::Result<()> {
    let size = (640, 360);
    let options = TexelOptions::default();
    for c in colors {
        let (lit, g) = match drawn {
            Drawn::BuiltIn => {
                let (view, _) = image_scene(&c.scene);
                (c.scene.clone(), GBuffer::procedural(&view, size.0, size.1))
            }
            Drawn::Mesh {
                mesh,
                gpu,
                source,
                what,
            } => {
                let world = mesh.in_world(&c.scene);
                let (lit, g, _) =
                    mesh_gbuffer(gpu, &c.scene, &world, *source, size, &options, what)?;
                (lit, g)
            }
        };
        let picture = light_picture(Backend::Reference, &lit, g, &options)?;
        let png = format!("{}.png", c.preset.name());
        write_png_with_text(
            &dir.join(&png),
            size,
            &picture.rgb,
            picture.encoding,
            &picture.text_chunks(),
        )?;
        println!(
            "wrote {} (exposure: {})",
            final_dir.join(png).display(),
            picture.exposure.describe()
        );
        if let Drawn::Mesh { mesh, .. } = drawn {
            let (shown, _) = image_scene(&picture.scene);
            let colors =
                vertex_colors(Backend::Reference, &shown, &mesh.points, Variant::default())?;
            let ply = format!("{}.ply", c.preset.name());
            lit_mesh::write_ply(
                &dir.join(&ply),
                &mesh.in_world(&c.scene),
                &displayed_8bit(&colors),
            )?;
            println!("wrote {}", final_dir.join(ply).display());
        }
    }
    Ok(())
}
