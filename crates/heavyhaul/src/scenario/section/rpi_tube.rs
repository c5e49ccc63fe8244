//! `[rpi_tube]`: the full-state tube of the `rpi-tube-mpc` follower (docs/method.md §13): its weights,
//! optional gain and ε-approximation. One struct for both forms.

use crate::scenario::checker::{Checker, Sec};
use serde::{Deserialize, Serialize};

/// `[rpi_tube]` in the file, as is: the full-state tube of the `rpi-tube-mpc` follower
/// (docs/method.md §13). The LQR weights give K = [k_s, k_v] unless `gain` overrides it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RpiTubeSettings {
    /// Weight on the spacing error, 1/m².
    pub q_spacing: f64,
    /// Weight on the speed error, s²/m².
    pub q_speed: f64,
    /// Weight on the ancillary input, s⁴/m².
    pub r_input: f64,
    /// Explicit K = [k_s (1/s²), k_v (1/s)] instead of the LQR gain.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gain: Option<[f64; 2]>,
    /// The tube's ε per axis as a fraction of the partial sum's extent.
    pub epsilon_fraction: f64,
    /// Most terms s of the partial sum F_s (Z then has at most 2(s + 2) vertices, each a
    /// constraint pair of every program).
    pub max_terms: usize,
}

/// Assumption (no source; tuned on scenarios/paper.toml): a heavy speed weight, so that Z stays
/// within centimetres, K·Z leaves most of the snow input set (see `heavyhaul check`) and the
/// adjacent spacing error on dry rail comes close to standard MPC's.
impl Default for RpiTubeSettings {
    fn default() -> Self {
        RpiTubeSettings {
            q_spacing: 1.0,
            q_speed: 100.0,
            r_input: 10.0,
            gain: None,
            epsilon_fraction: 0.01,
            max_terms: 16,
        }
    }
}

impl RpiTubeSettings {
    /// The defaults with every optional key given: the schema's `[rpi_tube]`.
    pub(in crate::scenario) fn every_key() -> Self {
        RpiTubeSettings {
            gain: Some([0.0, 0.0]),
            ..RpiTubeSettings::default()
        }
    }
}

pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut RpiTubeSettings) {
    let d = RpiTubeSettings::default();
    let (x, dx) = (&mut s.q_spacing, d.q_spacing);
    c.number(sec, "q_spacing", x, dx, (0.0, 1e6), "1/m²");
    c.number(
        sec,
        "q_speed",
        &mut s.q_speed,
        d.q_speed,
        (0.0, 1e6),
        "s²/m²",
    );
    c.number(
        sec,
        "r_input",
        &mut s.r_input,
        d.r_input,
        (1e-9, 1e9),
        "s⁴/m²",
    );
    if let Some(g) = s.gain.as_mut() {
        let mut pair = *g;
        let unit = "[1/s², 1/s]";
        c.pair(sec, "gain", &mut pair, [0.0, 0.0], (-1e3, 1e3), unit);
        *g = pair;
    }
    let (x, dx) = (&mut s.epsilon_fraction, d.epsilon_fraction);
    let unit = "(of the partial sum's extent)";
    c.number(sec, "epsilon_fraction", x, dx, (1e-6, 1.0), unit);
    c.whole(sec, "max_terms", &mut s.max_terms, d.max_terms, 2, 10_000);
    c.finish(sec);
}
