//! The closed-loop runs of the study give the same metrics with either solver backend, to 1e-6 in
//! SI units: errors and spacings in m and m/s, forces as specific force (m/s², the unit of the
//! control input the solvers return), tube excursions in m and m/s. (A force in kN multiplies the
//! input by the 5584 t mass: the backends' 1e-7 agreement on inputs is ~1 N there.)

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::metrics::{compute, Metrics};
use heavyhaul::sim::run;
use heavyhaul::solver::Backend;
use rayon::prelude::*;

use crate::common::{paper, steps_spec};

fn metrics(backend: Backend, c: ControllerKind, cond: RailCondition, rho: f64) -> Metrics {
    let mut s = paper();
    s.control.solver = backend;
    let mut spec = steps_spec(&s, c, cond, 400);
    spec.rho = rho;
    compute(&run(&s, spec).unwrap(), s.metrics.steady_state_start_s)
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-6,
        "{what}: {a} vs {b} (difference {:.2e})",
        (a - b).abs()
    );
}

/// kN of the default train → m/s².
fn specific(kn: f64) -> f64 {
    kn * 1000.0 / 5_584_000.0
}

#[test]
fn both_backends_give_the_same_closed_loop_metrics() {
    let mut cases: Vec<(RailCondition, ControllerKind, f64)> = Vec::new();
    for cond in RailCondition::ALL {
        for c in [ControllerKind::TubeMpc, ControllerKind::Mpc] {
            cases.push((cond, c, 1.0));
        }
    }
    cases.push((RailCondition::Snow, ControllerKind::TubeMpc, 1.5));
    cases.push((RailCondition::Dry, ControllerKind::RpiTubeMpc, 1.0));
    // The 16 runs (Clarabel's the long ones) are independent: on every core at once.
    let pairs: Vec<(Metrics, Metrics)> = cases
        .par_iter()
        .map(|&(cond, c, rho)| {
            rayon::join(
                || metrics(Backend::Clarabel, c, cond, rho),
                || metrics(Backend::Fast, c, cond, rho),
            )
        })
        .collect();
    for (&(cond, c, rho), (a, b)) in cases.iter().zip(pairs) {
        let tag = format!("{c} {cond} rho {rho}");
        for (x, y, what) in [
            (
                a.leader_referenced.max_speed_error_mps,
                b.leader_referenced.max_speed_error_mps,
                "lr max speed",
            ),
            (
                a.leader_referenced.mean_speed_error_mps,
                b.leader_referenced.mean_speed_error_mps,
                "lr mean speed",
            ),
            (
                a.leader_referenced.max_spacing_error_m,
                b.leader_referenced.max_spacing_error_m,
                "lr max spacing",
            ),
            (
                a.leader_referenced.mean_spacing_error_m,
                b.leader_referenced.mean_spacing_error_m,
                "lr mean spacing",
            ),
            (
                a.adjacent.max_speed_error_mps,
                b.adjacent.max_speed_error_mps,
                "adj max speed",
            ),
            (
                a.adjacent.max_spacing_error_m,
                b.adjacent.max_spacing_error_m,
                "adj max spacing",
            ),
            (a.min_spacing_m, b.min_spacing_m, "min spacing"),
            (
                specific(a.max_traction_kn),
                specific(b.max_traction_kn),
                "max traction",
            ),
            (
                specific(a.max_braking_kn),
                specific(b.max_braking_kn),
                "max braking",
            ),
        ] {
            close(x, y, &format!("{tag} {what}"));
        }
        for (fa, fb) in a.followers.iter().zip(&b.followers) {
            let (vb, sb) = (a.tube_bound_speed_mps, a.tube_bound_spacing_m);
            close(
                fa.max_speed_tube_ratio * vb,
                fb.max_speed_tube_ratio * vb,
                &format!("{tag} train {} max |v~|", fa.train),
            );
            close(
                fa.max_spacing_tube_ratio * sb,
                fb.max_spacing_tube_ratio * sb,
                &format!("{tag} train {} max |s~|", fa.train),
            );
            assert_eq!(
                fa.speed_tube_violation_rate, fb.speed_tube_violation_rate,
                "{tag}"
            );
        }
        assert_eq!((a.solver_fallbacks, b.solver_fallbacks), (0, 0), "{tag}");
        assert_eq!(a.safety_violations, b.safety_violations, "{tag}");
    }
}
