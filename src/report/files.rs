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
    write: impl FnOnce(&mut BufWriter<TempFile>) -> std::io::Result<()>,
) -> Result<()> {
    let label = path.display().to_string();
    let tmp = temp_path(path);
    let kill = Kill::injected();
    let result = (|| {
        let file = TempFile {
            file: File::create(&tmp)?,
            written: 0,
            kill_after: (kill == Some(Kill::MidWrite)).then_some(KILL_AFTER_BYTES),
        };
        let mut out = BufWriter::with_capacity(1 << 20, file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?.file;
        file.sync_all()?;
        if kill == Some(Kill::BeforeRename) {
            std::process::abort();
        }
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(label, e)
    })
}

/// The temporary file [`write_atomically`] fills. It counts what reaches the
/// file, so that a test can stop the process midway through the writing.
pub struct TempFile {
    file: File,
    written: u64,
    kill_after: Option<u64>,
}

impl Write for TempFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if let Some(k) = self.kill_after {
            if self.written + buf.len() as u64 >= k {
                // What a kill leaves: the bytes up to that moment in the
                // temporary file.
                let upto = (k - self.written) as usize;
                self.file.write_all(&buf[..upto])?;
                self.file.sync_all()?;
                std::process::abort();
            }
        }
        let n = self.file.write(buf)?;
        self.written += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Where `LIGHTBENCH_INJECT_FAULT` stops a run that writes a file (the
/// `fault-injection` feature, on in `cargo test` only): `kill-mid-write` aborts
/// once [`KILL_AFTER_BYTES`] reached the temporary file, `kill-before-rename`
/// once it is complete and synced, as a kill at those moments would.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kill {
    MidWrite,
    BeforeRename,
}

/// Bytes written before `kill-mid-write` stops the process.
pub const KILL_AFTER_BYTES: u64 = 64 << 10;

impl Kill {
    fn injected() -> Option<Kill> {
        #[cfg(feature = "fault-injection")]
        match std::env::var("LIGHTBENCH_INJECT_FAULT").as_deref() {
            Ok("kill-mid-write") => return Some(Kill::MidWrite),
            Ok("kill-before-rename") => return Some(Kill::BeforeRename),
            _ => {}
        }
        None
    }
}

/// Writes a folder as a whole: `write` fills a temporary folder beside `dir`
/// (`.NAME.tmp-PID`), which then replaces `dir` (the old one, if any, is moved
/// aside first and removed after). An error or an interrupted run leaves the old
/// folder as it was; only a crash between the two renames (a moment) leaves the
/// old and the new folder under their temporary names instead.
///
/// An existing `dir` is replaced only when everything in it is one of `ours`
/// (the files this output consists of): a folder holding anything else (a
/// mistyped `--report ~`) is refused before any work, never moved or deleted.
pub fn write_dir_atomically<T, E: From<Error>>(
    dir: &Path,
    ours: &[&str],
    write: impl FnOnce(&Path) -> std::result::Result<T, E>,
) -> std::result::Result<T, E> {
    let label = dir.display().to_string();
    check_replaceable(dir, ours)?;
    let tmp = temp_path(dir);
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|e| Error::io(&label, e))?;
    let value = match write(&tmp) {
        Ok(v) => v,
        Err(e) => {
            let _ = std::fs::remove_dir_all(&tmp);
            return Err(e);
        }
    };
    let old = dir.with_file_name(format!(
        ".{}.old-{}",
        dir.file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        std::process::id()
    ));
    let had_old = dir.exists();
    let swapped = (|| {
        if had_old {
            std::fs::rename(dir, &old)?;
        }
        std::fs::rename(&tmp, dir)
    })();
    if let Err(e) = swapped {
        if had_old && !dir.exists() {
            let _ = std::fs::rename(&old, dir);
        }
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(Error::io(label, e).into());
    }
    if had_old {
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(value)
}

/// Whether [`write_dir_atomically`] may replace `dir`: absent, or a folder holding
/// only `ours`.
pub fn check_replaceable(dir: &Path, ours: &[&str]) -> Result<()> {
    let label = dir.display().to_string();
    if !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() || dir.file_name().is_none() {
        return Err(Error::input(
            label,
            "",
            "is not a folder this command can write",
        ));
    }
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(&label, e))?;
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(&label, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let file = entry.file_type().map(|t| t.is_file()).unwrap_or(false);
        if !file || !ours.contains(&name.as_str()) {
            return Err(Error::input(
                label,
                "",
                format!(
                    "holds `{name}`, which this command did not write: give a new folder (the output replaces the folder as a whole)"
                ),
            ));
        }
    }
    Ok(())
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
    fn a_folder_is_replaced_whole_or_not_at_all() {
        let root = std::env::temp_dir().join(format!("lightbench-dir-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&root).unwrap();
        let dir = root.join("report");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("a.txt"), "old").unwrap();
        // A failure halfway: the old folder stays as it was, nothing else is left.
        let ours = ["a.txt", "b.txt"];
        let failed: Result<()> = write_dir_atomically(&dir, &ours, |tmp| {
            std::fs::write(tmp.join("a.txt"), "new").unwrap();
            Err(Error::input("x", "", "stop"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read_to_string(dir.join("a.txt")).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(&root).unwrap().count(),
            1,
            "a temporary folder was left"
        );
        // Success: the new folder in place of the old one.
        write_dir_atomically::<_, Error>(&dir, &ours, |tmp| {
            std::fs::write(tmp.join("b.txt"), "new").unwrap();
            Ok(())
        })
        .unwrap();
        assert!(!dir.join("a.txt").exists());
        assert_eq!(std::fs::read_to_string(dir.join("b.txt")).unwrap(), "new");
        assert_eq!(std::fs::read_dir(&root).unwrap().count(), 1);
        // A folder holding anything else is refused and left alone.
        std::fs::write(dir.join("mine.txt"), "keep").unwrap();
        let refused = write_dir_atomically::<_, Error>(&dir, &ours, |_| Ok(()));
        assert!(refused
            .unwrap_err()
            .to_string()
            .contains("holds `mine.txt`"));
        assert_eq!(
            std::fs::read_to_string(dir.join("mine.txt")).unwrap(),
            "keep"
        );
        std::fs::remove_dir_all(&root).unwrap();
    }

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
