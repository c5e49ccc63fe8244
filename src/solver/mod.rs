//! Cone-program backends (placeholder until the solver module lands).
pub mod problem;
use serde::{Deserialize, Serialize};
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    Clarabel,
    Fast,
}
// Interface placeholder matching the solver module under construction.
use problem::{HorizonProblem, HorizonSolution};
#[derive(Debug, Clone, Default)]
pub struct SolverSettings {}
pub trait HorizonSolver {
    fn solve(&mut self, problem: &HorizonProblem, warm_start: Option<&HorizonSolution>) -> HorizonSolution;
    fn backend(&self) -> Backend;
}
pub fn new_solver(_backend: Backend, _settings: &SolverSettings) -> Box<dyn HorizonSolver + Send> {
    unimplemented!("solver module not yet merged")
}
#[derive(Debug, Clone)]
pub struct ParseBackendError(pub String);
impl std::str::FromStr for Backend {
    type Err = ParseBackendError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s { "fast" => Ok(Backend::Fast), "clarabel" => Ok(Backend::Clarabel), o => Err(ParseBackendError(format!("unknown solver `{o}`; allowed: fast, clarabel"))) }
    }
}
impl std::fmt::Display for ParseBackendError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result { f.write_str(&self.0) }
}
