//! The changing-adhesion experiment: one scenario with rail-condition zones, run
//! three ways with the same disturbance draws: the fixed design of the run's condition (dry), the
//! fixed design of the poorest condition the line has (the worst case), and the adaptive design
//! with preview. One row per way.

use crate::adhesion::RailCondition;
use crate::control::ControllerKind;
use crate::error::Result;
use crate::metrics::{compute, Metrics};
use crate::scenario::{DesignMode, Scenario};
use crate::sim::{run, Overrides, RunResult};
use rayon::prelude::*;
use serde::Serialize;

/// How the followers' design is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Way {
    /// The fixed design of the run's own rail condition, whatever the zones (dry in the shipped
    /// scenarios).
    FixedRunCondition,
    /// The fixed design of the poorest condition on the line ([`worst_condition`]).
    FixedWorstCase,
    /// The adaptive design: each train's design follows its adhesion estimate, and a follower's
    /// also the poorest report of the trains ahead (the preview board).
    AdaptivePreview,
}

impl Way {
    /// The three ways, in the order of the table's rows.
    pub const ALL: [Way; 3] = [
        Way::FixedRunCondition,
        Way::FixedWorstCase,
        Way::AdaptivePreview,
    ];

    /// The way's name in the table and the figure: `fixed_run_condition`, `fixed_worst_case`,
    /// `adaptive_preview`.
    pub fn name(self) -> &'static str {
        match self {
            Way::FixedRunCondition => "fixed_run_condition",
            Way::FixedWorstCase => "fixed_worst_case",
            Way::AdaptivePreview => "adaptive_preview",
        }
    }

    /// The scenario of this way: `s` with its `[adaptation]` set.
    pub fn scenario(self, s: &Scenario) -> Scenario {
        let (worst, run_condition) = (worst_condition(s), s.condition);
        let mut s = s.clone();
        let a = &mut s.adaptation;
        match self {
            Way::FixedRunCondition => {
                a.design = DesignMode::Fixed;
                a.design_condition = Some(run_condition);
            }
            Way::FixedWorstCase => {
                a.design = DesignMode::Fixed;
                a.design_condition = Some(worst);
            }
            Way::AdaptivePreview => {
                a.design = DesignMode::Adaptive;
                a.design_condition = None;
                a.preview = true;
            }
        }
        s
    }
}

/// The poorest rail condition of the line: of the run's and the zones' (a zone with a curve of
/// its own counts as the poorest condition whose μ0 is at or below its peak, else snow).
pub fn worst_condition(s: &Scenario) -> RailCondition {
    let ad = &s.adhesion;
    let by_mu0 = |a: &RailCondition, b: &RailCondition| ad.mu0(*a).total_cmp(&ad.mu0(*b));
    let of_zone = |z: &crate::adhesion::AdhesionZone| {
        z.condition.unwrap_or_else(|| {
            RailCondition::ALL
                .into_iter()
                .filter(|&c| ad.mu0(c) <= z.mu0())
                .max_by(by_mu0)
                .unwrap_or(RailCondition::Snow)
        })
    };
    std::iter::once(s.condition)
        .chain(ad.zones.iter().map(of_zone))
        .min_by(by_mu0)
        .unwrap_or(s.condition)
}

/// One way's run and its row.
#[derive(Debug, Clone, Serialize)]
pub struct WayRow {
    /// The way this row was run.
    pub way: Way,
    /// The fixed design's condition (none: adaptive).
    pub design_condition: Option<RailCondition>,
    /// Safety-spacing violations (eq. 25), rows over every train and the whole run.
    pub safety_violations: usize,
    /// Follower samples in the window with |ṽ| above the speed tube.
    pub speed_tube_violations: usize,
    /// Largest |ṽ|/speed bound over the followers and the window (above 1: outside the tube).
    pub max_speed_tube_ratio: f64,
    /// Mean |Δs_i| (leader-referenced) over the followers and the window, m.
    pub mean_spacing_error_m: f64,
    /// Largest |Δs_i| (leader-referenced) over the followers and the window, m.
    pub max_spacing_error_m: f64,
    /// Mean |Δv_i| (leader-referenced) over the followers and the window, m/s.
    pub mean_speed_error_mps: f64,
    /// This way's mean spacing error over the worst-case design's.
    pub spacing_error_vs_worst_case: f64,
    /// Design switches of the followers over the run (0 with a fixed design).
    pub design_switches: usize,
    /// Follower steps within a horizon after a switch that needed a softened constraint.
    pub softened_after_switch_steps: u64,
    /// Mean |μ̂ − μ′| of the adhesion estimate, averaged over every train (leader included).
    pub estimate_mean_abs_error: f64,
    /// Over the followers' entries into a zone the trains ahead had reported: the least lead
    /// (s before the entry the follower was on a fit design; negative: after; −∞: never while
    /// in the zone); none with a fixed design or without such entries.
    pub min_follower_lead_s: Option<f64>,
    /// Followers' entries into a zone nobody ahead had reported (no train had reached its limit).
    pub unreported_entries: usize,
    /// Follower steps on a design richer than the rail under them needs.
    pub steps_richer_than_rail: u64,
    /// The leader's steps so (it meets every stretch first: at most a cell's travel per zone
    /// entry with probing).
    pub leader_steps_richer_than_rail: u64,
    /// Adhesion tests of every train's probing axle, and how many slipped.
    pub probes: u64,
    /// How many of them slipped.
    pub probe_slips: u64,
    /// Followers' safety and speed-tube violations within 60 s of a zone entry or exit.
    pub violations_near_zone_changes: usize,
    /// How far the leader got in the run, m (a design that slows the platoon costs travel).
    pub leader_distance_m: f64,
    /// The platoon's least speed, m/s.
    pub min_speed_mps: f64,
}

/// The three ways, in [`Way::ALL`]'s order.
pub struct AdhesionStudy {
    /// One row per way, in [`Way::ALL`]'s order.
    pub rows: Vec<WayRow>,
    /// Each way's run and its metrics, for figures and further reading.
    pub runs: Vec<(Way, RunResult, Metrics)>,
}

/// Runs the three ways of `s` with `controller` at ρ = `rho` (in parallel).
pub fn run_study(s: &Scenario, controller: ControllerKind, rho: f64) -> Result<AdhesionStudy> {
    let runs: Vec<(Way, RunResult, Metrics)> = Way::ALL
        .par_iter()
        .map(|&way| {
            let sc = way.scenario(s);
            let spec = Overrides {
                controller: Some(controller),
                rho: Some(rho),
                ..Overrides::default()
            }
            .run_spec(&sc)?;
            let r = run(&sc, spec)?;
            let m = compute(&r, sc.metrics.steady_state_start_s);
            Ok((way, r, m))
        })
        .collect::<Result<_>>()?;
    let worst = runs
        .iter()
        .find(|(w, _, _)| *w == Way::FixedWorstCase)
        .map_or(f64::NAN, |(_, _, m)| {
            m.leader_referenced.mean_spacing_error_m
        });
    let rows = runs
        .iter()
        .map(|(way, r, m)| row(*way, &way.scenario(s), r, m, worst))
        .collect();
    Ok(AdhesionStudy { rows, runs })
}

fn row(way: Way, s: &Scenario, r: &RunResult, m: &Metrics, worst_mean_m: f64) -> WayRow {
    let samples = m.window.samples_per_train as f64;
    let lr = &m.leader_referenced;
    let followers = &r.adaptation[1..];
    let entries = || followers.iter().flat_map(|a| a.entries.iter());
    let reported = entries().filter(|e| e.needed.is_some() && e.reported_ahead);
    WayRow {
        way,
        design_condition: s.adaptation.fixed_condition(s.condition),
        safety_violations: m.safety_violations,
        speed_tube_violations: m
            .followers
            .iter()
            .map(|f| (f.speed_tube_violation_rate * samples).round() as usize)
            .sum(),
        max_speed_tube_ratio: m
            .followers
            .iter()
            .map(|f| f.max_speed_tube_ratio)
            .fold(0.0, f64::max),
        mean_spacing_error_m: lr.mean_spacing_error_m,
        max_spacing_error_m: lr.max_spacing_error_m,
        mean_speed_error_mps: lr.mean_speed_error_mps,
        spacing_error_vs_worst_case: lr.mean_spacing_error_m / worst_mean_m,
        design_switches: followers.iter().map(|a| a.switches.len()).sum(),
        softened_after_switch_steps: followers
            .iter()
            .map(|a| a.softened_after_switch_steps)
            .sum(),
        estimate_mean_abs_error: mean(r.adaptation.iter().map(|a| a.estimate_mean_abs_error)),
        min_follower_lead_s: reported
            .map(|e| e.lead_s.unwrap_or(f64::NEG_INFINITY))
            .reduce(f64::min),
        unreported_entries: entries()
            .filter(|e| e.needed.is_some() && !e.reported_ahead)
            .count(),
        steps_richer_than_rail: followers.iter().map(|a| a.steps_richer_than_rail).sum(),
        leader_steps_richer_than_rail: r.adaptation[0].steps_richer_than_rail,
        probes: r.adaptation.iter().map(|a| a.probes).sum(),
        probe_slips: r.adaptation.iter().map(|a| a.probe_slips).sum(),
        violations_near_zone_changes: followers
            .iter()
            .map(|a| {
                a.safety_violations_near_zone_changes + a.speed_tube_violations_near_zone_changes
            })
            .sum(),
        leader_distance_m: leader_distance(r),
        min_speed_mps: r
            .rows
            .iter()
            .map(|x| x.speed_mps)
            .fold(f64::INFINITY, f64::min),
    }
}

fn leader_distance(r: &RunResult) -> f64 {
    let mut leader = r.rows.iter().filter(|x| x.train == 1);
    let first = leader.next().map_or(0.0, |x| x.position_m);
    leader.next_back().map_or(0.0, |x| x.position_m - first)
}

fn mean(xs: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    sum / n.max(1) as f64
}
