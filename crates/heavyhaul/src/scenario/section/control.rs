//! `[control]`: the followers' controllers (Table 2). The file gives the horizon in s and the
//! linearisation speed in km/h; [`ControlSettings`] holds steps and m/s.

use crate::scenario::checker::{Checker, Choice, Sec};
use crate::scenario::spelling::kmh;
use crate::solver::Backend;
use crate::units::kmh_to_mps;
use serde::{Deserialize, Serialize};

/// `control.terminal_weight`: where the terminal weight P of the cost (38) comes from
/// (docs/method.md §7.1, Theorem 3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminalWeight {
    /// P from the discrete algebraic Riccati equation (default).
    Riccati,
    /// The paper's P = diag(p).
    Paper,
}

/// `control.discretisation`: how the prediction model (5)–(10) is discretised over δ
/// (docs/method.md §3.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Discretisation {
    /// Forward Euler, the paper's model (9).
    Euler,
    /// Exact zero-order hold of the linear model: matches the continuous plant's spacing channel.
    Zoh,
}

impl Choice for TerminalWeight {
    const NAMES: &'static [&'static str] = &["riccati", "paper"];
}
impl Choice for Discretisation {
    const NAMES: &'static [&'static str] = &["euler", "zoh"];
}
impl Choice for Backend {
    const NAMES: &'static [&'static str] = &["fast", "clarabel"];
}

/// `[control]`: the followers' controllers (Table 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ControlConfig {
    /// Control period δ, s (default 0.5): inputs are held over it; a run has duration_s/δ steps.
    pub sampling_time_s: f64,
    /// Prediction horizon T_p, s (default 20): n_p = T_p/δ rounded (40 by default), 1 to 400
    /// steps. The spacing tube (32) holds over n_p steps.
    pub horizon_s: f64,
    /// Diagonal of the state weight Q of the cost (38) (default [0.5, 0.5]); `q` and `p` may
    /// not both be zero. With `terminal_weight = "riccati"` it also sets P.
    pub q: [f64; 2],
    /// Diagonal of F, the weight on the difference to the predecessor's estimated nominal
    /// trajectory in (38) (default [0.5, 0.5]).
    pub f: [f64; 2],
    /// Diagonal of the paper's P (used with `terminal_weight = "paper"`; default [4, 4], which
    /// with `discretisation = "euler"` leaves A + B·K_f not Schur-stable, docs/method.md §7.1).
    pub p: [f64; 2],
    /// Input weight R of the cost (38) (default 50), on the deviation from the holding input
    /// d_{i,2}/δ; it also enters K_f and the Riccati P.
    pub r: f64,
    /// Where the terminal weight P comes from (default `riccati`: the discrete algebraic
    /// Riccati equation of Q and R; `paper`: diag(`p`)).
    pub terminal_weight: TerminalWeight,
    /// Tube-MPC's ancillary gain k_tube on the speed error, K_tube = [0, k_tube], 1/s (default
    /// 1): u = ū + K_tube·x̃ (31). A gain that breaks Theorem 1 is refused.
    pub k_tube: f64,
    /// Global input bound, m/s² (default 0.1, Table 2): |u| ≤ it, intersected with the
    /// adhesion and characteristic limits (22).
    pub input_bound_mps2: f64,
    /// Exact-penalty weight on the slacks of the softened state and terminal constraints
    /// (default 1e4, docs/method.md §7.1); the input limits stay hard.
    pub slack_weight: f64,
    /// Solver of the followers' programs (default `fast`; `clarabel` is the reference);
    /// `--solver` overrides it.
    pub solver: Backend,
    /// Discretisation of the prediction model (default `zoh`, exact; `euler`: the paper's (9)).
    pub discretisation: Discretisation,
    /// v_r of the linearisation (eq. 5), km/h (default 68): the resistance slope h is taken
    /// there (docs/method.md §3.2).
    pub linearisation_speed_kmh: f64,
    /// Largest change of a follower's commanded input per second, m/s³ (absent: no limit): the
    /// command moves at most this·δ from the previous one (not in safe mode); the safety filter
    /// acts after the clamp.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub input_rate_limit_mps3: Option<f64>,
}

impl Default for ControlConfig {
    fn default() -> Self {
        ControlConfig {
            sampling_time_s: 0.5,
            horizon_s: 20.0,
            q: [0.5, 0.5],
            f: [0.5, 0.5],
            p: [4.0, 4.0],
            r: 50.0,
            terminal_weight: TerminalWeight::Riccati,
            k_tube: 1.0,
            input_bound_mps2: 0.1,
            slack_weight: 1.0e4,
            solver: Backend::Fast,
            discretisation: Discretisation::Zoh,
            linearisation_speed_kmh: 68.0,
            input_rate_limit_mps3: None,
        }
    }
}

impl ControlConfig {
    /// The defaults with every optional key given: the schema's `[control]`.
    pub(in crate::scenario) fn every_key() -> Self {
        ControlConfig {
            input_rate_limit_mps3: Some(1.0),
            ..ControlConfig::default()
        }
    }
}

/// `[control]` in SI: the horizon in steps, the linearisation speed in m/s.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ControlSettings {
    /// δ, s.
    pub sampling_time_s: f64,
    /// n_p = T_p/δ.
    pub horizon_steps: usize,
    /// Diagonal of the state weight Q of (38).
    pub q_diag: [f64; 2],
    /// Diagonal of F, the weight on the difference to the predecessor's trajectory in (38).
    pub f_diag: [f64; 2],
    /// Diagonal of the paper's P, used with [`TerminalWeight::Paper`].
    pub p_diag: [f64; 2],
    /// Input weight R of (38).
    pub r: f64,
    /// Where the terminal weight P comes from.
    pub terminal_weight: TerminalWeight,
    /// Ancillary gain k_tube, K_tube = [0, k_tube], 1/s.
    pub k_tube: f64,
    /// Global |u| bound, m/s² (Table 2: 0.1).
    pub input_bound_mps2: f64,
    /// Exact-penalty weight on the soft state and terminal constraints.
    pub slack_weight: f64,
    /// Solver backend of the followers' programs.
    pub solver: Backend,
    /// Discretisation of the prediction model.
    pub discretisation: Discretisation,
    /// v_r of the linearisation (eq. 5), m/s.
    pub linearisation_speed_mps: f64,
    /// Largest change of a follower's commanded input per second, m/s³ (`None`: no limit).
    pub input_rate_limit_mps3: Option<f64>,
}

pub(in crate::scenario) fn horizon_steps(c: &ControlConfig) -> usize {
    (c.horizon_s / c.sampling_time_s).round() as usize
}

pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut ControlConfig) {
    let d = ControlConfig::default();
    let (x, dx) = (&mut s.sampling_time_s, d.sampling_time_s);
    c.number(sec, "sampling_time_s", x, dx, (0.01, 10.0), "s");
    let (x, dx) = (&mut s.horizon_s, d.horizon_s);
    c.number(sec, "horizon_s", x, dx, (0.0, 600.0), "s");
    let steps = horizon_steps(s);
    if steps == 0 || steps > 400 {
        let message = format!(
            "must give 1 to 400 steps of sampling_time_s ({} s); it gives {steps}",
            s.sampling_time_s
        );
        c.error(sec, "horizon_s", s.horizon_s, message);
    }
    weights(c, sec, s, &d);
    let (x, dx) = (&mut s.input_bound_mps2, d.input_bound_mps2);
    c.number(sec, "input_bound_mps2", x, dx, (1e-4, 10.0), "m/s²");
    let (x, dx) = (&mut s.slack_weight, d.slack_weight);
    c.number(sec, "slack_weight", x, dx, (1.0, 1.0e9), "");
    c.choice::<Backend>(sec, "solver");
    c.choice::<Discretisation>(sec, "discretisation");
    let (x, dx) = (&mut s.linearisation_speed_kmh, d.linearisation_speed_kmh);
    c.number(sec, "linearisation_speed_kmh", x, dx, (0.0, 400.0), "km/h");
    let rate = &mut s.input_rate_limit_mps3;
    c.number_opt(sec, "input_rate_limit_mps3", rate, (1e-4, 100.0), "m/s³");
    c.finish(sec);
    if s.q.iter().chain(&s.p).all(|&x| x == 0.0) {
        let message = "Q and P cannot both be zero: nothing would be regulated";
        c.error(sec, "q", format!("{:?}", s.q.to_vec()), message);
    }
}

/// The cost's weights and the tube's gain.
fn weights<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut ControlConfig, d: &ControlConfig) {
    c.pair(sec, "q", &mut s.q, d.q, (0.0, 1e6), "(diagonal of Q)");
    c.pair(sec, "f", &mut s.f, d.f, (0.0, 1e6), "(diagonal of F)");
    let unit = "(diagonal of the paper's P)";
    c.pair(sec, "p", &mut s.p, d.p, (0.0, 1e6), unit);
    c.number(sec, "r", &mut s.r, d.r, (0.0, 1e6), "");
    c.choice::<TerminalWeight>(sec, "terminal_weight");
    c.number(sec, "k_tube", &mut s.k_tube, d.k_tube, (-1e3, 1e3), "1/s");
}

pub(in crate::scenario) fn to_si(c: &ControlConfig) -> ControlSettings {
    ControlSettings {
        sampling_time_s: c.sampling_time_s,
        horizon_steps: horizon_steps(c),
        q_diag: c.q,
        f_diag: c.f,
        p_diag: c.p,
        r: c.r,
        terminal_weight: c.terminal_weight,
        k_tube: c.k_tube,
        input_bound_mps2: c.input_bound_mps2,
        slack_weight: c.slack_weight,
        solver: c.solver,
        discretisation: c.discretisation,
        linearisation_speed_mps: kmh_to_mps(c.linearisation_speed_kmh),
        input_rate_limit_mps3: c.input_rate_limit_mps3,
    }
}

/// The horizon as configured while it gives the same steps, else the steps times δ.
pub(in crate::scenario) fn file_form(hint: &ControlConfig, si: &ControlSettings) -> ControlConfig {
    let mut c = ControlConfig {
        sampling_time_s: si.sampling_time_s,
        horizon_s: hint.horizon_s,
        q: si.q_diag,
        f: si.f_diag,
        p: si.p_diag,
        r: si.r,
        terminal_weight: si.terminal_weight,
        k_tube: si.k_tube,
        input_bound_mps2: si.input_bound_mps2,
        slack_weight: si.slack_weight,
        solver: si.solver,
        discretisation: si.discretisation,
        linearisation_speed_kmh: kmh(hint.linearisation_speed_kmh, si.linearisation_speed_mps),
        input_rate_limit_mps3: si.input_rate_limit_mps3,
    };
    if horizon_steps(&c) != si.horizon_steps {
        c.horizon_s = si.horizon_steps as f64 * si.sampling_time_s;
    }
    c
}
