//! OBJ meshes through tobj, with their indices checked first.

use std::path::Path;

use glam::DVec3;

use super::{area_weighted_normals, bad, Mesh};
use crate::error::{Error, Result};

impl Mesh {
    /// Reads the vertices of every object of an OBJ file: positions, and each
    /// vertex's normal from the first face corner that names one (`f v//vn`);
    /// vertices without one get area-weighted normals from the faces. The vertices
    /// are tobj's: those the faces use, in the order the faces first use them (a
    /// `v` no face uses is not read, so a point cloud belongs in a points CSV).
    pub fn from_obj(path: &Path) -> Result<Mesh> {
        let label = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|e| Error::io(&label, e))?;
        Mesh::from_obj_reader(&mut std::io::BufReader::new(file), path)
    }

    /// As [`Mesh::from_obj`], from a reader; `path` names it in errors.
    pub fn from_obj_reader(reader: &mut impl std::io::BufRead, path: &Path) -> Result<Mesh> {
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .map_err(|e| Error::io(path.display().to_string(), e))?;
        check_obj_indices(&bytes)
            .map_err(|(line, message)| bad(path, format!("line {line}"), message))?;
        let reader = &mut std::io::Cursor::new(bytes);
        let options = tobj::LoadOptions {
            single_index: false,
            triangulate: true,
            ignore_points: true,
            ignore_lines: true,
        };
        // Materials do not matter to lighting here: an unreadable .mtl is skipped.
        let (models, _) =
            tobj::load_obj_buf(reader, &options, |_| Err(tobj::LoadError::OpenFileFailed))
                .map_err(|e| bad(path, "", format!("not a readable OBJ file ({e})")))?;
        let (mut positions, mut normals, mut triangles) = (Vec::new(), Vec::new(), Vec::new());
        let mut missing = Vec::new();
        for model in &models {
            let m = &model.mesh;
            let base = positions.len();
            let count = m.positions.len() / 3;
            let v3 = |c: &[f32]| DVec3::new(c[0].into(), c[1].into(), c[2].into());
            positions.extend(m.positions.chunks_exact(3).map(v3));
            let file_normals: Vec<DVec3> = m.normals.chunks_exact(3).map(v3).collect();
            let mut own: Vec<Option<DVec3>> = vec![None; count];
            for (corner, &i) in m.indices.iter().enumerate() {
                if i as usize >= count {
                    return Err(bad(
                        path,
                        model.name.clone(),
                        "a face refers to a vertex that does not exist",
                    ));
                }
                if let Some(&ni) = m.normal_indices.get(corner) {
                    let Some(&n) = file_normals.get(ni as usize) else {
                        return Err(bad(
                            path,
                            model.name.clone(),
                            "a face refers to a normal that does not exist",
                        ));
                    };
                    own[i as usize].get_or_insert(n);
                }
            }
            for t in m.indices.chunks_exact(3) {
                let off = |i: u32| (base + i as usize) as u32;
                triangles.push([off(t[0]), off(t[1]), off(t[2])]);
            }
            for (k, n) in own.into_iter().enumerate() {
                if n.is_none() {
                    missing.push(base + k);
                }
                normals.push(n.unwrap_or(DVec3::ZERO));
            }
        }
        if !missing.is_empty() {
            let computed = area_weighted_normals(&positions, &triangles);
            for i in missing {
                normals[i] = computed[i];
            }
        }
        Mesh::from_parts(path, positions, Some(normals), triangles)
    }
}

/// Element indices an OBJ face, line or point may use: tobj 4.0 resolves them
/// with unchecked arithmetic (`index * 3 + 2` overflows, a panic in debug builds
/// and a misread in release, for indices near the integer limits), so each is
/// checked first: non-zero, a relative one within the elements read so far, an
/// absolute one at most u32::MAX. Returns the line and the reason.
fn check_obj_indices(bytes: &[u8]) -> std::result::Result<(), (usize, String)> {
    let mut counts = [0i64; 3]; // v, vt, vn read so far
    for (n, line) in String::from_utf8_lossy(bytes).lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f" | "l" | "p") => {
                for word in words {
                    for (k, part) in word.split('/').enumerate().take(3) {
                        if part.is_empty() {
                            continue;
                        }
                        let Ok(x) = part.parse::<i64>() else {
                            return Err((n + 1, format!("{part:?} is not an element index")));
                        };
                        let ok = match x {
                            0 => false,
                            x if x < 0 => counts[k] + x >= 0,
                            x => x <= i64::from(u32::MAX),
                        };
                        if !ok {
                            return Err((n + 1, format!("index {x} is out of range")));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}
