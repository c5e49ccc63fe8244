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
    pub enabled: bool,
    pub propagation_speed_mps: f64,
    pub brake_pipe_pressure_kpa: f64,
    pub min_reduction_kpa: f64,
    pub full_service_reduction_kpa: f64,
    /// Cylinder pressure per unit of brake-pipe reduction.
    pub cylinder_kpa_per_reduction_kpa: f64,
    pub application_time_constant_s: f64,
    pub release_time_constant_s: f64,
    /// After a release, time before an application reaches full effect.
    pub recharge_time_s: f64,
    /// An application before the recharge time: refused, or reduced to the recharged share.
    pub early_application: EarlyApplication,
    /// Converted shoe force of one wagon at full-service cylinder pressure.
    pub shoe_force_full_service_kn: f64,
    /// φ(V) = coefficient·(V + speed)/(2V + speed), V in km/h (composite shoe).
    pub shoe_friction_coefficient: f64,
    pub shoe_friction_speed_kmh: f64,
    /// Bound on a train's brake efficiency, ±fraction, for the controllers' design.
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
