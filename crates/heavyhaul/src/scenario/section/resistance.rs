//! `[resistance]`: the Davis coefficients. The file's units are those of [`Davis`] (N/kN of
//! train weight, v in m/s).

use crate::scenario::checker::{Checker, Sec};
use crate::train::Davis;
use serde::{Deserialize, Serialize};

/// `[resistance]`: Davis coefficients in N/kN of train weight, v in m/s (docs/method.md §3.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ResistanceConfig {
    /// Davis c0, N/kN (default 0.9163): the speed-independent part of r(v) (eq. 2); with c2
    /// it gives the prediction model's constant l = −(c0 − c2·v_r²)·g/1000.
    pub c0_n_per_kn: f64,
    /// Davis c1, N/kN per m/s (default 0.01721): with c2 it gives the prediction model's slope
    /// h = −(c1 + 2·c2·v_r)·g/1000 at `control.linearisation_speed_kmh` (docs/method.md §3.2).
    pub c1_n_per_kn_per_mps: f64,
    /// Davis c2, N/kN per (m/s)² (default 0.001614): the quadratic part, in full in the plant,
    /// through h and l in the prediction model.
    pub c2_n_per_kn_per_mps2: f64,
}

impl Default for ResistanceConfig {
    /// Table 2: 0.92 + 0.0048 V + 0.000125 V² N/kN (V in km/h), in m/s.
    fn default() -> Self {
        ResistanceConfig {
            c0_n_per_kn: 0.9163,
            c1_n_per_kn_per_mps: 0.01721,
            c2_n_per_kn_per_mps2: 0.001614,
        }
    }
}

impl ResistanceConfig {
    /// The coefficients as a [`Davis`] resistance law (same units).
    pub fn davis(&self) -> Davis {
        Davis {
            c0: self.c0_n_per_kn,
            c1: self.c1_n_per_kn_per_mps,
            c2: self.c2_n_per_kn_per_mps2,
        }
    }
}

pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut ResistanceConfig) {
    let d = ResistanceConfig::default();
    let (x, dx) = (&mut s.c0_n_per_kn, d.c0_n_per_kn);
    c.number(sec, "c0_n_per_kn", x, dx, (0.0, 20.0), "N/kN");
    let (x, dx) = (&mut s.c1_n_per_kn_per_mps, d.c1_n_per_kn_per_mps);
    c.number(
        sec,
        "c1_n_per_kn_per_mps",
        x,
        dx,
        (0.0, 1.0),
        "N/kN per m/s",
    );
    let (x, dx) = (&mut s.c2_n_per_kn_per_mps2, d.c2_n_per_kn_per_mps2);
    let unit = "N/kN per (m/s)²";
    c.number(sec, "c2_n_per_kn_per_mps2", x, dx, (0.0, 0.1), unit);
    c.finish(sec);
}

pub(in crate::scenario) fn file_form(si: &Davis) -> ResistanceConfig {
    ResistanceConfig {
        c0_n_per_kn: si.c0,
        c1_n_per_kn_per_mps: si.c1,
        c2_n_per_kn_per_mps2: si.c2,
    }
}
