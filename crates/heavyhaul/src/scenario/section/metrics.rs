//! `[metrics]`: the statistics window. One struct for both forms.

use crate::scenario::checker::{Checker, Sec};
use serde::{Deserialize, Serialize};

/// `[metrics]` in the file, as is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsSettings {
    /// Statistics use t ≥ this (the initial transient is excluded), s.
    pub steady_state_start_s: f64,
}

impl Default for MetricsSettings {
    fn default() -> Self {
        MetricsSettings {
            steady_state_start_s: 60.0,
        }
    }
}

/// The window must start before the run ends (`duration_s`, as checked).
pub(in crate::scenario) fn check<'a>(
    c: &mut Checker<'a>,
    sec: &Sec<'a>,
    s: &mut MetricsSettings,
    duration_s: f64,
) {
    let d = MetricsSettings::default();
    let (x, dx) = (&mut s.steady_state_start_s, d.steady_state_start_s);
    c.number(sec, "steady_state_start_s", x, dx, (0.0, 1e7), "s");
    c.finish(sec);
    if s.steady_state_start_s >= duration_s {
        let message = format!("must be below scenario.duration_s ({duration_s} s): the statistics window would be empty");
        c.error(sec, "steady_state_start_s", s.steady_state_start_s, message);
    }
}
