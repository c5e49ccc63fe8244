//! `heavyhaul adhesion-study`: a scenario with rail-condition zones run three ways (fixed design
//! of the run's condition, fixed worst-case design, adaptive with preview) into one
//! table (`adhesion_study.csv`, `adhesion_study.md`, `adhesion_study.json`) and one figure.

use anyhow::{Context, Result};
use heavyhaul::control::ControllerKind;
use heavyhaul::experiments::adhesion_study::{run_study, AdhesionStudy, Way, WayRow};
use heavyhaul::output::write_atomic;
use heavyhaul::sim::RunResult;
use heavyhaul::Scenario;
use heavyhaul_plot::{render, Band, Figure, Panel, Series};
use std::fmt::Write as _;
use std::path::Path;

pub fn adhesion_study(path: &Path, controller: ControllerKind, rho: f64, out: &Path) -> Result<()> {
    let s = super::commands::load(path)?;
    super::commands::check_consistency(path, &s)?;
    let study = run_study(&s, controller, rho)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let write = |name: &str, bytes: &[u8]| {
        let p = out.join(name);
        write_atomic(&p, bytes).with_context(|| format!("writing {}", p.display()))
    };
    write("adhesion_study.csv", &csv(&study.rows)?)?;
    let mut md = markdown(&study, path, controller, rho);
    md.push_str(&design_timing(&s)?);
    write("adhesion_study.md", md.as_bytes())?;
    let per_train: Vec<_> = study
        .runs
        .iter()
        .map(|(w, r, _)| (w.name(), &r.adaptation))
        .collect();
    let json = serde_json::json!({ "rows": study.rows, "per_train": per_train });
    write("adhesion_study.json", &serde_json::to_vec_pretty(&json)?)?;
    render(&figure(&study, &s), &out.join("adhesion_study"))?;
    print!("{md}");
    println!(
        "wrote {0}/adhesion_study.csv, .md, .json, .png and .svg",
        out.display()
    );
    Ok(())
}

/// How long one offline design takes (median of 5 per condition): why the designs are
/// precomputed per run rather than computed online at each switch.
fn design_timing(s: &Scenario) -> Result<String> {
    let mut times = Vec::new();
    for c in heavyhaul::RailCondition::ALL {
        for _ in 0..5 {
            let t = std::time::Instant::now();
            heavyhaul::control::ControlDesign::new(s, c)?;
            times.push(t.elapsed().as_secs_f64());
        }
    }
    times.sort_by(f64::total_cmp);
    Ok(format!(
        "\nOne offline design (η, tube, tightened sets, terminal ingredients) takes {:.2} ms \
         (median of {} on this machine): the three are computed once per run and switched.\n",
        1e3 * times[times.len() / 2],
        times.len()
    ))
}

fn csv(rows: &[WayRow]) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "way",
        "design_condition",
        "safety_violations",
        "speed_tube_violations",
        "max_speed_tube_ratio",
        "mean_spacing_error_m",
        "max_spacing_error_m",
        "mean_speed_error_mps",
        "spacing_error_vs_worst_case",
        "design_switches",
        "softened_after_switch_steps",
        "estimate_mean_abs_error",
        "min_follower_lead_s",
        "unreported_entries",
        "steps_richer_than_rail",
        "leader_steps_richer_than_rail",
        "probes",
        "probe_slips",
        "violations_near_zone_changes",
        "leader_distance_m",
        "min_speed_mps",
    ])?;
    for r in rows {
        w.write_record([
            r.way.name().to_string(),
            r.design_condition
                .map_or("adaptive".into(), |c| c.name().into()),
            r.safety_violations.to_string(),
            r.speed_tube_violations.to_string(),
            r.max_speed_tube_ratio.to_string(),
            r.mean_spacing_error_m.to_string(),
            r.max_spacing_error_m.to_string(),
            r.mean_speed_error_mps.to_string(),
            r.spacing_error_vs_worst_case.to_string(),
            r.design_switches.to_string(),
            r.softened_after_switch_steps.to_string(),
            r.estimate_mean_abs_error.to_string(),
            r.min_follower_lead_s
                .map_or(String::new(), |x| x.to_string()),
            r.unreported_entries.to_string(),
            r.steps_richer_than_rail.to_string(),
            r.leader_steps_richer_than_rail.to_string(),
            r.probes.to_string(),
            r.probe_slips.to_string(),
            r.violations_near_zone_changes.to_string(),
            r.leader_distance_m.to_string(),
            r.min_speed_mps.to_string(),
        ])?;
    }
    Ok(w.into_inner()?)
}

fn markdown(study: &AdhesionStudy, path: &Path, controller: ControllerKind, rho: f64) -> String {
    let mut m = format!(
        "# Changing adhesion: {} ({}, rho = {rho})\n\n\
         | way | design | safety viol. | speed-tube viol. | max ṽ/bound | mean \\|Δs\\| m | max \\|Δs\\| m | vs worst case | switches | softened after switch | mean \\|μ̂−μ′\\| | least lead s (reported zones) | unreported entries | steps richer than rail (leader) | probes (slipped) | viol. near zone changes | leader distance km | least speed km/h |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        path.display(),
        controller.label()
    );
    for r in &study.rows {
        let lead = match r.min_follower_lead_s {
            None => "–".to_string(),
            Some(x) if x.is_finite() => format!("{x:.1}"),
            Some(_) => "never".to_string(),
        };
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {:.2} | {:.3} | {:.2} | {:.2} | {} | {} | {:.4} | {lead} | {} | {} ({}) | {} ({}) | {} | {:.2} | {:.1} |",
            r.way.name(),
            r.design_condition.map_or("adaptive", |c| c.name()),
            r.safety_violations,
            r.speed_tube_violations,
            r.max_speed_tube_ratio,
            r.mean_spacing_error_m,
            r.max_spacing_error_m,
            r.spacing_error_vs_worst_case,
            r.design_switches,
            r.softened_after_switch_steps,
            r.estimate_mean_abs_error,
            r.unreported_entries,
            r.steps_richer_than_rail,
            r.leader_steps_richer_than_rail,
            r.probes,
            r.probe_slips,
            r.violations_near_zone_changes,
            r.leader_distance_m / 1000.0,
            r.min_speed_mps * 3.6,
        );
    }
    m.push_str(&per_train(study));
    m.push_str(
        "\nLead: how long before its locomotive entered a zone a follower already planned on a \
         design fit for it (negative: after; never: not while in the zone), over the entries \
         into zones the trains ahead had already reported; a zone where no train reached the \
         rail's limit is never reported (unreported entries). Steps richer than rail: follower \
         steps on a design richer than the rail under the locomotive needs (the leader's, which \
         meets every stretch first, in brackets). Probes: adhesion tests of every train's \
         probing axle, once per 50 m of line (docs/adhesion-zones.md), and how many slipped.\n",
    );
    m
}

/// Per train of every way: steps in each design, switches, the estimate's error, violations
/// near zone changes, and each zone entry's lead.
fn per_train(study: &AdhesionStudy) -> String {
    let mut m = String::from(
        "\n| way | train | steps dry/wet/snow | switches | steps richer than rail | mean \\|μ̂−μ′\\| | max μ̂−μ′ | viol. near zone changes (safety, speed tube) | zone entries: lead s (reported ahead) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for (way, r, _) in &study.runs {
        for a in &r.adaptation {
            let entries: Vec<String> = a
                .entries
                .iter()
                .map(|e| {
                    let lead = e.lead_s.map_or("–".into(), |x| format!("{x:.1}"));
                    let seen = if e.reported_ahead { "yes" } else { "no" };
                    format!("zone {}: {lead} ({seen})", e.zone)
                })
                .collect();
            let [d, w, sn] = a.steps_in_design;
            let _ = writeln!(
                m,
                "| {} | {} | {d}/{w}/{sn} | {} | {} | {:.4} | {:.4} | {}, {} | {} |",
                way.name(),
                a.train,
                a.switches.len(),
                a.steps_richer_than_rail,
                a.estimate_mean_abs_error,
                a.estimate_max_overestimate,
                a.safety_violations_near_zone_changes,
                a.speed_tube_violations_near_zone_changes,
                entries.join("; ")
            );
        }
    }
    m
}

/// Three panels against time: the last follower's spacing error for every way; train 2's μ′
/// and μ̂ in the adaptive run; each train's design (as its μ0) in the adaptive run.
fn figure(study: &AdhesionStudy, s: &Scenario) -> Figure {
    let colors = [1usize, 3, 0];
    let last = s.platoon.trains;
    let mut p1 = Panel::new(
        format!("Train {last}: leader-referenced spacing error"),
        "time [s]",
        "Δs [m]",
    );
    for (k, (way, r, _)) in study.runs.iter().enumerate() {
        let pts = train_series(r, last, |row| row.delta_s_m);
        p1 = p1.with_series(Series::line(way.name(), pts).color(colors[k % 3]));
    }
    let adaptive = study
        .runs
        .iter()
        .find(|(w, _, _)| *w == Way::AdaptivePreview);
    let mut p2 = Panel::new("Train 2 (adaptive): adhesion", "time [s]", "μ");
    let mut p3 = Panel::new("Adaptive: design of each train (its μ0)", "time [s]", "μ0");
    if let Some((_, r, _)) = adaptive {
        p2 = p2
            .with_series(Series::line("μ′ (true)", train_series(r, 2, |x| x.mu_actual)).color(0))
            .with_series(
                Series::line("μ̂ (estimate)", train_series(r, 2, |x| x.mu_estimate)).color(3),
            );
        for i in 1..=last {
            let pts = train_series(r, i, |x| design_mu0(s, x.design));
            p3 = p3.with_series(Series::line(format!("train {i}"), pts).color(i - 1));
        }
        p2 = shade_zones(p2, r, s);
    }
    Figure::new("Changing adhesion: three designs", 1)
        .with_panel_size(1100, 330)
        .with_panel(p1)
        .with_panel(p2)
        .with_panel(p3)
}

fn train_series(
    r: &RunResult,
    train: usize,
    f: impl Fn(&heavyhaul::sim::record::Row) -> f64,
) -> Vec<(f64, f64)> {
    r.rows
        .iter()
        .filter(|x| x.train == train)
        .map(|x| (x.time_s, f(x)))
        .collect()
}

fn design_mu0(s: &Scenario, design: Option<heavyhaul::RailCondition>) -> f64 {
    design.map_or(f64::NAN, |c| s.adhesion.mu0(c))
}

/// Shades the times train 2's locomotive is in a zone.
fn shade_zones(mut p: Panel, r: &RunResult, s: &Scenario) -> Panel {
    let top = s
        .adhesion
        .curves
        .iter()
        .map(|k| k.peak().1)
        .fold(0.0, f64::max);
    let two = r.rows.iter().filter(|x| x.train == 2);
    let inside: Vec<(f64, bool)> = two
        .map(|x| {
            let z = heavyhaul::adhesion::zone_at(&s.adhesion.zones, x.position_m, x.time_s);
            (x.time_s, z.is_some())
        })
        .collect();
    let mut start = None;
    let mut first = true;
    for (k, &(t, on)) in inside.iter().enumerate() {
        let end = k + 1 == inside.len();
        match (start, on) {
            (None, true) => start = Some(t),
            (Some(a), false) => {
                let name = if first { "train 2 in a zone" } else { "" };
                p = p.with_band(
                    Band::new(name, vec![(a, 0.0), (t, 0.0)], vec![(a, top), (t, top)]).color(6),
                );
                first = false;
                start = None;
            }
            _ => {}
        }
        if end {
            if let Some(a) = start {
                p = p.with_band(
                    Band::new("", vec![(a, 0.0), (t, 0.0)], vec![(a, top), (t, top)]).color(6),
                );
            }
        }
    }
    p
}
