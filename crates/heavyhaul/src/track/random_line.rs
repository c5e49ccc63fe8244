//! Random lines of the heavy-haul kind, seeded, for testing a platoon on lines nobody tuned it
//! for ("any other real line of grades within ±10 ‰"). Each line is 64 km of constant
//! stretches 1.5–5 km long joined by 500 m ramps: level and gentle ones (±3 ‰), long descents
//! (−4 to −10 ‰, at least every fourth stretch) and climbs (+3 to +10 ‰, at most 2 km where steeper than +4 ‰), with one or two
//! 60 km/h stretches and four curves.

use super::synthetic::{Curve, LimitStretch, SyntheticSpec};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Length of every random line, m.
pub const RANDOM_LINE_LENGTH_M: f64 = 64_000.0;
/// The steepest grade of a random line, ‰.
pub const RANDOM_LINE_MAX_PERMILLE: f64 = 10.0;
/// The ramp between two stretches, m.
const RAMP_M: f64 = 500.0;

/// The generator setting of random line `seed` (the same seed, the same line).
pub fn random_line(seed: u64) -> SyntheticSpec {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    SyntheticSpec {
        length_m: RANDOM_LINE_LENGTH_M,
        step_m: 50.0,
        waves: Vec::new(),
        humps: Vec::new(),
        knots: knots(&mut rng),
        clip_permille: RANDOM_LINE_MAX_PERMILLE,
        curves: curves(&mut rng),
        limits: limits(&mut rng),
        speed_limit_kmh: 80.0,
    }
}

/// Constant stretches joined by ramps, as (position, grade) knots of a piecewise-linear profile.
fn knots(rng: &mut ChaCha8Rng) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 0.0)];
    let mut s = 0.0;
    for stretch in 0.. {
        if s >= RANDOM_LINE_LENGTH_M {
            break;
        }
        // Every fourth stretch descends, so that no line lacks a long descent.
        let kind: f64 = if stretch % 4 == 1 { 0.6 } else { rng.random() };
        let (grade, length) = if kind < 0.5 {
            (
                rng.random_range(-3.0..=3.0),
                rng.random_range(1_500.0..=5_000.0),
            )
        } else if kind < 0.75 {
            (
                rng.random_range(-10.0..=-4.0),
                rng.random_range(1_500.0..=5_000.0),
            )
        } else {
            let g: f64 = rng.random_range(3.0..=10.0);
            let longest = if g > 4.0 { 2_000.0 } else { 5_000.0 };
            (g, rng.random_range(1_000.0..=longest))
        };
        out.push((s + RAMP_M, grade));
        s += RAMP_M + length;
        out.push((s, grade));
    }
    out
}

fn limits(rng: &mut ChaCha8Rng) -> Vec<LimitStretch> {
    let n = rng.random_range(1..=2usize);
    (0..n)
        .map(|k| LimitStretch {
            // One in each half of [20, 56] km, so that two never overlap.
            start_m: 20_000.0 + 18_000.0 * k as f64 + rng.random_range(0.0..=12_000.0),
            length_m: rng.random_range(2_000.0..=4_000.0),
            speed_limit_kmh: 60.0,
        })
        .collect()
}

fn curves(rng: &mut ChaCha8Rng) -> Vec<Curve> {
    (0..4)
        .map(|k| {
            let radius_m: f64 = rng.random_range(600.0..=1_500.0);
            Curve {
                start_m: 16_000.0 * k as f64 + rng.random_range(2_000.0..=14_000.0),
                length_m: rng.random_range(500.0..=1_000.0),
                radius_m,
                speed_limit_kmh: if radius_m < 800.0 { 70.0 } else { 80.0 },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_lines_are_reproducible_bounded_and_differ_by_seed() {
        let a = random_line(7).build().unwrap();
        assert_eq!(a, random_line(7).build().unwrap());
        assert_ne!(a, random_line(8).build().unwrap());
        assert!((a.length_m() - RANDOM_LINE_LENGTH_M).abs() < 1e-6);
        for seed in 0..20 {
            let p = random_line(seed).build().unwrap();
            let segs = p.segments();
            assert!(segs
                .iter()
                .all(|s| s.gradient_permille.abs() <= RANDOM_LINE_MAX_PERMILLE + 1e-12));
            assert!(segs.iter().any(|s| s.speed_limit_kmh < 60.5), "{seed}");
            assert!(segs.iter().any(|s| s.gradient_permille <= -4.0), "{seed}");
        }
    }
}
