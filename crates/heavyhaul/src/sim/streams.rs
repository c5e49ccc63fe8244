//! The random streams of a run, by name. Every random draw comes from a `ChaCha8Rng` seeded with
//! one stream's seed, derived from the run's seed, so that the streams do not overlap and adding
//! a draw to one leaves the others alone. The ids are part of the results: changing one changes
//! every run that uses it.

use crate::adhesion::RailCondition;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// One named random stream.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RandomStream {
    /// The uniform additive disturbance on rail `condition`.
    UniformDisturbance { condition: RailCondition },
    /// The adhesion wander on rail `condition`.
    AdhesionWander { condition: RailCondition },
    /// Which messages the network loses.
    MessageLoss,
    /// The solver failures injected at random.
    SolverFailure,
    /// Each train's air-brake efficiency within the shoe-force spread.
    AirBrakeSpread,
    /// The seed of a Monte Carlo campaign's run `k` (from the campaign's base seed).
    CampaignRun(usize),
    /// A rare-event campaign's draws at `level` for sample or chain `chain` (from its seed).
    RiskChain { level: u32, chain: u32 },
}

impl RandomStream {
    /// The stream's number in the seed derivation; the disturbances of each rail condition
    /// get a block of 16.
    fn id(self) -> u64 {
        match self {
            RandomStream::UniformDisturbance { condition } => 16 * condition as u64 + 1,
            RandomStream::AdhesionWander { condition } => 16 * condition as u64 + 2,
            RandomStream::MessageLoss => 3,
            RandomStream::SolverFailure => 4,
            RandomStream::AirBrakeSpread => 5,
            RandomStream::CampaignRun(k) => 1000 + k as u64,
            RandomStream::RiskChain { level, chain } => {
                (1 << 62) | (u64::from(level) << 32) | u64::from(chain)
            }
        }
    }

    /// The stream's seed in a run seeded with `run_seed`.
    pub fn seed(self, run_seed: u64) -> u64 {
        mix(run_seed, self.id())
    }

    /// The stream's generator in a run seeded with `run_seed`.
    pub fn rng(self, run_seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(self.seed(run_seed))
    }
}

/// The SplitMix64 finaliser of `seed` and a stream id: portable and well mixed, used only to
/// derive seeds, never as a generator.
fn mix(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use RailCondition::*;

    #[test]
    fn the_stream_ids_are_the_published_ones() {
        let ids = [
            (RandomStream::UniformDisturbance { condition: Dry }, 1),
            (RandomStream::UniformDisturbance { condition: Wet }, 17),
            (RandomStream::UniformDisturbance { condition: Snow }, 33),
            (RandomStream::AdhesionWander { condition: Dry }, 2),
            (RandomStream::AdhesionWander { condition: Wet }, 18),
            (RandomStream::AdhesionWander { condition: Snow }, 34),
            (RandomStream::MessageLoss, 3),
            (RandomStream::SolverFailure, 4),
            (RandomStream::AirBrakeSpread, 5),
            (RandomStream::CampaignRun(0), 1000),
            (RandomStream::CampaignRun(7), 1007),
        ];
        for (stream, id) in ids {
            assert_eq!(stream.id(), id, "{stream:?}");
        }
    }

    #[test]
    fn the_seeds_are_the_splitmix_finaliser_of_the_run_seed_and_the_id() {
        // Pinned values: a changed derivation would change every run's draws.
        assert_eq!(RandomStream::MessageLoss.seed(42), 0x5FD3_0D2F_CBEF_75E3);
        assert_eq!(RandomStream::CampaignRun(3).seed(42), 0xEA3D_CABB_C12E_7CB9);
    }
}
