//! The multi-mass plant (docs/method.md §14): one lumped mass per vehicle (or per group of
//! wagons), a draft-gear coupling between neighbours, external forces on each mass at its own
//! position, integrated by an implicit SDIRK2 step. The controllers keep the train-level model;
//! this plant is the mismatch they must survive.
//!
//! What the train-level world sees of a chain ([`ChainState::train_state`]): the head position
//! of the locomotive (where the spacing is measured from) and the centre-of-mass speed. The
//! coupling forces cancel in the sum of the masses' equations, so the centre of mass obeys the
//! train-level momentum balance (4) exactly but for where the external forces act; the
//! locomotive's own speed carries the in-train waves, which a feedback on it would amplify.

pub mod draft_gear;
pub mod integrator;
#[cfg(test)]
mod tests;
pub mod vehicle_chain;

pub use draft_gear::DraftGear;
pub use vehicle_chain::VehicleChain;

use super::TrainState;
use crate::brake::{AirBrake, ShoeFriction};
use crate::error::{PlantError, Result};
use crate::track::TrackProfile;
use integrator::{sdirk2_step, shoe_per_mass, Loads, Workspace};

/// How often a sub-step whose Newton iteration fails is halved before the step is an error.
const MAX_HALVINGS: u32 = 8;

/// The chain's state: each mass's front position and speed, and its last acceleration (Newton's
/// start for the next step).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainState {
    pub fronts_m: Vec<f64>,
    pub speeds_mps: Vec<f64>,
    pub accel_mps2: Vec<f64>,
}

impl ChainState {
    /// All masses at `speed_mps`, the head at `head_m`, each coupling stretched to carry the
    /// running resistance of the masses behind it (the steady state of a train cruising on the
    /// level): a run then starts without a slack run-in that the rigid plant does not have.
    pub fn cruising(chain: &VehicleChain, head_m: f64, speed_mps: f64) -> Self {
        let n = chain.len();
        let mut fronts_m = Vec::with_capacity(n);
        let mut front = head_m;
        let behind = |j: usize| -> f64 {
            (j + 1..n)
                .map(|k| chain.resistance(k, speed_mps).force_n)
                .sum()
        };
        for j in 0..n {
            fronts_m.push(front);
            if j + 1 < n {
                let x = chain.gear.static_extension_m(behind(j));
                front -= chain.lengths_m[j] + x;
            }
        }
        ChainState {
            fronts_m,
            speeds_mps: vec![speed_mps; n],
            accel_mps2: vec![0.0; n],
        }
    }

    pub fn centre_of_mass_speed_mps(&self, chain: &VehicleChain) -> f64 {
        let momentum: f64 = chain
            .masses_kg
            .iter()
            .zip(&self.speeds_mps)
            .map(|(m, v)| m * v)
            .sum();
        momentum / chain.total_mass_kg()
    }

    /// The train-level view: the locomotive's head and the centre-of-mass speed.
    pub fn train_state(&self, chain: &VehicleChain) -> TrainState {
        TrainState {
            position_m: self.fronts_m[0],
            speed_mps: self.centre_of_mass_speed_mps(chain),
        }
    }

    /// The train's length now (head to the last vehicle's rear), m.
    pub fn length_m(&self, chain: &VehicleChain) -> f64 {
        let n = chain.len();
        self.fronts_m[0] - (self.fronts_m[n - 1] - chain.lengths_m[n - 1])
    }
}

/// The largest tension and compression over a period, with where (coupling k: behind the
/// consist's vehicle k, 1-based, vehicle 1 the locomotive).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CouplerExtremes {
    pub max_tension_n: f64,
    pub tension_index: usize,
    /// As a positive magnitude, N (0: no coupling was in compression).
    pub max_compression_n: f64,
    pub compression_index: usize,
}

impl CouplerExtremes {
    fn take(&mut self, chain: &VehicleChain, tension_n: &[f64]) {
        for (j, &f) in tension_n.iter().enumerate() {
            if f > self.max_tension_n {
                self.max_tension_n = f;
                self.tension_index = vehicle_ahead(chain, j);
            }
            if -f > self.max_compression_n {
                self.max_compression_n = -f;
                self.compression_index = vehicle_ahead(chain, j);
            }
        }
    }
}

/// The consist's vehicle (1-based) ahead of coupling j: the last one of mass j.
fn vehicle_ahead(chain: &VehicleChain, j: usize) -> usize {
    1 + chain.mass_of_wagon.iter().filter(|&&m| m <= j).count()
}

/// The multi-mass plant of one train, with its reusable buffers.
#[derive(Debug, Clone)]
pub struct MultiMassPlant {
    pub chain: VehicleChain,
    /// Implicit sub-step, s.
    pub substep_s: f64,
    workspace: Workspace,
    shoe_n: Vec<f64>,
    /// Every coupling's force at the end of the last period, N (tension +).
    pub last_tension_n: Vec<f64>,
}

impl MultiMassPlant {
    pub fn new(chain: VehicleChain, substep_s: f64) -> Self {
        let n = chain.len();
        MultiMassPlant {
            workspace: Workspace::new(n),
            shoe_n: Vec::with_capacity(n),
            last_tension_n: vec![0.0; n.saturating_sub(1)],
            chain,
            substep_s,
        }
    }

    /// Advances `state` by `period_s` under a held locomotive force, the additive disturbance
    /// and the wagons' air brake (advanced too; each wagon's shoe force held over a sub-step at
    /// its midpoint value, as the rigid plant holds their sum). Returns the period's extremes.
    pub fn advance(
        &mut self,
        track: &TrackProfile,
        state: &mut ChainState,
        (force_n, extra_mps2): (f64, f64),
        period_s: f64,
        mut brake: Option<&mut AirBrake>,
    ) -> Result<CouplerExtremes> {
        let (n, h) = super::substeps(
            "multi-mass plant",
            (force_n, extra_mps2),
            period_s,
            self.substep_s,
        )?;
        let mut extremes = CouplerExtremes::default();
        let mut friction = ShoeFriction {
            coefficient: 0.0,
            speed_mps: 1.0,
        };
        let mut shoe_n = std::mem::take(&mut self.shoe_n);
        for _ in 0..n {
            shoe_n.clear();
            if let Some(b) = brake.as_deref_mut() {
                b.advance(0.5 * h);
                let total = b.shoe_force_n();
                let p_sum: f64 = (0..b.wagon_count())
                    .map(|w| b.cylinder_pressure_pa(w))
                    .sum();
                let share = |w: usize| {
                    if p_sum > 0.0 {
                        total * b.cylinder_pressure_pa(w) / p_sum
                    } else {
                        0.0
                    }
                };
                let wagons = (0..b.wagon_count()).map(share);
                shoe_per_mass(&self.chain, wagons, &mut shoe_n);
                friction = b.settings().friction;
                b.advance(0.5 * h);
            }
            let loads = Loads {
                locomotive_force_n: force_n,
                extra_mps2,
                shoe_n: &shoe_n,
                friction,
            };
            let stepped = self.substep(track, &loads, state, h, 0);
            if let Err(e) = stepped {
                self.shoe_n = shoe_n;
                return Err(e);
            }
            extremes.take(
                &self.chain,
                &self.workspace.tension_n[..self.chain.len() - 1],
            );
        }
        self.shoe_n = shoe_n;
        self.last_tension_n
            .copy_from_slice(&self.workspace.tension_n[..self.chain.len() - 1]);
        Ok(extremes)
    }

    /// One sub-step; where Newton fails, two of half the length (the logged fallback is the
    /// error after [`MAX_HALVINGS`]).
    fn substep(
        &mut self,
        track: &TrackProfile,
        loads: &Loads,
        state: &mut ChainState,
        h: f64,
        depth: u32,
    ) -> Result<()> {
        let s = (
            &mut state.fronts_m[..],
            &mut state.speeds_mps[..],
            &mut state.accel_mps2[..],
        );
        if sdirk2_step(&self.chain, track, loads, s, h, &mut self.workspace)? {
            return Ok(());
        }
        if depth >= MAX_HALVINGS {
            return Err(PlantError::NewtonDidNotConverge { substep_s: h }.into());
        }
        self.substep(track, loads, state, 0.5 * h, depth + 1)?;
        self.substep(track, loads, state, 0.5 * h, depth + 1)
    }
}
