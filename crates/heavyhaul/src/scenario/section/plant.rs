//! `[plant]`: the simulated trains, rigid or multi-mass with draft-gear couplings (docs/method.md §14).
//! One struct for both forms; [`PlantSettings::draft_gear`] gives the coupling in SI.

use crate::plant::multi_mass::DraftGear;
use crate::scenario::checker::{Checker, Choice, Rule, Sec};
use serde::{Deserialize, Serialize};

/// `[plant]` in the file, as is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantSettings {
    /// RK4 sub-step of the rigid plant, s.
    pub substep_s: f64,
    /// `rigid` (one mass per train, eq. 4) or `multi_mass` (docs/method.md §14).
    pub model: PlantModel,
    /// Wagons lumped into one mass of the multi-mass plant (the locomotive is always its own).
    pub vehicles_per_mass: usize,
    /// Implicit sub-step of the multi-mass plant, s.
    pub multi_mass_substep_s: f64,
    /// Free slack of a coupler pair, m.
    pub coupler_slack_m: f64,
    /// Draft-gear preload, kN.
    pub draft_gear_preload_kn: f64,
    /// Loading stiffness of a coupling (two gears in series), MN/m.
    pub draft_gear_stiffness_mn_per_m: f64,
    /// Travel of a coupling (two gears) before it locks solid, m.
    pub draft_gear_stroke_m: f64,
    /// Unloading curve as a share of the loading curve (1 − absorptivity).
    pub draft_gear_unloading_ratio: f64,
    /// Stiffness of the locked stage, MN/m.
    pub locked_stiffness_mn_per_m: f64,
    /// Viscous damping of an engaged coupling, kN·s/m.
    pub draft_gear_damping_kn_s_per_m: f64,
    /// Deflection rate over which the force passes from unloading to loading, m/s.
    pub draft_gear_transition_speed_mps: f64,
    /// Coupler force beyond which a step is counted (`coupler_over_limit_steps`), kN.
    pub coupler_force_limit_kn: f64,
}

/// `plant.model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlantModel {
    /// One rigid mass per train, as the paper.
    #[default]
    Rigid,
    /// A lumped mass per vehicle (or group) with draft-gear couplings.
    MultiMass,
}

impl Choice for PlantModel {
    const NAMES: &'static [&'static str] = &["rigid", "multi_mass"];
}

impl Default for PlantSettings {
    fn default() -> Self {
        // Sources and assumptions: data/README.md, "Draft gear and couplers".
        PlantSettings {
            substep_s: 0.1,
            model: PlantModel::Rigid,
            vehicles_per_mass: 1,
            multi_mass_substep_s: 0.05,
            coupler_slack_m: 0.0095,
            draft_gear_preload_kn: 150.0,
            draft_gear_stiffness_mn_per_m: 5.45,
            draft_gear_stroke_m: 0.166,
            draft_gear_unloading_ratio: 0.2,
            locked_stiffness_mn_per_m: 100.0,
            draft_gear_damping_kn_s_per_m: 50.0,
            draft_gear_transition_speed_mps: 0.02,
            coupler_force_limit_kn: 2250.0,
        }
    }
}

impl PlantSettings {
    /// The coupling characteristic in SI.
    pub fn draft_gear(&self) -> DraftGear {
        DraftGear {
            slack_m: self.coupler_slack_m,
            preload_n: self.draft_gear_preload_kn * 1e3,
            stiffness_n_per_m: self.draft_gear_stiffness_mn_per_m * 1e6,
            stroke_m: self.draft_gear_stroke_m,
            unloading_ratio: self.draft_gear_unloading_ratio,
            locked_stiffness_n_per_m: self.locked_stiffness_mn_per_m * 1e6,
            damping_n_s_per_m: self.draft_gear_damping_kn_s_per_m * 1e3,
            transition_speed_mps: self.draft_gear_transition_speed_mps,
        }
    }
}

/// Ranges; the locked stage must be the stiff one.
pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut PlantSettings) {
    let d = PlantSettings::default();
    c.number(
        sec,
        "substep_s",
        &mut s.substep_s,
        d.substep_s,
        (1e-4, 0.1),
        "s",
    );
    c.choice::<PlantModel>(sec, "model");
    let (n, dn) = (&mut s.vehicles_per_mass, d.vehicles_per_mass);
    c.whole(sec, "vehicles_per_mass", n, dn, 1, 1000);
    c.number_rules(sec, coupler_rules(s, &d));
    c.number_rules(sec, stiffness_rules(s, &d));
    c.number_rules(sec, damping_and_limit_rules(s, &d));
    c.finish(sec);
    if s.locked_stiffness_mn_per_m < s.draft_gear_stiffness_mn_per_m {
        let message = format!(
            "must be at least draft_gear_stiffness_mn_per_m ({} MN/m): the locked stage is the stiff one",
            s.draft_gear_stiffness_mn_per_m
        );
        let locked = s.locked_stiffness_mn_per_m;
        c.error(sec, "locked_stiffness_mn_per_m", locked, message);
    }
}

/// The multi-mass sub-step, the coupler's slack and the draft gear's preload.
fn coupler_rules<'v>(s: &'v mut PlantSettings, d: &PlantSettings) -> [Rule<'v>; 3] {
    [
        (
            "multi_mass_substep_s",
            &mut s.multi_mass_substep_s,
            d.multi_mass_substep_s,
            (1e-4, 0.5),
            "s",
        ),
        (
            "coupler_slack_m",
            &mut s.coupler_slack_m,
            d.coupler_slack_m,
            (0.0, 0.5),
            "m",
        ),
        (
            "draft_gear_preload_kn",
            &mut s.draft_gear_preload_kn,
            d.draft_gear_preload_kn,
            (0.0, 5000.0),
            "kN",
        ),
    ]
}

/// The draft gear's loading and unloading curves and its locked stage.
fn stiffness_rules<'v>(s: &'v mut PlantSettings, d: &PlantSettings) -> [Rule<'v>; 4] {
    [
        (
            "draft_gear_stiffness_mn_per_m",
            &mut s.draft_gear_stiffness_mn_per_m,
            d.draft_gear_stiffness_mn_per_m,
            (1e-3, 1e4),
            "MN/m",
        ),
        (
            "draft_gear_stroke_m",
            &mut s.draft_gear_stroke_m,
            d.draft_gear_stroke_m,
            (1e-3, 1.0),
            "m",
        ),
        (
            "draft_gear_unloading_ratio",
            &mut s.draft_gear_unloading_ratio,
            d.draft_gear_unloading_ratio,
            (0.0, 1.0),
            "(share)",
        ),
        (
            "locked_stiffness_mn_per_m",
            &mut s.locked_stiffness_mn_per_m,
            d.locked_stiffness_mn_per_m,
            (1e-3, 1e5),
            "MN/m",
        ),
    ]
}

/// The damping, its transition and the force counted as over the limit.
fn damping_and_limit_rules<'v>(s: &'v mut PlantSettings, d: &PlantSettings) -> [Rule<'v>; 3] {
    [
        (
            "draft_gear_damping_kn_s_per_m",
            &mut s.draft_gear_damping_kn_s_per_m,
            d.draft_gear_damping_kn_s_per_m,
            (0.0, 1e5),
            "kN·s/m",
        ),
        (
            "draft_gear_transition_speed_mps",
            &mut s.draft_gear_transition_speed_mps,
            d.draft_gear_transition_speed_mps,
            (1e-5, 1.0),
            "m/s",
        ),
        (
            "coupler_force_limit_kn",
            &mut s.coupler_force_limit_kn,
            d.coupler_force_limit_kn,
            (1.0, 1e5),
            "kN",
        ),
    ]
}
