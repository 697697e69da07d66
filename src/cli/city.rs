//! `lightbench city`: the generated many-light scene and its points.

use clap::Args;
use lightbench::report::files::{check_writable, write_atomically};
use std::io::Write;
use std::path::PathBuf;

#[derive(Args)]
pub(crate) struct CityArgs {
    #[arg(long, default_value_t = 4096, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 20)))]
    pub(crate) lights: u64,
    /// Ground vertices.
    #[arg(long, default_value_t = 1 << 20, value_parser = clap::value_parser!(u64).range(1..=(1u64 << 26)))]
    pub(crate) vertices: u64,
    /// The old name of --vertices: refused with a message saying so.
    #[arg(long, hide = true)]
    pub(crate) points: Option<String>,
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// The share of lamps that are spot lights pointing down, in [0, 1].
    #[arg(long, default_value_t = 0.0, value_parser = lightbench::input::args::fraction)]
    pub(crate) spot_fraction: f64,
    /// streets: lamps along streets with polynomial tails; grid: one lamp per
    /// unit cell, jittered, 0.3 above flat ground, windowed with range 3.
    #[arg(long, value_enum, default_value_t = super::LayoutArg::Streets)]
    pub(crate) layout: super::LayoutArg,
    /// Scene file to write (JSON).
    #[arg(long)]
    pub(crate) scene_out: PathBuf,
    /// Points file to write (CSV).
    #[arg(long)]
    pub(crate) points_out: PathBuf,
}

pub(crate) fn run(args: &CityArgs) -> anyhow::Result<()> {
    if let Some(n) = &args.points {
        return Err(super::cli_error(
            "--points",
            &format!(
                "the city's ground size is --vertices {n} (--points names a points file elsewhere)"
            ),
        )
        .into());
    }
    check_writable(&args.scene_out)?;
    check_writable(&args.points_out)?;
    let (scene, points) = lightbench::input::city::city(&lightbench::input::city::CityOptions {
        lights: args.lights as usize,
        points: args.vertices as usize,
        seed: args.seed,
        spot_fraction: args.spot_fraction,
        layout: args.layout.layout(),
    });
    let json = scene.to_json();
    write_atomically(&args.points_out, |w| points.write_csv(w))?;
    write_atomically(&args.scene_out, |w| w.write_all(json.as_bytes()))?;
    Ok(())
}
