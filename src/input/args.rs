//! The command line's value parsers, in the library so they can be fuzzed in
//! process (`tests/suite/fuzz.rs`). Each returns the one-line reason it refused a value.

use crate::scene::Preset;

/// The most vertices a generated mesh may have (the torus, the city's ground).
pub const MAX_VERTICES: usize = 1 << 26;

/// A fraction in [0, 1] (`--spot-fraction`).
pub fn fraction(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(f) if (0.0..=1.0).contains(&f) => Ok(f),
        _ => Err(format!("{s:?} is not a fraction in [0, 1]")),
    }
}

/// An error budget ε: finite and >= 0 (`--cull-epsilon`).
pub fn epsilon(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(e) if e.is_finite() && e >= 0.0 => Ok(e),
        _ => Err(format!(
            "{s:?} is not an error budget (a finite number >= 0)"
        )),
    }
}

/// A relative threshold, written `5%` or `0.05` (`diff --threshold`): finite,
/// in [0, 10].
pub fn threshold(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let value = match t.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().map(|x| x / 100.0),
        None => t.parse::<f64>(),
    };
    match value {
        Ok(x) if x.is_finite() && (0.0..=10.0).contains(&x) => Ok(x),
        _ => Err(format!(
            "{s:?} is not a threshold (a share such as 5% or 0.05, at most 1000%)"
        )),
    }
}

/// A preset's name (`--preset`, `--presets`).
/// A duration: plain seconds (`60`, `0.5`) or humantime's form (`90s`, `2m`,
/// `1h 30m`); > 0.
pub fn seconds(s: &str) -> Result<std::time::Duration, String> {
    let d = match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x > 0.0 && x < 1e9 => std::time::Duration::from_secs_f64(x),
        Ok(x) => return Err(format!("{x} seconds: expected a positive time")),
        Err(_) => humantime::parse_duration(s.trim())
            .map_err(|e| format!("{s:?}: expected seconds or a time such as 90s or 2m ({e})"))?,
    };
    if d.is_zero() {
        return Err(format!("{s:?}: expected a positive time"));
    }
    Ok(d)
}

pub fn preset(s: &str) -> Result<Preset, String> {
    Preset::parse(s).ok_or_else(|| format!("unknown preset {s:?} (expected {})", Preset::names()))
}

/// A vertex count in 1..=[`MAX_VERTICES`] (`--points N`).
pub fn vertex_count(s: &str) -> Result<usize, String> {
    match s.parse::<usize>() {
        Ok(n) if (1..=MAX_VERTICES).contains(&n) => Ok(n),
        _ => Err(format!("{s} is not a vertex count in 1..={MAX_VERTICES}")),
    }
}

/// Whether `--points` names a count (all digits) rather than a file.
pub fn is_count(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())
}
