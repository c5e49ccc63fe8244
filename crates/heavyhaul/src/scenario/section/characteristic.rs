//! `[traction]` and `[braking]`: the locomotive's force tables (km/h, kN) capped by constant
//! power (kW; 0: no cap). The SI form is a [`Characteristic`] each, in m/s, N and W.

use crate::adhesion::Characteristic;
use crate::scenario::checker::{Checker, Sec};
use crate::units::{mps_to_kmh, n_to_kn};
use serde::{Deserialize, Serialize};

/// `[traction]`: force table (km/h, kN) capped by constant power (0 kW: no cap).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TractionConfig {
    /// Table speeds, km/h, non-negative and strictly increasing (default [0, 51.5]); the force
    /// is linear between them and held beyond the ends.
    pub speed_kmh: Vec<f64>,
    /// Table forces F_t,char, kN, one per speed, non-negative (default [627.8, 447]).
    pub force_kn: Vec<f64>,
    /// Constant-power cap, kW (default 6400; 0: no cap): the force is min(table, P/v).
    pub power_kw: f64,
}

impl Default for TractionConfig {
    /// SS4-family: 627.8 kN at 0 to 447 kN at 51.5 km/h, and 6400 kW.
    fn default() -> Self {
        TractionConfig {
            speed_kmh: vec![0.0, 51.5],
            force_kn: vec![627.8, 447.0],
            power_kw: 6400.0,
        }
    }
}

/// `[braking]`: like `[traction]`, its own defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BrakingConfig {
    /// Table speeds, km/h, non-negative and strictly increasing (default [0, 10]); the force
    /// is linear between them and held beyond the ends.
    pub speed_kmh: Vec<f64>,
    /// Table forces F_b,char, kN, one per speed, as magnitudes (default [0, 400]: faded to zero
    /// below 10 km/h).
    pub force_kn: Vec<f64>,
    /// Constant-power cap, kW (default 5570; 0: no cap): the force is min(table, P/v).
    pub power_kw: f64,
}

impl Default for BrakingConfig {
    /// SS4-family electric braking: 400 kN and 5570 kW above 10 km/h, faded to zero below.
    fn default() -> Self {
        BrakingConfig {
            speed_kmh: vec![0.0, 10.0],
            force_kn: vec![0.0, 400.0],
            power_kw: 5570.0,
        }
    }
}

impl TractionConfig {
    /// The traction characteristic in SI (m/s, N, W).
    pub fn characteristic(&self) -> Characteristic {
        characteristic_of(&self.speed_kmh, &self.force_kn, self.power_kw)
    }
}

impl BrakingConfig {
    /// The electric-braking characteristic in SI (m/s, N, W).
    pub fn characteristic(&self) -> Characteristic {
        characteristic_of(&self.speed_kmh, &self.force_kn, self.power_kw)
    }
}

/// The characteristic of a table (power 0: no power limit).
fn characteristic_of(speed_kmh: &[f64], force_kn: &[f64], power_kw: f64) -> Characteristic {
    let power = (power_kw > 0.0).then_some(power_kw);
    Characteristic::from_table(speed_kmh, force_kn, power)
}

pub(in crate::scenario) fn check_traction<'a>(
    c: &mut Checker<'a>,
    sec: &Sec<'a>,
    s: &mut TractionConfig,
) {
    let d = TractionConfig::default();
    let table = (&mut s.speed_kmh, &mut s.force_kn, &mut s.power_kw);
    check(c, sec, table, (d.speed_kmh, d.force_kn, d.power_kw));
}

pub(in crate::scenario) fn check_braking<'a>(
    c: &mut Checker<'a>,
    sec: &Sec<'a>,
    s: &mut BrakingConfig,
) {
    let d = BrakingConfig::default();
    let table = (&mut s.speed_kmh, &mut s.force_kn, &mut s.power_kw);
    check(c, sec, table, (d.speed_kmh, d.force_kn, d.power_kw));
}

/// A table: (speeds km/h, forces kN, power kW).
type Table<'t> = (&'t mut Vec<f64>, &'t mut Vec<f64>, &'t mut f64);

/// All three back at `default` when the table is not a valid characteristic.
fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, t: Table, default: (Vec<f64>, Vec<f64>, f64)) {
    let (speeds, forces, power) = t;
    let v = c.numbers(sec, "speed_kmh", speeds, ((1, 1000), (0.0, 1000.0)), "km/h");
    *speeds = v.unwrap_or_else(|| default.0.clone());
    let f = c.numbers(sec, "force_kn", forces, ((1, 1000), (0.0, 1.0e5)), "kN");
    *forces = f.unwrap_or_else(|| default.1.clone());
    c.number(sec, "power_kw", power, default.2, (0.0, 1.0e6), "kW");
    c.finish(sec);
    if let Err(msg) = characteristic_of(speeds, forces, *power).check() {
        c.error(sec, "speed_kmh", format!("{speeds:?}"), msg);
        (*speeds, *forces, *power) = default;
    }
}

pub(in crate::scenario) fn traction_file_form(
    hint: &TractionConfig,
    si: &Characteristic,
) -> TractionConfig {
    match table(&hint.characteristic(), si) {
        None => hint.clone(),
        Some((speed_kmh, force_kn, power_kw)) => TractionConfig {
            speed_kmh,
            force_kn,
            power_kw,
        },
    }
}

pub(in crate::scenario) fn braking_file_form(
    hint: &BrakingConfig,
    si: &Characteristic,
) -> BrakingConfig {
    match table(&hint.characteristic(), si) {
        None => hint.clone(),
        Some((speed_kmh, force_kn, power_kw)) => BrakingConfig {
            speed_kmh,
            force_kn,
            power_kw,
        },
    }
}

/// A characteristic's table in file units, `None` when `hint` (the configured one) is it.
fn table(hint: &Characteristic, si: &Characteristic) -> Option<(Vec<f64>, Vec<f64>, f64)> {
    if hint == si {
        return None;
    }
    Some((
        si.speed_mps.iter().map(|&v| mps_to_kmh(v)).collect(),
        si.force_n.iter().map(|&f| n_to_kn(f)).collect(),
        si.power_w.map_or(0.0, |w| w / 1000.0),
    ))
}
