//! The report of a study: `report.md` with our tables beside the paper's, the figures (PNG and
//! SVG), every table as CSV and the whole result as `results.json`. Files are written atomically.

pub mod coupler_figure;
pub mod csv_tables;
pub mod feasibility_map;
pub mod figures;
pub mod line_figures;
pub mod line_section;
pub mod markdown;
pub mod paper;
pub mod plant_comparison;
pub mod rpi_figure;

use anyhow::Result;
use heavyhaul::experiments::study::Study;
use heavyhaul::experiments::tables::{self, Tables};
use heavyhaul::output::write_atomic;
use heavyhaul::scenario::Scenario;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The settings that produced a report.
#[derive(Debug, Clone, Serialize)]
pub struct Settings {
    pub software: String,
    pub scenario: String,
    pub scenario_name: String,
    pub track: String,
    pub seed: u64,
    pub steps: usize,
    pub sampling_time_s: f64,
    pub duration_s: f64,
    pub statistics_window_start_s: f64,
    pub conditions: Vec<String>,
    pub rhos: Vec<f64>,
    pub controllers: Vec<String>,
    pub solver: String,
    pub discretisation: String,
    pub terminal_weight: String,
    pub eta_speed_range: String,
    pub machine: String,
    pub wall_time_s: f64,
}

/// The machine, for the solve-time table.
pub fn machine_description() -> String {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    format!(
        "{cpu}, {cores} cores available, {} {}",
        std::env::consts::OS,
        std::env::consts::ARCH
    )
}

pub fn settings(study: &Study, scenario: &Scenario) -> Settings {
    Settings {
        software: format!("heavyhaul {}", env!("CARGO_PKG_VERSION")),
        scenario: scenario.source.display().to_string(),
        scenario_name: scenario.name.clone(),
        track: scenario.track_file.display().to_string(),
        seed: scenario.seed,
        steps: study.steps,
        sampling_time_s: scenario.control.sampling_time_s,
        duration_s: study.steps as f64 * scenario.control.sampling_time_s,
        statistics_window_start_s: scenario.metrics.steady_state_start_s,
        conditions: study
            .config
            .conditions
            .iter()
            .map(|c| c.name().to_string())
            .collect(),
        rhos: study.config.rhos.clone(),
        controllers: study
            .config
            .controllers
            .iter()
            .map(|c| c.name().to_string())
            .collect(),
        solver: scenario.control.solver.to_string(),
        discretisation: format!("{:?}", scenario.control.discretisation).to_lowercase(),
        terminal_weight: format!("{:?}", scenario.control.terminal_weight).to_lowercase(),
        eta_speed_range: scenario.adhesion.eta_speed_range.describe(),
        machine: machine_description(),
        wall_time_s: study.wall_time_s,
    }
}

/// Everything `results.json` holds.
#[derive(Serialize)]
pub struct Results<'a> {
    pub settings: Settings,
    pub adhesion: &'a [heavyhaul::adhesion::summary::ConditionSummary],
    pub tables: &'a Tables,
    pub runs: Vec<&'a heavyhaul::metrics::Metrics>,
    pub figures: &'a [figures::FigureFile],
}

/// What was written.
pub struct ReportFiles {
    pub report: PathBuf,
    pub figures: Vec<figures::FigureFile>,
    pub tables: Tables,
}

/// Writes the whole report of a study into `dir`.
pub fn write_report(study: &Study, scenario: &Scenario, dir: &Path) -> Result<ReportFiles> {
    let paper = paper::paper_reference()?;
    std::fs::create_dir_all(dir)?;
    let tables = tables::build(study, &paper);
    let line_maps = line_figures::feasibility_maps(study, scenario)?;
    let trips = match &line_maps {
        Some(_) => heavyhaul::line::trip::of_scenario(scenario)?
            .into_iter()
            .filter(|t| study.config.conditions.contains(&t.condition))
            .collect(),
        None => Vec::new(),
    };
    let mut figs = figures::write_all(study, scenario, &dir.join("figures"))?;
    if let Some(maps) = &line_maps {
        figs.extend(line_figures::write_all(
            study,
            scenario,
            maps,
            &dir.join("figures"),
        )?);
    }
    let settings = settings(study, scenario);
    for (name, bytes) in csv_tables::tables_csv(&tables)? {
        write_atomic(&dir.join(name), &bytes)?;
    }
    let results = Results {
        settings: settings.clone(),
        adhesion: &study.adhesion,
        tables: &tables,
        runs: study.runs.iter().map(|r| &r.metrics).collect(),
        figures: &figs,
    };
    write_atomic(
        &dir.join("results.json"),
        &serde_json::to_vec_pretty(&results)?,
    )?;
    let md = markdown::report(
        study,
        &tables,
        &settings,
        &paper,
        &figs,
        dir,
        line_maps.as_deref().map(|maps| line_section::LineInputs {
            maps,
            trips: &trips,
        }),
    );
    let report_path = dir.join("report.md");
    write_atomic(&report_path, md.as_bytes())?;
    Ok(ReportFiles {
        report: report_path,
        figures: figs,
        tables,
    })
}
