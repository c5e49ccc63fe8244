//! Rare-event risk on the paper's scenario: the margin is the event, the innovations are the
//! model's, and where the event is frequent (short runs at ρ = 22) subset simulation agrees
//! with crude Monte Carlo within their intervals. The closed-form cases are the subset
//! simulation's unit tests.

use heavyhaul::control::ControllerKind;
use heavyhaul::experiments::risk::{self, RiskConfig, RiskEvent, SubsetSettings};
use heavyhaul::sim::{run, Overrides, RunSpec};
use rayon::prelude::*;

use crate::common::paper;

/// Tube-MPC on dry rail, 60 steps, ρ = 22: a safety breach in about 3 % of the runs.
fn frequent() -> RunSpec {
    Overrides {
        controller: Some(ControllerKind::TubeMpc),
        rho: Some(22.0),
        steps: Some(60),
        ..Overrides::default()
    }
    .run_spec(&paper())
    .unwrap()
}

fn config(settings: SubsetSettings) -> RiskConfig {
    RiskConfig {
        settings,
        ..RiskConfig::default()
    }
}

#[test]
fn the_margin_is_at_most_zero_exactly_in_the_runs_that_breach_the_safety_spacing() {
    let s = paper();
    let base = frequent();
    let (mut breached, mut kept) = (0, 0);
    for i in 0..60 {
        let r = run(
            &s,
            RunSpec {
                seed: base.seed + i,
                ..base
            },
        )
        .unwrap();
        let margin = RiskEvent::Safety.margin(&r).unwrap();
        let violated = r.rows.iter().any(|x| x.safety_violation);
        assert_eq!(
            margin < 0.0,
            violated,
            "seed {}: margin {margin}",
            base.seed + i
        );
        if violated {
            breached += 1;
        } else {
            kept += 1;
        }
    }
    assert!(breached > 0 && kept > 0, "{breached} breached, {kept} kept");
}

#[test]
fn subset_simulation_agrees_with_crude_monte_carlo_where_the_event_is_frequent() {
    let s = paper();
    let base = frequent();
    let n = 600;
    let hits: usize = (0..n as u64)
        .into_par_iter()
        .map(|i| {
            let r = run(
                &s,
                RunSpec {
                    seed: 7_000 + i,
                    ..base
                },
            )
            .unwrap();
            usize::from(RiskEvent::Safety.margin(&r).unwrap() <= 0.0)
        })
        .sum();
    let crude = hits as f64 / n as f64;
    let crude_se = (crude * (1.0 - crude) / n as f64).sqrt();
    assert!(
        crude >= 1e-3,
        "the comparison needs a frequent event: {crude}"
    );
    let settings = SubsetSettings {
        samples_per_level: 200,
        level_probability: 0.1,
        max_evaluations: 2_000,
        seed: 11,
    };
    let r = risk::estimate(&s, base, RiskEvent::Safety, &config(settings)).unwrap();
    assert!(r.reached);
    let p = r.probability_per_run;
    let se = p * r.cov;
    assert!(
        (p - crude).abs() <= 1.96 * (se * se + crude_se * crude_se).sqrt(),
        "subset {p:.4} ± {se:.4}, crude {crude:.4} ± {crude_se:.4}"
    );
    let km = r.train_km_per_run;
    assert!(r.ci95_low * km <= crude && crude <= r.ci95_high * km);
    assert!(r.runs < n, "it took {} runs", r.runs);
}

#[test]
fn a_scenario_without_randomness_and_a_rigid_coupler_event_are_refused_by_name() {
    let mut s = paper();
    let spec = frequent();
    let settings = SubsetSettings {
        samples_per_level: 20,
        level_probability: 0.1,
        max_evaluations: 100,
        seed: 1,
    };
    let coupler = risk::estimate(&s, spec, RiskEvent::Coupler, &config(settings));
    let msg = coupler.unwrap_err().to_string();
    assert!(msg.contains("multi-mass"), "{msg}");
    s.disturbance.kind = heavyhaul::scenario::DisturbanceKind::None;
    let none = risk::estimate(&s, spec, RiskEvent::Safety, &config(settings));
    let msg = none.unwrap_err().to_string();
    assert!(msg.contains("nothing is random"), "{msg}");
}
