#![warn(missing_docs)]
//! Solvers for the per-train horizon cone program ([`HorizonProblem`]).
//!
//! Two interchangeable backends behind [`HorizonSolver`]:
//!
//! * [`Backend::Clarabel`]: the general-purpose Clarabel interior-point solver on a sparse
//!   epigraph formulation — the reference.
//! * [`Backend::Fast`]: a primal-dual interior-point method written for this structure (Riccati
//!   factorisation of the KKT system, O(n) per iteration, no allocation in the loop).
//!
//! Both return the same post-processed point: the inputs clamped into their bounds, the states
//! rolled out exactly from them, and each slack set to its optimal value `max(0, h − g·x)`, so the
//! dynamics and soft constraints hold exactly and the reported objective is the true objective
//! of the returned plan.
//!
//! The public surface is what a user of the program needs: the problem and solution types, the
//! settings, [`new_solver`] (or [`FastSolver`] / [`ClarabelSolver`] directly), the checks
//! [`validate`], [`evaluate_objective`] and [`max_constraint_violation`], the representative
//! instances of [`instances`] (benchmarks), and the 2×2 [`algebra`] the problem is written in.
//! The fast backend's internals (KKT factorisation, cones, presolve, active set) are private.
//!
//! ```
//! use heavyhaul_solver::{instances, new_solver, Backend, SolveStatus, SolverSettings};
//!
//! let problem = instances::typical(0, 40);
//! let settings = SolverSettings::for_backend(Backend::Fast);
//! let mut solver = new_solver(Backend::Fast, &settings);
//! let plan = solver.solve(&problem, None);
//! assert_eq!(plan.status, SolveStatus::Solved);
//! assert_eq!(plan.u.len(), 40);
//! let u0 = plan.u[0]; // the input a receding-horizon controller applies
//! assert!(problem.u_lo[0] <= u0 && u0 <= problem.u_hi[0]);
//! ```

#[cfg(test)]
mod agreement_tests;
pub mod algebra;
mod clarabel_backend;
mod error;
mod fast;
pub mod instances;
mod problem;

pub use algebra::{Mat2, Vec2};
pub use clarabel_backend::ClarabelSolver;
pub use error::Error;
pub use fast::FastSolver;
pub use problem::{CapturedSolve, HorizonProblem, HorizonSolution, SolveStatus, StateConstraint};

use algebra::{dot, mat_vec, norm_mat_vec, sub};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which solver implementation to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// Clarabel (reference, general sparse IPM).
    Clarabel,
    /// The structure-exploiting interior-point method of [`FastSolver`].
    #[default]
    Fast,
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Backend::Clarabel => "clarabel",
            Backend::Fast => "fast",
        })
    }
}

impl FromStr for Backend {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "clarabel" => Ok(Backend::Clarabel),
            "fast" => Ok(Backend::Fast),
            _ => Err(Error::UnknownBackend(s.to_string())),
        }
    }
}

/// Interior-point settings shared by both backends.
///
/// Tolerances are relative (see each backend); the defaults are tight enough that the two
/// backends agree to ~1e-7 on the inputs, which a receding-horizon loop needs to be reproducible
/// across backends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SolverSettings {
    /// Most interior-point iterations per solve; beyond it the solve ends with
    /// [`SolveStatus::MaxIterations`] (or [`SolveStatus::AlmostSolved`] at the reduced tolerances).
    pub max_iterations: u32,
    /// Absolute duality-gap tolerance (objective units).
    pub tol_gap_abs: f64,
    /// Relative duality-gap tolerance.
    pub tol_gap_rel: f64,
    /// Relative primal/dual residual tolerance.
    pub tol_feas: f64,
    /// Infeasibility-certificate tolerances.
    pub tol_infeas_abs: f64,
    /// Relative tolerance of the infeasibility certificate.
    pub tol_infeas_rel: f64,
    /// Fast backend: besides the gap and residual tests, convergence requires that the last
    /// iteration moved the first input (the one a receding-horizon controller applies) by no more
    /// than this (absolute, input units). On flat, badly conditioned instances a small relative
    /// gap does not pin the input down; this does.
    pub tol_input: f64,
    /// Reduced tolerances for [`SolveStatus::AlmostSolved`] when the iteration limit or a
    /// numerical problem stops the solver early.
    pub reduced_tol_gap: f64,
    /// Reduced relative residual tolerance for [`SolveStatus::AlmostSolved`].
    pub reduced_tol_feas: f64,
    /// Use the warm start handed to [`HorizonSolver::solve`] (fast backend only; Clarabel has no
    /// warm start). The guess is used only if its plan is at least as good as the solver's own
    /// LQ-based guess; with the shifted previous plan this saves ~10–15% of the iterations.
    pub warm_start: bool,
}

impl SolverSettings {
    /// The defaults of one backend. Both stop on the same residual tolerances; the fast path
    /// also requires its first input (the one a controller applies) to have settled to
    /// `tol_input`, which pins that input down at a 10× looser duality gap than Clarabel needs
    /// for the same closed-loop agreement (`tests/backends.rs`: with Clarabel at 1e-8 the
    /// closed-loop metrics of the two backends drift apart by 3e-6, with the fast path at 1e-7 by
    /// 1.3e-6; the pair below agrees to 1e-6). Saves about one iteration per solve.
    pub fn for_backend(backend: Backend) -> Self {
        match backend {
            Backend::Fast => SolverSettings {
                tol_gap_abs: 1e-8,
                tol_gap_rel: 1e-8,
                ..SolverSettings::default()
            },
            Backend::Clarabel => SolverSettings::default(),
        }
    }
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            max_iterations: 100,
            tol_gap_abs: 1e-9,
            tol_gap_rel: 1e-9,
            tol_feas: 1e-9,
            tol_infeas_abs: 1e-9,
            tol_infeas_rel: 1e-9,
            tol_input: 1e-7,
            reduced_tol_gap: 5e-5,
            reduced_tol_feas: 1e-4,
            warm_start: true,
        }
    }
}

/// A reusable solver for [`HorizonProblem`]s.
pub trait HorizonSolver {
    /// Solves `problem`. `warm_start` (e.g. the previous plan shifted by one stage) may be used
    /// as a starting guess; it is ignored when its dimensions do not match. Never panics on bad
    /// data: invalid problems give [`SolveStatus::NumericalError`] with a finite (zero) input.
    fn solve(
        &mut self,
        problem: &HorizonProblem,
        warm_start: Option<&HorizonSolution>,
    ) -> HorizonSolution;

    /// Which implementation this solver is.
    fn backend(&self) -> Backend;
}

/// Creates a solver of the given backend.
pub fn new_solver(backend: Backend, settings: &SolverSettings) -> Box<dyn HorizonSolver + Send> {
    match backend {
        Backend::Clarabel => Box::new(ClarabelSolver::new(settings.clone())),
        Backend::Fast => Box::new(FastSolver::new(settings.clone())),
    }
}

/// Checks dimensions and finiteness of a problem. Empty input intervals (`u_lo > u_hi`) are
/// *not* an error: they make the problem infeasible, which the solvers report.
pub fn validate(p: &HorizonProblem) -> Result<(), Error> {
    check_problem(p).map_err(Error::InvalidProblem)
}

fn check_problem(p: &HorizonProblem) -> Result<(), String> {
    let n = p.horizon;
    if n == 0 {
        return Err("horizon must be at least 1".into());
    }
    let len = |name: &str, got: usize, want: usize| {
        if got == want {
            Ok(())
        } else {
            Err(format!("{name} has length {got}, expected {want}"))
        }
    };
    len("affine", p.affine.len(), n)?;
    len("reference", p.reference.len(), n + 1)?;
    len("u_lo", p.u_lo.len(), n)?;
    len("u_hi", p.u_hi.len(), n)?;
    let finitev = |v: &Vec2| v.iter().all(|x| x.is_finite());
    for (name, m) in [("a", &p.a), ("q", &p.q), ("f", &p.f), ("p", &p.p)] {
        if !algebra::is_finite(m) {
            return Err(format!("matrix {name} is not finite"));
        }
    }
    if !finitev(&p.b) || !finitev(&p.x0) {
        return Err("b or x0 is not finite".into());
    }
    if !p.affine.iter().all(finitev) || !p.reference.iter().all(finitev) {
        return Err("affine term or reference is not finite".into());
    }
    if !p.u_lo.iter().chain(&p.u_hi).all(|v| v.is_finite()) {
        return Err("input bounds must be finite".into());
    }
    if !p.r.is_finite() {
        return Err("input weight r is not finite".into());
    }
    if !(p.slack_weight.is_finite() && p.slack_weight >= 0.0) {
        return Err("slack_weight must be finite and ≥ 0".into());
    }
    for (kind, list) in [("hard", &p.hard), ("soft", &p.soft)] {
        for (j, c) in list.iter().enumerate() {
            if c.stage == 0 || c.stage > n {
                return Err(format!(
                    "{kind} constraint {j} has stage {}, expected 1..={n}",
                    c.stage
                ));
            }
            if !finitev(&c.g) || !c.h.is_finite() {
                return Err(format!("{kind} constraint {j} is not finite"));
            }
        }
    }
    Ok(())
}

/// States x_0..x_n of the dynamics driven by `u` (which must have length `horizon`).
pub fn rollout(p: &HorizonProblem, u: &[f64]) -> Vec<Vec2> {
    let mut x = Vec::with_capacity(u.len() + 1);
    x.push(p.x0);
    for (k, &uk) in u.iter().enumerate() {
        let ax = mat_vec(&p.a, x[k]);
        let d = p.affine.get(k).copied().unwrap_or([0.0; 2]);
        x.push([ax[0] + p.b[0] * uk + d[0], ax[1] + p.b[1] * uk + d[1]]);
    }
    x
}

fn stage_cost(p: &HorizonProblem, x: &[Vec2], u: &[f64]) -> f64 {
    let n = p.horizon;
    let mut j = 0.0;
    for m in 0..n {
        let r = p.reference[m];
        j += norm_mat_vec(&p.q, x[m]) + norm_mat_vec(&p.f, sub(x[m], r));
        j += (p.r * u[m]).abs();
    }
    let r = p.reference[n];
    j + norm_mat_vec(&p.p, x[n]) + norm_mat_vec(&p.p, sub(x[n], r))
}

/// The objective of [`HorizonProblem`] at inputs `u` (states rolled out from them) and the given
/// slacks. Returns +∞ if the lengths do not match the problem or the value is not a number
/// (non-finite data), so that comparisons with it are never silently false.
pub fn evaluate_objective(p: &HorizonProblem, u: &[f64], slack: &[f64]) -> f64 {
    if u.len() != p.horizon
        || slack.len() != p.soft.len()
        || p.affine.len() != p.horizon
        || p.reference.len() != p.horizon + 1
    {
        return f64::INFINITY;
    }
    let x = rollout(p, u);
    let j = stage_cost(p, &x, u) + p.slack_weight * slack.iter().sum::<f64>();
    if j.is_nan() {
        f64::INFINITY
    } else {
        j
    }
}

/// The largest violation of any constraint by `sol`, with the states rolled out from `sol.u`
/// (so the dynamics hold by construction): input bounds, hard constraints, soft constraints with
/// their slacks and `σ ≥ 0`. 0 if all hold; +∞ on mismatched lengths or non-finite values.
pub fn max_constraint_violation(p: &HorizonProblem, sol: &HorizonSolution) -> f64 {
    let n = p.horizon;
    if sol.u.len() != n
        || sol.slack.len() != p.soft.len()
        || p.u_lo.len() != n
        || p.u_hi.len() != n
        || p.affine.len() != n
        || !sol.u.iter().chain(&sol.slack).all(|v| v.is_finite())
    {
        return f64::INFINITY;
    }
    let x = rollout(p, &sol.u);
    let mut v: f64 = 0.0;
    for k in 0..n {
        v = v.max(p.u_lo[k] - sol.u[k]).max(sol.u[k] - p.u_hi[k]);
    }
    let gx = |c: &StateConstraint| -> Option<f64> { x.get(c.stage).map(|xs| dot(c.g, *xs)) };
    for c in &p.hard {
        match gx(c) {
            Some(g) => v = v.max(c.h - g),
            None => return f64::INFINITY,
        }
    }
    for (c, &s) in p.soft.iter().zip(&sol.slack) {
        match gx(c) {
            Some(g) => v = v.max(c.h - g - s).max(-s),
            None => return f64::INFINITY,
        }
    }
    if v.is_nan() {
        f64::INFINITY
    } else {
        v
    }
}

/// A finite input to return when there is no usable solution: 0 clamped into the bounds
/// (the midpoint for an empty interval, 0 for non-finite bounds).
fn fallback_input(lo: f64, hi: f64) -> f64 {
    let v = if lo <= hi {
        0.0f64.clamp(lo, hi)
    } else {
        0.5 * (lo + hi)
    };
    if v.is_finite() {
        v
    } else {
        0.0
    }
}

/// Builds the reported solution from raw solver inputs: clamp into the bounds (removing the
/// interior-point residual), roll out, set each slack to `max(0, h − g·x)`, evaluate.
/// `raw_u = None` (or a non-finite value) yields the fallback input. A usable status whose plan
/// violates a hard constraint by more than `hard_tol·(1 + |h|)` is downgraded to
/// [`SolveStatus::NumericalError`]: "usable" must mean safe to apply. The problem must be valid.
pub(crate) fn finish(
    p: &HorizonProblem,
    raw_u: Option<&[f64]>,
    mut status: SolveStatus,
    iterations: u32,
    hard_tol: f64,
) -> HorizonSolution {
    let n = p.horizon;
    let u: Vec<f64> = (0..n)
        .map(|k| {
            let (lo, hi) = (p.u_lo[k], p.u_hi[k]);
            match raw_u.and_then(|r| r.get(k)) {
                Some(&v) if v.is_finite() && lo <= hi => v.clamp(lo, hi),
                _ => fallback_input(lo, hi),
            }
        })
        .collect();
    let x = rollout(p, &u);
    if status.is_usable()
        && p.hard.iter().any(|c| {
            let xs = x[c.stage];
            c.h - c.g[0] * xs[0] - c.g[1] * xs[1] > hard_tol * (1.0 + c.h.abs())
        })
    {
        status = SolveStatus::NumericalError;
    }
    let slack: Vec<f64> = p
        .soft
        .iter()
        .map(|c| {
            let xs = x[c.stage];
            (c.h - c.g[0] * xs[0] - c.g[1] * xs[1]).max(0.0)
        })
        .collect();
    let objective = stage_cost(p, &x, &u) + p.slack_weight * slack.iter().sum::<f64>();
    HorizonSolution {
        status,
        u,
        x,
        slack,
        objective,
        iterations,
    }
}

/// The answer to an invalid problem: a finite, dimension-safe placeholder.
pub(crate) fn invalid_solution(p: &HorizonProblem) -> HorizonSolution {
    let n = p.horizon;
    let u: Vec<f64> = (0..n)
        .map(|k| match (p.u_lo.get(k), p.u_hi.get(k)) {
            (Some(&lo), Some(&hi)) => fallback_input(lo, hi),
            _ => 0.0,
        })
        .collect();
    let x0 = if p.x0.iter().all(|v| v.is_finite()) {
        p.x0
    } else {
        [0.0; 2]
    };
    HorizonSolution {
        status: SolveStatus::NumericalError,
        u,
        x: vec![x0; n + 1],
        slack: vec![0.0; p.soft.len()],
        objective: f64::INFINITY,
        iterations: 0,
    }
}
