//! Cone-program backends (placeholder until the solver module lands).
pub mod problem;
use serde::{Deserialize, Serialize};
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    Clarabel,
    Fast,
}
