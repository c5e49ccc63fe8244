//! The study of the paper (docs/method.md §10): three rail conditions × the actual-to-design disturbance
//! levels ρ = 1 and 1.5 × PID, MPC, Tube-MPC and the RPI Tube-MPC (docs/method.md §13), every controller of a (condition, ρ) pair seeing
//! the same disturbance draws. Runs go in parallel over a rayon pool; a front end may watch them
//! through a [`ProgressHandle`].

use crate::adhesion::summary::{summarise, ConditionSummary, SummaryInputs};
use crate::adhesion::RailCondition;
use crate::control::ControllerKind;
use crate::error::Result;
use crate::metrics::{compute, Metrics};
use crate::parallel::{map_jobs, ProgressHandle};
use crate::scenario::Scenario;
use crate::sim::{run, Overrides, RunResult};
use std::time::Instant;

/// What to run.
#[derive(Debug, Clone)]
pub struct StudyConfig {
    /// Rail conditions to run (default: dry, wet, snow).
    pub conditions: Vec<RailCondition>,
    /// Ratios ρ of the actual to the design disturbance bound (default: 1 and 1.5).
    pub rhos: Vec<f64>,
    /// Follower controllers to compare (default: all four).
    pub controllers: Vec<ControllerKind>,
    /// What every run changes of the scenario: seed, solver, steps (shorter runs for tests and
    /// quick looks). Its controller, condition and ρ are replaced by each run's.
    pub overrides: Overrides,
    /// Worker threads (default: rayon's, i.e. one per core).
    pub jobs: Option<usize>,
    /// Record wall-clock solve times (needed for Table 6; off for byte-identical runs).
    pub record_timing: bool,
    /// Told about each finished run (the binary draws a bar with it).
    pub progress: ProgressHandle,
}

impl Default for StudyConfig {
    fn default() -> Self {
        StudyConfig {
            conditions: RailCondition::ALL.to_vec(),
            rhos: vec![1.0, 1.5],
            controllers: ControllerKind::ALL.to_vec(),
            overrides: Overrides::default(),
            jobs: None,
            record_timing: true,
            progress: ProgressHandle::default(),
        }
    }
}

/// One run of the study.
pub struct StudyRun {
    /// The followers' controller of this run.
    pub controller: ControllerKind,
    /// The rail condition of this run (the design's and the rail's).
    pub condition: RailCondition,
    /// Ratio ρ of the actual disturbance bound to the design's η.
    pub rho: f64,
    /// The run's metrics over the scenario's statistics window.
    pub metrics: Metrics,
    /// The full run: rows, events, counters.
    pub result: RunResult,
}

/// The finished study.
pub struct Study {
    /// What was run.
    pub config: StudyConfig,
    /// Every run, in the order condition × ρ × controller of the configuration.
    pub runs: Vec<StudyRun>,
    /// The adhesion figures of every rail condition (peak, force limit, η), dry, wet, snow.
    pub adhesion: Vec<ConditionSummary>,
    /// Wall-clock time of the whole study, s.
    pub wall_time_s: f64,
    /// Control steps of each run.
    pub steps: usize,
}

impl Study {
    /// The run of (`controller`, `condition`, `rho`), if the study has it (ρ matched to 1e-12).
    pub fn get(
        &self,
        controller: ControllerKind,
        condition: RailCondition,
        rho: f64,
    ) -> Option<&StudyRun> {
        self.runs.iter().find(|r| {
            r.controller == controller && r.condition == condition && (r.rho - rho).abs() < 1e-12
        })
    }
}

/// Runs the study on a scenario.
pub fn run_study(scenario: &Scenario, config: StudyConfig) -> Result<Study> {
    let t0 = Instant::now();
    let mut jobs = Vec::new();
    for &condition in &config.conditions {
        for &rho in &config.rhos {
            for &controller in &config.controllers {
                jobs.push((controller, condition, rho));
            }
        }
    }
    let steps = config.overrides.resolve(scenario).steps;
    let runs = map_jobs(
        &jobs,
        config.jobs,
        &config.progress,
        |&(controller, condition, rho)| {
            let mut spec = Overrides {
                controller: Some(controller),
                condition: Some(condition),
                rho: Some(rho),
                ..config.overrides
            }
            .run_spec(scenario)?;
            spec.record_timing = config.record_timing;
            let result = run(scenario, spec)?;
            let metrics = compute(&result, scenario.metrics.steady_state_start_s);
            Ok(StudyRun {
                controller,
                condition,
                rho,
                metrics,
                result,
            })
        },
        |&(controller, condition, rho)| {
            format!("{} {} rho={rho}", controller.label(), condition.name())
        },
    )?;
    let adhesion = summarise(&SummaryInputs {
        loco: &scenario.locomotive,
        mass_kg: scenario.train.mass_kg(),
        curves: scenario.adhesion.curves,
        actual_min_factor: scenario.adhesion.actual_min_factor,
        eta_speed_range: scenario.adhesion.eta_speed_range,
        cruise_speed_mps: scenario.leader.cruise_speed_mps,
        global_bound: scenario.control.input_bound_mps2,
    });
    Ok(Study {
        config,
        runs,
        adhesion,
        wall_time_s: t0.elapsed().as_secs_f64(),
        steps,
    })
}
