//! One function per subcommand.

use super::Command;
use anyhow::{Context, Result};
use heavyhaul::adhesion::summary::{summarise, SummaryInputs};
use heavyhaul::adhesion::{EtaSpeedRange, Locomotive, RailCondition};
use heavyhaul::output::write_atomic;
use heavyhaul::scenario::{self, Scenario};
use heavyhaul::track::{load::write_track_csv, synthetic};
use heavyhaul::units::kmh_to_mps;
use std::path::Path;

pub fn dispatch(cmd: Command) -> Result<()> {
    match cmd {
        Command::Adhesion { scenario, json } => adhesion(scenario.as_deref(), json),
        Command::Check { file } => check(&file),
        Command::MakeTrack { preset, out } => make_track(&preset, &out),
        Command::Reproduce {
            out,
            scenario,
            jobs,
            conditions,
            steps,
        } => reproduce(&out, &scenario, jobs, conditions, steps),
        Command::Montecarlo {
            scenario,
            runs,
            rho,
            controller,
            condition,
            jobs,
            steps,
            out,
        } => montecarlo(
            &scenario,
            runs,
            rho,
            &controller,
            condition.as_deref(),
            jobs,
            steps,
            out.as_deref(),
        ),
        Command::Bench {
            scenario,
            json,
            quick,
        } => bench(&scenario, json, quick),
        Command::Run {
            scenario,
            controller,
            condition,
            rho,
            seed,
            solver,
            out,
            no_timing,
        } => run(
            &scenario,
            &controller,
            condition.as_deref(),
            rho,
            seed,
            solver.as_deref(),
            &out,
            no_timing,
        ),
    }
}

fn load(path: &Path) -> Result<Scenario> {
    scenario::load(path).map_err(|e| anyhow::Error::new(heavyhaul::error::Error::Input(e)))
}

/// The scenario's cross-field consistency (Theorem 1, tightened sets, initial spacing), as an
/// input error naming the file.
fn check_consistency(path: &Path, s: &Scenario) -> Result<String> {
    heavyhaul::control::design::check_report(s).map_err(|e| match e {
        heavyhaul::error::Error::Inconsistent(msg) => {
            anyhow::Error::new(heavyhaul::error::Error::Input(
                heavyhaul::error::InputError::new(
                    path,
                    heavyhaul::error::Location::File,
                    "",
                    format!("inconsistent settings: {msg}"),
                )
                .into(),
            ))
        }
        other => anyhow::Error::new(other),
    })
}

fn adhesion(scenario: Option<&Path>, json: bool) -> Result<()> {
    let default_loco = Locomotive::ss4b(184.0e3);
    let rows = match scenario {
        Some(p) => {
            let s = load(p)?;
            summarise(&SummaryInputs {
                loco: &s.locomotive,
                mass_kg: s.train.mass_kg(),
                curves: s.adhesion.curves,
                actual_min_factor: s.adhesion.actual_min_factor,
                eta_speed_range: s.adhesion.eta_speed_range,
                cruise_speed_mps: s.leader.cruise_speed_mps,
                global_bound: s.control.input_bound_mps2,
            })
        }
        None => summarise(&SummaryInputs {
            loco: &default_loco,
            mass_kg: 5584.0e3,
            curves: RailCondition::ALL.map(|c| c.default_curve()),
            actual_min_factor: 0.8,
            eta_speed_range: EtaSpeedRange::Full {
                v_lim_mps: kmh_to_mps(80.0),
            },
            cruise_speed_mps: kmh_to_mps(68.0),
            global_bound: 0.1,
        }),
    };
    if json {
        #[derive(serde::Serialize)]
        struct Out<'a> {
            conditions: &'a [heavyhaul::adhesion::summary::ConditionSummary],
        }
        println!("{}", serde_json::to_string(&Out { conditions: &rows })?);
    } else {
        println!(
            "{:<6} {:>14} {:>8} {:>16} {:>12} {:>12} {:>10}",
            "rail", "creep_at_peak", "mu0", "adhesion_force", "U_max", "U_min", "eta"
        );
        println!(
            "{:<6} {:>14} {:>8} {:>16} {:>12} {:>12} {:>10}",
            "", "m/s", "", "kN", "m/s²", "m/s²", "m/s²"
        );
        for r in &rows {
            println!(
                "{:<6} {:>14.4} {:>8.4} {:>16.2} {:>12.5} {:>12.5} {:>10.5}",
                r.name,
                r.creep_speed_at_peak,
                r.mu0,
                r.adhesion_force_kn,
                r.u_max_mps2,
                r.u_min_mps2,
                r.eta_mps2
            );
        }
        println!("(U at the cruise speed; η over the speed range [0, v_lim] unless the scenario says otherwise)");
    }
    Ok(())
}

fn check(file: &Path) -> Result<()> {
    let s = load(file)?;
    let report = check_consistency(file, &s)?;
    println!("{}: ok", file.display());
    print!("{report}");
    Ok(())
}

fn make_track(preset: &str, out: &Path) -> Result<()> {
    let preset = match preset {
        "gentle" => synthetic::Preset::Gentle,
        "harsh" => synthetic::Preset::Harsh,
        other => anyhow::bail!("unknown preset `{other}`; allowed: gentle, harsh"),
    };
    let profile = synthetic::SyntheticSpec::preset(preset).build()?;
    let mut buf = Vec::new();
    write_track_csv(&profile, &mut buf)?;
    write_atomic(out, &buf).with_context(|| format!("writing {}", out.display()))?;
    println!(
        "wrote {} ({} segments, {:.1} km)",
        out.display(),
        profile.segment_count(),
        profile.length_m() / 1000.0
    );
    Ok(())
}

fn bad_arg(flag: &str, msg: String) -> anyhow::Error {
    anyhow::Error::new(heavyhaul::error::Error::Input(
        heavyhaul::error::InputErrors(vec![heavyhaul::error::InputError::new(
            "command line",
            heavyhaul::error::Location::Key(flag.to_string()),
            "",
            msg,
        )]),
    ))
}

#[allow(clippy::too_many_arguments)]
fn run(
    path: &Path,
    controller: &str,
    condition: Option<&str>,
    rho: Option<f64>,
    seed: Option<u64>,
    solver: Option<&str>,
    out: &Path,
    no_timing: bool,
) -> Result<()> {
    let mut s = load(path)?;
    let controller: heavyhaul::control::ControllerKind = controller
        .parse()
        .map_err(|e: String| bad_arg("--controller", e))?;
    let condition = match condition {
        Some(c) => c.parse().map_err(|e: String| bad_arg("--condition", e))?,
        None => s.condition,
    };
    if let Some(r) = rho {
        if !(r.is_finite() && (0.0..=100.0).contains(&r)) {
            return Err(bad_arg(
                "--rho",
                format!("value `{r}` must lie in [0, 100]"),
            ));
        }
    }
    if let Some(b) = solver {
        s.control.solver = b
            .parse()
            .map_err(|e: heavyhaul::solver::Error| bad_arg("--solver", e.to_string()))?;
    }
    check_consistency(path, &s)?;
    let mut spec = heavyhaul::sim::RunSpec::new(controller, condition);
    spec.rho = rho;
    spec.seed = seed;
    spec.record_timing = !no_timing;
    let result = heavyhaul::sim::run(&s, spec)?;
    let metrics = heavyhaul::metrics::compute(&result, s.metrics.steady_state_start_s);
    heavyhaul::output::write_run(out, &result, &metrics)?;
    print!("{}", heavyhaul::output::summary_table(&metrics));
    if !result.events.is_empty() {
        let mut kinds: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
        for e in &result.events {
            *kinds.entry(e.kind.as_str()).or_default() += 1;
        }
        let list: Vec<String> = kinds.iter().map(|(k, n)| format!("{k} ×{n}")).collect();
        eprintln!(
            "events: {} (see {}/events.csv)",
            list.join(", "),
            out.display()
        );
    }
    println!(
        "wrote {}/timeseries.csv, events.csv and {}/metrics.json",
        out.display(),
        out.display()
    );
    Ok(())
}

fn parse_condition(flag: &str, c: &str) -> Result<heavyhaul::adhesion::RailCondition> {
    c.parse().map_err(|e: String| bad_arg(flag, e))
}

fn check_jobs_steps(jobs: Option<usize>, steps: Option<usize>) -> Result<()> {
    if jobs == Some(0) {
        return Err(bad_arg("--jobs", "value `0` must be at least 1".into()));
    }
    if steps == Some(0) {
        return Err(bad_arg("--steps", "value `0` must be at least 1".into()));
    }
    Ok(())
}

fn reproduce(
    out: &Path,
    scenario: &Path,
    jobs: Option<usize>,
    conditions: Option<Vec<String>>,
    steps: Option<usize>,
) -> Result<()> {
    check_jobs_steps(jobs, steps)?;
    let s = load(scenario)?;
    check_consistency(scenario, &s)?;
    if let Some(n) = steps {
        if n > s.steps() {
            return Err(bad_arg(
                "--steps",
                format!(
                    "value `{n}` exceeds the scenario's {} steps (scenario.duration_s)",
                    s.steps()
                ),
            ));
        }
    }
    let mut cfg = heavyhaul::experiments::study::StudyConfig {
        jobs,
        steps,
        progress: crate::progress::terminal_bar(),
        ..Default::default()
    };
    if let Some(list) = conditions {
        cfg.conditions = list
            .iter()
            .map(|c| parse_condition("--conditions", c))
            .collect::<Result<Vec<_>>>()?;
    }
    let study = heavyhaul::experiments::study::run_study(&s, cfg)?;
    let files = crate::report::write_report(&study, &s, out)?;
    println!(
        "{} runs in {:.1} s; wrote {} ({} figures, tables as CSV, results.json)",
        study.runs.len(),
        study.wall_time_s,
        files.report.display(),
        files.figures.len()
    );
    for r in files
        .tables
        .table5
        .iter()
        .filter(|r| r.error_type == "adjacent")
    {
        println!(
            "  {:<5} {:<9} adjacent: max |dv| {:.4} m/s (paper {:.4}), max |ds| {:.4} m (paper {:.4})",
            r.condition, r.controller, r.ours.max_speed_error_mps, r.paper.max_speed_error_mps, r.ours.max_spacing_error_m, r.paper.max_spacing_error_m
        );
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn montecarlo(
    path: &Path,
    runs: usize,
    rho: Option<f64>,
    controller: &str,
    condition: Option<&str>,
    jobs: Option<usize>,
    steps: Option<usize>,
    out: Option<&Path>,
) -> Result<()> {
    check_jobs_steps(jobs, steps)?;
    if runs == 0 {
        return Err(bad_arg("--runs", "value `0` must be at least 1".into()));
    }
    let s = load(path)?;
    check_consistency(path, &s)?;
    let controller: heavyhaul::control::ControllerKind = controller
        .parse()
        .map_err(|e: String| bad_arg("--controller", e))?;
    let condition = match condition {
        Some(c) => parse_condition("--condition", c)?,
        None => s.condition,
    };
    let rho = rho.unwrap_or(s.disturbance.rho);
    if !(rho.is_finite() && (0.0..=100.0).contains(&rho)) {
        return Err(bad_arg(
            "--rho",
            format!("value `{rho}` must lie in [0, 100]"),
        ));
    }
    let cfg = heavyhaul::experiments::montecarlo::CampaignConfig {
        runs,
        controller,
        condition,
        rho,
        steps,
        jobs,
        progress: crate::progress::terminal_bar(),
    };
    let c = heavyhaul::experiments::montecarlo::run_campaign(&s, &cfg)?;
    print!("{}", heavyhaul::experiments::montecarlo::campaign_table(&c));
    if let Some(dir) = out {
        write_atomic(
            &dir.join("montecarlo.json"),
            &serde_json::to_vec_pretty(&c)?,
        )?;
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record([
            "seed",
            "max_speed_error_mps",
            "max_spacing_error_m",
            "min_spacing_m",
            "max_speed_tube_ratio",
            "safety_violations",
            "solver_fallbacks",
        ])?;
        for (seed, m) in c.seeds.iter().zip(&c.metrics) {
            let ratio = m
                .followers
                .iter()
                .map(|f| f.max_speed_tube_ratio)
                .fold(0.0, f64::max);
            w.write_record([
                seed.to_string(),
                m.leader_referenced.max_speed_error_mps.to_string(),
                m.leader_referenced.max_spacing_error_m.to_string(),
                m.min_spacing_m.to_string(),
                ratio.to_string(),
                m.safety_violations.to_string(),
                m.solver_fallbacks.to_string(),
            ])?;
        }
        write_atomic(&dir.join("runs.csv"), &w.into_inner()?)?;
        println!(
            "wrote {}/montecarlo.json and {}/runs.csv",
            dir.display(),
            dir.display()
        );
    }
    Ok(())
}

fn bench(path: &Path, json: bool, quick: bool) -> Result<()> {
    let s = load(path)?;
    check_consistency(path, &s)?;
    let report = crate::bench::run_benchmarks(&s, crate::bench::BenchOptions { quick })?;
    if json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print!("{}", crate::bench::table(&report));
    }
    Ok(())
}
