//! Offline design (Algorithm 1, "Controller Setup"): the prediction model, η for the rail
//! condition, the tube and the tightened input margin, the terminal weight and gain, and the
//! stability conditions (35) evaluated numerically and reported rather than assumed.

pub(crate) mod dare;
pub(crate) mod design_set;
pub(crate) mod model;
pub mod rpi;
pub(crate) mod tube;

pub use design_set::DesignSet;

use crate::adhesion::disturbance_bound::EtaProblem;
use crate::adhesion::{eta, InputLimits, RailCondition};
use crate::control::design::dare::{eigen_moduli, lqr_gain, solve_dare, sym_eigenvalues};
use crate::control::design::model::PredictionModel;
use crate::control::design::rpi::mismatch::PlantMismatch;
use crate::control::design::rpi::RpiDesign;
use crate::control::design::tube::Tube;
use crate::error::Error;
use crate::scenario::{Scenario, TerminalWeight};
use crate::solver::algebra::{add_outer, congruence, diag, mat_t_vec, mat_vec, Mat2, Vec2};
use crate::train::grade_map::GradeForceMap;
use serde::Serialize;
use std::fmt::Write;

/// Eigenvalue verdicts of one matrix of eq. (35).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct DefinitenessCheck {
    /// Eigenvalues of the (symmetrised) matrix, in ascending order.
    pub eigenvalues: Vec2,
    /// Strictly negative definite, as (35) asks.
    pub negative_definite: bool,
    /// Negative semi-definite (to 1e-9 relative).
    pub negative_semidefinite: bool,
}

impl DefinitenessCheck {
    fn of(m: &Mat2) -> Self {
        let e = sym_eigenvalues(m);
        let scale = m
            .iter()
            .flatten()
            .fold(0.0f64, |a, x| a.max(x.abs()))
            .max(1e-12);
        DefinitenessCheck {
            eigenvalues: e,
            negative_definite: e[1] < -1e-12 * scale,
            negative_semidefinite: e[1] <= 1e-9 * scale,
        }
    }
    fn verdict(&self) -> &'static str {
        if self.negative_definite {
            "holds (negative definite)"
        } else if self.negative_semidefinite {
            "holds only with equality (negative semi-definite, not strictly)"
        } else {
            "FAILS (an eigenvalue is positive)"
        }
    }
}

/// Everything the controllers of one run need that does not change during it.
#[derive(Debug, Clone, Serialize)]
pub struct ControlDesign {
    /// Rail condition the design is for.
    pub condition: RailCondition,
    /// Nominal (peak) adhesion coefficient μ0 the controllers plan with, dimensionless.
    pub mu0: f64,
    /// Disturbance bound η (eq. 18), plus any further bounded disturbance such as the air brake's
    /// force spread, m/s².
    pub eta_mps2: f64,
    /// Prediction model: Φ, Γ (Euler or exact ZOH) and the linearised resistance (eqs. 5–10).
    pub model: PredictionModel,
    /// Error tube of the Tube-MPC follower (eq. 32) and its input margin (eq. 33).
    pub tube: Tube,
    /// State weight Q of the cost (38) (`[control] q`, diag(0.5, 0.5) by default).
    pub q: Mat2,
    /// Weight F of the cost (38) on the deviation from the predecessor's estimated trajectory.
    pub f: Mat2,
    /// Input weight R of the cost (38), a scalar (50 by default).
    pub r: f64,
    /// Terminal weight P (Riccati or the paper's).
    pub p: Mat2,
    /// Where P comes from: the Riccati equation (default) or the paper's diagonal.
    pub terminal_weight: TerminalWeight,
    /// K_f = −(R + BᵀPB)⁻¹BᵀPA.
    pub k_f: Vec2,
    /// Moduli of the eigenvalues of A + B·K_f.
    pub terminal_eigen_moduli: Vec2,
    /// Whether both moduli are below 1 (A + B·K_f Schur-stable); false with the paper's P (§11).
    pub terminal_schur_stable: bool,
    /// Eq. (35), first and second matrix.
    pub stability_35: [DefinitenessCheck; 2],
    /// Nominal and tightened input limits at the cruise speed.
    pub limits_at_cruise: InputLimits,
    /// The input limits at the cruise speed tightened by the tube's margin, Ū of eq. (33).
    pub tightened_at_cruise: InputLimits,
    /// The full-state tube of the `rpi-tube-mpc` follower (docs/method.md §13), or why it cannot be built
    /// for this scenario (only an error when that controller is asked for).
    #[serde(skip)]
    pub rpi: std::result::Result<RpiDesign, String>,
    /// Eq. (35) for the RPI design's Riccati terminal weight.
    #[serde(skip)]
    pub rpi_stability_35: Option<[DefinitenessCheck; 2]>,
}

impl ControlDesign {
    /// The design of `condition` for a scenario (Algorithm 1, "Controller Setup"). Errors with
    /// [`Error::Inconsistent`] when k_tube breaks Theorem 1, the Riccati equation fails, or the
    /// tightened input set at the cruise speed is empty or excludes zero.
    pub fn new(s: &Scenario, condition: RailCondition) -> Result<Self, Error> {
        let c = &s.control;
        let model = PredictionModel::new(
            &s.train.resistance,
            c.linearisation_speed_mps,
            c.sampling_time_s,
            c.discretisation,
        );
        let mu0 = s.adhesion.mu0(condition);
        let eta_mps2 = eta(&EtaProblem {
            loco: &s.locomotive,
            mass_kg: s.train.mass_kg(),
            mu0,
            mu_min_factor: s.adhesion.actual_min_factor,
            global_bound: c.input_bound_mps2,
            speeds: s.adhesion.eta_speed_range,
        });
        let tube = Tube::new(&model, c.k_tube, eta_mps2, c.horizon_steps)?;
        let (q, f) = (diag(c.q_diag), diag(c.f_diag));
        let p = match c.terminal_weight {
            TerminalWeight::Paper => diag(c.p_diag),
            TerminalWeight::Riccati => solve_dare(&model.a, model.b, &q, c.r)?,
        };
        let k_f = lqr_gain(&model.a, model.b, c.r, &p);
        let (a, b) = (model.a, model.b);
        let a_f = add_outer(&a, b, k_f);
        let moduli = eigen_moduli(&a_f);
        let stability_35 = stability_35(&a, b, &q, &f, c.r, &p);
        let v = s.leader.cruise_speed_mps;
        let limits_at_cruise =
            InputLimits::new(&s.locomotive, mu0, v, s.train.mass_kg(), c.input_bound_mps2);
        let tightened_at_cruise = limits_at_cruise.tightened(tube.input_margin_mps2);
        if tightened_at_cruise.u_max <= 0.0 || tightened_at_cruise.u_min >= 0.0 {
            return Err(Error::Inconsistent(format!(
                "the tightened input set (33) is empty or excludes zero on {condition} rail at {:.1} km/h: U = [{:.4}, {:.4}] m/s², \
                 the tube margin k_tube·η/(k_tube − h) = {:.4} m/s² (η = {eta_mps2:.4} m/s²) leaves [{:.4}, {:.4}]; \
                 lower adhesion.actual_min_factor's spread, use adhesion.eta_speed_range = \"band\", or raise control.k_tube",
                v * 3.6,
                limits_at_cruise.u_min,
                limits_at_cruise.u_max,
                tube.input_margin_mps2,
                tightened_at_cruise.u_min,
                tightened_at_cruise.u_max
            )));
        }
        Ok(ControlDesign {
            condition,
            mu0,
            eta_mps2,
            model,
            tube,
            q,
            f,
            r: c.r,
            p,
            terminal_weight: c.terminal_weight,
            k_f,
            terminal_eigen_moduli: moduli,
            terminal_schur_stable: moduli[0] < 1.0 && moduli[1] < 1.0,
            stability_35,
            limits_at_cruise,
            tightened_at_cruise,
            rpi: Err(String::new()),
            rpi_stability_35: None,
        }
        .with_rpi(s))
    }

    /// The design with `extra_mps2` added to η (a further bounded disturbance, e.g. the air
    /// brake's force spread): the tube and the tightened sets grow with it.
    pub fn with_extra_disturbance(&self, s: &Scenario, extra_mps2: f64) -> Result<Self, Error> {
        let c = &s.control;
        let eta_mps2 = self.eta_mps2 + extra_mps2;
        let tube = Tube::new(&self.model, c.k_tube, eta_mps2, c.horizon_steps)?;
        let tightened_at_cruise = self.limits_at_cruise.tightened(tube.input_margin_mps2);
        if tightened_at_cruise.is_empty() {
            return Err(Error::Inconsistent(format!(
                "with the air brake's spread ({extra_mps2:.4} m/s² added to η = {:.4} m/s²) the tightened input set (33) on {} rail is empty: lower air_brake.pressure_spread_fraction",
                self.eta_mps2, self.condition
            )));
        }
        Ok(ControlDesign {
            eta_mps2,
            tube,
            tightened_at_cruise,
            ..self.clone()
        }
        .with_rpi(s))
    }

    /// The design with its RPI tube built for its η.
    fn with_rpi(mut self, s: &Scenario) -> Self {
        let c = &s.control;
        let v_max = s
            .track
            .segments()
            .iter()
            .fold(0.0f64, |a, g| a.max(g.speed_limit_kmh / 3.6));
        let variation_mps2 = GradeForceMap::new(&s.train, &s.track).map_or(0.0, |g| {
            g.max_variation_n(v_max * c.sampling_time_s) / s.train.mass_kg()
        });
        let (_, substep) =
            crate::plant::substeps("plant", (0.0, 0.0), c.sampling_time_s, s.plant.substep_s)
                .unwrap_or((1, s.plant.substep_s));
        let mismatch = PlantMismatch::new(&self.model.davis, c.linearisation_speed_mps, v_max)
            .with_staircase(variation_mps2, substep);
        let rpi = RpiDesign::new(
            &self.model,
            self.eta_mps2,
            &mismatch,
            &s.rpi_tube,
            &self.q,
            c.r,
            c.horizon_steps,
        );
        self.rpi_stability_35 = rpi
            .as_ref()
            .ok()
            .map(|d| stability_35(&self.model.a, self.model.b, &self.q, &self.f, c.r, &d.p));
        self.rpi = rpi.map_err(|e| match e {
            Error::Inconsistent(m) => m,
            other => other.to_string(),
        });
        self
    }

    /// The RPI design, or the error that prevented it.
    pub fn rpi(&self) -> Result<&RpiDesign, Error> {
        self.rpi.as_ref().map_err(|e| {
            Error::Inconsistent(format!(
                "the rpi-tube-mpc design failed on {} rail: {e}",
                self.condition
            ))
        })
    }

    /// A + B·K_f.
    pub fn terminal_matrix(&self) -> Mat2 {
        add_outer(&self.model.a, self.model.b, self.k_f)
    }
}

/// Eq. (35): M1 = Q + AᵀPA − AᵀPB(R+BᵀPB)⁻¹BᵀPA − P and M2 = F + AᵀPA − 2·AᵀPB(R+BᵀPB)⁻¹BᵀPA − P.
fn stability_35(a: &Mat2, b: Vec2, q: &Mat2, f: &Mat2, r: f64, p: &Mat2) -> [DefinitenessCheck; 2] {
    let atpa = congruence(a, p);
    let pb = mat_vec(p, b);
    let atpb = mat_t_vec(a, pb);
    let s_inv = 1.0 / (r + b[0] * pb[0] + b[1] * pb[1]);
    let combine = |base: &Mat2, w: f64| -> Mat2 {
        let mut m = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                m[i][j] = base[i][j] + atpa[i][j] - w * atpb[i] * atpb[j] * s_inv - p[i][j];
            }
        }
        m
    };
    [
        DefinitenessCheck::of(&combine(q, 1.0)),
        DefinitenessCheck::of(&combine(f, 2.0)),
    ]
}

/// Checks the scenario's consistency beyond single values (Theorem 1, empty tightened sets, the
/// initial spacing against the safety spacing, the Riccati equation) and describes the design.
pub fn check_report(s: &Scenario) -> Result<String, Error> {
    check_report_with_designs(s).map(|(text, _)| text)
}

/// [`check_report`] and the design of each rail condition it describes, in
/// [`RailCondition::ALL`]'s order (so that a caller who wants both computes the designs once).
pub fn check_report_with_designs(s: &Scenario) -> Result<(String, Vec<ControlDesign>), Error> {
    let mut out = String::new();
    let pl = &s.platoon;
    let _ = writeln!(
        out,
        "  consist: {} vehicles, {:.0} t, {:.1} m; M_mu = {:.0} t",
        s.train.consist.vehicles.len(),
        s.train.mass_kg() / 1000.0,
        s.train.length_m(),
        s.locomotive.adhesive_mass_kg / 1000.0
    );
    let _ = writeln!(
        out,
        "  track: {} ({} segments, {:.1} km); platoon of {} trains, leader starts at {:.0} m; {} steps of {} s",
        s.track_file.display(),
        s.track.segment_count(),
        s.track.length_m() / 1000.0,
        pl.trains,
        pl.leader_start_m,
        s.steps(),
        s.control.sampling_time_s
    );
    let _ = writeln!(
        out,
        "  eta over the {}",
        s.adhesion.eta_speed_range.describe()
    );
    check_initial_spacing(s)?;
    let _ = writeln!(
        out,
        "  {:<5} {:>7} {:>9} {:>9} {:>9} {:>9} {:>20} {:>16} {:>14}",
        "rail",
        "mu0",
        "eta",
        "|v~|<=",
        "|s~|<=",
        "alpha",
        "U_bar at cruise",
        "K_f",
        "|eig(A+BK_f)|"
    );
    let mut notes = Vec::new();
    let mut designs = Vec::with_capacity(RailCondition::ALL.len());
    for cond in RailCondition::ALL {
        let d = ControlDesign::new(s, cond)?;
        let _ = writeln!(
            out,
            "  {:<5} {:>7.4} {:>9.5} {:>9.5} {:>9.4} {:>9.4} {:>9.4},{:>9.4} {:>8.4},{:>7.4} {:>6.4},{:>6.4}",
            cond.name(),
            d.mu0,
            d.eta_mps2,
            d.tube.speed_bound_mps,
            d.tube.spacing_bound_m,
            d.tube.alpha,
            d.tightened_at_cruise.u_min,
            d.tightened_at_cruise.u_max,
            d.k_f[0],
            d.k_f[1],
            d.terminal_eigen_moduli[0],
            d.terminal_eigen_moduli[1]
        );
        if cond == RailCondition::Dry {
            notes = design_notes(&d);
        }
        designs.push(d);
    }
    for n in notes {
        let _ = writeln!(out, "{n}");
    }
    rpi_lines(&mut out, &designs);
    Ok((out, designs))
}

/// The RPI Tube-MPC design per rail condition (or why it cannot be built).
fn rpi_lines(out: &mut String, designs: &[ControlDesign]) {
    let _ = writeln!(
        out,
        "  rpi-tube-mpc (docs/method.md §13): full-state gain, tube Z = outer eps-approximation of the mRPI set"
    );
    for d in designs {
        match crate::control::design::rpi::report::RpiSummary::of(d) {
            Some(r) => {
                let _ = writeln!(out, "{}", r.line(d.condition.name()));
            }
            None => {
                let e = d.rpi.as_ref().err().map_or("", |e| e.as_str());
                let _ = writeln!(out, "  {:<5} not available: {e}", d.condition.name());
            }
        }
    }
}

/// Refuses an initial spacing below the safety spacing of eq. (25) on any rail condition.
fn check_initial_spacing(s: &Scenario) -> Result<(), Error> {
    let pl = &s.platoon;
    let v1 = pl.initial_speed_mps;
    for i in 2..=pl.trains {
        let dv_prev = if i == 2 {
            0.0
        } else {
            pl.initial_speed_error_mps
        };
        let ds_prev = if i == 2 {
            0.0
        } else {
            pl.initial_spacing_error_m
        };
        // Train i starts Δs_i(0) further back than its place (see the closed loop's initial
        // states), so its gap to train i − 1 grows by Δs_i(0) − Δs_{i−1}(0).
        let gap = pl.time_headway_s * v1
            + pl.standstill_spacing_m
            + (pl.initial_spacing_error_m - ds_prev);
        let (v_prev, v_i) = (v1 - dv_prev, v1 - pl.initial_speed_error_mps);
        for cond in RailCondition::ALL {
            let mu0 = s.adhesion.mu0(cond);
            let u_min = InputLimits::new(
                &s.locomotive,
                mu0,
                v_i,
                s.train.mass_kg(),
                s.control.input_bound_mps2,
            )
            .u_min;
            let safe =
                pl.safety_margin_m + ((v_prev * v_prev - v_i * v_i) / (2.0 * u_min)).max(0.0);
            if gap < safe {
                return Err(Error::Inconsistent(format!(
                    "initial spacing of train {i} ({gap:.1} m) is below the safety spacing of eq. (25) on {cond} rail ({safe:.1} m): \
                     raise platoon.standstill_spacing_m or platoon.initial_spacing_error_m, or reduce |platoon.initial_speed_error_mps|"
                )));
            }
        }
    }
    Ok(())
}

/// The notes on the dry-rail design: the terminal weight and the two conditions (35).
fn design_notes(d: &ControlDesign) -> Vec<String> {
    vec![
        format!(
            "  terminal weight: {:?}, P = [[{:.3}, {:.3}], [{:.3}, {:.3}]], A+BK_f {}",
            d.terminal_weight,
            d.p[0][0],
            d.p[0][1],
            d.p[1][0],
            d.p[1][1],
            if d.terminal_schur_stable {
                "Schur stable"
            } else {
                "NOT Schur stable (an eigenvalue on or outside the unit circle)"
            }
        ),
        format!(
            "  stability condition (35) first: {} (eigenvalues {:.3e}, {:.3e})",
            d.stability_35[0].verdict(),
            d.stability_35[0].eigenvalues[0],
            d.stability_35[0].eigenvalues[1]
        ),
        format!(
            "  stability condition (35) second: {} (eigenvalues {:.3e}, {:.3e})",
            d.stability_35[1].verdict(),
            d.stability_35[1].eigenvalues[0],
            d.stability_35[1].eigenvalues[1]
        ),
    ]
}
