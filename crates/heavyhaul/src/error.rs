//! Errors for bad input: each names the file, the place in it (line or key), the value found and
//! what is allowed, so a user can fix the input without reading the source.

use std::fmt;
use std::path::{Path, PathBuf};

/// Where in an input the problem is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// A data line of a CSV file (1-based, header is line 1).
    Line(usize),
    /// A dotted key of a TOML file, e.g. `consist.locomotive.mass_t`.
    Key(String),
    /// The file as a whole (empty, unreadable, ...).
    File,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(n) => write!(f, "line {n}"),
            Location::Key(k) => write!(f, "key `{k}`"),
            Location::File => write!(f, "file"),
        }
    }
}

/// A problem with an input file or value.
#[derive(Debug, Clone, PartialEq)]
pub struct InputError {
    pub file: PathBuf,
    pub location: Location,
    /// The offending value as found (may be empty when something is missing).
    pub value: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl InputError {
    pub fn new(
        file: impl AsRef<Path>,
        location: Location,
        value: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        InputError {
            file: file.as_ref().to_path_buf(),
            location,
            value: value.into(),
            message: message.into(),
        }
    }

    /// An error about a key of a configuration file.
    pub fn key(
        file: impl AsRef<Path>,
        key: impl Into<String>,
        value: impl fmt::Display,
        message: impl Into<String>,
    ) -> Self {
        Self::new(file, Location::Key(key.into()), value.to_string(), message)
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if self.location != Location::File {
            write!(f, ": {}", self.location)?;
        }
        if !self.value.is_empty() {
            write!(f, ": value `{}`", self.value)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for InputError {}

/// Several input errors found in one pass (a scenario check reports all of them, not just the first).
#[derive(Debug, Clone, PartialEq)]
pub struct InputErrors(pub Vec<InputError>);

impl fmt::Display for InputErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "error: {e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for InputErrors {}

impl From<InputError> for InputErrors {
    fn from(e: InputError) -> Self {
        InputErrors(vec![e])
    }
}

/// Errors of the library's operations.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Input(#[from] InputErrors),
    #[error(
        "position {position_m:.1} m is outside the track profile [{start_m:.1}, {end_m:.1}] m"
    )]
    OffTrack {
        position_m: f64,
        start_m: f64,
        end_m: f64,
    },
    #[error("configuration is inconsistent: {0}")]
    Inconsistent(String),
    #[error("i/o error on {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write a table: {0}")]
    Csv(#[from] csv::Error),
    #[error("cannot write JSON: {0}")]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Plant(#[from] PlantError),
    #[error("{0}")]
    Other(String),
}

/// A plant that could not advance: its inputs or its integrator left the finite numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    #[error(
        "{plant} step with non-finite input: force {force_n} N, extra {extra_mps2} m/s², period {period_s} s"
    )]
    NonFiniteInput {
        /// Which plant: `rigid` or `multi-mass`.
        plant: &'static str,
        force_n: f64,
        extra_mps2: f64,
        period_s: f64,
    },
    #[error("multi-mass plant: non-finite Newton step")]
    NonFiniteNewtonStep,
    #[error("multi-mass plant: Newton did not converge in a sub-step of {substep_s:.2e} s")]
    NewtonDidNotConverge { substep_s: f64 },
}

impl From<InputError> for Error {
    fn from(e: InputError) -> Self {
        Error::Input(e.into())
    }
}

impl Error {
    /// An i/o error on `path`, for `map_err`.
    pub fn io(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
        move |source| Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
