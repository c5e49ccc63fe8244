//! `[air_brake]`: the wagons' pneumatic brake (docs/method.md §12). The file gives pressures in kPa,
//! forces in kN and the shoes' speed in km/h; [`AirBrakeSettings`] holds Pa, N and m/s.

use crate::brake::{AirBrakeSettings, EarlyApplication, ShoeFriction};
use crate::scenario::checker::{Checker, Choice, Rule, Sec};
use crate::scenario::spelling::{keep, kmh, kpa};
use crate::units::{kmh_to_mps, kn_to_n, kpa_to_pa, n_to_kn};
use serde::{Deserialize, Serialize};

/// `[air_brake]`: the wagons' pneumatic brake (docs/method.md §12), defaults for a loaded 100 t C80
/// wagon on a 600 kPa brake pipe; every value's source is in `data/README.md` ("Air brake").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AirBrakeConfig {
    /// Whether the wagons have the air brake (default false: electric braking only, as in the
    /// paper; the other keys are then checked but not used).
    pub enabled: bool,
    /// Speed c_prop at which a brake-pipe change travels along the train, m/s (default 250):
    /// a wagon acts (length of the vehicles ahead of it)/c_prop after the command.
    pub propagation_speed_mps: f64,
    /// Charged brake-pipe pressure, kPa (default 600): the full-service reduction must stay
    /// below it, and the full-service cylinder pressure may not exceed it.
    pub brake_pipe_pressure_kpa: f64,
    /// Minimum reduction r_min, kPa (default 50): the lightest application; a command is 0 or
    /// a reduction in [r_min, r_full].
    pub min_reduction_kpa: f64,
    /// Full-service reduction r_full, kPa (default 170): the deepest application, the one
    /// `shoe_force_full_service_kn` refers to.
    pub full_service_reduction_kpa: f64,
    /// Cylinder pressure per unit of brake-pipe reduction, kPa per kPa (default 2.5): the
    /// cylinder aims at this times the reduction. The force does not depend on it (it is
    /// `shoe_force_full_service_kn`·r/r_full), but its full-service cylinder pressure must not
    /// exceed the brake-pipe pressure.
    pub cylinder_kpa_per_reduction_kpa: f64,
    /// First-order time constant of a rising cylinder pressure, s (default 6).
    pub application_time_constant_s: f64,
    /// First-order time constant of a falling cylinder pressure (release), s (default 15).
    pub release_time_constant_s: f64,
    /// After a release, time before an application reaches full effect, s (default 60): the
    /// auxiliary reservoirs' recharge, one clock for the train started by the release command.
    pub recharge_time_s: f64,
    /// An application before the recharge time: refused, or reduced to the recharged share
    /// (default `reduce`: the cylinder pressure scaled by the elapsed part of `recharge_time_s`).
    pub early_application: EarlyApplication,
    /// Converted shoe force of one wagon at full-service cylinder pressure, kN (default 160);
    /// proportional to the cylinder pressure below it.
    pub shoe_force_full_service_kn: f64,
    /// φ0 of the composite shoe's friction φ(V) = φ0·(V + V0)/(2V + V0), V in km/h (default
    /// 0.322): a wagon's retarding force is its shoe force times φ.
    pub shoe_friction_coefficient: f64,
    /// V0 of φ(V) above, km/h (default 150).
    pub shoe_friction_speed_kmh: f64,
    /// Bound on a train's brake efficiency, ±fraction, for the controllers' design (default
    /// 0.02): each train's efficiency is drawn uniformly in 1 ± it from the seed; the design
    /// adds it times the deepest planned application's deceleration to η, and the safety
    /// spacing counts on the low end.
    pub pressure_spread_fraction: f64,
}

impl Default for AirBrakeConfig {
    fn default() -> Self {
        AirBrakeConfig {
            enabled: false,
            propagation_speed_mps: 250.0,
            brake_pipe_pressure_kpa: 600.0,
            min_reduction_kpa: 50.0,
            full_service_reduction_kpa: 170.0,
            cylinder_kpa_per_reduction_kpa: 2.5,
            application_time_constant_s: 6.0,
            release_time_constant_s: 15.0,
            recharge_time_s: 60.0,
            early_application: EarlyApplication::Reduce,
            shoe_force_full_service_kn: 160.0,
            shoe_friction_coefficient: 0.322,
            shoe_friction_speed_kmh: 150.0,
            pressure_spread_fraction: 0.02,
        }
    }
}

impl AirBrakeConfig {
    /// The section in SI.
    pub fn settings(&self) -> AirBrakeSettings {
        AirBrakeSettings {
            enabled: self.enabled,
            propagation_speed_mps: self.propagation_speed_mps,
            brake_pipe_pressure_pa: kpa_to_pa(self.brake_pipe_pressure_kpa),
            min_reduction_pa: kpa_to_pa(self.min_reduction_kpa),
            full_service_reduction_pa: kpa_to_pa(self.full_service_reduction_kpa),
            cylinder_pressure_per_reduction: self.cylinder_kpa_per_reduction_kpa,
            application_time_constant_s: self.application_time_constant_s,
            release_time_constant_s: self.release_time_constant_s,
            recharge_time_s: self.recharge_time_s,
            early_application: self.early_application,
            shoe_force_full_service_n: kn_to_n(self.shoe_force_full_service_kn),
            friction: ShoeFriction {
                coefficient: self.shoe_friction_coefficient,
                speed_mps: kmh_to_mps(self.shoe_friction_speed_kmh),
            },
            pressure_spread_fraction: self.pressure_spread_fraction,
        }
    }
}

impl Choice for EarlyApplication {
    const NAMES: &'static [&'static str] = &["refuse", "reduce"];
}

/// Ranges, then the valve's order (r_min ≤ r_full < brake-pipe pressure) and a full-service
/// cylinder pressure the reservoirs can give.
pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut AirBrakeConfig) {
    let d = AirBrakeConfig::default();
    c.flag(sec, "enabled");
    c.number_rules(sec, valve_rules(s, &d));
    c.number_rules(sec, cylinder_rules(s, &d));
    c.number_rules(sec, shoe_rules(s, &d));
    c.choice::<EarlyApplication>(sec, "early_application");
    c.finish(sec);
    cross_field(c, sec, s);
}

/// The brake pipe and its commands.
fn valve_rules<'v>(s: &'v mut AirBrakeConfig, d: &AirBrakeConfig) -> [Rule<'v>; 5] {
    [
        (
            "propagation_speed_mps",
            &mut s.propagation_speed_mps,
            d.propagation_speed_mps,
            (10.0, 1000.0),
            "m/s",
        ),
        (
            "brake_pipe_pressure_kpa",
            &mut s.brake_pipe_pressure_kpa,
            d.brake_pipe_pressure_kpa,
            (100.0, 1500.0),
            "kPa",
        ),
        (
            "min_reduction_kpa",
            &mut s.min_reduction_kpa,
            d.min_reduction_kpa,
            (1.0, 1000.0),
            "kPa",
        ),
        (
            "full_service_reduction_kpa",
            &mut s.full_service_reduction_kpa,
            d.full_service_reduction_kpa,
            (1.0, 1000.0),
            "kPa",
        ),
        (
            "recharge_time_s",
            &mut s.recharge_time_s,
            d.recharge_time_s,
            (0.0, 3600.0),
            "s",
        ),
    ]
}

/// The wagons' cylinders.
fn cylinder_rules<'v>(s: &'v mut AirBrakeConfig, d: &AirBrakeConfig) -> [Rule<'v>; 3] {
    [
        (
            "cylinder_kpa_per_reduction_kpa",
            &mut s.cylinder_kpa_per_reduction_kpa,
            d.cylinder_kpa_per_reduction_kpa,
            (0.1, 10.0),
            "kPa per kPa",
        ),
        (
            "application_time_constant_s",
            &mut s.application_time_constant_s,
            d.application_time_constant_s,
            (0.01, 600.0),
            "s",
        ),
        (
            "release_time_constant_s",
            &mut s.release_time_constant_s,
            d.release_time_constant_s,
            (0.01, 600.0),
            "s",
        ),
    ]
}

/// The wagons' shoes, and the spread the controllers' design allows for.
fn shoe_rules<'v>(s: &'v mut AirBrakeConfig, d: &AirBrakeConfig) -> [Rule<'v>; 4] {
    [
        (
            "shoe_force_full_service_kn",
            &mut s.shoe_force_full_service_kn,
            d.shoe_force_full_service_kn,
            (0.0, 2000.0),
            "kN",
        ),
        (
            "shoe_friction_coefficient",
            &mut s.shoe_friction_coefficient,
            d.shoe_friction_coefficient,
            (0.01, 1.0),
            "",
        ),
        (
            "shoe_friction_speed_kmh",
            &mut s.shoe_friction_speed_kmh,
            d.shoe_friction_speed_kmh,
            (1.0, 1000.0),
            "km/h",
        ),
        (
            "pressure_spread_fraction",
            &mut s.pressure_spread_fraction,
            d.pressure_spread_fraction,
            (0.0, 0.9),
            "(fraction of the nominal force)",
        ),
    ]
}

fn cross_field<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &AirBrakeConfig) {
    let (lo, hi, pipe) = (
        s.min_reduction_kpa,
        s.full_service_reduction_kpa,
        s.brake_pipe_pressure_kpa,
    );
    if lo > hi {
        let message = format!("must not exceed full_service_reduction_kpa ({hi} kPa)");
        c.error(sec, "min_reduction_kpa", lo, message);
    }
    if hi >= pipe {
        let message = format!("must stay below brake_pipe_pressure_kpa ({pipe} kPa)");
        c.error(sec, "full_service_reduction_kpa", hi, message);
        return;
    }
    let cylinder = s.cylinder_kpa_per_reduction_kpa * hi;
    if cylinder > pipe {
        let message = format!(
            "gives a full-service cylinder pressure of {cylinder} kPa ({hi} kPa reduction), above the brake-pipe pressure ({pipe} kPa) the reservoirs are charged to"
        );
        c.error(
            sec,
            "cylinder_kpa_per_reduction_kpa",
            s.cylinder_kpa_per_reduction_kpa,
            message,
        );
    }
}

pub(in crate::scenario) fn file_form(
    hint: &AirBrakeConfig,
    si: &AirBrakeSettings,
) -> AirBrakeConfig {
    AirBrakeConfig {
        enabled: si.enabled,
        propagation_speed_mps: si.propagation_speed_mps,
        brake_pipe_pressure_kpa: kpa(hint.brake_pipe_pressure_kpa, si.brake_pipe_pressure_pa),
        min_reduction_kpa: kpa(hint.min_reduction_kpa, si.min_reduction_pa),
        full_service_reduction_kpa: kpa(
            hint.full_service_reduction_kpa,
            si.full_service_reduction_pa,
        ),
        cylinder_kpa_per_reduction_kpa: si.cylinder_pressure_per_reduction,
        application_time_constant_s: si.application_time_constant_s,
        release_time_constant_s: si.release_time_constant_s,
        recharge_time_s: si.recharge_time_s,
        early_application: si.early_application,
        shoe_force_full_service_kn: keep(
            hint.shoe_force_full_service_kn,
            si.shoe_force_full_service_n,
            kn_to_n,
            n_to_kn,
        ),
        shoe_friction_coefficient: si.friction.coefficient,
        shoe_friction_speed_kmh: kmh(hint.shoe_friction_speed_kmh, si.friction.speed_mps),
        pressure_spread_fraction: si.pressure_spread_fraction,
    }
}
