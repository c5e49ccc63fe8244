//! Command-line interface: argument parsing and printing only; the work is in the library.

mod adhesion_study;
mod campaign;
mod commands;
mod feasibility;
mod import_track;
mod risk;

use clap::{Args, Parser, Subcommand, ValueEnum};
use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::sim::Overrides;
use heavyhaul::solver::Backend;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "heavyhaul",
    version,
    about = "Cooperative control of heavy-haul group trains: adhesion-dependent Tube-MPC, standard MPC and PID",
    long_about = "heavyhaul simulates a platoon of virtually coupled ~5000 t freight trains over a gradient profile, \
each follower under its own distributed controller, and reproduces the study of \"Robust Cooperative Control \
for Heavy-Haul Group Trains via Tube-MPC Considering Wheel-Rail Adhesion\".\n\n\
Start with `heavyhaul reproduce` (the whole study into results/), or `heavyhaul run scenarios/paper.toml \
--controller tube-mpc --out out/` for one run. `heavyhaul check FILE` explains what is wrong with a scenario."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Print adhesion peaks, force limits, input limits at cruise speed and the disturbance bound η per rail condition.
    Adhesion {
        /// Use this scenario's consist, characteristics and adhesion curves instead of the defaults.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Check a scenario file: every problem with file, key, value and what is allowed.
    Check {
        /// The scenario file (TOML).
        file: PathBuf,
    },
    /// Map along the line where the formation at cruise speed has a common acceleration: feasibility.csv, a figure, the infeasible stretches in km.
    Feasibility {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Rail condition (default: the scenario's).
        #[arg(long, value_enum)]
        condition: Option<ConditionArg>,
        /// Distance between leader positions of the map, m.
        #[arg(long, default_value_t = 50.0)]
        step_m: f64,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run one closed-loop simulation and write timeseries.csv and metrics.json.
    Run {
        /// The scenario file (TOML).
        scenario: PathBuf,
        #[command(flatten)]
        overrides: OverrideArgs,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Write zero solve times, so that the same scenario and seed give byte-identical files.
        #[arg(long)]
        no_timing: bool,
    },
    /// Reproduce the paper's study: every rail condition × ρ = 1, 1.5 × PID, MPC, Tube-MPC; report, figures, tables.
    Reproduce {
        /// Output folder.
        #[arg(long, default_value = "results")]
        out: PathBuf,
        /// Scenario file.
        #[arg(long, default_value = "scenarios/paper.toml")]
        scenario: PathBuf,
        /// Parallel runs (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Only these rail conditions (comma-separated: dry,wet,snow).
        #[arg(long, value_enum, value_delimiter = ',')]
        conditions: Option<Vec<ConditionArg>>,
        /// Shorter runs: this many steps instead of the scenario's duration.
        #[arg(long)]
        steps: Option<usize>,
        /// `multi-mass`: also run ρ = 1 on the multi-mass plant and add the plant comparison to
        /// the report.
        #[arg(long, value_enum, default_value = "rigid")]
        plant: PlantArg,
    },
    /// A scenario with rail-condition zones run three ways (fixed design of its condition, fixed worst-case design, adaptive with preview): one table and one figure.
    AdhesionStudy {
        /// The scenario file (TOML), e.g. scenarios/changing-adhesion.toml.
        scenario: PathBuf,
        /// The follower controller.
        #[arg(long, value_enum, default_value = "tube-mpc")]
        controller: ControllerArg,
        /// Actual-to-design disturbance ratio.
        #[arg(long, default_value_t = 1.0)]
        rho: f64,
        /// Output folder.
        #[arg(long, default_value = "results/adhesion-study")]
        out: PathBuf,
    },
    /// Run N seeded simulations in parallel and print the distribution of every metric.
    Montecarlo {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// Number of runs.
        #[arg(long)]
        runs: usize,
        #[command(flatten)]
        overrides: OverrideArgs,
        /// Parallel runs (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Also write montecarlo.json (distributions) and runs.csv (per-run metrics) here, and
        /// each finished run's record at once (journal/), so that an interrupted campaign can be
        /// resumed.
        #[arg(long, conflicts_with = "resume")]
        out: Option<PathBuf>,
        /// Continue the interrupted campaign of this --out folder: its finished runs are read,
        /// the rest run; the other flags must be the campaign's. The files written equal those of
        /// a campaign never interrupted.
        #[arg(long, value_name = "DIR")]
        resume: Option<PathBuf>,
        /// Run only shard K of N (K is 1-based: 1..=N) of the seeds, for job arrays; needs
        /// --out, where it also writes shard.toml for `heavyhaul merge`.
        #[arg(long, value_name = "K/N")]
        shard: Option<heavyhaul::experiments::shard::Shard>,
        /// Write zero solve times, so that the same campaign gives byte-identical files.
        #[arg(long)]
        no_timing: bool,
    },
    /// Combine the --out folders of `montecarlo --shard K/N` (K = 1..N) into the montecarlo.json and runs.csv of the whole campaign.
    Merge {
        /// The shard folders, in any order.
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Estimate the probability of a rare event per train-km (subset simulation over the disturbance draws): risk.json.
    Risk {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// safety (a gap below the safety spacing), speed (above the line limit) or coupler (a
        /// coupler force over the multi-mass plant's limit).
        #[arg(long)]
        event: heavyhaul::experiments::risk::RiskEvent,
        #[command(flatten)]
        overrides: OverrideArgs,
        /// The most runs it may take.
        #[arg(long, default_value_t = 20_000)]
        runs: usize,
        /// Runs per level of the subset simulation (a multiple of 10).
        #[arg(long, default_value_t = 500)]
        per_level: usize,
        /// Parallel runs (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Shard K of N (1-based): an independent estimate with a seed of its own, for
        /// `heavyhaul merge-risk`.
        #[arg(long, value_name = "K/N")]
        shard: Option<heavyhaul::experiments::shard::Shard>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Combine the --out folders of `risk --shard K/N` (K = 1..N) into one estimate.
    MergeRisk {
        /// The shard folders, in any order.
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
    /// Benchmarks: per-train solves of both backends on real instances, closed-loop steps, scaling with the platoon size, the whole reproduction.
    Bench {
        /// Scenario file.
        #[arg(long, default_value = "scenarios/paper.toml")]
        scenario: PathBuf,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Skip the whole-reproduction row and the Clarabel closed loop, with three timing passes
        /// over the solver instances instead of five and one closed-loop run instead of three.
        #[arg(long)]
        quick: bool,
    },
    /// Write a synthetic track profile as CSV (how data/tracks/*.csv were made).
    MakeTrack {
        /// gentle (the default profile), harsh, heavy-haul, or random (a seeded random line of
        /// the heavy-haul kind, grades within ±10 ‰).
        #[arg(long, default_value = "gentle")]
        preset: String,
        /// The seed of `--preset random`.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Write the line run the other way (from its far end, gradients negated).
        #[arg(long)]
        reverse: bool,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Convert a real line (elevation CSV, TTOBench JSON, railML 2) to a track CSV and report what was done.
    ImportTrack(import_track::ImportTrackArgs),
}

/// What `run` and `montecarlo` may change of the scenario (the library's `Overrides`).
#[derive(Args, Debug, Clone)]
pub struct OverrideArgs {
    /// The follower controller.
    #[arg(long, value_enum, default_value = "tube-mpc")]
    pub controller: ControllerArg,
    /// Rail condition (default: the scenario's).
    #[arg(long, value_enum)]
    pub condition: Option<ConditionArg>,
    /// Actual-to-design disturbance ratio (default: the scenario's).
    #[arg(long)]
    pub rho: Option<f64>,
    /// Seed (default: the scenario's); montecarlo derives each run's seed from it.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Solver backend (default: the scenario's).
    #[arg(long, value_enum, ignore_case = true)]
    pub solver: Option<BackendArg>,
    /// Shorter runs: this many steps instead of the scenario's duration.
    #[arg(long)]
    pub steps: Option<usize>,
}

impl From<&OverrideArgs> for Overrides {
    fn from(a: &OverrideArgs) -> Self {
        Overrides {
            condition: a.condition.map(Into::into),
            rho: a.rho,
            seed: a.seed,
            solver: a.solver.map(Into::into),
            controller: Some(a.controller.into()),
            steps: a.steps,
        }
    }
}

/// The follower controllers, as the command line spells them.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerArg {
    /// Adhesion-dependent Tube-MPC (the paper's).
    #[value(alias = "tube_mpc", alias = "tubempc")]
    TubeMpc,
    /// Standard MPC.
    Mpc,
    /// PID with the same feed-forward.
    Pid,
    /// Tube-MPC with a full-state gain and an RPI tube (docs/method.md §13, not the paper's).
    #[value(alias = "rpi_tube_mpc")]
    RpiTubeMpc,
}

impl From<ControllerArg> for ControllerKind {
    fn from(a: ControllerArg) -> Self {
        match a {
            ControllerArg::TubeMpc => ControllerKind::TubeMpc,
            ControllerArg::Mpc => ControllerKind::Mpc,
            ControllerArg::Pid => ControllerKind::Pid,
            ControllerArg::RpiTubeMpc => ControllerKind::RpiTubeMpc,
        }
    }
}

/// `reproduce --plant`.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlantArg {
    Rigid,
    #[value(alias = "multi_mass")]
    MultiMass,
}

/// The rail conditions of Table 3.
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConditionArg {
    Dry,
    Wet,
    /// Rain or snow.
    #[value(alias = "rain", alias = "rain_snow")]
    Snow,
}

impl From<ConditionArg> for RailCondition {
    fn from(a: ConditionArg) -> Self {
        match a {
            ConditionArg::Dry => RailCondition::Dry,
            ConditionArg::Wet => RailCondition::Wet,
            ConditionArg::Snow => RailCondition::Snow,
        }
    }
}

/// The solver backends (the solver crate does not depend on clap).
#[derive(ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum BackendArg {
    /// The structure-exploiting interior-point method.
    Fast,
    /// Clarabel (reference).
    Clarabel,
}

impl From<BackendArg> for Backend {
    fn from(a: BackendArg) -> Self {
        match a {
            BackendArg::Fast => Backend::Fast,
            BackendArg::Clarabel => Backend::Clarabel,
        }
    }
}

/// Runs the command line; returns the process exit code (0 ok, 1 failure, 2 bad input).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match commands::dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let code = match e.downcast_ref::<heavyhaul::error::Error>() {
                Some(heavyhaul::error::Error::Input(_)) => 2,
                _ if e.downcast_ref::<heavyhaul::error::InputErrors>().is_some() => 2,
                _ => 1,
            };
            let text = format!("{e:#}");
            if text.starts_with("error:") {
                eprintln!("{text}");
            } else {
                eprintln!("error: {text}");
            }
            ExitCode::from(code)
        }
    }
}
