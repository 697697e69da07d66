//! `lightbench kernels`'s folder: every module's WGSL and `manifest.json`.

use std::io::Write as _;
use std::path::Path;

use crate::error::{Error, Result};
use crate::report::files::write_dir_atomically;
use crate::study::kernels::KernelSet;

/// The manifest's file name.
pub const MANIFEST: &str = "manifest.json";

/// Every name the folder can hold: the manifest and each shipped module's file.
pub fn kernel_files() -> Vec<String> {
    let mut names: Vec<String> = crate::kernel::wgsl::ALL
        .iter()
        .map(|(name, _)| format!("{name}.wgsl"))
        .collect();
    names.push(MANIFEST.to_string());
    names
}

/// Writes `set` into `dir` whole or not at all; returns the bytes written.
pub fn write(dir: &Path, set: &KernelSet) -> Result<u64> {
    let names = kernel_files();
    let ours: Vec<&str> = names.iter().map(String::as_str).collect();
    write_dir_atomically(dir, &ours, |tmp| {
        let mut bytes = 0u64;
        let label = dir.display().to_string();
        for m in &set.modules {
            std::fs::write(tmp.join(&m.file), &m.source).map_err(|e| Error::io(&label, e))?;
            bytes += m.source.len() as u64;
        }
        let mut json = serde_json::to_vec_pretty(set).map_err(|e| Error::io(&label, e.into()))?;
        json.push(b'\n');
        let mut f = std::fs::File::create(tmp.join(MANIFEST)).map_err(|e| Error::io(&label, e))?;
        f.write_all(&json).map_err(|e| Error::io(&label, e))?;
        bytes += json.len() as u64;
        Ok::<u64, Error>(bytes)
    })
}
