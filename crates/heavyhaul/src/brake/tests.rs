//! One train's air brake against hand calculations: delays in train order, the first-order
//! approach, the steady force, the release and recharge rules.

use super::*;
use crate::train::Consist;
use crate::units::kmh_to_mps;

fn settings(early: EarlyApplication) -> AirBrakeSettings {
    AirBrakeSettings {
        enabled: true,
        early_application: early,
        ..AirBrakeSettings::default()
    }
}

fn brake(early: EarlyApplication) -> AirBrake {
    AirBrake::new(&settings(early), &Consist::default())
}

#[test]
fn pressures_rise_in_train_order_after_their_propagation_delays() {
    let s = settings(EarlyApplication::Reduce);
    let b0 = brake(EarlyApplication::Reduce);
    assert_eq!(b0.wagon_count(), 54);
    // Wagon j (0-based) starts 32.8 m (locomotive) + 12.1·j m behind the brake valve.
    for j in 0..54 {
        let expect = (32.8 + 12.1 * j as f64) / s.propagation_speed_mps;
        assert!((b0.delay_s(j) - expect).abs() < 1e-12, "wagon {j}");
    }
    let mut b = b0.clone();
    b.command(0.0, s.full_service_reduction_pa).unwrap();
    let target = s.full_service_cylinder_pressure_pa();
    let tau = s.application_time_constant_s;
    let mut t = 0.0;
    for j in 0..54 {
        // Just before wagon j's arrival: it and every wagon behind are still released.
        let before = b0.delay_s(j) - 1e-3;
        b.advance(before - t);
        t = before;
        assert!(
            (0..54).all(|k| (k < j) == (b.cylinder_pressure_pa(k) > 0.0)),
            "at wagon {j}"
        );
        if j > 0 {
            assert!(b.cylinder_pressure_pa(j - 1) > b.cylinder_pressure_pa(j));
            let dt = before - b0.delay_s(j - 1);
            let analytic = target * (1.0 - (-dt / tau).exp());
            assert!((b.cylinder_pressure_pa(j - 1) - analytic).abs() < 1e-6 * target);
        }
    }
}

#[test]
fn the_approach_is_first_order_with_the_application_time_constant() {
    let s = settings(EarlyApplication::Reduce);
    let mut b = brake(EarlyApplication::Reduce);
    let r = 0.5 * (s.min_reduction_pa + s.full_service_reduction_pa);
    b.command(10.0, r).unwrap();
    let target = s.cylinder_pressure_pa(r);
    let last = b.wagon_count() - 1;
    b.advance(b.delay_s(last) + s.application_time_constant_s);
    let at_tau = target * (1.0 - (-1.0f64).exp());
    assert!((b.cylinder_pressure_pa(last) - at_tau).abs() < 1e-6 * target);
    assert!((b.time_s() - (10.0 + b.delay_s(last) + s.application_time_constant_s)).abs() < 1e-9);
}

#[test]
fn the_steady_force_is_the_configured_shoe_force_times_the_friction() {
    let s = settings(EarlyApplication::Reduce);
    let mut b = brake(EarlyApplication::Reduce);
    b.command(0.0, s.full_service_reduction_pa).unwrap();
    b.advance(40.0 * s.application_time_constant_s);
    let v = kmh_to_mps(68.0);
    let phi = 0.322 * (68.0 + 150.0) / (2.0 * 68.0 + 150.0);
    let by_hand = 54.0 * s.shoe_force_full_service_n * phi;
    let ours = b.retarding_force_n(v);
    assert!(
        (ours - by_hand).abs() < 1e-9 * by_hand,
        "{ours} vs {by_hand}"
    );
    assert!((ours - s.full_service_force_n(v, 54)).abs() < 1e-9 * by_hand);
    let scaled = b.clone().with_efficiency(0.9).retarding_force_n(v);
    assert!((scaled - 0.9 * by_hand).abs() < 1e-9 * by_hand);
}

/// Applies full service at 0, releases at 30 s and lets the release run for 20 s.
fn applied_then_released(early: EarlyApplication) -> AirBrake {
    let s = settings(early);
    let mut b = brake(early);
    assert_eq!(
        b.command(0.0, s.full_service_reduction_pa).unwrap(),
        CommandOutcome::Applied {
            recharge_fraction: 1.0
        }
    );
    assert_eq!(b.command(30.0, 0.0).unwrap(), CommandOutcome::Released);
    b.advance(20.0);
    b
}

#[test]
fn an_early_second_application_is_refused_when_so_configured() {
    let s = settings(EarlyApplication::Refuse);
    let mut b = applied_then_released(EarlyApplication::Refuse);
    assert!(!b.is_recharged(50.0));
    let left = s.recharge_time_s - 20.0;
    let before = b.clone();
    let out = b.command(50.0, s.full_service_reduction_pa).unwrap();
    assert_eq!(
        out,
        CommandOutcome::Refused {
            recharged_in_s: left
        }
    );
    assert_eq!(b.reduction_pa(), 0.0);
    b.advance(10.0);
    let mut released = before.clone();
    released.advance(10.0);
    assert_eq!(b, released, "a refused command leaves no trace");
    // Once recharged, the same command applies in full.
    let when = 30.0 + s.recharge_time_s;
    let out = b.command(when, s.full_service_reduction_pa).unwrap();
    assert_eq!(
        out,
        CommandOutcome::Applied {
            recharge_fraction: 1.0
        }
    );
    assert!(b.is_recharged(when));
}

#[test]
fn an_early_second_application_is_reduced_to_the_recharged_share() {
    let s = settings(EarlyApplication::Reduce);
    let mut b = applied_then_released(EarlyApplication::Reduce);
    let fraction = 20.0 / s.recharge_time_s;
    let out = b.command(50.0, s.full_service_reduction_pa).unwrap();
    match out {
        CommandOutcome::Applied { recharge_fraction } => {
            assert!(
                (recharge_fraction - fraction).abs() < 1e-12,
                "{recharge_fraction}"
            )
        }
        other => panic!("expected a reduced application, got {other:?}"),
    }
    b.advance(60.0 * s.application_time_constant_s);
    let v = kmh_to_mps(60.0);
    let full = s.full_service_force_n(v, 54);
    assert!((b.retarding_force_n(v) - fraction * full).abs() < 1e-6 * full);
    let p = b.cylinder_pressure_pa(53);
    assert!((p - fraction * s.full_service_cylinder_pressure_pa()).abs() < 1e-3);
}

#[test]
fn release_is_direct_and_slower_than_application() {
    let s = settings(EarlyApplication::Reduce);
    let mut b = brake(EarlyApplication::Reduce);
    b.command(0.0, s.min_reduction_pa).unwrap();
    assert_eq!(
        b.command(1.0, s.full_service_reduction_pa).unwrap(),
        CommandOutcome::Deepened
    );
    assert_eq!(
        b.command(1.0, s.full_service_reduction_pa).unwrap(),
        CommandOutcome::Unchanged
    );
    b.advance(100.0);
    let full = b.cylinder_pressure_pa(0);
    assert!((full - s.full_service_cylinder_pressure_pa()).abs() < 1e-6 * full);
    // A lighter reduction than the one held releases fully (no graduated release).
    let lighter = b.command(101.0, s.min_reduction_pa).unwrap();
    assert_eq!(lighter, CommandOutcome::ReleasedByLighterReduction);
    assert_eq!(b.reduction_pa(), 0.0);
    let tau = s.release_time_constant_s;
    assert!(tau > s.application_time_constant_s);
    b.advance(b.delay_s(0) + tau);
    assert!((b.cylinder_pressure_pa(0) - full * (-1.0f64).exp()).abs() < 1e-6 * full);
    assert_eq!(b.recharge_remaining_s(101.0), s.recharge_time_s);
}

#[test]
fn commands_outside_the_valve_set_or_back_in_time_are_errors() {
    let s = settings(EarlyApplication::Reduce);
    let mut b = brake(EarlyApplication::Reduce);
    for bad in [
        0.5 * s.min_reduction_pa,
        2.0 * s.full_service_reduction_pa,
        -1.0,
        f64::NAN,
    ] {
        let err = b.command(0.0, bad).unwrap_err().to_string();
        assert!(err.contains("not a command"), "{err}");
    }
    b.advance(5.0);
    let err = b.command(4.0, 0.0).unwrap_err().to_string();
    assert!(err.contains("before the brake's time"), "{err}");
    assert_eq!(b.command(5.0, 0.0).unwrap(), CommandOutcome::Unchanged);
}

#[test]
fn available_deceleration_follows_the_recharge_and_the_application_share() {
    let s = settings(EarlyApplication::Reduce);
    let (v, mass) = (kmh_to_mps(60.0), 5.584e6);
    let full = s.full_service_decel_mps2(v, 54, mass);
    let mut b = brake(EarlyApplication::Reduce);
    // Charged at the start: full service, scaled by the efficiency counted on.
    assert!((b.available_decel_mps2(v, mass, 0.98) - 0.98 * full).abs() < 1e-12);
    b.command(10.0, s.min_reduction_pa).unwrap();
    b.command(40.0, 0.0).unwrap();
    // Just released: nothing until the reservoirs recharge, then linearly back to full.
    assert!(b.available_decel_mps2(v, mass, 1.0).abs() < 1e-12);
    b.advance(s.recharge_time_s / 4.0);
    let quarter = b.available_decel_mps2(v, mass, 1.0);
    assert!((quarter - 0.25 * full).abs() < 1e-9, "{quarter} vs {full}");
    // An application now keeps that share while it is held (deepening does not restore it).
    let now = b.time_s();
    b.command(now, s.min_reduction_pa).unwrap();
    b.command(now + 5.0, s.full_service_reduction_pa).unwrap();
    assert!((b.available_decel_mps2(v, mass, 1.0) - 0.25 * full).abs() < 1e-9);
    // The build-up time is the last wagon's delay plus one application time constant.
    let expect = b.delay_s(53) + s.application_time_constant_s;
    assert!((b.build_up_s() - expect).abs() < 1e-12);
}
