//! The plot crate's error: bad figure data, a font or drawing failure, or a file that could
//! not be written. Rendering never panics on bad input.

use std::path::PathBuf;

/// Why a figure could not be rendered or written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The figure as a whole cannot be drawn (no panels, too small, too large).
    #[error("{0}")]
    Figure(String),
    /// One panel's data cannot be drawn; `panel` counts from 1.
    #[error("panel {panel} ({title:?}): {message}")]
    Panel {
        /// The panel's position in the figure, counting from 1.
        panel: usize,
        /// The panel's title.
        title: String,
        /// What is wrong with its data.
        message: String,
    },
    /// The embedded font could not be parsed.
    #[error("embedded font DejaVuSans.ttf could not be parsed")]
    Font,
    /// plotters reported a failure while drawing.
    #[error("plot drawing failed: {0}")]
    Draw(String),
    /// An output file could not be written.
    #[error("writing {}: {message}", path.display())]
    Write {
        /// The file that could not be written.
        path: PathBuf,
        /// Why, as the operating system or the backend said.
        message: String,
    },
}

/// The plot crate's result type, with [`Error`] as the default error.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// plotters' drawing errors, whatever the backend.
pub(crate) fn draw_err<E: std::error::Error + Send + Sync>(
    e: plotters::drawing::DrawingAreaErrorKind<E>,
) -> Error {
    Error::Draw(e.to_string())
}
