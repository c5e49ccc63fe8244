//! The train as a chain of lumped masses: the locomotive alone, then the wagons in groups of
//! `vehicles_per_mass`, and the external forces on each mass at its own position and speed
//! (docs/method.md §14): its share of the Davis resistance (N/kN of its own weight, eq. 2), the gradient
//! and curve force of each of its vehicles at that vehicle's centre (eq. 3), the air brake of its
//! own wagons, and the additive disturbance as the same acceleration on every mass.

use super::draft_gear::DraftGear;
use crate::error::Result;
use crate::track::TrackProfile;
use crate::train::{Davis, Train};
use crate::units::G;

/// Below this speed the resistance's and brake's constant terms fade linearly to 0, m/s: a
/// regularised Coulomb friction, so that a mass swinging back in a wave is not pushed further
/// (an assumption; the rigid plant instead holds the whole train at v = 0).
pub const FRICTION_REGULARISATION_MPS: f64 = 0.01;

/// The chain of one train, fixed during a run.
#[derive(Debug, Clone)]
pub struct VehicleChain {
    pub masses_kg: Vec<f64>,
    /// Length of each mass's vehicles, m.
    pub lengths_m: Vec<f64>,
    /// Distance of each mass's front behind the train head with every coupling at x = 0, m.
    pub front_offsets_m: Vec<f64>,
    /// Per mass: (offset of each vehicle's centre behind the mass's front, m; weight, kN).
    pub grade_points: Vec<Vec<(f64, f64)>>,
    /// Per wagon of the consist (0 = first wagon): the mass it belongs to.
    pub mass_of_wagon: Vec<usize>,
    pub gear: DraftGear,
    pub davis: Davis,
}

/// The external force on one mass and its slope in the mass's speed.
#[derive(Debug, Clone, Copy, Default)]
pub struct External {
    pub force_n: f64,
    pub slope_n_s_per_m: f64,
}

impl VehicleChain {
    /// The chain of `train` with `vehicles_per_mass` wagons per mass (≥ 1).
    pub fn new(train: &Train, vehicles_per_mass: usize, gear: DraftGear) -> Self {
        let vehicles = &train.consist.vehicles;
        let group = vehicles_per_mass.max(1);
        let mut chain = VehicleChain {
            masses_kg: Vec::new(),
            lengths_m: Vec::new(),
            front_offsets_m: Vec::new(),
            grade_points: Vec::new(),
            mass_of_wagon: Vec::new(),
            gear,
            davis: train.resistance,
        };
        let mut front = 0.0;
        let mut start = 0;
        while start < vehicles.len() {
            let end = if start == 0 {
                1
            } else {
                (start + group).min(vehicles.len())
            };
            let mut offset = 0.0;
            let mut points = Vec::with_capacity(end - start);
            for v in &vehicles[start..end] {
                points.push((offset + 0.5 * v.length_m, v.mass_kg * G / 1000.0));
                offset += v.length_m;
            }
            let index = chain.masses_kg.len();
            chain
                .mass_of_wagon
                .extend((start.max(1)..end).map(|_| index));
            chain
                .masses_kg
                .push(vehicles[start..end].iter().map(|v| v.mass_kg).sum());
            chain.lengths_m.push(offset);
            chain.front_offsets_m.push(front);
            chain.grade_points.push(points);
            front += offset;
            start = end;
        }
        chain
    }

    pub fn len(&self) -> usize {
        self.masses_kg.len()
    }

    pub fn total_mass_kg(&self) -> f64 {
        self.masses_kg.iter().sum()
    }

    /// Extension of coupling j (between masses j and j+1) from the masses' front positions, m.
    pub fn extension_m(&self, fronts_m: &[f64], j: usize) -> f64 {
        fronts_m[j] - self.lengths_m[j] - fronts_m[j + 1]
    }

    /// Gradient and curve force on mass j with its front at `front_m`, N (> 0 opposes motion).
    pub fn grade_force_n(&self, track: &TrackProfile, j: usize, front_m: f64) -> Result<f64> {
        track.weighted_grade_sum(front_m, &self.grade_points[j])
    }

    /// Running resistance of mass j at `speed_mps` (odd in v, regularised at standstill).
    pub fn resistance(&self, j: usize, speed_mps: f64) -> External {
        let weight_kn = self.masses_kg[j] * G / 1000.0;
        let d = &self.davis;
        let (ramp, ramp_slope) = regularised_sign(speed_mps);
        let v = speed_mps;
        let specific = d.c0 * ramp + d.c1 * v + d.c2 * v * v.abs();
        let slope = d.c0 * ramp_slope + d.c1 + 2.0 * d.c2 * v.abs();
        External {
            force_n: weight_kn * specific,
            slope_n_s_per_m: weight_kn * slope,
        }
    }
}

/// sign(v) with a linear ramp over ±[`FRICTION_REGULARISATION_MPS`], and its slope.
pub fn regularised_sign(speed_mps: f64) -> (f64, f64) {
    let z = speed_mps / FRICTION_REGULARISATION_MPS;
    if z.abs() >= 1.0 {
        (z.signum(), 0.0)
    } else {
        (z, 1.0 / FRICTION_REGULARISATION_MPS)
    }
}

/// Air-brake force on a mass from its wagons' shoe force `shoe_n` and the shoe friction.
pub fn brake_force(shoe_n: f64, friction: crate::brake::ShoeFriction, speed_mps: f64) -> External {
    if shoe_n == 0.0 {
        return External::default();
    }
    let (ramp, ramp_slope) = regularised_sign(speed_mps);
    let v = speed_mps.abs();
    let phi = friction.at(v);
    let e = 1e-6;
    let phi_slope =
        (friction.at(v + e) - friction.at((v - e).max(0.0))) / (v + e - (v - e).max(0.0));
    External {
        force_n: shoe_n * phi * ramp,
        slope_n_s_per_m: shoe_n * (phi * ramp_slope + phi_slope * ramp.abs()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::Consist;

    #[test]
    fn grouping_keeps_mass_length_and_wagons() {
        let train = Train::new(Consist::default(), Davis::default());
        let gear = DraftGear::linear(1e7);
        for group in [1, 2, 5, 54] {
            let c = VehicleChain::new(&train, group, gear);
            assert_eq!(c.len(), 1 + 54usize.div_ceil(group));
            assert!((c.total_mass_kg() - train.mass_kg()).abs() < 1e-6);
            let length: f64 = c.lengths_m.iter().sum();
            assert!((length - train.length_m()).abs() < 1e-9);
            assert_eq!(c.mass_of_wagon.len(), 54);
            assert_eq!(c.mass_of_wagon[0], 1);
            assert_eq!(*c.mass_of_wagon.last().unwrap(), c.len() - 1);
        }
    }

    #[test]
    fn resistance_shares_add_up_to_the_train_resistance() {
        let train = Train::new(Consist::default(), Davis::default());
        let c = VehicleChain::new(&train, 1, DraftGear::linear(1e7));
        let v = 68.0 / 3.6;
        let sum: f64 = (0..c.len()).map(|j| c.resistance(j, v).force_n).sum();
        let whole = train.running_resistance_n(v);
        assert!((sum - whole).abs() < 1e-9 * whole, "{sum} vs {whole}");
    }
}
