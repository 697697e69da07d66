//! Points (position + normal) and the points CSV format.

use std::io::BufRead;
use std::path::Path;

use crate::error::{clip, Error, Result};

/// The CSV header every points file starts with.
pub const POINTS_HEADER: &str = "x,y,z,nx,ny,nz";
const FIELDS: [&str; 6] = ["x", "y", "z", "nx", "ny", "nz"];

/// Points to light, stored as vec4 (w = 0) so they upload to the GPU without a copy.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Points {
    pub positions: Vec<[f32; 4]>,
    /// Not necessarily unit length: every evaluator normalizes.
    pub normals: Vec<[f32; 4]>,
}

impl Points {
    pub fn with_capacity(n: usize) -> Points {
        Points {
            positions: Vec::with_capacity(n),
            normals: Vec::with_capacity(n),
        }
    }

    pub fn push(&mut self, position: [f32; 3], normal: [f32; 3]) {
        let [x, y, z] = position;
        let [nx, ny, nz] = normal;
        self.positions.push([x, y, z, 0.0]);
        self.normals.push([nx, ny, nz, 0.0]);
    }

    pub fn len(&self) -> usize {
        self.positions.len()
    }

    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Every `step`-th point, starting at 0 (a subsample for checks against the reference).
    pub fn every(&self, step: usize) -> Points {
        let step = step.max(1);
        Points {
            positions: self.positions.iter().step_by(step).copied().collect(),
            normals: self.normals.iter().step_by(step).copied().collect(),
        }
    }

    /// Writes the points as CSV (`x,y,z,nx,ny,nz`), each value the shortest decimal
    /// that round-trips, so [`Points::from_csv`] reads back the same f32 values.
    pub fn write_csv(&self, out: &mut impl std::io::Write) -> std::io::Result<()> {
        let mut buf = ryu::Buffer::new();
        writeln!(out, "{POINTS_HEADER}")?;
        for (p, n) in self.positions.iter().zip(&self.normals) {
            let values = [p[0], p[1], p[2], n[0], n[1], n[2]];
            for (i, v) in values.iter().enumerate() {
                if i > 0 {
                    out.write_all(b",")?;
                }
                out.write_all(buf.format(*v).as_bytes())?;
            }
            out.write_all(b"\n")?;
        }
        Ok(())
    }

    /// Reads a points CSV file.
    pub fn from_csv_file(path: &Path) -> Result<Points> {
        let label = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| Error::io(&label, e))?;
        Points::from_csv(std::io::BufReader::new(file), &label)
    }

    /// Reads points CSV (`x,y,z,nx,ny,nz` header, one point per row); `file` names
    /// the source in errors. Blank lines are skipped; values are rounded to f32 and
    /// must be finite.
    pub fn from_csv(reader: impl BufRead, file: &str) -> Result<Points> {
        let mut stream = PointsStream::new(reader, file);
        Ok(stream.next_chunk(usize::MAX)?.unwrap_or_default())
    }

    /// Reads a points CSV file keeping the positions in f64 (for rebasing before
    /// they are rounded to f32): one `[x, y, z, nx, ny, nz]` per point.
    pub fn world_rows_from_csv_file(path: &Path) -> Result<Vec<[f64; 6]>> {
        let label = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| Error::io(&label, e))?;
        let mut stream = PointsStream::new(std::io::BufReader::new(file), &label);
        let mut rows = Vec::new();
        while let Some(r) = stream.next_row::<f64>()? {
            rows.push(r);
        }
        Ok(rows)
    }

    /// Points from f64 rows with `origin` subtracted in f64 first, then rounded to
    /// f32; `file` names the source in errors (a position still beyond f32's range).
    pub fn from_world_rows(rows: &[[f64; 6]], origin: [f64; 3], file: &str) -> Result<Points> {
        let mut points = Points::with_capacity(rows.len());
        for (i, r) in rows.iter().enumerate() {
            let p = [0, 1, 2].map(|c| (r[c] - origin[c]) as f32);
            if p.iter().any(|c| !c.is_finite()) {
                return Err(Error::input(
                    file,
                    format!("point {}", i + 1),
                    "the position relative to the origin is beyond f32's range",
                ));
            }
            points.push(p, [r[3] as f32, r[4] as f32, r[5] as f32]);
        }
        Ok(points)
    }
}

/// A points CSV read a chunk at a time, so a file of any length is evaluated in
/// bounded memory (`eval` streams its input and output this way).
pub struct PointsStream<R> {
    reader: R,
    file: String,
    line: String,
    number: usize,
    seen_header: bool,
    bytes: u64,
}

impl<R: BufRead> PointsStream<R> {
    /// `file` names the source in errors.
    pub fn new(reader: R, file: &str) -> PointsStream<R> {
        PointsStream {
            reader,
            file: file.to_string(),
            line: String::new(),
            number: 0,
            seen_header: false,
            bytes: 0,
        }
    }

    /// Bytes read so far (for progress).
    pub fn bytes_read(&self) -> u64 {
        self.bytes
    }

    /// Up to `max` more points, or `None` when none are left. The header is
    /// required before the first row; errors name the line.
    pub fn next_chunk(&mut self, max: usize) -> Result<Option<Points>> {
        let mut points = Points::default();
        while points.len() < max {
            let Some(row) = self.next_row::<f32>()? else {
                break;
            };
            points.push([row[0], row[1], row[2]], [row[3], row[4], row[5]]);
        }
        Ok((!points.is_empty()).then_some(points))
    }

    /// The next row as `T` (f32: rounded once from the decimal; f64 for world
    /// positions), or `None` at the end of the file.
    pub fn next_row<T: CsvValue>(&mut self) -> Result<Option<[T; 6]>> {
        let file = self.file.as_str();
        loop {
            self.line.clear();
            self.number += 1;
            let number = self.number;
            let read = self.reader.read_line(&mut self.line).map_err(|e| {
                if e.kind() == std::io::ErrorKind::InvalidData {
                    Error::input(file, format!("line {number}"), "not valid UTF-8")
                } else {
                    Error::io(file, e)
                }
            })?;
            self.bytes += read as u64;
            if read == 0 {
                if !self.seen_header {
                    return Err(Error::input(
                        file,
                        "",
                        format!("empty file (expected the header `{POINTS_HEADER}`)"),
                    ));
                }
                return Ok(None);
            }
            let mut text = self.line.trim_end_matches(['\n', '\r']);
            if number == 1 {
                text = text.strip_prefix('\u{feff}').unwrap_or(text);
            }
            if text.trim().is_empty() {
                continue;
            }
            if !self.seen_header {
                let fields: Vec<&str> = text.split(',').map(str::trim).collect();
                if fields != FIELDS {
                    return Err(Error::input(
                        file,
                        format!("line {number}"),
                        format!(
                            "expected the header `{POINTS_HEADER}`, found `{}`",
                            clip(text, 60)
                        ),
                    ));
                }
                self.seen_header = true;
                continue;
            }
            return parse_row::<T>(text)
                .map(Some)
                .map_err(|message| Error::input(file, format!("line {number}"), message));
        }
    }
}

/// A CSV number type: parsed straight from the decimal text.
pub trait CsvValue: std::str::FromStr + Copy + Default {
    fn is_finite(self) -> bool;
    /// What "finite" means, for the error message.
    const RANGE: &'static str;
}

impl CsvValue for f32 {
    fn is_finite(self) -> bool {
        f32::is_finite(self)
    }
    const RANGE: &'static str = "in f32 (magnitude must be <= 3.4028235e38)";
}

impl CsvValue for f64 {
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    const RANGE: &'static str = "in f64";
}

fn parse_row<T: CsvValue>(text: &str) -> std::result::Result<[T; 6], String> {
    let mut row = [T::default(); 6];
    let mut fields = text.split(',');
    for (i, name) in FIELDS.iter().enumerate() {
        let Some(raw) = fields.next() else {
            return Err(format!(
                "expected 6 values ({POINTS_HEADER}), found {}",
                text.split(',').count()
            ));
        };
        let raw = raw.trim();
        // Parsed straight to T, so the decimal value is rounded once.
        let v: T = raw
            .parse()
            .map_err(|_| format!("{name}: `{}` is not a number", clip(raw, 60)))?;
        if !v.is_finite() {
            return Err(format!(
                "{name}: `{}` is not finite {}",
                clip(raw, 60),
                T::RANGE
            ));
        }
        row[i] = v;
    }
    if fields.next().is_some() {
        return Err(format!(
            "expected 6 values ({POINTS_HEADER}), found {}",
            text.split(',').count()
        ));
    }
    Ok(row)
}

/// The scene without its model matrix and the points moved to world space by it
/// (in f64, rounded to f32): for culling, whose bins bound world-space points, and
/// for G-buffers, which hold world-space texels.
pub fn to_world(scene: &crate::scene::Scene, points: &Points) -> (crate::scene::Scene, Points) {
    let Some(m) = scene.model_matrix else {
        return (scene.clone(), points.clone());
    };
    let nm = crate::scene::transform::normal_matrix(&m);
    let mut out = Points::with_capacity(points.len());
    for (p, n) in points.positions.iter().zip(&points.normals) {
        let d = |v: &[f32; 4]| glam::DVec3::new(v[0].into(), v[1].into(), v[2].into());
        let f = |v: glam::DVec3| [v.x as f32, v.y as f32, v.z as f32];
        out.push(
            f(crate::scene::transform::model_point(&m, d(p))),
            f(nm * d(n)),
        );
    }
    (
        crate::scene::Scene {
            model_matrix: None,
            ..scene.clone()
        },
        out,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Points> {
        Points::from_csv(text.as_bytes(), "p.csv")
    }

    #[test]
    fn reads_rows_in_order_with_crlf_bom_and_blank_lines() {
        let p =
            parse("\u{feff}x,y,z,nx,ny,nz\r\n1,2,3,0,0,1\r\n\r\n-4.5, 5e-3 ,6,1,0,0\n").unwrap();
        assert_eq!(
            p.positions,
            vec![[1.0, 2.0, 3.0, 0.0], [-4.5, 5e-3, 6.0, 0.0]]
        );
        assert_eq!(p.normals, vec![[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 0.0]]);
        assert!(parse("x,y,z,nx,ny,nz\n").unwrap().is_empty());
    }

    #[test]
    fn written_csv_reads_back_exactly() {
        let mut p = Points::default();
        p.push([1e-30, -3.25, 1e7], [0.1, f32::MIN_POSITIVE, -0.0]);
        p.push([f32::MAX, 0.3, -1.0], [1.0, 2.0, 3.0]);
        let mut out = Vec::new();
        p.write_csv(&mut out).unwrap();
        assert_eq!(parse(std::str::from_utf8(&out).unwrap()).unwrap(), p);
    }

    #[test]
    fn errors_name_the_line_and_field() {
        let e = |t: &str| parse(t).unwrap_err().to_string();
        assert_eq!(
            e("x,y,z,nx,ny,nz\n1,2,3,0,0,1\n1,2,3,0,zero,1\n"),
            "p.csv: line 3: ny: `zero` is not a number"
        );
        assert_eq!(
            e("x,y,z,nx,ny,nz\n1,2,3,0,0\n"),
            "p.csv: line 2: expected 6 values (x,y,z,nx,ny,nz), found 5"
        );
        assert_eq!(
            e("x,y,z,nx,ny,nz\n1,2,3,0,0,1,7\n"),
            "p.csv: line 2: expected 6 values (x,y,z,nx,ny,nz), found 7"
        );
        assert!(e("x,y,z,nx,ny,nz\n1,2,NaN,0,0,1\n")
            .starts_with("p.csv: line 2: z: `NaN` is not finite"));
        assert!(e("x,y,z,nx,ny,nz\n1e39,2,3,0,0,1\n")
            .starts_with("p.csv: line 2: x: `1e39` is not finite"));
        assert_eq!(
            e("a,b\n"),
            "p.csv: line 1: expected the header `x,y,z,nx,ny,nz`, found `a,b`"
        );
        assert_eq!(
            e(""),
            "p.csv: empty file (expected the header `x,y,z,nx,ny,nz`)"
        );
    }
}
