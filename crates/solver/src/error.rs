//! The solver crate's errors. Solving itself never fails with an error: a problem the solvers
//! cannot use is answered with [`crate::SolveStatus::NumericalError`] and a finite input.

/// What can go wrong before a solve: naming a backend, or handing over a malformed problem.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Error {
    /// A backend name that is neither `clarabel` nor `fast`.
    #[error("unknown solver backend {0:?} (expected \"clarabel\" or \"fast\")")]
    UnknownBackend(String),
    /// A [`crate::HorizonProblem`] with wrong lengths or non-finite data (see [`crate::validate`]).
    #[error("invalid horizon problem: {0}")]
    InvalidProblem(String),
}
