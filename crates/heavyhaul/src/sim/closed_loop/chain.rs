//! The multi-mass plant of every train when `[plant] model = "multi_mass"`: each
//! train's chain, its state, and what the train-level loop sees of it.

use super::*;
use crate::plant::multi_mass::{ChainState, CouplerExtremes, MultiMassPlant, VehicleChain};
use crate::scenario::PlantModel;

/// One chain per train, leader first; empty with the rigid plant.
#[derive(Default)]
pub(super) struct Chains {
    plants: Vec<MultiMassPlant>,
    states: Vec<ChainState>,
}

impl Chains {
    /// Each train starts cruising at its initial speed, its couplings stretched to their
    /// steady state (no slack run-in at t = 0 that the rigid plant has not got).
    pub(super) fn new(scenario: &Scenario, states: &[TrainState]) -> Self {
        let p = &scenario.plant;
        if p.model != PlantModel::MultiMass {
            return Chains::default();
        }
        let chain = VehicleChain::new(&scenario.train, p.vehicles_per_mass, p.draft_gear());
        Chains {
            states: states
                .iter()
                .map(|s| ChainState::cruising(&chain, s.position_m, s.speed_mps))
                .collect(),
            plants: states
                .iter()
                .map(|_| MultiMassPlant::new(chain.clone(), p.multi_mass_substep_s))
                .collect(),
        }
    }

    pub(super) fn is_empty(&self) -> bool {
        self.plants.is_empty()
    }

    /// Train `j`'s coupler forces after the last step, N (`None`: rigid plant).
    pub(super) fn tensions_n(&self, j: usize) -> Option<&[f64]> {
        self.plants.get(j).map(|p| &p.last_tension_n[..])
    }

    /// How much longer than its rigid length train `j` is now, m.
    pub(super) fn stretch_m(&self, j: usize, rigid_length_m: f64) -> f64 {
        self.states[j].length_m(&self.plants[j].chain) - rigid_length_m
    }

    /// Advances every train by `period_s` under its (force, disturbance) and air brake (if any),
    /// in parallel (the chains are independent, so the result does not depend on the threads):
    /// each train's train-level state and coupler extremes into `out`.
    pub(super) fn advance_all(
        &mut self,
        track: &crate::track::TrackProfile,
        loads: &[(f64, f64)],
        period_s: f64,
        brakes: &mut [Option<&mut AirBrake>],
        out: &mut [Result<(TrainState, CouplerExtremes)>],
    ) {
        use rayon::prelude::*;
        self.plants
            .par_iter_mut()
            .zip(self.states.par_iter_mut())
            .zip(brakes.par_iter_mut())
            .zip(loads.par_iter())
            .zip(out.par_iter_mut())
            .for_each(|((((plant, state), brake), &load), out)| {
                *out = plant
                    .advance(track, state, load, period_s, brake.as_deref_mut())
                    .map(|e| (state.train_state(&plant.chain), e));
            });
    }
}
