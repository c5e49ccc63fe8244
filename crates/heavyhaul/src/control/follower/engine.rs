//! The receding-horizon engine shared by Tube-MPC and standard MPC: build the program, solve it
//! with the train's own solver object, and recover safely when the solve fails (the shifted
//! previous plan, then the terminal controller, braking when the gap is short) — never a NaN.

use crate::control::context::ControlContext;
use crate::control::design::tube::Tube;
use crate::control::follower::{program, rpi_program};
use crate::control::follower::{
    Fallback, FollowerObservation, FollowerOptions, SolveRecord, SOFTENED_SLACK,
};
use crate::control::leader::broadcast::NominalTrajectory;
use crate::error::Result;
use crate::solver::algebra::dot;
use crate::solver::{new_solver, Backend, HorizonSolver, SolverSettings};
use crate::solver::{CapturedSolve, HorizonSolution, SolveStatus, Vec2};
use std::time::Instant;

/// Extra gap below which a fallback brakes instead of coasting on a stale plan, m.
const BRAKE_GAP_MARGIN_M: f64 = 50.0;

pub struct PredictiveEngine {
    solver: Box<dyn HorizonSolver + Send>,
    /// The last plan actually followed (optimal or fallback), for shifting.
    last_plan: Option<NominalTrajectory>,
    last_solution: Option<HorizonSolution>,
    options: FollowerOptions,
    captured: Vec<CapturedSolve>,
}

/// One step's decision of the engine.
pub struct EngineStep {
    pub u_nominal: f64,
    pub trajectory: NominalTrajectory,
    pub solve: SolveRecord,
    pub fallback: Option<Fallback>,
}

impl PredictiveEngine {
    /// An engine on `backend` with its timing and capture options, given once.
    pub fn new(backend: Backend, options: FollowerOptions) -> Self {
        PredictiveEngine {
            solver: new_solver(backend, &SolverSettings::for_backend(backend)),
            last_plan: None,
            last_solution: None,
            options,
            captured: Vec::new(),
        }
    }

    /// The programs kept so far (see [`FollowerOptions::capture_every`]), handed over once.
    pub fn take_captured(&mut self) -> Vec<CapturedSolve> {
        std::mem::take(&mut self.captured)
    }

    pub fn step(
        &mut self,
        ctx: &ControlContext,
        obs: &FollowerObservation,
        x0: Vec2,
        tube: &Tube,
    ) -> Result<EngineStep> {
        let build = program::build(ctx, obs, x0, tube)?;
        Ok(self.solve(ctx, obs, &build, x0))
    }

    /// Solves `first`; when its solution needs a softened constraint, also solves the program
    /// `second` poses from that solution (from the same warm start) and keeps whichever needs
    /// the smaller slack (`first` on a tie or when `second` cannot pose one), with the time and
    /// iterations of both.
    pub fn solve_or_repose(
        &mut self,
        ctx: &ControlContext,
        obs: &FollowerObservation,
        first: &program::HorizonBuild,
        x0: Vec2,
        second: impl FnOnce(&EngineStep) -> Result<program::HorizonBuild>,
    ) -> Result<EngineStep> {
        let before = (self.last_solution.clone(), self.last_plan.clone());
        let one = self.solve(ctx, obs, first, x0);
        if one.fallback.is_some() || one.solve.max_slack <= SOFTENED_SLACK {
            return Ok(one);
        }
        let Ok(again) = second(&one) else {
            return Ok(one);
        };
        let after_one = (self.last_solution.take(), self.last_plan.take());
        (self.last_solution, self.last_plan) = before;
        let two = self.solve(ctx, obs, &again, x0);
        let time_s = one.solve.time_s + two.solve.time_s;
        let iterations = one.solve.iterations + two.solve.iterations;
        let mut best = if two.fallback.is_none() && two.solve.max_slack < one.solve.max_slack {
            let mut two = two;
            two.solve.reposed = true;
            two
        } else {
            (self.last_solution, self.last_plan) = after_one;
            one
        };
        best.solve.time_s = time_s;
        best.solve.iterations = iterations;
        Ok(best)
    }

    /// Solves a built program; `x0` is where a fallback starts its nominal (the program's x_0,
    /// or the measured state when x̄(0) is free). Nominal stage m is program stage m + prefix.
    pub fn solve(
        &mut self,
        ctx: &ControlContext,
        obs: &FollowerObservation,
        build: &program::HorizonBuild,
        x0: Vec2,
    ) -> EngineStep {
        let p = &build.problem;
        let pre = build.prefix;
        let warm = self.last_solution.as_ref().map(|s| {
            let mut w = shift_solution(s, pre);
            if pre == rpi_program::PREFIX {
                rpi_program::reanchor_warm_start(&mut w, p);
            }
            w
        });
        if let Some(every) = self.options.capture_every {
            if every > 0 && obs.step.is_multiple_of(every) {
                self.captured.push(CapturedSolve {
                    problem: p.clone(),
                    warm_start: warm.clone(),
                });
            }
        }
        let t0 = Instant::now();
        let sol = if obs.inject_solver_failure {
            None
        } else {
            Some(self.solver.solve(p, warm.as_ref()))
        };
        let time_s = if self.options.record_timing {
            t0.elapsed().as_secs_f64()
        } else {
            0.0
        };
        let (status, iterations) = sol.as_ref().map_or((SolveStatus::NumericalError, 0), |s| {
            (s.status, s.iterations)
        });
        let usable = sol.as_ref().is_some_and(|s| {
            s.status.is_usable()
                && s.u.iter().all(|u| u.is_finite())
                && s.x.iter().all(|x| x[0].is_finite() && x[1].is_finite())
        });
        if usable {
            let s = sol.expect("usable");
            let max_slack = s.slack.iter().copied().fold(0.0, f64::max);
            // Back from the deviation input v to ū = u_hold + v (clamped into the hard bounds
            // against solver tolerance).
            let inputs: Vec<f64> = s.u[pre..]
                .iter()
                .enumerate()
                .map(|(m, &v)| build.input(m, v.clamp(p.u_lo[m + pre], p.u_hi[m + pre])))
                .collect();
            let trajectory = NominalTrajectory {
                step: obs.step,
                states: s.x[pre..].to_vec(),
                inputs,
            };
            let u0 = trajectory.inputs[0];
            self.last_plan = Some(trajectory.clone());
            self.last_solution = Some(s);
            return EngineStep {
                u_nominal: u0,
                trajectory,
                solve: SolveRecord {
                    status,
                    time_s,
                    iterations,
                    max_slack,
                    reposed: false,
                },
                fallback: None,
            };
        }
        // Fallback.
        self.last_solution = None;
        let d = ctx.design;
        let a_f = d.terminal_matrix();
        let short_gap = obs.gap_m < obs.safety_spacing_m + BRAKE_GAP_MARGIN_M;
        let stale = self
            .last_plan
            .as_ref()
            .filter(|t| obs.step - t.step < ctx.horizon());
        let (u0, trajectory, fallback) = if short_gap {
            (
                build.input(0, p.u_lo[pre]),
                rollout(ctx, obs.step, x0, Some(p.u_lo[pre]), build),
                Fallback::Brake,
            )
        } else if let Some(prev) = stale {
            let mut t = prev.shifted(obs.step - prev.step, &a_f, d.k_f);
            let u = build.input(
                0,
                (t.inputs[0] - build.hold_input[0]).clamp(p.u_lo[pre], p.u_hi[pre]),
            );
            t.inputs[0] = u;
            // Re-anchor at the actual initial state so the broadcast stays consistent.
            t.states[0] = x0;
            (u, t, Fallback::ShiftedPlan)
        } else {
            let t = rollout(ctx, obs.step, x0, None, build);
            (t.inputs[0], t, Fallback::TerminalController)
        };
        if fallback != Fallback::ShiftedPlan {
            // Repeated failures keep shifting the original plan; other fallbacks start afresh.
            self.last_plan = None;
        }
        EngineStep {
            u_nominal: u0,
            trajectory,
            solve: SolveRecord {
                status,
                time_s,
                iterations,
                max_slack: 0.0,
                reposed: false,
            },
            fallback: Some(fallback),
        }
    }
}

/// The previous solution moved one step on, as a warm start; the `prefix` leading stages (the
/// re-anchoring of a free x̄(0)) stay where they are (the RPI engine then re-anchors them:
/// [`rpi_program::reanchor_warm_start`]).
fn shift_solution(s: &HorizonSolution, prefix: usize) -> HorizonSolution {
    let mut t = s.clone();
    if t.u.len() > prefix + 1 {
        let u = &mut t.u[prefix..];
        u.rotate_left(1);
        let last = u.len() - 1;
        u[last] = u[last - 1];
        let x = &mut t.x[prefix..];
        x.rotate_left(1);
        let lx = x.len() - 1;
        x[lx] = x[lx - 1];
    }
    t
}

/// The nominal trajectory of the terminal controller v = K_f·x (ū = u_hold + K_f·x, eq. 36),
/// optionally with a fixed first deviation `first` (braking).
fn rollout(
    ctx: &ControlContext,
    step: usize,
    x0: Vec2,
    first: Option<f64>,
    build: &program::HorizonBuild,
) -> NominalTrajectory {
    let d = ctx.design;
    let p = &build.problem;
    let pre = build.prefix;
    let n = p.horizon - pre;
    let mut states = vec![x0];
    let mut inputs = Vec::with_capacity(n);
    let mut x = x0;
    for m in 0..n {
        let v = match (m, first) {
            (0, Some(v)) => v,
            _ => dot(d.k_f, x).clamp(p.u_lo[m + pre], p.u_hi[m + pre]),
        };
        x = d.model.step(x, v, p.affine[m + pre]);
        inputs.push(build.input(m, v));
        states.push(x);
    }
    NominalTrajectory {
        step,
        states,
        inputs,
    }
}
