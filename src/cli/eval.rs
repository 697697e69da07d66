//! `lightbench eval`: colors at points, as CSV.

use super::*;
use anyhow::Context;
use clap::Args;
use lightbench::eval::display::image_scene;
use lightbench::eval::{shade_texels, Backend, Colors, Domain};
use lightbench::input::gbuffer::GBuffer;
use lightbench::input::mesh::Mesh;
use lightbench::kernel::features::Numerics;
use lightbench::kernel::pack::PackedScene;
use lightbench::numerics::rebase::{load_rebased, Origin};
use lightbench::report::files::{check_writable, write_atomically, write_colors_csv, CsvFloat};
use lightbench::Error;
use lightbench::Points;
use lightbench::Scene;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub(crate) struct EvalArgs {
    /// Scene file (JSON).
    #[arg(long)]
    pub(crate) scene: Option<PathBuf>,
    /// Points file: CSV with header x,y,z,nx,ny,nz (or --mesh / --gltf).
    #[arg(long, conflicts_with_all = ["mesh", "gltf"])]
    pub(crate) points: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) inputs: MeshArgs,
    /// With --mesh or --gltf: also write the lit mesh (.ply or .gltf, vertex colors
    /// as displayed) for a viewer.
    #[arg(long)]
    pub(crate) lit_mesh: Option<PathBuf>,
    /// Backend [default: gpu when an adapter exists, else cpu].
    #[arg(long, value_enum)]
    pub(crate) backend: Option<BackendArg>,
    /// Output CSV (header r,g,b); standard output when absent.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// vertex: one invocation per point; texel: the points laid out row-major as a
    /// G-buffer of --width texels a row, evaluated by the per-texel kernel.
    #[arg(long, value_enum, default_value_t = DomainArg::Vertex)]
    pub(crate) domain: DomainArg,
    /// Subtract a local origin in f64 from every position (scene and points) before
    /// rounding to f32: for coordinates far from 0, where f32 spacing (1/16 at 1e6)
    /// would move the inputs.
    #[arg(long, value_enum, default_value_t = RebaseArg::None)]
    pub(crate) rebase: RebaseArg,
    /// G-buffer width for --domain texel.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..=65536))]
    pub(crate) width: u32,
    #[command(flatten)]
    pub(crate) texel: TexelArgs,
    /// Skip point and spot lights while the skipped ones provably add at most this
    /// much per channel (linear color) to any point [default: off]. cpu, per vertex,
    /// precise numerics.
    #[arg(long = "cull-epsilon", value_parser = lightbench::input::args::epsilon)]
    pub(crate) cull_epsilon: Option<f64>,
    /// Points read, evaluated and written per step when streaming (per vertex from
    /// a points CSV): memory is bounded by this, not by the file's length.
    #[arg(long, hide = true, default_value_t = 1 << 22, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 26)))]
    pub(crate) chunk_points: u64,
    #[command(flatten)]
    pub(crate) device: DeviceArgs,
}

pub(crate) fn emit<T: CsvFloat>(out: &Option<PathBuf>, colors: &[[T; 3]]) -> anyhow::Result<()> {
    match out {
        Some(path) => Ok(write_atomically(path, |w| write_colors_csv(w, colors))?),
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
            let written = write_colors_csv(&mut w, colors).and_then(|_| w.flush());
            match written {
                // A closed pipe (`| head`) is the reader's choice, not a failure.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                r => r.context("writing to standard output"),
            }
        }
    }
}

pub(crate) fn run(args: &EvalArgs) -> anyhow::Result<()> {
    check_options(args)?;
    let origin = match args.rebase {
        RebaseArg::None => None,
        RebaseArg::Camera => Some(Origin::Camera),
        RebaseArg::Centroid => Some(Origin::Centroid),
    };
    let domain = args.domain.domain();
    let streamed = domain == Domain::Vertex
        && origin.is_none()
        && !args.inputs.given()
        && args.cull_epsilon.is_none();
    if streamed {
        let scene = Scene::from_file_with_preset(
            args.scene.as_deref().ok_or_else(no_scene)?,
            args.inputs.preset,
        )?;
        let points = args.points.as_deref().ok_or_else(missing_points)?;
        let gpu = gpu_for(args.backend, &args.device)?;
        return eval_streamed(args, &scene, points, backend(args.backend, gpu.as_ref()));
    }
    let (scene, points, mesh) = load_inputs(args, origin)?;
    let gpu = gpu_for(args.backend, &args.device)?;
    let ev = backend(args.backend, gpu.as_ref());
    if let (Some(path), Some(mesh)) = (&args.lit_mesh, &mesh) {
        // What a viewer shows: the scene's transfer, or sRGB for a linear scene.
        let (shown, _) = image_scene(&scene);
        let colors = vertex_colors(ev, &shown, &points, args.texel.variant())?;
        let world = mesh.in_world(&scene);
        write_lit_mesh(path, &world, &displayed_8bit(&colors))?;
    }
    if let Some(epsilon) = args.cull_epsilon {
        let culled = lightbench::eval::cpu::listed::evaluate_culled(
            &scene,
            &points,
            &lightbench::cull::CullOptions::new(epsilon),
        );
        eprintln!(
            "lightbench: culled at ε = {epsilon:e}: {:.1} of {} point and spot lights per point on average",
            culled.stats.mean_list,
            scene.lights.len()
        );
        return emit(&args.out, &culled.colors);
    }
    let colors = match domain {
        Domain::Vertex => ev.evaluate(&scene, &points, args.texel.variant())?,
        Domain::Texel => {
            // A G-buffer holds world-space texels: model-space points move there
            // first (in f64, as culling's bins do), so both domains light the
            // same world positions.
            let (scene, points) = lightbench::input::points::to_world(&scene, &points);
            let gbuffer = GBuffer::from_points(&points, args.width);
            let mut colors = shade_texels(ev, &scene, &gbuffer, &args.texel.options())?;
            colors.truncate(points.len());
            colors
        }
    };
    match colors {
        Colors::F64(c) => emit(&args.out, &c),
        Colors::F32(c) => emit(&args.out, &c),
    }
}

fn missing_points() -> lightbench::Error {
    cli_error("--points", "give --points, --mesh or --gltf")
}

/// Every check of the options alone, before any file is read or device made.
fn check_options(args: &EvalArgs) -> anyhow::Result<()> {
    if let Some(out) = &args.out {
        check_writable(out)?;
    }
    if args.lit_mesh.is_some() && !args.inputs.given() {
        return Err(cli_error("--lit-mesh", "needs --mesh or --gltf").into());
    }
    if let Some(path) = &args.lit_mesh {
        lit_mesh_format(path)?;
        check_writable(path)?;
    }
    if args.rebase != RebaseArg::None && args.inputs.given() {
        return Err(cli_error(
            "--rebase",
            "takes a points CSV (a mesh far from the origin: use the scene's model matrix)",
        )
        .into());
    }
    if args.cull_epsilon.is_some() {
        let supported = args.domain == DomainArg::Vertex
            && args.backend == Some(BackendArg::Cpu)
            && args.texel.numerics.numerics() == Numerics::Precise;
        if !supported {
            return Err(cli_error(
                "--cull-epsilon",
                "culling runs with --backend cpu --domain vertex --numerics precise",
            )
            .into());
        }
    }
    check_simd_variant(args.backend, args.texel.variant())
}

/// The scene, the points and (with --mesh or --gltf) the mesh they came from.
fn load_inputs(
    args: &EvalArgs,
    origin: Option<Origin>,
) -> anyhow::Result<(Scene, Points, Option<Mesh>)> {
    if args.inputs.given() {
        let (scene, mesh) = load_scene_mesh(args.scene.as_deref(), &args.inputs)?;
        let mesh = mesh.expect("a mesh with --mesh or --gltf");
        return Ok((scene, mesh.points.clone(), Some(mesh)));
    }
    let scene_path = args.scene.as_deref().ok_or_else(no_scene)?;
    let points_path = args.points.as_deref().ok_or_else(missing_points)?;
    Ok(match origin {
        None => (
            Scene::from_file_with_preset(scene_path, args.inputs.preset)?,
            Points::from_csv_file(points_path)?,
            None,
        ),
        Some(origin) => {
            let (scene, points, o) = load_rebased(scene_path, points_path, origin)?;
            eprintln!("lightbench: positions rebased to the origin {o:?}");
            (scene, points, None)
        }
    })
}

/// `eval` per vertex from a points CSV, a chunk at a time: read `--chunk-points`
/// points, evaluate them, append their rows to the output, repeat. Memory is
/// bounded by the chunk (about 80 bytes a point: positions and normals, colors,
/// the device's copies), not by the file. The output appears whole (written
/// beside the target and renamed) or not at all: an error at any line, or an
/// interrupted run, leaves no partial file.
pub(crate) fn eval_streamed(
    args: &EvalArgs,
    scene: &Scene,
    path: &Path,
    ev: Backend,
) -> anyhow::Result<()> {
    use lightbench::report::files::{write_color_rows, COLORS_HEADER};
    let label = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|cause| Error::Io {
        file: label.clone(),
        cause,
    })?;
    let total = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut stream = lightbench::input::points::PointsStream::new(
        std::io::BufReader::with_capacity(1 << 20, file),
        &label,
    );
    // A bar for long runs (it draws only when stderr is a terminal).
    let bar = if total > 1 << 26 {
        indicatif::ProgressBar::new(total)
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{elapsed:>4} [{bar:30}] {bytes}/{total_bytes} of {msg}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar.set_message(label.clone());
    let packed = PackedScene::new(scene);
    let variant = args.texel.variant();
    let chunk = args.chunk_points as usize;
    let mut rows = |w: &mut dyn Write| -> anyhow::Result<()> {
        w.write_all(COLORS_HEADER)?;
        while let Some(points) = stream.next_chunk(chunk)? {
            match ev.evaluate_packed(scene, &packed, &points, variant)? {
                Colors::F64(c) => write_color_rows(w, &c)?,
                Colors::F32(c) => write_color_rows(w, &c)?,
            }
            bar.set_position(stream.bytes_read());
        }
        Ok(())
    };
    match &args.out {
        Some(out) => {
            let mut failure = None;
            let written = write_atomically(out, |w| {
                rows(w).map_err(|e| {
                    let io = std::io::Error::other(e.to_string());
                    failure = Some(e);
                    io
                })
            });
            bar.finish_and_clear();
            if let Some(e) = failure {
                return Err(e);
            }
            written?;
        }
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
            let written = rows(&mut w).and_then(|_| Ok(w.flush()?));
            bar.finish_and_clear();
            if let Err(e) = written {
                // A closed pipe (`| head`) is the reader's choice, not a failure.
                let pipe = e
                    .downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe);
                if !pipe {
                    return Err(e);
                }
            }
        }
    }
    Ok(())
}
