//! The paper's Tables 4–7 computed from a study, each row beside the paper's published value.

use super::study::{Study, StudyRun};
use crate::adhesion::RailCondition;
use crate::control::ControllerKind;
use crate::metrics::{MinMaxMean, TrackingErrors};
use serde::{Deserialize, Serialize};

/// Table 4 entry: tube statistics of one follower (rates in %).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct TubeStats {
    /// Share of window samples with |s̃| above its bound, %.
    pub spacing_violation_rate_pct: f64,
    /// Share of window samples with |ṽ| above its bound, %.
    pub speed_violation_rate_pct: f64,
    /// Largest |s̃|/bound over the window (above 1: a violation; the gauge in Z for RPI).
    pub max_spacing_ratio: f64,
    /// Largest |ṽ|/bound over the window (above 1: a violation; the gauge in Z for RPI).
    pub max_speed_ratio: f64,
}

/// One follower's row of Table 4: its tube statistics at one (rail condition, ρ).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table4Row {
    /// Tube-MPC (the paper's rows) or the RPI Tube-MPC (no paper column).
    pub controller: ControllerKind,
    /// The rail condition of the run.
    pub condition: RailCondition,
    /// The follower, 2 ..= N (train 1 is the leader).
    pub train: usize,
    /// Ratio ρ of the actual disturbance bound to the design's η.
    pub rho: f64,
    /// Our tube statistics.
    pub ours: TubeStats,
    /// The paper's values (Tube-MPC at ρ = 1.5 only; `None` elsewhere).
    pub paper: Option<TubeStats>,
}

/// One row of Table 5: a controller's tracking errors on one rail condition at ρ = 1, over the
/// followers and the statistics window.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table5Row {
    /// The rail condition of the run.
    pub condition: RailCondition,
    /// The followers' controller.
    pub controller: ControllerKind,
    /// `leader-referenced` or `adjacent`.
    pub error_type: String,
    /// Our maximum and mean absolute errors.
    pub ours: TrackingErrors,
    /// The paper's values (zero where the reference has none).
    pub paper: TrackingErrors,
}

/// Reduction of Tube-MPC's maximum errors against a baseline, %.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Reduction {
    /// The rail condition of the runs.
    pub condition: RailCondition,
    /// `leader-referenced` or `adjacent`.
    pub error_type: String,
    /// The controller Tube-MPC is compared with: PID or MPC.
    pub baseline: ControllerKind,
    /// Our reduction of the maximum speed error, 100·(baseline − Tube-MPC)/baseline, %.
    pub ours_max_speed_pct: f64,
    /// Our reduction of the maximum spacing error, %.
    pub ours_max_spacing_pct: f64,
    /// The paper's reduction of the maximum speed error, %.
    pub paper_max_speed_pct: f64,
    /// The paper's reduction of the maximum spacing error, %.
    pub paper_max_spacing_pct: f64,
}

/// One row of Table 6: solve-time statistics of a controller at one level, ρ = 1.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table6Row {
    /// The controller timed (MPC, Tube-MPC, or RPI Tube-MPC without a paper column).
    pub controller: ControllerKind,
    /// `single train` or `train group`.
    pub level: String,
    /// Our minimum, maximum and mean solve time, s.
    pub ours: MinMaxMean,
    /// The paper's values, s (zero where it has none).
    pub paper: MinMaxMean,
}

/// The numbers of Table 7, ours or the paper's.
#[derive(Debug, Clone, Serialize, PartialEq, Default)]
pub struct ForceRow {
    /// Largest traction force over the followers and the whole run, kN.
    pub max_traction_kn: f64,
    /// Largest braking-force magnitude over the followers and the whole run, kN.
    pub max_braking_kn: f64,
    /// Adhesion force limit μ0·M_μ·g of the rail condition, kN.
    pub adhesion_force_kn: f64,
    /// Smallest actual spacing s_{i−1} − s_i − S_l (tail to head) over the run, m.
    pub min_spacing_m: f64,
    /// Actuator-limit violations: rows (every train, whole run) whose command left U(μ0, v) or
    /// whose applied force exceeded the traction or braking limit under the actual adhesion.
    pub actuator_violations: usize,
}

/// One row of Table 7: a tube controller's forces and spacing on one rail condition at ρ = 1.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table7Row {
    /// Tube-MPC (the paper's row) or the RPI Tube-MPC (no paper column).
    pub controller: ControllerKind,
    /// The rail condition of the run.
    pub condition: RailCondition,
    /// Our values.
    pub ours: ForceRow,
    /// The paper's values (zero for the RPI Tube-MPC and where the reference has none).
    pub paper: ForceRow,
}

/// Tables 4–7 of a study, ours beside the paper's, as [`build`] makes them.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Tables {
    /// Table 4: tube statistics per follower.
    pub table4: Vec<Table4Row>,
    /// Table 5: tracking errors per rail condition, controller and error type.
    pub table5: Vec<Table5Row>,
    /// Tube-MPC's reductions of the maximum errors against PID and MPC.
    pub table5_reductions: Vec<Reduction>,
    /// Table 6: solve times, single train and train group.
    pub table6: Vec<Table6Row>,
    /// The rail condition Table 6 was measured on.
    pub table6_condition: RailCondition,
    /// Table 7: forces, the adhesion limit and the smallest spacing.
    pub table7: Vec<Table7Row>,
}

fn tube(s: f64, v: f64, rs: f64, rv: f64) -> TubeStats {
    TubeStats {
        spacing_violation_rate_pct: s,
        speed_violation_rate_pct: v,
        max_spacing_ratio: rs,
        max_speed_ratio: rv,
    }
}

/// The paper's published values, as typed rows of a data file (the binary embeds one); each
/// table of [`build`] looks its paper column up here instead of hard-coding it.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PaperReference {
    /// The adhesion force and η of each rail condition.
    pub adhesion: Vec<PaperAdhesion>,
    /// Table 4's rows (ρ = 1.5).
    pub table4: Vec<PaperTubeStats>,
    /// Table 5's rows.
    pub table5: Vec<PaperTrackingErrors>,
    /// Table 6's rows.
    pub table6: Vec<PaperSolveTimes>,
    /// Table 7's rows.
    pub table7: Vec<PaperForces>,
}

/// The paper's adhesion force and disturbance bound η of one rail condition.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PaperAdhesion {
    /// The rail condition.
    pub condition: RailCondition,
    /// The paper's adhesion force limit, kN.
    pub adhesion_force_kn: f64,
    /// The paper's disturbance bound η, m/s².
    pub eta_mps2: f64,
}

/// One follower's row of the paper's Table 4.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PaperTubeStats {
    /// The rail condition.
    pub condition: RailCondition,
    /// The follower, 2 ..= 4.
    pub train: usize,
    /// The ρ of the row (1.5 in the paper).
    pub rho: f64,
    /// Spacing-tube violation rate, %.
    pub spacing_violation_rate_pct: f64,
    /// Speed-tube violation rate, %.
    pub speed_violation_rate_pct: f64,
    /// Largest |s̃|/bound.
    pub max_spacing_ratio: f64,
    /// Largest |ṽ|/bound.
    pub max_speed_ratio: f64,
}

/// One (rail, controller, error type) row of the paper's Table 5.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PaperTrackingErrors {
    /// The rail condition.
    pub condition: RailCondition,
    /// The controller.
    pub controller: ControllerKind,
    /// `leader-referenced` or `adjacent` ([`ERROR_TYPES`]).
    pub error_type: String,
    /// Maximum absolute speed error, m/s.
    pub max_speed_error_mps: f64,
    /// Mean absolute speed error, m/s.
    pub mean_speed_error_mps: f64,
    /// Maximum absolute spacing error, m.
    pub max_spacing_error_m: f64,
    /// Mean absolute spacing error, m.
    pub mean_spacing_error_m: f64,
}

/// One (controller, level) row of the paper's Table 6.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PaperSolveTimes {
    /// The controller (MPC or Tube-MPC).
    pub controller: ControllerKind,
    /// `single train` or `train group` ([`SOLVE_LEVELS`]).
    pub level: String,
    /// Minimum solve time, s.
    pub min_s: f64,
    /// Maximum solve time, s.
    pub max_s: f64,
    /// Mean solve time, s.
    pub mean_s: f64,
}

/// One rail condition's row of the paper's Table 7.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PaperForces {
    /// The rail condition.
    pub condition: RailCondition,
    /// Largest traction force, kN.
    pub max_traction_kn: f64,
    /// Largest braking force, kN.
    pub max_braking_kn: f64,
    /// Adhesion force limit, kN.
    pub adhesion_force_kn: f64,
    /// Smallest actual spacing, m.
    pub min_spacing_m: f64,
    /// Actuator-limit violations.
    pub actuator_violations: usize,
}

/// The two error types of Table 5, in the paper's order.
pub const ERROR_TYPES: [&str; 2] = ["leader-referenced", "adjacent"];
/// The two levels of Table 6.
pub const SOLVE_LEVELS: [&str; 2] = ["single train", "train group"];
/// The ρ at which the paper reports Table 4.
pub const PAPER_TABLE4_RHO: f64 = 1.5;

impl PaperReference {
    /// The paper's adhesion row of condition `c`, if the reference has it.
    pub fn adhesion(&self, c: RailCondition) -> Option<PaperAdhesion> {
        self.adhesion.iter().find(|r| r.condition == c).copied()
    }

    /// Table 4 (ρ = 1.5 only), follower `train`.
    pub fn table4(&self, c: RailCondition, train: usize, rho: f64) -> Option<TubeStats> {
        self.table4
            .iter()
            .find(|r| r.condition == c && r.train == train && (r.rho - rho).abs() < 1e-12)
            .map(|r| {
                tube(
                    r.spacing_violation_rate_pct,
                    r.speed_violation_rate_pct,
                    r.max_spacing_ratio,
                    r.max_speed_ratio,
                )
            })
    }

    /// The paper's Table 5 errors of (`c`, `k`, `error`), if the reference has them.
    pub fn table5(
        &self,
        c: RailCondition,
        k: ControllerKind,
        error: &str,
    ) -> Option<TrackingErrors> {
        self.table5
            .iter()
            .find(|r| r.condition == c && r.controller == k && r.error_type == error)
            .map(|r| TrackingErrors {
                max_speed_error_mps: r.max_speed_error_mps,
                mean_speed_error_mps: r.mean_speed_error_mps,
                max_spacing_error_m: r.max_spacing_error_m,
                mean_spacing_error_m: r.mean_spacing_error_m,
            })
    }

    /// The paper's Table 6 solve times of `k` at `level`, s, if the reference has them.
    pub fn table6(&self, k: ControllerKind, level: &str) -> Option<MinMaxMean> {
        self.table6
            .iter()
            .find(|r| r.controller == k && r.level == level)
            .map(|r| MinMaxMean {
                min: r.min_s,
                max: r.max_s,
                mean: r.mean_s,
            })
    }

    /// The paper's Table 7 row of condition `c`, if the reference has it.
    pub fn table7(&self, c: RailCondition) -> Option<ForceRow> {
        self.table7
            .iter()
            .find(|r| r.condition == c)
            .map(|r| ForceRow {
                max_traction_kn: r.max_traction_kn,
                max_braking_kn: r.max_braking_kn,
                adhesion_force_kn: r.adhesion_force_kn,
                min_spacing_m: r.min_spacing_m,
                actuator_violations: r.actuator_violations,
            })
    }

    /// Every paper cell the report prints that this reference lacks (empty when complete):
    /// all rails for the adhesion summary and Tables 4, 5, 7, and MPC/Tube-MPC for Table 6.
    pub fn missing_cells(&self) -> Vec<String> {
        let mut missing = Vec::new();
        for c in RailCondition::ALL {
            let name = c.name();
            if self.adhesion(c).is_none() {
                missing.push(format!("adhesion {name}"));
            }
            for train in 2..=4 {
                if self.table4(c, train, PAPER_TABLE4_RHO).is_none() {
                    missing.push(format!("table4 {name} train {train}"));
                }
            }
            for k in ControllerKind::PAPER {
                for e in ERROR_TYPES {
                    if self.table5(c, k, e).is_none() {
                        missing.push(format!("table5 {name} {} {e}", k.name()));
                    }
                }
            }
            if self.table7(c).is_none() {
                missing.push(format!("table7 {name}"));
            }
        }
        for k in [ControllerKind::Mpc, ControllerKind::TubeMpc] {
            for level in SOLVE_LEVELS {
                if self.table6(k, level).is_none() {
                    missing.push(format!("table6 {} {level}", k.name()));
                }
            }
        }
        missing
    }
}

fn reduction(base: f64, ours: f64) -> f64 {
    if base > 0.0 {
        100.0 * (base - ours) / base
    } else {
        0.0
    }
}

/// Builds every table the study has data for, each row beside `paper`'s value (missing
/// paper cells read as zero: check [`PaperReference::missing_cells`] first).
pub fn build(study: &Study, paper: &PaperReference) -> Tables {
    let mut tables = Tables {
        table4: Vec::new(),
        table5: Vec::new(),
        table5_reductions: Vec::new(),
        table6: Vec::new(),
        table6_condition: RailCondition::Dry,
        table7: Vec::new(),
    };
    for &c in &study.config.conditions {
        tables.table4.extend(table4_rows(study, paper, c));
        tables.table5.extend(table5_rows(study, paper, c));
        if let Some(tm) = study.get(ControllerKind::TubeMpc, c, 1.0) {
            tables
                .table5_reductions
                .extend(reduction_rows(study, paper, c, tm));
            tables.table7.push(table7_row(paper, c, tm));
        }
        if let Some(rpi) = study.get(ControllerKind::RpiTubeMpc, c, 1.0) {
            tables.table7.push(table7_row(paper, c, rpi));
        }
    }
    let t6_cond = if study.config.conditions.contains(&RailCondition::Dry) {
        RailCondition::Dry
    } else {
        study.config.conditions[0]
    };
    tables.table6 = table6_rows(study, paper, t6_cond);
    tables.table6_condition = t6_cond;
    tables
}

/// Table 4: the followers of Tube-MPC (then of the RPI Tube-MPC) at every ρ; the paper's column
/// only for Tube-MPC at its ρ.
fn table4_rows(study: &Study, paper: &PaperReference, c: RailCondition) -> Vec<Table4Row> {
    let mut rows = Vec::new();
    for (k, &rho) in [ControllerKind::TubeMpc, ControllerKind::RpiTubeMpc]
        .into_iter()
        .flat_map(|k| study.config.rhos.iter().map(move |r| (k, r)))
    {
        let Some(run) = study.get(k, c, rho) else {
            continue;
        };
        for f in &run.metrics.followers {
            rows.push(Table4Row {
                controller: k,
                condition: c,
                train: f.train,
                rho,
                ours: tube(
                    100.0 * f.spacing_tube_violation_rate,
                    100.0 * f.speed_tube_violation_rate,
                    f.max_spacing_tube_ratio,
                    f.max_speed_tube_ratio,
                ),
                paper: paper
                    .table4(c, f.train, rho)
                    .filter(|_| k == ControllerKind::TubeMpc),
            });
        }
    }
    rows
}

/// Table 5: both error types of every controller at ρ = 1.
fn table5_rows(study: &Study, paper: &PaperReference, c: RailCondition) -> Vec<Table5Row> {
    let mut rows = Vec::new();
    for &k in &study.config.controllers {
        let Some(run) = study.get(k, c, 1.0) else {
            continue;
        };
        for (error_type, ours) in [
            (ERROR_TYPES[0], run.metrics.leader_referenced),
            (ERROR_TYPES[1], run.metrics.adjacent),
        ] {
            rows.push(Table5Row {
                condition: c,
                controller: k,
                error_type: error_type.into(),
                ours,
                paper: paper.table5(c, k, error_type).unwrap_or_default(),
            });
        }
    }
    rows
}

/// Tube-MPC's reductions of the maximum errors against PID and MPC, ours and the paper's.
fn reduction_rows(
    study: &Study,
    paper: &PaperReference,
    c: RailCondition,
    tm: &StudyRun,
) -> Vec<Reduction> {
    let mut rows = Vec::new();
    for base in [ControllerKind::Pid, ControllerKind::Mpc] {
        let Some(b) = study.get(base, c, 1.0) else {
            continue;
        };
        for (kind, ours_t, ours_b) in [
            ("adjacent", tm.metrics.adjacent, b.metrics.adjacent),
            (
                "leader-referenced",
                tm.metrics.leader_referenced,
                b.metrics.leader_referenced,
            ),
        ] {
            let pt = paper
                .table5(c, ControllerKind::TubeMpc, kind)
                .unwrap_or_default();
            let pb = paper.table5(c, base, kind).unwrap_or_default();
            rows.push(Reduction {
                condition: c,
                error_type: kind.into(),
                baseline: base,
                ours_max_speed_pct: reduction(
                    ours_b.max_speed_error_mps,
                    ours_t.max_speed_error_mps,
                ),
                ours_max_spacing_pct: reduction(
                    ours_b.max_spacing_error_m,
                    ours_t.max_spacing_error_m,
                ),
                paper_max_speed_pct: reduction(pb.max_speed_error_mps, pt.max_speed_error_mps),
                paper_max_spacing_pct: reduction(pb.max_spacing_error_m, pt.max_spacing_error_m),
            });
        }
    }
    rows
}

/// Table 7: a tube controller's forces and spacing at ρ = 1 (the paper's only for Tube-MPC).
fn table7_row(paper: &PaperReference, c: RailCondition, tm: &StudyRun) -> Table7Row {
    let m = &tm.metrics;
    Table7Row {
        controller: tm.controller,
        condition: c,
        ours: ForceRow {
            max_traction_kn: m.max_traction_kn,
            max_braking_kn: m.max_braking_kn,
            adhesion_force_kn: m.adhesion_force_limit_kn,
            min_spacing_m: m.min_spacing_m,
            actuator_violations: m.actuator_violations,
        },
        paper: paper
            .table7(c)
            .filter(|_| tm.controller == ControllerKind::TubeMpc)
            .unwrap_or_default(),
    }
}

/// Table 6: solve times of the optimising controllers on one rail condition: those the paper
/// timed, and the RPI Tube-MPC (no paper column).
fn table6_rows(study: &Study, paper: &PaperReference, c: RailCondition) -> Vec<Table6Row> {
    let mut rows = Vec::new();
    for k in [
        ControllerKind::Mpc,
        ControllerKind::TubeMpc,
        ControllerKind::RpiTubeMpc,
    ] {
        let Some(run) = study.get(k, c, 1.0) else {
            continue;
        };
        let st = &run.metrics.solve_time_s;
        for (level, ours) in [
            (SOLVE_LEVELS[0], st.per_train),
            (SOLVE_LEVELS[1], st.per_group_step),
        ] {
            let p = paper.table6(k, level);
            if p.is_some() || k == ControllerKind::RpiTubeMpc {
                rows.push(Table6Row {
                    controller: k,
                    level: level.into(),
                    ours,
                    paper: p.unwrap_or_default(),
                });
            }
        }
    }
    rows
}
