//! The `lightbench` command: parse, dispatch, exit status. Each command's
//! arguments and logic live in `cli/`; everything they call is the library.

mod cli;

use std::process::ExitCode;

use clap::Parser;
use lightbench::error::EXIT_FAILED;
use lightbench::Error;

fn main() -> ExitCode {
    skip_device_select_layer();
    default_sigpipe();
    match cli::Cli::parse().run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let code = e
                .downcast_ref::<Error>()
                .map_or(EXIT_FAILED, Error::exit_code);
            ExitCode::from(code)
        }
    }
}

/// Rust ignores SIGPIPE, so printing to a closed pipe (`lightbench … | head`)
/// makes `println!` panic. A command-line tool is expected to end quietly there,
/// as the default action does; files are written through temporary files, so
/// ending mid-run leaves no partial output.
fn default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: restores a signal's default disposition, before any thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Mesa's implicit Vulkan layer VK_LAYER_MESA_device_select (installed with
/// lavapipe) reorders the adapters by asking the window system for its default
/// GPU: since wgpu enables VK_KHR_wayland_surface, the layer calls
/// `wl_display_connect`, and without `XDG_RUNTIME_DIR` libwayland prints
/// "error: XDG_RUNTIME_DIR is invalid or not set in the environment." twice
/// (Mesa 22.3; 25.0 no longer does). lightbench never presents and picks its
/// adapter itself, so in that case the layer is switched off through its own
/// `NODEVICE_SELECT` (its manifest's disable_environment), unless the user
/// steers it (`MESA_VK_DEVICE_SELECT`, or `NODEVICE_SELECT` already set). This
/// runs first in `main`, before any thread exists, so setting the variable is sound.
fn skip_device_select_layer() {
    let runtime_dir =
        std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir());
    let steered = ["MESA_VK_DEVICE_SELECT", "NODEVICE_SELECT"]
        .iter()
        .any(|v| std::env::var_os(v).is_some());
    if !runtime_dir && !steered {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}
