//! The estimator against known rails: convergence at saturation, the hold and the rise, what is
//! not evidence, and (proptest) the overestimate bound over random μ′ sequences.

use super::estimator::*;
use proptest::prelude::*;

const W: f64 = 184_000.0 * 9.81;
const M: f64 = 5_584_000.0;

fn settings() -> EstimatorSettings {
    EstimatorSettings {
        force_error_fraction: 0.02,
        accel_tolerance_mps2: 0.01,
        rise_hold_s: 30.0,
        rise_rate_per_s: 0.002,
        ceiling_mu: 0.2907,
        adhesive_weight_n: W,
        mass_kg: M,
    }
}

/// One step on rail `mu_true`: the plant saturates at the adhesion limit (the reading off by
/// the relative error `e`), the slip signal raised when the command exceeds it.
fn observe(commanded_n: f64, mu_true: f64, e: f64) -> Observation {
    let limit = mu_true * W;
    let slip = commanded_n.abs() > limit;
    let applied = commanded_n.clamp(-limit, limit);
    Observation {
        commanded_n,
        applied_n: applied * if slip { 1.0 + e } else { 1.0 },
        other_limit_n: 1e9,
        slip,
        accel_residual_mps2: (applied - commanded_n) / M,
        dt_s: 0.5,
    }
}

#[test]
fn converges_within_its_error_once_the_train_saturates() {
    let mut est = AdhesionEstimator::new(settings(), 0.2907);
    let mu_snow = 0.0959 * 0.85;
    est.update(&observe(300_000.0, mu_snow, 0.015));
    assert!((est.mu() - mu_snow).abs() <= est.uncertainty());
    assert_eq!(est.evidence(), Evidence::Limit);
    // Braking saturates too.
    est.update(&observe(-300_000.0, 0.9 * mu_snow, -0.02));
    assert!((est.mu() - 0.9 * mu_snow).abs() <= est.uncertainty());
}

#[test]
fn rises_only_after_the_hold_and_at_its_rate() {
    let s = settings();
    let mut est = AdhesionEstimator::new(s, 0.2907);
    est.update(&observe(300_000.0, 0.08, 0.0));
    let low = est.mu();
    // Back on dry rail, a small command: no evidence either way.
    let hold_steps = (s.rise_hold_s / 0.5) as usize;
    for _ in 0..hold_steps - 1 {
        est.update(&observe(50_000.0, 0.25, 0.0));
        assert_eq!(est.mu(), low, "no rise within the hold");
    }
    est.update(&observe(50_000.0, 0.25, 0.0));
    let steps = 100;
    for _ in 0..steps {
        est.update(&observe(50_000.0, 0.25, 0.0));
    }
    let expected = low + s.rise_rate_per_s * 0.5 * (steps + 1) as f64;
    assert!(
        (est.mu() - expected).abs() < 1e-12,
        "{} vs {expected}",
        est.mu()
    );
}

#[test]
fn a_force_held_by_the_characteristic_is_no_evidence() {
    let mut est = AdhesionEstimator::new(settings(), 0.2907);
    let o = Observation {
        commanded_n: 600_000.0,
        applied_n: 447_000.0,
        other_limit_n: 447_000.0,
        slip: false,
        accel_residual_mps2: 0.0,
        dt_s: 0.5,
    };
    est.update(&o);
    assert_eq!(est.mu(), 0.2907);
}

#[test]
fn an_acceleration_shortfall_bounds_the_adhesion_from_above() {
    let s = settings();
    let mut est = AdhesionEstimator::new(s, 0.2907);
    // The force reading shows the command, but the train accelerated 0.03 m/s² less.
    let o = Observation {
        commanded_n: 400_000.0,
        applied_n: 400_000.0,
        other_limit_n: 1e9,
        slip: false,
        accel_residual_mps2: -0.03,
        dt_s: 0.5,
    };
    est.update(&o);
    let expected = (400_000.0 - M * (0.03 - s.accel_tolerance_mps2)) / W;
    assert!((est.mu() - expected).abs() < 1e-12);
    assert_eq!(est.evidence(), Evidence::Limit);
}

proptest! {
    /// Over random rails (piecewise-constant μ′) and commands, whenever the rail's limit binds
    /// the estimate is never more than its uncertainty above the true μ′, and never above the
    /// ceiling.
    #[test]
    fn never_overestimates_by_more_than_its_bound(
        levels in prop::collection::vec((0.04f64..0.29, 1usize..80), 1..12),
        commands in prop::collection::vec(-700_000.0f64..700_000.0, 64),
        errors in prop::collection::vec(-0.02f64..0.02, 64),
    ) {
        let s = settings();
        let mut est = AdhesionEstimator::new(s, 0.2);
        let mut k = 0usize;
        for (mu_true, len) in levels {
            for _ in 0..len {
                let o = observe(commands[k % 64], mu_true, errors[k % 64]);
                est.update(&o);
                prop_assert!(est.mu() <= s.ceiling_mu);
                if o.slip {
                    prop_assert!(est.mu() - mu_true <= est.uncertainty() + 1e-15,
                        "μ̂ {} μ′ {} bound {}", est.mu(), mu_true, est.uncertainty());
                }
                k += 1;
            }
        }
    }
}

#[test]
fn a_probes_proof_replaces_a_prior_and_holds_through_the_rise_until_a_reading_shows_less() {
    // Told "dry" before the start: a prior, not evidence. The probe proves only 0.2326.
    let mut est = AdhesionEstimator::new(settings(), 0.2907);
    assert!(est.lower_edge() > 0.28);
    est.prove(0.2326);
    assert_eq!((est.mu(), est.evidence()), (0.2326, Evidence::Probe));
    assert_eq!(
        est.lower_edge(),
        0.2326,
        "the proof is net of the reading error"
    );
    // Quiet cruising: after the hold the estimate rises as a prior, the proof still stands.
    for _ in 0..200 {
        est.update(&observe(80_000.0, 0.27, 0.0));
    }
    assert!(est.mu() > 0.2326 && est.evidence() == Evidence::Prior);
    assert!(est.lower_edge() >= 0.2326);
    // A slip on poorer rail reads it, and the proof above it is gone.
    est.read_limit(0.14);
    assert_eq!((est.mu(), est.evidence()), (0.14, Evidence::Limit));
    assert!(est.lower_edge() < 0.14);
}

#[test]
fn a_proof_below_a_measured_value_leaves_the_measurement() {
    let mut est = AdhesionEstimator::new(settings(), 0.2907);
    est.update(&observe(500_000.0, 0.26, 0.0));
    assert_eq!(est.evidence(), Evidence::Limit);
    let measured = est.mu();
    est.prove(0.2326);
    assert_eq!((est.mu(), est.evidence()), (measured, Evidence::Limit));
    assert!(est.lower_edge() >= 0.2326);
}
