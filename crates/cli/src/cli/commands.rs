//! One function per subcommand.

use super::Command;
use anyhow::{Context, Result};
use heavyhaul::output::write_atomic;
use heavyhaul::scenario::{self, Scenario};
use heavyhaul::sim::Overrides;
use heavyhaul::track::{synthetic, write_track_csv};
use std::path::Path;

pub fn dispatch(cmd: Command) -> Result<()> {
    match cmd {
        Command::Adhesion { scenario, json } => adhesion(scenario.as_deref(), json),
        Command::Check { file } => check(&file),
        Command::Feasibility {
            scenario,
            condition,
            step_m,
            out,
        } => super::feasibility::feasibility(&scenario, condition.map(Into::into), step_m, &out),
        Command::MakeTrack {
            preset,
            seed,
            reverse,
            out,
        } => make_track(&preset, seed, reverse, &out),
        Command::ImportTrack(args) => super::import_track::run(&args),
        Command::Reproduce {
            out,
            scenario,
            jobs,
            conditions,
            steps,
            plant,
        } => reproduce(&out, &scenario, jobs, conditions, (steps, plant)),
        Command::Montecarlo {
            scenario,
            runs,
            overrides,
            jobs,
            out,
            resume,
            shard,
            no_timing,
        } => super::campaign::montecarlo(
            &scenario,
            super::campaign::CampaignArgs {
                runs,
                overrides: (&overrides).into(),
                jobs,
                shard,
                record_timing: !no_timing,
                resume: resume.is_some(),
            },
            out.as_deref().or(resume.as_deref()),
        ),
        Command::AdhesionStudy {
            scenario,
            controller,
            rho,
            out,
        } => super::adhesion_study::adhesion_study(&scenario, controller.into(), rho, &out),
        Command::Merge { dirs, out } => super::campaign::merge(&dirs, &out),
        Command::Risk {
            scenario,
            event,
            overrides,
            runs,
            per_level,
            jobs,
            shard,
            out,
        } => super::risk::risk(
            &scenario,
            super::risk::RiskArgs {
                event,
                overrides: (&overrides).into(),
                runs,
                per_level,
                jobs,
                shard,
            },
            &out,
        ),
        Command::MergeRisk { dirs, out } => super::risk::merge(&dirs, &out),
        Command::Bench {
            scenario,
            json,
            quick,
        } => bench(&scenario, json, quick),
        Command::Run {
            scenario,
            overrides,
            out,
            no_timing,
        } => run(&scenario, (&overrides).into(), &out, no_timing),
    }
}

pub(super) fn load(path: &Path) -> Result<Scenario> {
    scenario::load(path).map_err(|e| anyhow::Error::new(heavyhaul::error::Error::Input(e)))
}

/// The scenario's cross-field consistency (Theorem 1, tightened sets, initial spacing), as an
/// input error naming the file.
pub(super) fn check_consistency(path: &Path, s: &Scenario) -> Result<String> {
    Ok(heavyhaul::check::consistency_report(s, path)?)
}

fn adhesion(scenario: Option<&Path>, json: bool) -> Result<()> {
    let rows = match scenario {
        Some(p) => heavyhaul::adhesion::summary::for_scenario(&load(p)?),
        None => heavyhaul::adhesion::summary::for_default_configuration(),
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
    print!("{}", heavyhaul::check::check_scenario(&s, file)?.text);
    Ok(())
}

fn make_track(preset: &str, seed: u64, reverse: bool, out: &Path) -> Result<()> {
    let spec = match synthetic::Preset::ALL
        .into_iter()
        .find(|p| p.name() == preset)
    {
        Some(p) => synthetic::SyntheticSpec::preset(p),
        None if preset == "random" => heavyhaul::track::random_line(seed),
        None => {
            anyhow::bail!("unknown preset `{preset}`; allowed: gentle, harsh, heavy-haul, random")
        }
    };
    let profile = spec.build()?;
    let profile = if reverse {
        profile.reversed()?
    } else {
        profile
    };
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

pub(super) fn bad_arg(flag: &str, msg: String) -> anyhow::Error {
    anyhow::Error::new(heavyhaul::error::Error::Input(
        heavyhaul::error::InputErrors(vec![heavyhaul::error::InputError::new(
            "command line",
            heavyhaul::error::Location::Key(flag.to_string()),
            "",
            msg,
        )]),
    ))
}

/// The command line's overrides checked against the scenario, with the flags' names in the
/// messages.
pub(super) fn check_overrides(s: &Scenario, o: &Overrides) -> Result<()> {
    o.validate_as(s, "command line", |field| format!("--{field}"))
        .map_err(|e| anyhow::Error::new(heavyhaul::error::Error::Input(e)))
}

fn run(path: &Path, overrides: Overrides, out: &Path, no_timing: bool) -> Result<()> {
    let s = load(path)?;
    check_overrides(&s, &overrides)?;
    check_consistency(path, &s)?;
    let mut spec = overrides.resolve(&s);
    spec.record_timing = !no_timing;
    let result = heavyhaul::sim::run(&s, spec)?;
    let metrics = heavyhaul::metrics::compute(&result, s.metrics.steady_state_start_s);
    heavyhaul::output::write_run(out, &result, &metrics)?;
    print!("{}", heavyhaul::output::summary_table(&metrics));
    if !result.events.is_empty() {
        let mut kinds: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
        for e in &result.events {
            *kinds.entry(e.kind.name()).or_default() += 1;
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

/// The most worker threads `--jobs` may ask for: each reserves its stack, and a typo of
/// 100000 would otherwise spend minutes starting threads no machine has cores for.
const MAX_JOBS: usize = 1024;

pub(super) fn check_jobs(jobs: Option<usize>) -> Result<()> {
    match jobs {
        Some(0) => Err(bad_arg("--jobs", "value `0` must be at least 1".into())),
        Some(n) if n > MAX_JOBS => Err(bad_arg(
            "--jobs",
            format!(
                "value `{n}` must be at most {MAX_JOBS} (parallel runs, one worker thread each)"
            ),
        )),
        _ => Ok(()),
    }
}

fn reproduce(
    out: &Path,
    scenario: &Path,
    jobs: Option<usize>,
    conditions: Option<Vec<super::ConditionArg>>,
    (steps, plant): (Option<usize>, super::PlantArg),
) -> Result<()> {
    check_jobs(jobs)?;
    let s = load(scenario)?;
    let overrides = Overrides {
        steps,
        ..Overrides::default()
    };
    check_overrides(&s, &overrides)?;
    check_consistency(scenario, &s)?;
    let mut cfg = heavyhaul::experiments::study::StudyConfig {
        jobs,
        overrides,
        progress: crate::progress::terminal_bar(),
        ..Default::default()
    };
    if let Some(list) = conditions {
        cfg.conditions = list.into_iter().map(Into::into).collect();
    }
    let multi_mass_cfg = heavyhaul::experiments::study::StudyConfig {
        rhos: vec![1.0],
        conditions: cfg.conditions.clone(),
        jobs,
        overrides: overrides_again(steps),
        progress: crate::progress::terminal_bar(),
        ..Default::default()
    };
    let study = heavyhaul::experiments::study::run_study(&s, cfg)?;
    let files = crate::report::write_report(&study, &s, out)?;
    if plant == super::PlantArg::MultiMass {
        let mut chains = s.clone();
        chains.plant.model = heavyhaul::scenario::PlantModel::MultiMass;
        let multi = heavyhaul::experiments::study::run_study(&chains, multi_mass_cfg)?;
        let section = crate::report::plant_comparison::section(&study, &multi);
        let figure = crate::report::coupler_figure::write(&s, steps, &out.join("figures"))?;
        let mut md = std::fs::read_to_string(&files.report)?;
        md.push_str(&section);
        let png = figure.png.strip_prefix(out).unwrap_or(&figure.png);
        md.push_str(&format!(
            "\n{}\n\n![coupler forces]({})\n",
            figure.caption,
            png.display()
        ));
        heavyhaul::output::write_atomic(&files.report, md.as_bytes())?;
        println!(
            "{} multi-mass runs in {:.1} s; plant comparison added",
            multi.runs.len(),
            multi.wall_time_s
        );
    }
    println!(
        "{} runs in {:.1} s; wrote {} ({} figures, tables as CSV, results.json)",
        study.runs.len(),
        study.wall_time_s,
        files.report.display(),
        files.figures.len()
    );
    if crate::report::line_figures::applies(&s) {
        print_line_summary(&study);
    } else {
        print_paper_summary(&files.tables);
    }
    Ok(())
}

/// The paper's scenario: each run's adjacent errors beside the paper's.
fn print_paper_summary(tables: &heavyhaul::experiments::tables::Tables) {
    for r in tables.table5.iter().filter(|r| r.error_type == "adjacent") {
        let (dv, ds) = (r.ours.max_speed_error_mps, r.ours.max_spacing_error_m);
        let (c, k) = (r.condition.name(), r.controller.name());
        if heavyhaul::ControllerKind::PAPER.contains(&r.controller) {
            let (pv, ps) = (r.paper.max_speed_error_mps, r.paper.max_spacing_error_m);
            println!("  {c:<5} {k:<12} adjacent: max |dv| {dv:.4} m/s (paper {pv:.4}), max |ds| {ds:.4} m (paper {ps:.4})");
        } else {
            println!("  {c:<5} {k:<12} adjacent: max |dv| {dv:.4} m/s, max |ds| {ds:.4} m (not in the paper)");
        }
    }
}

/// A line study (air brake, look-ahead or gap planning) is not the paper's setting: each run
/// at ρ = 1 against its own plan and the line's limits instead.
fn print_line_summary(study: &heavyhaul::experiments::study::Study) {
    println!(
        "  a line study: each run against its plan (the paper's figures are for its own line)"
    );
    for r in crate::report::line_section::at_rho_one(study) {
        let m = &r.metrics;
        let (c, k) = (r.condition.name(), r.controller.name());
        println!(
            "  {c:<5} {k:<12} gap-plan deviation max {:.1} m, mean {:.2} m; stalled steps {}; trip ratio {:.4}; violations safety {} limit {} fallbacks {}",
            m.gap_plan.max_gap_plan_deviation_m,
            m.gap_plan.mean_gap_plan_deviation_m,
            m.counters.stalled_steps,
            m.trip.min_distance_ratio,
            m.safety_violations,
            m.speed_limit_violations,
            m.solver_fallbacks
        );
    }
}

/// The study's overrides, for its second (multi-mass) pass.
fn overrides_again(steps: Option<usize>) -> Overrides {
    Overrides {
        steps,
        ..Overrides::default()
    }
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
