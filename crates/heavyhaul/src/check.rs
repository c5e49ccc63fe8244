//! `heavyhaul check` as data: a scenario's consistency beyond single values and its offline
//! design per rail condition, for the command line and for library and Python users alike.

use crate::adhesion::RailCondition;
use crate::control::design::{check_report, check_report_with_designs, ControlDesign};
use crate::control::ControlContext;
use crate::error::{Error, InputError, Location, Result};
use crate::line::line_check::{check_line, describe};
use crate::line::{trip, ExtraBraking, LineWarning, TripFeasibility};
use crate::scenario::Scenario;
use crate::train::grade_map::GradeForceMap;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The offline design of one rail condition (Algorithm 1, "Controller Setup").
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct DesignSummary {
    /// The rail condition this design is for.
    pub condition: RailCondition,
    /// Nominal (peak) adhesion coefficient μ0 of the condition, dimensionless.
    pub mu0: f64,
    /// Design disturbance bound η (eq. 18), m/s².
    pub eta_mps2: f64,
    /// Tube bounds: |ṽ| ≤ speed bound, |s̃| ≤ spacing bound over n_p steps.
    pub tube_speed_bound_mps: f64,
    /// Bound on |s̃| over n_p steps started from s̃ = 0, m.
    pub tube_spacing_bound_m: f64,
    /// Speed-error pole of the tube, α = Φ22 − k_tube·Γ22 (1 − δ·k_tube for Euler on a flat
    /// resistance slope).
    pub alpha: f64,
    /// The tightened input set at the cruise speed.
    pub tightened_u_min_mps2: f64,
    /// Upper end of that tightened input set (33), m/s²; `tightened_u_min_mps2` is the lower.
    pub tightened_u_max_mps2: f64,
    /// Terminal gain K_f and the moduli of the eigenvalues of A + B·K_f.
    pub k_f: [f64; 2],
    /// Moduli of the two eigenvalues of A + B·K_f.
    pub terminal_eigen_moduli: [f64; 2],
    /// Whether both moduli are below 1 (A + B·K_f is Schur-stable); with the paper's P it is not.
    pub terminal_schur_stable: bool,
    /// Whether each matrix of the stability condition (35) is negative (semi-)definite.
    pub stability_35_holds: [bool; 2],
    /// The RPI Tube-MPC design (docs/method.md §13); `None` when it cannot be built for this scenario.
    pub rpi: Option<crate::control::design::rpi::report::RpiSummary>,
}

impl DesignSummary {
    /// The summary of a full design: its numbers, without the model and matrices.
    pub fn of(d: &ControlDesign) -> Self {
        DesignSummary {
            condition: d.condition,
            mu0: d.mu0,
            eta_mps2: d.eta_mps2,
            tube_speed_bound_mps: d.tube.speed_bound_mps,
            tube_spacing_bound_m: d.tube.spacing_bound_m,
            alpha: d.tube.alpha,
            tightened_u_min_mps2: d.tightened_at_cruise.u_min,
            tightened_u_max_mps2: d.tightened_at_cruise.u_max,
            k_f: d.k_f,
            terminal_eigen_moduli: d.terminal_eigen_moduli,
            terminal_schur_stable: d.terminal_schur_stable,
            stability_35_holds: d.stability_35.map(|c| c.negative_semidefinite),
            rpi: crate::control::design::rpi::report::RpiSummary::of(d),
        }
    }
}

/// What `heavyhaul check` finds for a scenario that is fine.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct CheckReport {
    /// The scenario file checked, as given.
    pub file: PathBuf,
    /// The offline design of each rail condition, in the order dry, wet, snow.
    pub designs: Vec<DesignSummary>,
    /// Stretches the consist cannot climb or hold (the line check): warnings, never a refusal.
    pub line_warnings: Vec<LineWarning>,
    /// Whether one train can carry the line per rail condition, and the climbs it stops on.
    pub trip: Vec<TripFeasibility>,
    /// The rail-condition zones along the line, as listed in the file.
    pub zones: Vec<crate::adhesion::AdhesionZone>,
    /// The report as `heavyhaul check` prints it.
    pub text: String,
}

/// Loads and checks a scenario file: every problem of the file at once, or the design.
pub fn check(path: &Path) -> Result<CheckReport> {
    let scenario = crate::scenario::load(path)?;
    check_scenario(&scenario, path)
}

/// Checks a loaded scenario; `file` names it in the report and in errors. The line check counts
/// on the scenario's air brake when it has one.
pub fn check_scenario(scenario: &Scenario, file: &Path) -> Result<CheckReport> {
    check_scenario_with_air_brake(scenario, file, &ExtraBraking::of_scenario(scenario))
}

/// [`check_scenario`] with the air brake's capability for the line check's descents.
pub fn check_scenario_with_air_brake(
    scenario: &Scenario,
    file: &Path,
    air: &ExtraBraking,
) -> Result<CheckReport> {
    let (report, designs) = check_report_with_designs(scenario).map_err(in_file(file))?;
    let grade_map = GradeForceMap::new(&scenario.train, &scenario.track)?;
    let any_design = designs
        .first()
        .ok_or_else(|| Error::Other("no rail condition was designed".into()))?;
    let ctx = ControlContext::new(scenario, any_design).with_grade_map(&grade_map);
    let line_warnings = check_line(&ctx, air)?;
    let trip = trip::trip_feasibility(&ctx)?;
    Ok(CheckReport {
        file: file.to_path_buf(),
        designs: designs.iter().map(DesignSummary::of).collect(),
        text: format!(
            "{}: ok\n{report}{}{}{}",
            file.display(),
            describe(&line_warnings, air.is_given()),
            trip::describe(&trip),
            crate::adhesion::zones::describe(
                &scenario.adhesion.zones,
                &scenario.track,
                &line_warnings
            ),
        ),
        line_warnings,
        trip,
        zones: scenario.adhesion.zones.clone(),
    })
}

/// The consistency checks alone (what every run does before it starts), as an input error
/// naming `file`; on success the design report's text.
pub fn consistency_report(scenario: &Scenario, file: &Path) -> Result<String> {
    check_report(scenario).map_err(in_file(file))
}

/// An inconsistency as an input error naming `file`; other errors as they are.
fn in_file(file: &Path) -> impl Fn(Error) -> Error + '_ {
    move |e| match e {
        Error::Inconsistent(msg) => Error::from(InputError::new(
            file,
            Location::File,
            "",
            format!("inconsistent settings: {msg}"),
        )),
        other => other,
    }
}
