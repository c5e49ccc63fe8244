//! `[adaptation]`: the design's adhesion and the online estimator. The estimator's constants
//! are assumptions (no source gives them for the SS4B): see `adhesion::estimator`. The file's
//! units are SI already.

use crate::adhesion::RailCondition;
use crate::scenario::checker::{Checker, Choice, Sec};
use serde::{Deserialize, Serialize};

/// `adaptation.design`: one design for the run, or one switched per follower.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignMode {
    /// One design: of `design_condition`, else of the run's rail condition (as the paper).
    #[default]
    Fixed,
    /// Each follower switches between the dry, wet and snow designs from its estimate.
    Adaptive,
}

impl Choice for DesignMode {
    const NAMES: &'static [&'static str] = &["fixed", "adaptive"];
}

/// `[adaptation]`: the design's adhesion and the online estimator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptationConfig {
    /// One design for the run, or one switched per follower from its estimate (default
    /// `fixed`, as the paper).
    pub design: DesignMode,
    /// Fixed only: the condition whose design every follower uses (absent: the run's).
    pub design_condition: Option<RailCondition>,
    /// Adaptive only: followers use the estimates the trains ahead broadcast for the stretch
    /// they are about to enter (default true).
    pub preview: bool,
    /// How far ahead of its locomotive a follower takes the reports into account, m (default
    /// 1500).
    pub preview_distance_m: f64,
    /// Relative error ε of the applied-force reading that gives μ at a wheel slip (default
    /// 0.02); the estimate's stated uncertainty is ε/(1 − ε)·μ̂.
    pub force_error_fraction: f64,
    /// Acceleration residual below which the model is not contradicted, m/s² (default 0.01;
    /// the additive disturbance's bound is added to it).
    pub accel_tolerance_mps2: f64,
    /// Hysteresis: time without evidence of less adhesion before the estimate may rise, s
    /// (default 30).
    pub rise_hold_s: f64,
    /// How fast the estimate rises after the hold, μ per s (default 0.002).
    pub rise_rate_per_s: f64,
    /// Adaptive only: every train tests its rail once per preview cell with a bounded test
    /// force on one axle, so that no design richer than the rail is used without evidence
    /// (default true).
    pub probe: bool,
    /// The probing axle's share of the adhesive weight (default 0.125: one of the SS4B's
    /// eight axles).
    pub probe_axle_share: f64,
    /// How long a probing axle that slips loses its uncarried force before the anti-slip
    /// control cuts its torque and the other axles take it up, s (default 0.1, an assumption).
    pub probe_slip_reaction_s: f64,
}

impl Default for AdaptationConfig {
    fn default() -> Self {
        AdaptationConfig {
            design: DesignMode::Fixed,
            design_condition: None,
            preview: true,
            preview_distance_m: 1500.0,
            force_error_fraction: 0.02,
            accel_tolerance_mps2: 0.01,
            rise_hold_s: 30.0,
            rise_rate_per_s: 0.002,
            probe: true,
            probe_axle_share: 0.125,
            probe_slip_reaction_s: 0.1,
        }
    }
}

impl AdaptationConfig {
    /// The defaults with every optional key given: the schema's `[adaptation]`.
    pub(in crate::scenario) fn every_key() -> Self {
        AdaptationConfig {
            design_condition: Some(RailCondition::Dry),
            ..AdaptationConfig::default()
        }
    }
}

/// `[adaptation]` in SI (the file's units are SI already).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AdaptationSettings {
    /// Fixed design, or switched per follower from its adhesion estimate.
    pub design: DesignMode,
    /// Fixed only: the condition of the one design (`None`: the run's condition).
    pub design_condition: Option<RailCondition>,
    /// Adaptive only: followers also take the poorest estimate reported ahead of them.
    pub preview: bool,
    /// How far ahead of its locomotive a follower reads those reports, m.
    pub preview_distance_m: f64,
    /// Relative error ε of the applied-force reading (dimensionless).
    pub force_error_fraction: f64,
    /// Acceleration residual the model's own error can explain, m/s².
    pub accel_tolerance_mps2: f64,
    /// Time without evidence of less adhesion before the estimate may rise, s.
    pub rise_hold_s: f64,
    /// Rate at which the estimate rises after the hold, μ per s.
    pub rise_rate_per_s: f64,
    /// Adaptive only: every train tests its rail with one axle once per preview cell.
    pub probe: bool,
    /// The probing axle's share of the adhesive weight (dimensionless).
    pub probe_axle_share: f64,
    /// How long a slipping probe axle loses its uncarried force, s.
    pub probe_slip_reaction_s: f64,
}

impl AdaptationSettings {
    /// The condition of the one design of a fixed run on `run_condition`; `None` when adaptive.
    pub fn fixed_condition(&self, run_condition: RailCondition) -> Option<RailCondition> {
        match self.design {
            DesignMode::Fixed => Some(self.design_condition.unwrap_or(run_condition)),
            DesignMode::Adaptive => None,
        }
    }
}

/// Ranges of the estimator's constants; a design condition only with a fixed design.
pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut AdaptationConfig) {
    let d = AdaptationConfig::default();
    c.choice::<DesignMode>(sec, "design");
    c.choice::<RailCondition>(sec, "design_condition");
    c.flag(sec, "preview");
    let (x, dx) = (&mut s.preview_distance_m, d.preview_distance_m);
    c.number(sec, "preview_distance_m", x, dx, (0.0, 1e5), "m");
    let (x, dx) = (&mut s.force_error_fraction, d.force_error_fraction);
    c.number(sec, "force_error_fraction", x, dx, (0.0, 0.5), "(fraction)");
    let (x, dx) = (&mut s.accel_tolerance_mps2, d.accel_tolerance_mps2);
    c.number(sec, "accel_tolerance_mps2", x, dx, (0.0, 1.0), "m/s²");
    let (x, dx) = (&mut s.rise_hold_s, d.rise_hold_s);
    c.number(sec, "rise_hold_s", x, dx, (0.0, 1e5), "s");
    let (x, dx) = (&mut s.rise_rate_per_s, d.rise_rate_per_s);
    c.number(sec, "rise_rate_per_s", x, dx, (1e-6, 1.0), "(μ per s)");
    c.flag(sec, "probe");
    let (x, dx) = (&mut s.probe_axle_share, d.probe_axle_share);
    c.number(sec, "probe_axle_share", x, dx, (0.01, 1.0), "(share)");
    let (x, dx) = (&mut s.probe_slip_reaction_s, d.probe_slip_reaction_s);
    c.number(sec, "probe_slip_reaction_s", x, dx, (0.0, 10.0), "s");
    c.finish(sec);
    if let (DesignMode::Adaptive, Some(cond)) = (s.design, s.design_condition) {
        let message = "applies to design = \"fixed\" only; remove it or set design = \"fixed\"";
        c.error(
            sec,
            "design_condition",
            format!("\"{}\"", cond.name()),
            message,
        );
        s.design_condition = None;
    }
}

pub(in crate::scenario) fn to_si(a: &AdaptationConfig) -> AdaptationSettings {
    AdaptationSettings {
        design: a.design,
        design_condition: a.design_condition,
        preview: a.preview,
        preview_distance_m: a.preview_distance_m,
        force_error_fraction: a.force_error_fraction,
        accel_tolerance_mps2: a.accel_tolerance_mps2,
        rise_hold_s: a.rise_hold_s,
        rise_rate_per_s: a.rise_rate_per_s,
        probe: a.probe,
        probe_axle_share: a.probe_axle_share,
        probe_slip_reaction_s: a.probe_slip_reaction_s,
    }
}

pub(in crate::scenario) fn file_form(si: &AdaptationSettings) -> AdaptationConfig {
    AdaptationConfig {
        design: si.design,
        design_condition: si.design_condition,
        preview: si.preview,
        preview_distance_m: si.preview_distance_m,
        force_error_fraction: si.force_error_fraction,
        accel_tolerance_mps2: si.accel_tolerance_mps2,
        rise_hold_s: si.rise_hold_s,
        rise_rate_per_s: si.rise_rate_per_s,
        probe: si.probe,
        probe_axle_share: si.probe_axle_share,
        probe_slip_reaction_s: si.probe_slip_reaction_s,
    }
}
