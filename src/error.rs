//! Library errors. Input errors carry the file and the field path or line, so
//! the binary can print one line a user can act on.

use std::fmt;

/// Exit status of a command that validated something and found it wrong (a result
/// outside its bound), and of any failure not listed below.
pub const EXIT_FAILED: u8 = 1;
/// Exit status for bad input: a scene field, a points row, a command-line value,
/// a file that cannot be read or written.
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit status when no usable device was found or the device failed (lost,
/// out of memory, a pipeline that does not compile).
pub const EXIT_DEVICE: u8 = 3;

/// Every failure the library reports.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Bad user input: a scene field, a points row, a command-line value.
    #[error("{0}")]
    Input(InputError),
    /// Reading or writing a file failed. The message holds the system's reason,
    /// which is therefore not also a `source` (the binary prints an error with
    /// its chain, and the reason would show twice).
    #[error("{}: {cause}", printable(file))]
    Io { file: String, cause: std::io::Error },
    /// No GPU adapter could be found.
    #[error(
        "no GPU adapter found{detail}; install a Vulkan driver (on headless Linux, Mesa's lavapipe: \
         `apt-get install mesa-vulkan-drivers`), or pick one with WGPU_BACKEND / WGPU_ADAPTER_NAME"
    )]
    NoAdapter { detail: String },
    /// The device reported an error, or the work does not fit it.
    #[error("GPU error: {0}")]
    Gpu(GpuError),
    /// A measured result failed its check against the derived bound (a timed kernel
    /// that computes the wrong thing fails loudly instead of winning).
    #[error("result check failed: {0}")]
    Check(String),
}

impl Error {
    /// The command's exit status for this error: 2 for bad input (what the user
    /// typed or put in a file, or a file named that cannot be read or written),
    /// 3 for no usable device or a device fault, 1 for a failed check.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::Input(_) | Error::Io { .. } => EXIT_BAD_INPUT,
            Error::NoAdapter { .. } | Error::Gpu(_) => EXIT_DEVICE,
            Error::Check(_) => EXIT_FAILED,
        }
    }

    pub(crate) fn input(
        file: impl Into<String>,
        location: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Input(InputError {
            file: file.into(),
            location: location.into(),
            message: message.into(),
        })
    }

    pub(crate) fn gpu(fault: GpuFault, message: impl Into<String>) -> Self {
        Error::Gpu(GpuError {
            fault,
            message: message.into(),
        })
    }

    pub(crate) fn io(file: impl Into<String>, source: std::io::Error) -> Self {
        Error::Io {
            file: file.into(),
            cause: source,
        }
    }
}

/// What went wrong on the device.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpuFault {
    /// Requesting the device, or waiting for it, failed.
    Device,
    /// The device was lost.
    Lost,
    /// A validation error: a pipeline that does not build, a bad binding.
    Validation,
    OutOfMemory,
    /// The work exceeds one of this device's limits (a storage binding, the
    /// loop budget, the dispatch size).
    Limit,
    /// Reading results back failed.
    Readback,
    /// The library was called out of order or with unprepared inputs.
    Usage,
}

/// A device error: its kind and a one-line message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct GpuError {
    pub fault: GpuFault,
    pub message: String,
}

/// `file: location: message`, e.g. `scene.json: lights[2].attenuation.quadratic: must be >= 0`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputError {
    /// The file (or `command line`) the bad value came from.
    pub file: String,
    /// A field path (`lights[2].color`) or `line 7`; empty when the whole input is at fault.
    pub location: String,
    pub message: String,
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Field names and quoted values come from the user's file: control
        // characters in them are escaped, so an error is always one line.
        let (file, location, message) = (
            printable(&self.file),
            printable(&self.location),
            printable(&self.message),
        );
        if location.is_empty() {
            write!(f, "{file}: {message}")
        } else {
            write!(f, "{file}: {location}: {message}")
        }
    }
}

/// `text` with every control character (newline, carriage return, NUL, …) written
/// as its escape (`\n`, `\u{0}`).
pub(crate) fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return text.into();
    }
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_default().to_string()
            } else {
                c.to_string()
            }
        })
        .collect::<String>()
        .into()
}

/// `text` cut to at most `max` characters, with an ellipsis when cut (for quoting
/// user input in messages).
pub(crate) fn clip(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

/// wgpu's multi-line error text ("…\n\nCaused by:\n  …") as one line.
pub(crate) fn one_line(text: &str) -> String {
    text.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && *l != "Caused by:")
        .collect::<Vec<_>>()
        .join(": ")
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
