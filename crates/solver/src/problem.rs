//! The per-train finite-horizon cone program, in stage-wise form.
//!
//! Every MPC controller of the crate (Tube-MPC, standard MPC, the leader's planner) reduces its step
//! to one [`HorizonProblem`]: a two-state, one-input linear system over `horizon` stages with a
//! sum-of-2-norms cost (eq. 38 of the paper), hard input bounds, optional hard state constraints
//! and soft (exact-penalty) state constraints. The backends in [`crate`] solve exactly this
//! problem; nothing about trains leaks in here, which is what lets the fast path be checked against
//! Clarabel on random instances.

use crate::algebra::{Mat2, Vec2};
use serde::{Deserialize, Serialize};

/// A linear state inequality `g · x_stage ≥ h` at one stage (1 ..= horizon).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StateConstraint {
    /// Stage index m of the state x_m it constrains, 1 ..= horizon (x_0 is fixed data).
    pub stage: usize,
    /// Coefficient vector g of the constrained state (for the followers: spacing and speed error).
    pub g: Vec2,
    /// Right-hand side h of g · x ≥ h.
    pub h: f64,
}

/// One instance of the program
///
/// ```text
/// minimise   Σ_{m=0}^{n-1} ( ‖Q x_m‖₂ + ‖F (x_m − r_m)‖₂ + |R u_m| )
///            + ‖P x_n‖₂ + ‖P (x_n − r_n)‖₂ + slack_weight · Σ_j σ_j
/// subject to x_0 = x0,  x_{m+1} = A x_m + B u_m + d_m           (m = 0 .. n-1)
///            u_lo[m] ≤ u_m ≤ u_hi[m]                            (hard)
///            g · x_stage ≥ h                for every hard constraint
///            g · x_stage + σ_j ≥ h, σ_j ≥ 0 for every soft constraint j
/// ```
///
/// The m = 0 state terms are constants (x_0 is fixed) but are part of the reported objective.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorizonProblem {
    /// Number of stages n ≥ 1.
    pub horizon: usize,
    /// State matrix A of x_{m+1} = A x_m + B u_m + d_m.
    pub a: Mat2,
    /// Input vector B.
    pub b: Vec2,
    /// Initial state x_0 (fixed data, not a decision variable).
    pub x0: Vec2,
    /// Known affine term d_m of each stage, length n.
    pub affine: Vec<Vec2>,
    /// Stage state weight Q (general 2×2).
    pub q: Mat2,
    /// Stage weight F on the deviation from the reference (the predecessor's estimated trajectory).
    pub f: Mat2,
    /// Terminal weight P (general 2×2, e.g. from the Riccati equation).
    pub p: Mat2,
    /// Input weight R ≥ 0 (scalar: the input is one-dimensional).
    pub r: f64,
    /// Reference r_m for m = 0 ..= n, length n + 1.
    pub reference: Vec<Vec2>,
    /// Hard input bounds, length n each.
    pub u_lo: Vec<f64>,
    /// Upper input bounds, length n; `u_lo > u_hi` makes the problem infeasible.
    pub u_hi: Vec<f64>,
    /// Hard state constraints (may make the problem infeasible).
    pub hard: Vec<StateConstraint>,
    /// Soft state constraints, each with its own slack.
    pub soft: Vec<StateConstraint>,
    /// Linear penalty on every slack (exact penalty: large, e.g. 1e4).
    pub slack_weight: f64,
}

/// One program as a controller posed it, with the warm start it handed to the solver (the shifted
/// previous solution), so that benchmarks can replay solves exactly as in the closed loop.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CapturedSolve {
    /// The program as posed.
    pub problem: HorizonProblem,
    /// The warm start handed to the solver with it (`None`: none was given).
    pub warm_start: Option<HorizonSolution>,
}

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// Converged to the requested tolerances.
    Solved,
    /// Converged to reduced tolerances: usable.
    AlmostSolved,
    /// The constraints admit no point (primal infeasible).
    Infeasible,
    /// Stopped at the iteration limit without converging.
    MaxIterations,
    /// Numerical trouble (factorisation failure, NaN, ...).
    NumericalError,
}

impl SolveStatus {
    /// Whether the solution may be applied.
    pub fn is_usable(self) -> bool {
        matches!(self, SolveStatus::Solved | SolveStatus::AlmostSolved)
    }
}

/// The solution of a [`HorizonProblem`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorizonSolution {
    /// How the solve ended; only [`SolveStatus::is_usable`] solutions should be applied.
    pub status: SolveStatus,
    /// u_0 .. u_{n-1}.
    pub u: Vec<f64>,
    /// x_0 .. x_n (x_0 = x0).
    pub x: Vec<Vec2>,
    /// One slack per soft constraint, in the order of `HorizonProblem::soft`.
    pub slack: Vec<f64>,
    /// The objective as defined on [`HorizonProblem`], evaluated at the returned point.
    pub objective: f64,
    /// Solver iterations (for the fast path: interior-point iterations plus the Newton steps of
    /// its polish).
    pub iterations: u32,
}
