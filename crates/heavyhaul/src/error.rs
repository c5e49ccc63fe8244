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
    /// The input file, as given.
    pub file: PathBuf,
    /// Where in the file: a CSV line, a TOML key, or the whole file.
    pub location: Location,
    /// The offending value as found (may be empty when something is missing).
    pub value: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl InputError {
    /// An error about `file` at `location`; `value` is the offending value as found.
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
    /// One or more problems with an input file or value, each naming file, place and value.
    #[error(transparent)]
    Input(#[from] InputErrors),
    /// A position outside the track profile (a train left the line, or a query beyond its ends).
    #[error(
        "position {position_m:.1} m is outside the track profile [{start_m:.1}, {end_m:.1}] m"
    )]
    OffTrack {
        /// The position asked for, m.
        position_m: f64,
        /// Start of the track profile, m.
        start_m: f64,
        /// End of the track profile, m.
        end_m: f64,
    },
    /// Settings that are valid one by one but not together (e.g. a gain that breaks Theorem 1, an
    /// empty tightened input set); the message says which and what to change.
    #[error("configuration is inconsistent: {0}")]
    Inconsistent(String),
    /// A file could not be read or written.
    #[error("i/o error on {path}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying i/o error.
        #[source]
        source: std::io::Error,
    },
    /// A CSV error, as when a table cannot be written.
    #[error("cannot write a table: {0}")]
    Csv(#[from] csv::Error),
    /// A JSON document could not be written.
    #[error("cannot write JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// The simulated train could not advance (non-finite input or integrator failure).
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// Any other failure, described by its message.
    #[error("{0}")]
    Other(String),
}

/// A plant that could not advance: its inputs or its integrator left the finite numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// A step asked with a non-finite force or extra acceleration, or a period that is not
    /// positive.
    #[error(
        "{plant} step with non-finite input: force {force_n} N, extra {extra_mps2} m/s², period {period_s} s"
    )]
    NonFiniteInput {
        /// Which plant: `plant` (the rigid one) or `multi-mass plant`.
        plant: &'static str,
        /// The locomotive force of the step, N.
        force_n: f64,
        /// The extra acceleration of the step (the disturbance w), m/s².
        extra_mps2: f64,
        /// The step's length, s (must be positive).
        period_s: f64,
    },
    /// A Newton iteration of the multi-mass integrator produced a non-finite step.
    #[error("multi-mass plant: non-finite Newton step")]
    NonFiniteNewtonStep,
    /// The multi-mass integrator's Newton iteration did not converge within a sub-step.
    #[error("multi-mass plant: Newton did not converge in a sub-step of {substep_s:.2e} s")]
    NewtonDidNotConverge {
        /// Length of the sub-step that failed, s.
        substep_s: f64,
    },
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

/// The library's result type, with [`Error`] as the default error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
