//! Representative horizon programs for benchmarks, tests and diagnostics.
//!
//! [`typical`] mimics one Tube-MPC step of a follower train (0.5 s sampling, spacing/speed error
//! states, tightened acceleration bounds, three soft state constraints per stage and a terminal
//! set), with the free data drawn from a seeded portable RNG so that results are reproducible.

use super::problem::{HorizonProblem, StateConstraint};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A typical follower instance with horizon `n` (40 in the controllers).
pub fn typical(seed: u64, n: usize) -> HorizonProblem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x0 = [rng.random_range(-5.0..5.0), rng.random_range(-0.5..0.5)];
    let affine = (0..n)
        .map(|_| [rng.random_range(-0.02..0.02), rng.random_range(-0.05..0.05)])
        .collect();
    // The predecessor's predicted error trajectory: decays towards zero with some wobble.
    let r_amp = [rng.random_range(-3.0..3.0), rng.random_range(-0.3..0.3)];
    let reference = (0..=n)
        .map(|m| {
            let decay = (-(m as f64) / 20.0).exp();
            [
                r_amp[0] * decay + rng.random_range(-0.2..0.2),
                r_amp[1] * decay + rng.random_range(-0.02..0.02),
            ]
        })
        .collect();
    // Tube tightening: the admissible band shrinks a little along the horizon.
    let u_lo = (0..n).map(|k| -0.05 + 0.0002 * k as f64).collect();
    let u_hi = (0..n).map(|k| 0.06 - 0.0002 * k as f64).collect();
    let mixed_h = rng.random_range(-260.0..-150.0);
    let mut soft = Vec::with_capacity(3 * n + 2);
    for m in 1..=n {
        soft.push(StateConstraint {
            stage: m,
            g: [1.0, 0.0],
            h: -800.0,
        });
        soft.push(StateConstraint {
            stage: m,
            g: [1.0, 400.0],
            h: mixed_h,
        });
        soft.push(StateConstraint {
            stage: m,
            g: [0.0, 1.0],
            h: -3.0,
        });
    }
    // Terminal set |K_f x_n| ≤ bound.
    let kf = [0.0, 0.03];
    soft.push(StateConstraint {
        stage: n,
        g: kf,
        h: -0.05,
    });
    soft.push(StateConstraint {
        stage: n,
        g: [-kf[0], -kf[1]],
        h: -0.05,
    });
    HorizonProblem {
        horizon: n,
        a: [[1.0, 0.5], [0.0, 0.9996]],
        b: [0.0, -0.5],
        x0,
        affine,
        q: [[0.5, 0.0], [0.0, 0.5]],
        f: [[0.5, 0.0], [0.0, 0.5]],
        p: [[6.2, 2.1], [2.1, 9.4]],
        r: 50.0,
        reference,
        u_lo,
        u_hi,
        hard: Vec::new(),
        soft,
        slack_weight: 1e4,
    }
}
