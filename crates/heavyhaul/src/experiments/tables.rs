//! The paper's Tables 4–7 computed from a study, each row beside the paper's published value.

use super::study::Study;
use crate::adhesion::RailCondition;
use crate::control::ControllerKind;
use crate::metrics::{MinMaxMean, TrackingErrors};
use serde::Serialize;

/// Table 4 entry: tube statistics of one follower (rates in %).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct TubeStats {
    pub spacing_violation_rate_pct: f64,
    pub speed_violation_rate_pct: f64,
    pub max_spacing_ratio: f64,
    pub max_speed_ratio: f64,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table4Row {
    pub condition: RailCondition,
    pub train: usize,
    pub rho: f64,
    pub ours: TubeStats,
    pub paper: Option<TubeStats>,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table5Row {
    pub condition: RailCondition,
    pub controller: ControllerKind,
    /// `leader-referenced` or `adjacent`.
    pub error_type: String,
    pub ours: TrackingErrors,
    pub paper: TrackingErrors,
}

/// Reduction of Tube-MPC's maximum errors against a baseline, %.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Reduction {
    pub condition: RailCondition,
    pub error_type: String,
    pub baseline: ControllerKind,
    pub ours_max_speed_pct: f64,
    pub ours_max_spacing_pct: f64,
    pub paper_max_speed_pct: f64,
    pub paper_max_spacing_pct: f64,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table6Row {
    pub controller: ControllerKind,
    /// `single train` or `train group`.
    pub level: String,
    pub ours: MinMaxMean,
    pub paper: MinMaxMean,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ForceRow {
    pub max_traction_kn: f64,
    pub max_braking_kn: f64,
    pub adhesion_force_kn: f64,
    pub min_spacing_m: f64,
    pub actuator_violations: usize,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Table7Row {
    pub condition: RailCondition,
    pub ours: ForceRow,
    pub paper: ForceRow,
}

#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Tables {
    pub table4: Vec<Table4Row>,
    pub table5: Vec<Table5Row>,
    pub table5_reductions: Vec<Reduction>,
    pub table6: Vec<Table6Row>,
    /// The rail condition Table 6 was measured on.
    pub table6_condition: RailCondition,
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

/// Table 4 of the paper (ρ = 1.5), per condition and follower 2–4.
pub fn paper_table4(c: RailCondition, train: usize) -> Option<TubeStats> {
    let rows = match c {
        RailCondition::Dry => [
            tube(0.0, 19.25, 0.58, 2.06),
            tube(13.22, 17.07, 1.25, 2.59),
            tube(0.0, 18.52, 0.84, 2.29),
        ],
        RailCondition::Wet => [
            tube(0.0, 19.25, 0.82, 1.96),
            tube(0.0, 15.82, 0.45, 1.95),
            tube(0.62, 16.65, 1.09, 2.07),
        ],
        RailCondition::Snow => [
            tube(0.62, 19.46, 1.12, 1.98),
            tube(0.0, 15.82, 0.51, 1.97),
            tube(5.31, 17.79, 1.30, 4.57),
        ],
    };
    (2..=4).contains(&train).then(|| rows[train - 2])
}

fn te(a: f64, b: f64, c: f64, d: f64) -> TrackingErrors {
    TrackingErrors {
        max_speed_error_mps: a,
        mean_speed_error_mps: b,
        max_spacing_error_m: c,
        mean_spacing_error_m: d,
    }
}

/// Table 5 of the paper: (leader-referenced, adjacent).
pub fn paper_table5(c: RailCondition, k: ControllerKind) -> (TrackingErrors, TrackingErrors) {
    use ControllerKind::*;
    use RailCondition::*;
    match (c, k) {
        (Dry, Pid) => (
            te(0.2053, 0.0404, 1.3847, 0.2907),
            te(0.1731, 0.0407, 1.0756, 0.2816),
        ),
        (Dry, Mpc) => (
            te(0.1508, 0.0294, 0.5807, 0.1117),
            te(0.1380, 0.0273, 0.6098, 0.1323),
        ),
        (Dry, TubeMpc) => (
            te(0.1130, 0.0163, 0.2299, 0.0601),
            te(0.0568, 0.0109, 0.2937, 0.0831),
        ),
        (Wet, Pid) => (
            te(0.1835, 0.0332, 1.0909, 0.2100),
            te(0.1464, 0.0335, 0.7900, 0.1816),
        ),
        (Wet, Mpc) => (
            te(0.1795, 0.0250, 0.4952, 0.1303),
            te(0.1252, 0.0215, 0.4368, 0.0695),
        ),
        (Wet, TubeMpc) => (
            te(0.0844, 0.0141, 0.1734, 0.0448),
            te(0.0412, 0.0082, 0.1766, 0.0605),
        ),
        (Snow, Pid) => (
            te(0.1534, 0.0327, 1.3470, 0.2572),
            te(0.1488, 0.0344, 1.1277, 0.2642),
        ),
        (Snow, Mpc) => (
            te(0.1531, 0.0187, 0.5955, 0.0674),
            te(0.1171, 0.0166, 0.5955, 0.0786),
        ),
        (Snow, TubeMpc) => (
            te(0.0854, 0.0105, 0.1856, 0.0535),
            te(0.0385, 0.0064, 0.1885, 0.0872),
        ),
    }
}

/// Table 6 of the paper: (single train, train group), s.
pub fn paper_table6(k: ControllerKind) -> Option<(MinMaxMean, MinMaxMean)> {
    let m = |min, max, mean| MinMaxMean { min, max, mean };
    match k {
        ControllerKind::Mpc => Some((m(0.2085, 1.5430, 0.8117), m(0.6298, 4.3914, 2.4348))),
        ControllerKind::TubeMpc => Some((m(0.3914, 1.3528, 0.9119), m(1.1745, 4.0473, 2.7356))),
        ControllerKind::Pid => None,
    }
}

/// Table 7 of the paper (and its adhesion forces and 818.7 m minimum spacing).
pub fn paper_table7(c: RailCondition) -> ForceRow {
    let (t, b, a) = match c {
        RailCondition::Dry => (330.44, 290.44, 524.73),
        RailCondition::Wet => (293.92, 278.02, 293.92),
        RailCondition::Snow => (173.11, 173.11, 173.11),
    };
    ForceRow {
        max_traction_kn: t,
        max_braking_kn: b,
        adhesion_force_kn: a,
        min_spacing_m: 818.7,
        actuator_violations: 0,
    }
}

fn reduction(base: f64, ours: f64) -> f64 {
    if base > 0.0 {
        100.0 * (base - ours) / base
    } else {
        0.0
    }
}

/// Builds every table the study has data for.
pub fn build(study: &Study) -> Tables {
    let mut t4 = Vec::new();
    let mut t5 = Vec::new();
    let mut red = Vec::new();
    let mut t7 = Vec::new();
    for &c in &study.config.conditions {
        for &rho in &study.config.rhos {
            if let Some(run) = study.get(ControllerKind::TubeMpc, c, rho) {
                for f in &run.metrics.followers {
                    t4.push(Table4Row {
                        condition: c,
                        train: f.train,
                        rho,
                        ours: tube(
                            100.0 * f.spacing_tube_violation_rate,
                            100.0 * f.speed_tube_violation_rate,
                            f.max_spacing_tube_ratio,
                            f.max_speed_tube_ratio,
                        ),
                        paper: if (rho - 1.5).abs() < 1e-12 {
                            paper_table4(c, f.train)
                        } else {
                            None
                        },
                    });
                }
            }
        }
        for &k in &study.config.controllers {
            if let Some(run) = study.get(k, c, 1.0) {
                let (plr, padj) = paper_table5(c, k);
                t5.push(Table5Row {
                    condition: c,
                    controller: k,
                    error_type: "leader-referenced".into(),
                    ours: run.metrics.leader_referenced,
                    paper: plr,
                });
                t5.push(Table5Row {
                    condition: c,
                    controller: k,
                    error_type: "adjacent".into(),
                    ours: run.metrics.adjacent,
                    paper: padj,
                });
            }
        }
        if let Some(tm) = study.get(ControllerKind::TubeMpc, c, 1.0) {
            for base in [ControllerKind::Pid, ControllerKind::Mpc] {
                let Some(b) = study.get(base, c, 1.0) else {
                    continue;
                };
                let (plr_t, padj_t) = paper_table5(c, ControllerKind::TubeMpc);
                let (plr_b, padj_b) = paper_table5(c, base);
                for (kind, ours_t, ours_b, pt, pb) in [
                    (
                        "adjacent",
                        tm.metrics.adjacent,
                        b.metrics.adjacent,
                        padj_t,
                        padj_b,
                    ),
                    (
                        "leader-referenced",
                        tm.metrics.leader_referenced,
                        b.metrics.leader_referenced,
                        plr_t,
                        plr_b,
                    ),
                ] {
                    red.push(Reduction {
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
                        paper_max_speed_pct: reduction(
                            pb.max_speed_error_mps,
                            pt.max_speed_error_mps,
                        ),
                        paper_max_spacing_pct: reduction(
                            pb.max_spacing_error_m,
                            pt.max_spacing_error_m,
                        ),
                    });
                }
            }
            let m = &tm.metrics;
            t7.push(Table7Row {
                condition: c,
                ours: ForceRow {
                    max_traction_kn: m.max_traction_kn,
                    max_braking_kn: m.max_braking_kn,
                    adhesion_force_kn: m.adhesion_force_limit_kn,
                    min_spacing_m: m.min_spacing_m,
                    actuator_violations: m.actuator_violations,
                },
                paper: paper_table7(c),
            });
        }
    }
    let t6_cond = if study.config.conditions.contains(&RailCondition::Dry) {
        RailCondition::Dry
    } else {
        study.config.conditions[0]
    };
    let mut t6 = Vec::new();
    for k in [ControllerKind::Mpc, ControllerKind::TubeMpc] {
        if let (Some(run), Some((ps, pg))) = (study.get(k, t6_cond, 1.0), paper_table6(k)) {
            let st = &run.metrics.solve_time_s;
            t6.push(Table6Row {
                controller: k,
                level: "single train".into(),
                ours: st.per_train,
                paper: ps,
            });
            t6.push(Table6Row {
                controller: k,
                level: "train group".into(),
                ours: st.per_group_step,
                paper: pg,
            });
        }
    }
    Tables {
        table4: t4,
        table5: t5,
        table5_reductions: red,
        table6: t6,
        table6_condition: t6_cond,
        table7: t7,
    }
}
