//! The line module against hand calculations: one capability value, the map on a constant
//! grade and on a grade step built to be infeasible under snow, the line check on a 60 ‰ climb
//! and a −10 ‰ descent, and the heavy-haul preset's steep climb under snow.

use super::feasibility::{FeasibilityMap, FeasibilityOptions};
use super::line_check::{check_line, describe, LineWarningKind};
use super::{Capability, ExtraBraking};
use crate::adhesion::RailCondition;
use crate::control::{ControlContext, ControlDesign};
use crate::scenario::{self, Scenario};
use crate::track::synthetic::{Preset, SyntheticSpec};
use crate::track::{Segment, TrackProfile};
use crate::units::{kmh_to_mps, G};
use std::path::Path;

fn paper() -> Scenario {
    scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml"))
        .unwrap()
}

/// The paper's scenario on a straight line of (start m, gradient ‰) pieces ending at `end_m`.
fn on_line(pieces: &[(f64, f64)], end_m: f64) -> Scenario {
    let mut s = paper();
    let segs: Vec<Segment> = pieces
        .iter()
        .map(|&(start_m, g)| Segment {
            start_m,
            gradient_permille: g,
            curve_radius_m: None,
            speed_limit_kmh: 80.0,
        })
        .collect();
    s.track = TrackProfile::new(&segs, end_m).unwrap();
    s
}

/// Vehicle masses (t) and centre offsets behind the head (m) of the paper's consist, written
/// out: the locomotive (184 t, 32.8 m) then 54 wagons (100 t, 12.1 m).
fn vehicles() -> Vec<(f64, f64)> {
    let mut v = vec![(184.0, 16.4)];
    v.extend((0..54).map(|j| (100.0, 32.8 + 12.1 * j as f64 + 6.05)));
    v
}

/// Head position at which the mass (t) of the vehicles whose centres are past a point first
/// exceeds `mass_t` (strictly), relative to that point.
fn head_past(mass_t: f64) -> f64 {
    let mut sum = 0.0;
    for (m, o) in vehicles() {
        sum += m;
        if sum > mass_t {
            return o;
        }
    }
    f64::INFINITY
}

#[test]
fn one_capability_value_by_hand() {
    // Dry, 68 km/h, whole train on +2 ‰, air brake 0.3 m/s²: U_max = 6400 kW / v / M =
    // 0.060678, U_min = −5570 kW / v / M = −0.052808; r/M = (0.9163 + 0.01721 v + 0.001614 v²)
    // g/1000 = 0.017827; gradient 2 g/1000 = 0.019620: passive −0.037447.
    let s = on_line(&[(0.0, 2.0)], 10_000.0);
    let d = ControlDesign::new(&s, RailCondition::Dry).unwrap();
    let ctx = ControlContext::new(&s, &d);
    let air = ExtraBraking::full_service(|_| 0.3);
    let cap = Capability {
        ctx: &ctx,
        mu: d.mu0,
        extra: &air,
        margin_mps2: 0.0,
    };
    let iv = cap.interval(5_000.0, kmh_to_mps(68.0)).unwrap();
    assert!((iv.hi - 0.023231).abs() < 2e-6, "{}", iv.hi);
    assert!((iv.lo - (-0.390255)).abs() < 2e-6, "{}", iv.lo);
    let tight = Capability {
        margin_mps2: 0.01,
        ..cap
    };
    let t = tight.interval(5_000.0, kmh_to_mps(68.0)).unwrap();
    assert!((t.hi - (iv.hi - 0.01)).abs() < 1e-12 && (t.lo - (iv.lo + 0.01)).abs() < 1e-12);
    // A faulty air-brake curve never adds braking force.
    let bad = ExtraBraking::full_service(|_| f64::NAN);
    assert_eq!(bad.decel_mps2(10.0), 0.0);
    assert_eq!(ExtraBraking::full_service(|_| -1.0).decel_mps2(10.0), 0.0);
}

#[test]
fn on_a_constant_grade_the_intersection_is_the_single_trains_range() {
    let s = on_line(&[(0.0, -2.5)], 20_000.0);
    for cond in RailCondition::ALL {
        let map =
            FeasibilityMap::compute(&s, cond, &ExtraBraking::none(), Default::default()).unwrap();
        assert!(map.samples.len() > 200);
        let d = ControlDesign::new(&s, cond).unwrap();
        let ctx = ControlContext::new(&s, &d);
        let cap = Capability {
            ctx: &ctx,
            mu: d.mu0,
            extra: &ExtraBraking::none(),
            margin_mps2: 0.0,
        };
        let single = cap.interval(10_000.0, map.speed_mps).unwrap();
        for m in &map.samples {
            assert_eq!(m.nominal, single);
            for t in &m.trains {
                assert_eq!(t.nominal, single);
            }
            let margin = d.tube.input_margin_mps2;
            assert!((m.tightened.lo - (single.lo + margin)).abs() < 1e-15);
            assert!((m.tightened.hi - (single.hi - margin)).abs() < 1e-15);
        }
        assert!(map.nominal_stretches.is_empty() && map.tightened_stretches.is_empty());
    }
}

/// −4 ‰ up to km 20, +4 ‰ beyond. Under snow each train holds an interval 2·μ0·M_μ·g/M wide
/// (adhesion binds both ways at 68 km/h), so two trains disagree when their gradients differ by
/// more than Δ = 1000·width/g ‰: from when the leader has a mass fraction Δ/8 past the step
/// (train 2 is still on −4 ‰) until the last train has (1 − Δ/8) past it.
#[test]
fn the_map_finds_exactly_the_snow_stretch_of_a_grade_step() {
    let s = on_line(&[(0.0, -4.0), (20_000.0, 4.0)], 40_000.0);
    let map = FeasibilityMap::compute(
        &s,
        RailCondition::Snow,
        &ExtraBraking::none(),
        Default::default(),
    )
    .unwrap();
    let width = 2.0 * s.adhesion.mu0(RailCondition::Snow) * 184.0e3 * G / 5584.0e3;
    let delta = 1000.0 * width / G;
    let mass = 5584.0;
    let start = 20_000.0 + head_past(delta / 8.0 * mass);
    // Train 4 still disagrees while its mass past the step is below (1 − Δ/8)·M, i.e. before
    // the vehicle that brings it to that mass crosses: the first head where mass ≥ threshold.
    let end = 20_000.0 + 3.0 * map.gap_m + head_past((1.0 - delta / 8.0) * mass - 1e-9);
    let first = (start / 50.0).ceil() * 50.0;
    let last = ((end / 50.0).ceil() - 1.0) * 50.0;
    assert_eq!(
        map.nominal_stretches.len(),
        1,
        "{:?}",
        map.nominal_stretches
    );
    let st = &map.nominal_stretches[0];
    assert!(
        (st.stretch.start_m - first).abs() < 1e-6,
        "{} vs {first}",
        st.stretch.start_m
    );
    assert!(
        (st.stretch.end_m - last).abs() < 1e-6,
        "{} vs {last}",
        st.stretch.end_m
    );
    assert!(
        st.trains.contains(&1) && st.trains.contains(&4),
        "{:?}",
        st.trains
    );
    assert!(st.worst_conflict_mps2 > 0.0);
    // The tightened sets are narrower: their stretch covers the nominal one.
    let t = &map.tightened_stretches[0];
    assert!(t.stretch.start_m <= st.stretch.start_m && t.stretch.end_m >= st.stretch.end_m);
    // Dry rail leaves 11.6 ‰ of room: the same step is feasible there.
    let dry = FeasibilityMap::compute(
        &s,
        RailCondition::Dry,
        &ExtraBraking::none(),
        Default::default(),
    )
    .unwrap();
    assert!(dry.nominal_stretches.is_empty());
    // The step size is honoured and bad options are refused.
    let opts = FeasibilityOptions {
        step_m: 0.0,
        ..Default::default()
    };
    assert!(FeasibilityMap::compute(&s, RailCondition::Dry, &ExtraBraking::none(), opts).is_err());
}

/// Flat, with a 60 ‰ climb over km 10–11 and a −10 ‰ descent over km 20–25. Hand numbers at
/// 51.5 km/h: r = 82.1 kN; dry traction 447 kN leaves 364.9 kN, i.e. 620 t on 60 ‰: the
/// locomotive and 5 wagons (head 87.25 m in), until 7 wagons remain (the 48th's centre leaves
/// at 607.55 m): km 10.1–11.6. Snow: 173.1 − 82.1 kN holds 154.5 t: the locomotive (16.4 m)
/// until 2 wagons remain (668.05 m): km 10.0–11.7. At 80 km/h the dry electric brake is
/// 250.6 kN + r 115.3 kN = 3730 t on −10 ‰: 36 wagons in (462.35 m) until 38 remain
/// (232.45 m): km 20.5–25.2; snow 173.1 + 115.3 kN = 2940 t: km 20.4–25.3.
#[test]
fn the_line_check_names_a_60_permille_climb_and_a_10_permille_descent() {
    let s = on_line(
        &[
            (0.0, 0.0),
            (10_000.0, 60.0),
            (11_000.0, 0.0),
            (20_000.0, -10.0),
            (25_000.0, 0.0),
        ],
        40_000.0,
    );
    let d = ControlDesign::new(&s, RailCondition::Dry).unwrap();
    let ctx = ControlContext::new(&s, &d);
    let w = check_line(&ctx, &ExtraBraking::none()).unwrap();
    let named = |cond, kind| -> Vec<String> {
        w.iter()
            .filter(|x| x.condition == cond && x.kind == kind)
            .map(|x| x.stretch.km())
            .collect()
    };
    use LineWarningKind::*;
    assert_eq!(named(RailCondition::Dry, Climb), ["km 10.1–11.6"]);
    assert_eq!(named(RailCondition::Snow, Climb), ["km 10.0–11.7"]);
    assert_eq!(named(RailCondition::Dry, DescentElectric), ["km 20.5–25.2"]);
    assert_eq!(
        named(RailCondition::Snow, DescentElectric),
        ["km 20.4–25.3"]
    );
    assert_eq!(named(RailCondition::Wet, Climb).len(), 1);
    assert_eq!(named(RailCondition::Wet, DescentElectric).len(), 1);
    assert!(w.iter().all(|x| x.kind != DescentWithAirBrake));
    let text = describe(&w, false);
    assert!(
        text.contains("warning: dry: cannot climb at 51.5 km/h"),
        "{text}"
    );
    assert!(text.contains("km 20.4–25.3"), "{text}");
    // Full service (0.3 m/s², 1675 kN) holds the descent; a weak one (0.005 m/s², 28 kN) does
    // not, over a shorter stretch inside the electric one.
    let strong = check_line(&ctx, &ExtraBraking::full_service(|_| 0.3)).unwrap();
    assert!(strong.iter().all(|x| x.kind != DescentWithAirBrake));
    let weak = check_line(&ctx, &ExtraBraking::full_service(|_| 0.005)).unwrap();
    let both: Vec<_> = weak
        .iter()
        .filter(|x| x.condition == RailCondition::Dry && x.kind == DescentWithAirBrake)
        .collect();
    assert_eq!(both.len(), 1);
    assert!(both[0].stretch.start_m > 20_470.0 && both[0].stretch.end_m < 25_230.0);
    // A gentle line gives no warning at all on dry rail.
    let flat = on_line(&[(0.0, 1.0)], 20_000.0);
    let ctx = ControlContext::new(&flat, &d);
    assert!(check_line(&ctx, &ExtraBraking::none())
        .unwrap()
        .iter()
        .all(|x| x.condition != RailCondition::Dry));
}

/// The heavy-haul preset's +6 ‰ climb (km 23.3–24.3): one train entering at 68 km/h under snow,
/// at the worst actual adhesion 0.8·μ0 with full traction, stays above the minimum speed.
#[test]
fn the_heavy_haul_climb_is_carried_over_under_snow() {
    let mut s = paper();
    s.track = SyntheticSpec::preset(Preset::HeavyHaul).build().unwrap();
    let d = ControlDesign::new(&s, RailCondition::Snow).unwrap();
    let ctx = ControlContext::new(&s, &d);
    let mu = d.mu0 * s.adhesion.actual_min_factor;
    let (mut x, mut v) = (22_000.0, kmh_to_mps(68.0));
    let mut v_min = v;
    let dt = 0.1;
    while x < 24_600.0 + 700.0 {
        let passive = ctx.passive_accel(x, v).unwrap();
        let hold = (kmh_to_mps(68.0) - v) * 0.05 - passive;
        let u = hold.min(ctx.limits(mu, v).u_max);
        v += (u + passive) * dt;
        x += v * dt;
        v_min = v_min.min(v);
    }
    let v_min_kmh = v_min * 3.6;
    assert!(v_min_kmh > super::MIN_CLIMB_SPEED_KMH, "{v_min_kmh} km/h");
    assert!(
        v_min_kmh < 66.0,
        "the climb should slow the train: {v_min_kmh} km/h"
    );
}
