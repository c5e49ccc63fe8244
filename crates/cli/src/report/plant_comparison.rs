//! `reproduce --plant multi_mass`: report.md's section comparing each controller on the rigid
//! and the multi-mass plant at ρ = 1: tracking errors, the steps that left the tube,
//! coupler-force extremes and the steps over the coupler limit.

use heavyhaul::experiments::study::{Study, StudyRun};
use heavyhaul::metrics::Metrics;
use std::fmt::Write;

/// Follower-steps in the window with the spacing or speed error outside the tube.
fn tube_leaving_steps(m: &Metrics) -> usize {
    let n = m.window.samples_per_train as f64;
    m.followers
        .iter()
        .map(|f| {
            (f.spacing_tube_violation_rate
                .max(f.speed_tube_violation_rate)
                * n)
                .round() as usize
        })
        .sum()
}

/// "max kN (train, vehicle)" of the largest tension or compression over the trains.
fn extreme(m: &Metrics, compression: bool) -> String {
    let pick = |c: &heavyhaul::metrics::CouplerMetrics| {
        if compression {
            (c.max_compression_kn, c.max_compression_index)
        } else {
            (c.max_tension_kn, c.max_tension_index)
        }
    };
    m.couplers
        .iter()
        .map(|c| (pick(c), c.train))
        .max_by(|a, b| a.0 .0.total_cmp(&b.0 .0))
        .map_or("—".into(), |((kn, at), train)| {
            format!("{kn:.0} ({train}, {at})")
        })
}

fn row(s: &mut String, plant: &str, r: &StudyRun) {
    let m = &r.metrics;
    let e = &m.leader_referenced;
    let tube = if r.controller == heavyhaul::ControllerKind::TubeMpc {
        tube_leaving_steps(m).to_string()
    } else {
        "—".into()
    };
    let over = if m.couplers.is_empty() {
        "—".into()
    } else {
        m.couplers
            .iter()
            .map(|c| c.coupler_over_limit_steps)
            .sum::<usize>()
            .to_string()
    };
    let _ = writeln!(
        s,
        "| {} | {} | {plant} | {:.4} | {:.3} | {:.3} | {tube} | {} | {} | {over} | {} | {} |",
        r.controller.name(),
        r.condition.name(),
        e.max_speed_error_mps,
        e.max_spacing_error_m,
        e.mean_spacing_error_m,
        extreme(m, false),
        extreme(m, true),
        m.safety_violations,
        m.solver_fallbacks,
    );
}

/// The section: every (controller, condition) at ρ = 1 on both plants.
pub fn section(rigid: &Study, multi_mass: &Study) -> String {
    let mut s = String::from(
        "\n## In-train forces: rigid and multi-mass plant (ρ = 1)\n\n\
         The controllers plan on the train-level model on both plants; the multi-mass plant \
         (draft-gear couplings, `[plant] model = \"multi_mass\"`) is a mismatch the tube's \
         disturbance bound does not cover. Leader-referenced errors over the window; coupler \
         forces over the whole run, as the largest over the trains with (train, vehicle ahead of \
         the coupler).\n\n\
         | controller | condition | plant | max abs dv (m/s) | max abs ds (m) | mean abs ds (m) | \
         tube-leaving steps | max tension (kN) | max compression (kN) | over-limit steps | \
         safety violations | fallbacks |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for m in &multi_mass.runs {
        if let Some(r) = rigid.get(m.controller, m.condition, 1.0) {
            row(&mut s, "rigid", r);
        }
        row(&mut s, "multi-mass", m);
    }
    let limit = multi_mass
        .runs
        .iter()
        .flat_map(|r| r.metrics.couplers.first())
        .map(|c| c.coupler_force_limit_kn)
        .next();
    let over: Vec<String> = multi_mass
        .runs
        .iter()
        .filter(|r| {
            r.metrics
                .couplers
                .iter()
                .any(|c| c.coupler_over_limit_steps > 0)
        })
        .map(|r| format!("{} {}", r.controller.name(), r.condition.name()))
        .collect();
    if let Some(limit) = limit {
        let verdict = if over.is_empty() {
            "no controller exceeded it".to_string()
        } else {
            format!("exceeded by: {}", over.join(", "))
        };
        let _ = writeln!(s, "\nCoupler force limit {limit:.0} kN: {verdict}.");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use heavyhaul::adhesion::RailCondition;
    use heavyhaul::experiments::study::{run_study, StudyConfig};
    use heavyhaul::scenario::PlantModel;
    use heavyhaul::sim::Overrides;
    use heavyhaul::ControllerKind;

    fn study(s: &heavyhaul::Scenario) -> Study {
        let cfg = StudyConfig {
            conditions: vec![RailCondition::Dry],
            rhos: vec![1.0],
            controllers: vec![ControllerKind::Pid, ControllerKind::TubeMpc],
            overrides: Overrides {
                steps: Some(40),
                ..Overrides::default()
            },
            record_timing: false,
            ..Default::default()
        };
        run_study(s, cfg).unwrap()
    }

    /// Both plants per controller; a limit below the cruise's pull is reported as exceeded.
    #[test]
    fn both_plants_side_by_side_and_the_limit_named() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/paper.toml");
        let rigid_scenario = heavyhaul::scenario::load(path.as_ref()).unwrap();
        let mut chains = rigid_scenario.clone();
        chains.plant.model = PlantModel::MultiMass;
        chains.plant.coupler_force_limit_kn = 100.0;
        let text = section(&study(&rigid_scenario), &study(&chains));
        assert_eq!(text.matches("| rigid |").count(), 2, "{text}");
        assert_eq!(text.matches("| multi-mass |").count(), 2, "{text}");
        assert!(
            text.contains("Coupler force limit 100 kN: exceeded by: pid dry, tube-mpc dry"),
            "{text}"
        );
        // The rigid rows have no coupler forces.
        let rigid_row = text.lines().find(|l| l.contains("| rigid |")).unwrap();
        assert!(rigid_row.contains("| — | — | — |"), "{rigid_row}");
    }
}
