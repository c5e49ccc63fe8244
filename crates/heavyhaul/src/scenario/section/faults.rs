//! `[faults]`: injected failures (none by default). The file lists blackout starts and
//! durations side by side and the adhesion drop key by key; [`FaultSettings`] pairs them.

use crate::scenario::checker::{Checker, Sec};
use serde::{Deserialize, Serialize};

/// `[faults]`: injected failures (none by default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultsConfig {
    /// Steps at which every follower's solver fails (default none); a failure takes the
    /// fallbacks of docs/method.md §7.4.
    pub solver_failure_steps: Vec<u64>,
    /// Probability that any one follower's solve fails (default 0), drawn per follower and step
    /// from a seeded stream.
    pub solver_failure_rate: f64,
    /// Probability that a message is lost (default 0): the leader's plan and each follower's
    /// trajectory to its successor; a receiver keeps the last message it got.
    pub message_loss_rate: f64,
    /// Extra delay of every message, whole steps (default 0).
    pub message_delay_steps: u64,
    /// Blackout starts, one duration each, s (default none): every message sent in a blackout
    /// is lost.
    pub blackout_start_s: Vec<f64>,
    /// Blackout durations, s, one per `blackout_start_s`.
    pub blackout_duration_s: Vec<f64>,
    /// Message age beyond which a follower drops to safe-distance mode, s (default 5; rounded
    /// up to whole steps): it then brakes moderately to open its gap.
    pub safe_mode_after_s: f64,
    /// A sudden drop of the actual adhesion: its start, s; `None`: no drop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adhesion_drop_start_s: Option<f64>,
    /// Length of the adhesion drop, s (default 10).
    pub adhesion_drop_duration_s: f64,
    /// μ'/μ0 during the drop (default 0.5): every train's factor is capped at it, whatever
    /// the disturbance model.
    pub adhesion_drop_factor: f64,
}

impl Default for FaultsConfig {
    fn default() -> Self {
        FaultsConfig {
            solver_failure_steps: Vec::new(),
            solver_failure_rate: 0.0,
            message_loss_rate: 0.0,
            message_delay_steps: 0,
            blackout_start_s: Vec::new(),
            blackout_duration_s: Vec::new(),
            safe_mode_after_s: 5.0,
            adhesion_drop_start_s: None,
            adhesion_drop_duration_s: 10.0,
            adhesion_drop_factor: 0.5,
        }
    }
}

impl FaultsConfig {
    /// The defaults with every optional key given: the schema's `[faults]`.
    pub(in crate::scenario) fn every_key() -> Self {
        FaultsConfig {
            adhesion_drop_start_s: Some(0.0),
            ..FaultsConfig::default()
        }
    }
}

/// `[faults]` in SI: the blackouts as (start, duration) pairs, the adhesion drop as one triple.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultSettings {
    /// Steps at which every follower's solver fails.
    pub solver_failure_steps: Vec<u64>,
    /// Probability that any one solve fails.
    pub solver_failure_rate: f64,
    /// Probability that a trajectory message is lost.
    pub message_loss_rate: f64,
    /// Every message arrives this many steps late.
    pub message_delay_steps: u64,
    /// Communication blackouts: (start, duration) in s.
    pub blackouts_s: Vec<(f64, f64)>,
    /// Time without a fresh message after which a follower falls back to safe-distance mode, s.
    pub safe_mode_after_s: f64,
    /// A sudden drop of the actual adhesion: (start s, duration s, μ'/μ0).
    pub adhesion_drop: Option<(f64, f64, f64)>,
}

impl Default for FaultSettings {
    /// No faults: the `[faults]` defaults.
    fn default() -> Self {
        (&FaultsConfig::default()).into()
    }
}

impl From<&FaultsConfig> for FaultSettings {
    fn from(f: &FaultsConfig) -> Self {
        to_si(f)
    }
}

/// Ranges; the failure steps must be whole numbers.
pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut FaultsConfig) {
    let typed: Vec<f64> = s.solver_failure_steps.iter().map(|&k| k as f64).collect();
    let (len, range) = ((0, 100_000), (0.0, 1e9));
    let unit = "(step numbers)";
    let steps = c.numbers(sec, "solver_failure_steps", &typed, (len, range), unit);
    if steps.is_none() {
        s.solver_failure_steps.clear();
    }
    let steps = steps.unwrap_or_default();
    blackouts(c, sec, s);
    adhesion_drop(c, sec, s);
    let d = FaultsConfig::default();
    let (x, dx) = (&mut s.solver_failure_rate, d.solver_failure_rate);
    c.number(
        sec,
        "solver_failure_rate",
        x,
        dx,
        (0.0, 1.0),
        "(probability)",
    );
    let (x, dx) = (&mut s.message_loss_rate, d.message_loss_rate);
    c.number(sec, "message_loss_rate", x, dx, (0.0, 1.0), "(probability)");
    let (n, dn) = (&mut s.message_delay_steps, d.message_delay_steps);
    c.whole(sec, "message_delay_steps", n, dn, 0, 1000);
    let (x, dx) = (&mut s.safe_mode_after_s, d.safe_mode_after_s);
    c.number(sec, "safe_mode_after_s", x, dx, (0.0, 1e6), "s");
    c.finish(sec);
    if steps.iter().any(|k| k.fract() != 0.0) {
        let message = "must hold whole step numbers";
        c.error(sec, "solver_failure_steps", format!("{steps:?}"), message);
    }
}

/// Blackout starts and durations, one each.
fn blackouts<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut FaultsConfig) {
    let rule = ((0, 1000), (0.0, 1e7));
    let starts = c.numbers(sec, "blackout_start_s", &s.blackout_start_s, rule, "s");
    s.blackout_start_s = starts.unwrap_or_default();
    let lengths = c.numbers(
        sec,
        "blackout_duration_s",
        &s.blackout_duration_s,
        rule,
        "s",
    );
    s.blackout_duration_s = lengths.unwrap_or_default();
    if s.blackout_start_s.len() != s.blackout_duration_s.len() {
        let message = format!(
            "must have one entry per blackout_start_s ({} given)",
            s.blackout_start_s.len()
        );
        let shown = format!("{:?}", s.blackout_duration_s);
        c.error(sec, "blackout_duration_s", shown, message);
    }
}

fn adhesion_drop<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut FaultsConfig) {
    let d = FaultsConfig::default();
    let start = &mut s.adhesion_drop_start_s;
    c.number_opt(sec, "adhesion_drop_start_s", start, (0.0, 1e7), "s");
    let (x, dx) = (&mut s.adhesion_drop_duration_s, d.adhesion_drop_duration_s);
    c.number(sec, "adhesion_drop_duration_s", x, dx, (0.0, 1e7), "s");
    let (x, dx) = (&mut s.adhesion_drop_factor, d.adhesion_drop_factor);
    c.number(sec, "adhesion_drop_factor", x, dx, (0.0, 1.0), "(μ'/μ0)");
}

pub(in crate::scenario) fn to_si(f: &FaultsConfig) -> FaultSettings {
    FaultSettings {
        solver_failure_steps: f.solver_failure_steps.clone(),
        solver_failure_rate: f.solver_failure_rate,
        message_loss_rate: f.message_loss_rate,
        message_delay_steps: f.message_delay_steps,
        blackouts_s: f
            .blackout_start_s
            .iter()
            .copied()
            .zip(f.blackout_duration_s.iter().copied())
            .collect(),
        safe_mode_after_s: f.safe_mode_after_s,
        adhesion_drop: f
            .adhesion_drop_start_s
            .map(|s| (s, f.adhesion_drop_duration_s, f.adhesion_drop_factor)),
    }
}

/// The file form; without a drop, its duration and factor stay as configured.
pub(in crate::scenario) fn file_form(hint: &FaultsConfig, si: &FaultSettings) -> FaultsConfig {
    let (starts, lengths) = si.blackouts_s.iter().copied().unzip();
    let (drop_start, drop_length, drop_factor) = match si.adhesion_drop {
        Some((s, l, f)) => (Some(s), l, f),
        None => (
            None,
            hint.adhesion_drop_duration_s,
            hint.adhesion_drop_factor,
        ),
    };
    FaultsConfig {
        solver_failure_steps: si.solver_failure_steps.clone(),
        solver_failure_rate: si.solver_failure_rate,
        message_loss_rate: si.message_loss_rate,
        message_delay_steps: si.message_delay_steps,
        blackout_start_s: starts,
        blackout_duration_s: lengths,
        safe_mode_after_s: si.safe_mode_after_s,
        adhesion_drop_start_s: drop_start,
        adhesion_drop_duration_s: drop_length,
        adhesion_drop_factor: drop_factor,
    }
}
