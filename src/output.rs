//! Writing results: the colors CSV, and files that appear whole or not at all.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A float type the colors CSV can hold, written as the shortest decimal that
/// round-trips at its own precision (`NaN`, `inf`, `-inf` for non-finite values).
pub trait CsvFloat: Copy {
    fn write_to(self, buf: &mut ryu::Buffer) -> &str;
}

impl CsvFloat for f32 {
    fn write_to(self, buf: &mut ryu::Buffer) -> &str {
        buf.format(self)
    }
}

impl CsvFloat for f64 {
    fn write_to(self, buf: &mut ryu::Buffer) -> &str {
        buf.format(self)
    }
}

/// The colors CSV's header line.
pub const COLORS_HEADER: &[u8] = b"r,g,b\n";

/// Writes `r,g,b` and one row per color, in order.
pub fn write_colors_csv<T: CsvFloat>(
    out: &mut impl Write,
    colors: &[[T; 3]],
) -> std::io::Result<()> {
    out.write_all(COLORS_HEADER)?;
    write_color_rows(out, colors)
}

/// One row per color, without the header (for output written chunk by chunk).
pub fn write_color_rows<T: CsvFloat>(
    out: &mut (impl Write + ?Sized),
    colors: &[[T; 3]],
) -> std::io::Result<()> {
    let mut buf = ryu::Buffer::new();
    for [r, g, b] in colors {
        out.write_all(r.write_to(&mut buf).as_bytes())?;
        out.write_all(b",")?;
        out.write_all(g.write_to(&mut buf).as_bytes())?;
        out.write_all(b",")?;
        out.write_all(b.write_to(&mut buf).as_bytes())?;
        out.write_all(b"\n")?;
    }
    Ok(())
}

/// Writes `path` through a temporary file in the same directory, renamed into
/// place only when `write` succeeds: an error or an interrupted run leaves either
/// the old file or the new one, never a partial file.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let label = path.display().to_string();
    let tmp = temp_path(path);
    let result = (|| {
        let file = File::create(&tmp)?;
        let mut out = BufWriter::with_capacity(1 << 20, file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(label, e)
    })
}

/// Checks, before any work is done, that `path` can be written: its directory
/// exists and it is not itself a directory. (The write itself may still fail.)
pub fn check_writable(path: &Path) -> Result<()> {
    let label = path.display().to_string();
    if path.is_dir() {
        return Err(Error::input(label, "", "is a directory, not a file"));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::input(
            label,
            "",
            format!(
                "cannot write here: directory {} does not exist",
                dir.display()
            ),
        ));
    }
    Ok(())
}

fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_round_trip_and_non_finite_values_are_spelled_out() {
        let mut out = Vec::new();
        let colors = [
            [0.1f32, 1.0, f32::NAN],
            [f32::INFINITY, -f32::INFINITY, 1e-30],
        ];
        write_colors_csv(&mut out, &colors).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(text, "r,g,b\n0.1,1.0,NaN\ninf,-inf,1e-30\n");
        for (row, line) in colors.iter().zip(text.lines().skip(1)) {
            for (v, s) in row.iter().zip(line.split(',')) {
                let back: f32 = s.parse().unwrap();
                assert!(back == *v || (back.is_nan() && v.is_nan()));
            }
        }
    }

    #[test]
    fn failed_write_leaves_no_file() {
        let dir = std::env::temp_dir().join(format!("lightbench-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.csv");
        let r = write_atomically(&path, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("interrupted"))
        });
        assert!(r.is_err());
        assert!(!path.exists());
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "temp file left behind"
        );
        write_atomically(&path, |w| w.write_all(b"whole")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "whole");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
