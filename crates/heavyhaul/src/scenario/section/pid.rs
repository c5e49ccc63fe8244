//! `[pid]`: the PID follower's gains. The file's units are SI already: one struct for both forms.

use crate::scenario::checker::{Checker, Sec};
use serde::{Deserialize, Serialize};

/// `[pid]` in the file, as is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain on the spacing error Δs_i, 1/s² (default 0.02): u = d_{i,2}/δ +
    /// kp·Δs_i + ki·∫Δs_i dt + kd·Δv_i, clamped to the input set.
    pub kp: f64,
    /// Integral gain on ∫Δs_i dt, 1/s³ (default 0.0003); the integral holds while the output
    /// saturates in the error's direction.
    pub ki: f64,
    /// Derivative gain on Δv_i, the spacing error's rate, 1/s (default 0.35).
    pub kd: f64,
}

impl Default for PidGains {
    fn default() -> Self {
        PidGains {
            kp: 0.02,
            ki: 0.0003,
            kd: 0.35,
        }
    }
}

pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut PidGains) {
    let d = PidGains::default();
    c.number(sec, "kp", &mut s.kp, d.kp, (0.0, 100.0), "1/s²");
    c.number(sec, "ki", &mut s.ki, d.ki, (0.0, 100.0), "1/s³");
    c.number(sec, "kd", &mut s.kd, d.kd, (0.0, 100.0), "1/s");
    c.finish(sec);
}
