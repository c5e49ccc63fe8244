//! What a run records of its adhesion estimates and designs, per train: steps in
//! each design, the switches, softened steps after a switch, the estimate's error against the
//! true μ′, violations near zone changes and, per zone entered, how early the train was on a
//! design fit for it.

use crate::adhesion::RailCondition;
use crate::sim::record::Row;
use serde::Serialize;

/// Violations within this many seconds of a zone entry or exit count as "around" it.
pub const ZONE_CHANGE_WINDOW_S: f64 = 60.0;

/// One switch of a train's design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DesignSwitch {
    /// Time of the step it switched at, s.
    pub time_s: f64,
    /// The train's head position then, m.
    pub position_m: f64,
    /// The rail condition of the design it switched to.
    pub to: RailCondition,
}

/// A train's locomotive entering a zone.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ZoneEntry {
    /// 1-based, as `heavyhaul check` lists the zones.
    pub zone: usize,
    /// Time of the step at whose start the locomotive was first in the zone, s.
    pub time_s: f64,
    /// The train's head (its locomotive's) position then, m.
    pub position_m: f64,
    /// The design the zone's rail needs (none with a fixed design).
    pub needed: Option<RailCondition>,
    /// The trains ahead had already reported the zone's poorer adhesion at the entry.
    pub reported_ahead: bool,
    /// How long before the entry the train was on a fit design, s (negative: after it; the
    /// time since the start when it never switched; none: never while in the zone, or a fixed
    /// design).
    pub lead_s: Option<f64>,
    /// The same in metres of its locomotive's travel (none also when it never switched).
    pub lead_m: Option<f64>,
}

impl ZoneEntry {
    /// An entry under a fixed design: nothing to switch.
    pub fn fixed(zone: usize, time_s: f64, position_m: f64) -> Self {
        ZoneEntry {
            zone,
            time_s,
            position_m,
            needed: None,
            reported_ahead: false,
            lead_s: None,
            lead_m: None,
        }
    }
}

/// One train's record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrainAdaptation {
    /// The train, 1 = leader.
    pub train: usize,
    /// Steps planned on the dry, wet and snow design.
    pub steps_in_design: [u64; 3],
    /// Its design switches, in order.
    pub switches: Vec<DesignSwitch>,
    /// Steps planned on a design richer than the rail under the locomotive needs (exposure).
    pub steps_richer_than_rail: u64,
    /// Adhesion tests its probing axle made.
    pub probes: u64,
    /// How many of them slipped.
    pub probe_slips: u64,
    /// Traction those slips lost, summed over their steps, kN·s.
    pub probe_lost_kn_s: f64,
    /// Steps within the horizon after a switch with a non-zero slack (the softening that
    /// carries the program over the switch).
    pub softened_after_switch_steps: u64,
    /// Mean |μ̂ − μ′| of its adhesion estimate over the run's steps.
    pub estimate_mean_abs_error: f64,
    /// The largest μ̂ − μ′ (> 0: an overestimate).
    pub estimate_max_overestimate: f64,
    /// Its locomotive's zone entries, in order.
    pub entries: Vec<ZoneEntry>,
    /// Its steps below the safety spacing (25) within [`ZONE_CHANGE_WINDOW_S`] of a zone
    /// change.
    pub safety_violations_near_zone_changes: usize,
    /// Its steps with |ṽ| beyond the speed tube within [`ZONE_CHANGE_WINDOW_S`] of a zone
    /// change.
    pub speed_tube_violations_near_zone_changes: usize,
    /// When its locomotive entered or left a zone, s (what "near a zone change" is measured
    /// from).
    #[serde(skip)]
    pub zone_change_times_s: Vec<f64>,
    #[serde(skip)]
    error_sum: f64,
    #[serde(skip)]
    samples: u64,
    /// An entry not yet on a fit design: its index and the design it needs.
    #[serde(skip)]
    pub pending: Option<(usize, RailCondition)>,
}

impl TrainAdaptation {
    /// An empty record of `train` (1 = leader).
    pub fn new(train: usize) -> Self {
        TrainAdaptation {
            train,
            steps_in_design: [0; 3],
            switches: Vec::new(),
            steps_richer_than_rail: 0,
            probes: 0,
            probe_slips: 0,
            probe_lost_kn_s: 0.0,
            softened_after_switch_steps: 0,
            estimate_mean_abs_error: 0.0,
            estimate_max_overestimate: f64::NEG_INFINITY,
            entries: Vec::new(),
            safety_violations_near_zone_changes: 0,
            speed_tube_violations_near_zone_changes: 0,
            zone_change_times_s: Vec::new(),
            error_sum: 0.0,
            samples: 0,
            pending: None,
        }
    }

    /// Counts one adhesion test of a `dt_s` step.
    pub fn probed(&mut self, outcome: &crate::adhesion::ProbeOutcome, dt_s: f64) {
        self.probes += 1;
        if let crate::adhesion::ProbeOutcome::Slipped { lost_force_n, .. } = outcome {
            self.probe_slips += 1;
            self.probe_lost_kn_s += lost_force_n / 1000.0 * dt_s;
        }
    }

    /// Adds one step's estimate μ̂ against the true μ′ to the error statistics.
    pub fn estimate(&mut self, mu_hat: f64, mu_true: f64) {
        self.error_sum += (mu_hat - mu_true).abs();
        self.samples += 1;
        self.estimate_mean_abs_error = self.error_sum / self.samples as f64;
        self.estimate_max_overestimate = self.estimate_max_overestimate.max(mu_hat - mu_true);
    }

    /// Records a switch to the design of `to` at `time_s` and head position `position_m`.
    pub fn switched(&mut self, to: RailCondition, time_s: f64, position_m: f64) {
        self.switches.push(DesignSwitch {
            time_s,
            position_m,
            to,
        });
    }

    /// An entry into `zone`, needing `need`; `fit`: the train already plans on it or a poorer one.
    pub fn entered(
        &mut self,
        zone: usize,
        need: RailCondition,
        fit: bool,
        reported_ahead: bool,
        time_s: f64,
        pos: f64,
    ) {
        let mut e = ZoneEntry::fixed(zone, time_s, pos);
        e.needed = Some(need);
        e.reported_ahead = reported_ahead;
        if fit {
            let last = self.switches.last();
            e.lead_s = Some(time_s - last.map_or(0.0, |s| s.time_s));
            e.lead_m = last.map(|s| pos - s.position_m);
            self.pending = None;
        } else {
            self.pending = Some((self.entries.len(), need));
        }
        self.entries.push(e);
    }

    /// The pending entry got its fit design at (time, position): a negative lead.
    pub fn resolve_pending(&mut self, time_s: f64, position_m: f64) {
        if let Some((i, _)) = self.pending.take() {
            let e = &mut self.entries[i];
            e.lead_s = Some(e.time_s - time_s);
            e.lead_m = Some(e.position_m - position_m);
        }
    }

    /// Counts the violations of this train's rows near its zone changes.
    pub fn count_near_zone_changes(&mut self, rows: &[Row]) {
        let near = |t: f64| {
            self.zone_change_times_s
                .iter()
                .any(|&c| (t - c).abs() <= ZONE_CHANGE_WINDOW_S)
        };
        let mine = rows
            .iter()
            .filter(|r| r.train == self.train && near(r.time_s));
        let (mut safety, mut tube) = (0, 0);
        for r in mine {
            safety += usize::from(r.safety_violation);
            let bound = r.tube_bound_v_mps;
            tube += usize::from(bound > 0.0 && r.tube_error_v_mps.abs() > bound);
        }
        self.safety_violations_near_zone_changes = safety;
        self.speed_tube_violations_near_zone_changes = tube;
    }
}
