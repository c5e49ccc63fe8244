//! The adaptive design with preview on `scenarios/changing-adhesion.toml`: followers
//! switch before their locomotive enters a zone the trains ahead reported (and after it without
//! the preview); the design set's thresholds; the preview board's rules; and the issue's
//! targets for the Tube-MPC at ρ = 1.

use heavyhaul::adhesion::{Evidence, RailCondition};
use heavyhaul::adhesion::{PreviewBoard, PreviewReport as Report};
use heavyhaul::control::design::DesignSet;
use heavyhaul::control::{ControlDesign, ControllerKind};
use heavyhaul::experiments::adhesion_study::{run_study, worst_condition, AdhesionStudy, Way};
use heavyhaul::scenario::Scenario;
use heavyhaul::sim::{run, Overrides, RunResult};
use std::sync::OnceLock;

use crate::common::load;

fn changing() -> Scenario {
    load("changing-adhesion.toml")
}

/// The study of the scenario (Tube-MPC, ρ = 1), run once for every test that checks it or one
/// of its three runs (each a 1200 s run of the platoon).
fn study() -> &'static AdhesionStudy {
    static STUDY: OnceLock<AdhesionStudy> = OnceLock::new();
    STUDY.get_or_init(|| run_study(&changing(), ControllerKind::TubeMpc, 1.0).unwrap())
}

/// The scenario's own run of `s` (`Overrides::default()`), taken from the study: checked to be
/// the study's run of `way`, the same scenario under the same specification.
fn studied_run(way: Way, s: &Scenario) -> &'static RunResult {
    assert_eq!(
        *s,
        way.scenario(&changing()),
        "{way:?}: not the study's scenario"
    );
    let own = Overrides::default().run_spec(s).unwrap();
    let studied = Overrides {
        controller: Some(ControllerKind::TubeMpc),
        rho: Some(1.0),
        ..Overrides::default()
    }
    .run_spec(s)
    .unwrap();
    assert_eq!(own, studied, "{way:?}: not the study's specification");
    let (_, r, _) = study().runs.iter().find(|(w, _, _)| *w == way).unwrap();
    r
}

/// The adaptive design's scenario, with or without the preview.
fn adaptive(preview: bool) -> Scenario {
    let mut s = Way::AdaptivePreview.scenario(&changing());
    s.adaptation.preview = preview;
    s
}

/// The snow zone is the second; (lead s, reported ahead) of each follower's entry into it.
fn snow_entries(r: &RunResult) -> Vec<(Option<f64>, bool, f64)> {
    r.adaptation[1..]
        .iter()
        .map(|a| {
            let e = a
                .entries
                .iter()
                .find(|e| e.zone == 2)
                .expect("every follower enters it");
            (e.lead_s, e.reported_ahead, e.time_s)
        })
        .collect()
}

#[test]
fn followers_switch_before_entering_a_zone_the_leader_reported() {
    let r = studied_run(Way::AdaptivePreview, &adaptive(true));
    let leader_snow = r.adaptation[0]
        .switches
        .iter()
        .find(|s| s.to == RailCondition::Snow)
        .expect("the leader meets the snow and reports it")
        .time_s;
    for (n, (lead, reported, entry_s)) in snow_entries(r).into_iter().enumerate() {
        let train = n + 2;
        assert!(
            entry_s > leader_snow,
            "train {train} enters after the leader's report"
        );
        assert!(
            reported,
            "train {train}: the zone was reported before its entry"
        );
        let lead = lead.expect("on a fit design at or before the entry");
        assert!(
            lead > 0.0,
            "train {train} switched {lead} s before entering: must be > 0"
        );
        let entry = r.adaptation[n + 1]
            .entries
            .iter()
            .find(|e| e.zone == 2)
            .unwrap();
        assert!(
            entry.lead_m.unwrap() > 0.0,
            "and before its locomotive got there"
        );
    }
}

#[test]
fn without_the_preview_followers_switch_only_after_entering() {
    let s = adaptive(false);
    let r = run(&s, Overrides::default().run_spec(&s).unwrap()).unwrap();
    for (n, (lead, _, _)) in snow_entries(&r).into_iter().enumerate() {
        let lead = lead.expect("the train's own saturation switches it inside the zone");
        assert!(lead < 0.0, "train {}: lead {lead} s", n + 2);
    }
}

#[test]
fn the_design_set_switches_at_the_lower_edge_of_each_designs_range() {
    let s = changing();
    let set = DesignSet::new(|c| ControlDesign::new(&s, c)).unwrap();
    let f = s.adhesion.actual_min_factor;
    let mu0 = |c| s.adhesion.mu0(c);
    use RailCondition::*;
    assert_eq!(set.condition_for(f * mu0(Dry), f), Dry);
    assert_eq!(set.condition_for(f * mu0(Dry) - 1e-9, f), Wet);
    assert_eq!(set.condition_for(f * mu0(Wet), f), Wet);
    assert_eq!(set.condition_for(f * mu0(Wet) - 1e-9, f), Snow);
    assert_eq!(
        set.condition_for(0.0, f),
        Snow,
        "below every range: the poorest"
    );
    assert_eq!(set.poorer(Dry, Wet), Wet);
    assert_eq!(set.poorer(Snow, Wet), Snow);
    assert_eq!(worst_condition(&s), Snow);
}

fn report(position_m: f64, mu: f64, evidence: Evidence) -> Report {
    Report {
        position_m,
        mu,
        evidence,
        train: 1,
        time_s: 0.0,
    }
}

#[test]
fn the_board_falls_with_any_report_and_rises_only_with_evidence() {
    let mut b = PreviewBoard::new(0.0, 10_000.0);
    assert!(b.poorest(0.0, 10_000.0).is_none());
    b.report(report(5020.0, 0.09, Evidence::Limit));
    b.report(report(5030.0, 0.25, Evidence::Prior));
    assert_eq!(
        b.poorest(5000.0, 5049.0).unwrap().mu,
        0.09,
        "a drift up is not news"
    );
    b.report(report(5040.0, 0.20, Evidence::Floor));
    assert_eq!(
        b.poorest(5000.0, 5049.0).unwrap().mu,
        0.20,
        "a carried force is"
    );
    b.report(report(5010.0, 0.08, Evidence::Prior));
    assert_eq!(
        b.poorest(5000.0, 5049.0).unwrap().mu,
        0.08,
        "any lower report counts"
    );
    // The range covers its cells and no other.
    b.report(report(7000.0, 0.05, Evidence::Limit));
    assert_eq!(b.poorest(4000.0, 6999.0).unwrap().mu, 0.08);
    assert_eq!(b.poorest(4000.0, 7000.0).unwrap().mu, 0.05);
    b.report(report(-5.0, 0.01, Evidence::Limit));
    assert_eq!(b.poorest(0.0, 100.0), None, "off the line: ignored");
}

#[test]
fn adaptive_preview_meets_the_issues_targets() {
    let study = study();
    let row = |w: Way| study.rows.iter().find(|r| r.way == w).unwrap();
    let adaptive = row(Way::AdaptivePreview);
    assert_eq!(adaptive.safety_violations, 0);
    assert_eq!(adaptive.speed_tube_violations, 0);
    // Probing costs tracking (it keeps followers off designs the rail has not proved: 0.67 of
    // the worst case before it, while they ran on the dry design through the unreported wet
    // zone), but the adaptive design still tracks better than the worst case.
    assert_eq!(adaptive.steps_richer_than_rail, 0);
    assert!(adaptive.probes > 0 && adaptive.probe_slips > 0);
    assert!(
        adaptive.spacing_error_vs_worst_case <= 0.9,
        "mean spacing error {} of the worst case's",
        adaptive.spacing_error_vs_worst_case
    );
    // The fixed dry design shows what goes wrong.
    let dry = row(Way::FixedRunCondition);
    assert!(dry.speed_tube_violations > 0 && dry.steps_richer_than_rail > 0);
}

#[test]
fn in_a_run_every_slip_leaves_the_estimate_within_its_bound() {
    // The fixed dry design slips on the snow climb: there the estimate must read the rail.
    let s = Way::FixedRunCondition.scenario(&changing());
    let r = studied_run(Way::FixedRunCondition, &s);
    let eps = s.adaptation.force_error_fraction;
    let mass_t = s.train.mass_kg() / 1000.0;
    let mut slips = 0;
    for row in &r.rows {
        let commanded_kn = row.u_commanded_mps2.abs() * mass_t;
        let held = (row.force_kn.abs() - commanded_kn).abs() > 1e-6;
        if held && (row.force_kn.abs() - row.adhesion_limit_kn).abs() < 1e-6 {
            slips += 1;
            let bound = eps / (1.0 - eps) * row.mu_estimate;
            assert!(
                row.mu_estimate - row.mu_actual <= bound + 1e-12,
                "train {} at {} s: μ̂ {} μ′ {}",
                row.train,
                row.time_s,
                row.mu_estimate,
                row.mu_actual
            );
        }
    }
    assert!(
        slips > 100,
        "the dry design must slip on snow ({slips} slips)"
    );
}

#[test]
fn over_fifty_seeds_no_follower_plans_on_a_design_richer_than_its_rail() {
    use rayon::prelude::*;
    let s = adaptive(true);
    let base = s.seed;
    let results: Vec<(u64, u64, usize, u64)> = (0..50u64)
        .into_par_iter()
        .map(|i| {
            let spec = Overrides {
                seed: Some(base + i),
                ..Overrides::default()
            }
            .run_spec(&s)
            .unwrap();
            let r = run(&s, spec).unwrap();
            let richer = r.adaptation[1..]
                .iter()
                .map(|a| a.steps_richer_than_rail)
                .sum();
            let m = heavyhaul::metrics::compute(&r, s.metrics.steady_state_start_s);
            let limit = r.rows.iter().filter(|x| x.speed_limit_violation).count();
            let tube = m
                .followers
                .iter()
                .filter(|f| f.speed_tube_violation_rate > 0.0);
            (
                base + i,
                richer,
                m.safety_violations + limit,
                tube.count() as u64,
            )
        })
        .collect();
    for (seed, richer, violations, tube) in results {
        assert_eq!(
            richer, 0,
            "seed {seed}: follower steps richer than the rail"
        );
        assert_eq!(
            violations, 0,
            "seed {seed}: safety or speed-limit violations"
        );
        assert_eq!(tube, 0, "seed {seed}: followers with speed-tube violations");
    }
}
