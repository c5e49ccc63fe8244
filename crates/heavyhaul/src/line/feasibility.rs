//! The formation feasibility map (docs/method.md §12): for leader positions s on a grid, with train i's
//! head at s − (i−1)·(S_d + t_d·v + L) (the formation at speed v), each train's holdable
//! acceleration interval, their common intersection and the stretches where it is empty — for
//! the nominal input sets and for the Tube-MPC's tightened ones.

use super::capability::{Capability, ExtraBraking};
use super::stretch::{grid, runs, Stretch};
use crate::adhesion::RailCondition;
use crate::control::{ControlContext, ControlDesign};
use crate::error::{Error, InputError, Location, Result};
use crate::line::AccelInterval;
use crate::scenario::Scenario;
use crate::train::grade_map::GradeForceMap;
use serde::Serialize;
use std::path::Path;

/// Grid step of the map when none is given, m.
pub const DEFAULT_STEP_M: f64 = 50.0;

/// How the map is sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeasibilityOptions {
    /// Distance between leader positions, m.
    pub step_m: f64,
    /// The formation's speed, m/s; `None` is the leader's cruise speed.
    pub speed_mps: Option<f64>,
}

impl Default for FeasibilityOptions {
    fn default() -> Self {
        FeasibilityOptions {
            step_m: DEFAULT_STEP_M,
            speed_mps: None,
        }
    }
}

/// The most leader positions one map samples (each holds every train's intervals): 200,000,
/// a 10,000 km line at the default step.
pub const MAX_MAP_SAMPLES: usize = 200_000;

impl FeasibilityOptions {
    /// Refuses a step or speed that is not positive and finite, or a step so fine that the map
    /// of `track` would exceed [`MAX_MAP_SAMPLES`], naming `source` and the keys as
    /// `key("step_m")`, `key("speed_mps")` would be spelled there.
    pub fn validate_as(
        &self,
        track: &crate::track::TrackProfile,
        source: &Path,
        key: impl Fn(&str) -> String,
    ) -> Result<()> {
        let bad = |field: &str, value: f64, what: &str| {
            Error::from(InputError::new(
                source,
                Location::Key(key(field)),
                format!("{value}"),
                format!("must be {what}"),
            ))
        };
        if !(self.step_m.is_finite() && self.step_m > 0.0) {
            return Err(bad("step_m", self.step_m, "a positive, finite length in m"));
        }
        let finest = track.length_m() / MAX_MAP_SAMPLES as f64;
        if self.step_m < finest {
            let what = format!(
                "at least {finest:.4} m on this {:.1} km line: a map holds at most {MAX_MAP_SAMPLES} samples",
                track.length_m() / 1e3
            );
            return Err(bad("step_m", self.step_m, &what));
        }
        match self.speed_mps {
            Some(v) if !(v.is_finite() && v > 0.0) => {
                Err(bad("speed_mps", v, "a positive, finite speed"))
            }
            _ => Ok(()),
        }
    }
}

/// One train at one sample of the map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrainSample {
    /// The train's head position, m: the leader's minus (i − 1) head-to-head gaps.
    pub head_m: f64,
    /// Holdable accelerations within U(μ0, v) (and the extra brake), m/s².
    pub nominal: AccelInterval,
    /// The same within U(μ0, v) ⊖ the tube's input margin, m/s².
    pub tightened: AccelInterval,
}

/// The formation with its leader at `position_m`.
#[derive(Debug, Clone, PartialEq)]
pub struct MapSample {
    /// The leader's head position, m.
    pub position_m: f64,
    /// Train 1 (the leader) first.
    pub trains: Vec<TrainSample>,
    /// The intersections over all trains; empty when `lo > hi`.
    pub nominal: AccelInterval,
    /// Intersection of the trains' tightened intervals (Tube-MPC), m/s²; empty when `lo > hi`.
    pub tightened: AccelInterval,
}

/// A stretch of leader positions where the formation has no common acceleration.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InfeasibleStretch {
    /// Leader positions from the first to the last infeasible sample, m.
    #[serde(flatten)]
    pub stretch: Stretch,
    /// The trains (1-based) whose intervals bound the empty intersection somewhere on it: the
    /// one with the highest lower end and the one with the lowest upper end.
    pub trains: Vec<usize>,
    /// The largest lo − hi of the intersection on the stretch, m/s².
    pub worst_conflict_mps2: f64,
}

/// The map of one rail condition.
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibilityMap {
    /// The rail condition mapped.
    pub condition: RailCondition,
    /// Nominal adhesion μ0 the intervals are taken at, dimensionless.
    pub mu0: f64,
    /// The formation's speed, m/s (the leader's cruise speed unless given).
    pub speed_mps: f64,
    /// Head-to-head distance between adjacent trains, m.
    pub gap_m: f64,
    /// Distance between the leader positions sampled, m.
    pub step_m: f64,
    /// Tube-MPC's input margin taken off U(μ0, v) for the tightened intervals, m/s².
    pub tube_margin_mps2: f64,
    /// Whether an extra (air) brake was counted on the braking side.
    pub extra_braking: bool,
    /// One sample per leader position, in increasing position.
    pub samples: Vec<MapSample>,
    /// Stretches where the nominal intervals have no common acceleration.
    pub nominal_stretches: Vec<InfeasibleStretch>,
    /// Stretches where the tightened intervals have no common acceleration.
    pub tightened_stretches: Vec<InfeasibleStretch>,
}

impl FeasibilityMap {
    /// The map of `condition`, with that condition's offline design (for μ0 and the margin).
    pub fn compute(
        scenario: &Scenario,
        condition: RailCondition,
        extra: &ExtraBraking,
        options: FeasibilityOptions,
    ) -> Result<Self> {
        let design = ControlDesign::new(scenario, condition)?;
        Self::with_design(scenario, &design, extra, options)
    }

    /// The map for a given design: its μ0, and its tube margin for the tightened sets.
    pub fn with_design(
        scenario: &Scenario,
        design: &ControlDesign,
        extra: &ExtraBraking,
        options: FeasibilityOptions,
    ) -> Result<Self> {
        options.validate_as(
            &scenario.track,
            Path::new("feasibility options"),
            str::to_string,
        )?;
        let grade_map = GradeForceMap::new(&scenario.train, &scenario.track)?;
        let ctx = ControlContext::new(scenario, design).with_grade_map(&grade_map);
        let v = options
            .speed_mps
            .unwrap_or(scenario.leader.cruise_speed_mps);
        let gap_m = ctx.desired_gap(v);
        let margin = design.tube.input_margin_mps2;
        let cap = |m| Capability {
            ctx: &ctx,
            mu: design.mu0,
            extra,
            margin_mps2: m,
        };
        let (nominal, tightened) = (cap(0.0), cap(margin));
        let positions = leader_positions(scenario, gap_m, options.step_m)?;
        let samples = positions
            .iter()
            .map(|&s| sample(scenario.platoon.trains, gap_m, s, v, &nominal, &tightened))
            .collect::<Result<Vec<_>>>()?;
        Ok(FeasibilityMap {
            condition: design.condition,
            mu0: design.mu0,
            speed_mps: v,
            gap_m,
            step_m: options.step_m,
            tube_margin_mps2: margin,
            extra_braking: extra.is_given(),
            nominal_stretches: stretches(&samples, |m| m.nominal, |t| t.nominal),
            tightened_stretches: stretches(&samples, |m| m.tightened, |t| t.tightened),
            samples,
        })
    }
}

/// The grid of leader positions at which every train of the formation stands on the track.
fn leader_positions(scenario: &Scenario, gap_m: f64, step_m: f64) -> Result<Vec<f64>> {
    let track = &scenario.track;
    let offsets = scenario.train.consist.vehicle_centre_offsets_m();
    let behind = offsets.last().copied().unwrap_or(0.0);
    let first = track.start_m() + behind + (scenario.platoon.trains - 1) as f64 * gap_m;
    if first > track.end_m() {
        return Err(Error::Inconsistent(format!(
            "the track ({:.1} km) is shorter than the formation of {} trains at {gap_m:.0} m spacing ({:.1} km)",
            track.length_m() / 1000.0,
            scenario.platoon.trains,
            (first - track.start_m()) / 1000.0
        )));
    }
    Ok(grid(track.start_m(), step_m, first, track.end_m()))
}

fn sample(
    trains: usize,
    gap_m: f64,
    s: f64,
    v: f64,
    nominal: &Capability,
    tightened: &Capability,
) -> Result<MapSample> {
    let all = AccelInterval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };
    let mut out = MapSample {
        position_m: s,
        trains: Vec::with_capacity(trains),
        nominal: all,
        tightened: all,
    };
    for i in 0..trains {
        let head_m = s - i as f64 * gap_m;
        let t = TrainSample {
            head_m,
            nominal: nominal.interval(head_m, v)?,
            tightened: tightened.interval(head_m, v)?,
        };
        out.nominal = intersect(out.nominal, t.nominal);
        out.tightened = intersect(out.tightened, t.tightened);
        out.trains.push(t);
    }
    Ok(out)
}

fn intersect(a: AccelInterval, b: AccelInterval) -> AccelInterval {
    AccelInterval {
        lo: a.lo.max(b.lo),
        hi: a.hi.min(b.hi),
    }
}

/// The runs of samples whose common interval (`common`) is empty, with the trains that bound it.
fn stretches(
    samples: &[MapSample],
    common: impl Fn(&MapSample) -> AccelInterval,
    own: impl Fn(&TrainSample) -> AccelInterval,
) -> Vec<InfeasibleStretch> {
    let flags: Vec<bool> = samples.iter().map(|m| common(m).is_empty()).collect();
    runs(&flags)
        .into_iter()
        .map(|(a, b)| {
            let mut trains = Vec::new();
            let mut worst = f64::NEG_INFINITY;
            for m in &samples[a..=b] {
                let c = common(m);
                worst = worst.max(c.lo - c.hi);
                let by = |key: &dyn Fn(&TrainSample) -> f64| {
                    (0..m.trains.len())
                        .max_by(|&x, &y| key(&m.trains[x]).total_cmp(&key(&m.trains[y])))
                        .map(|k| k + 1)
                };
                trains.extend(by(&|t| own(t).lo));
                trains.extend(by(&|t| -own(t).hi));
            }
            trains.sort_unstable();
            trains.dedup();
            InfeasibleStretch {
                stretch: Stretch {
                    start_m: samples[a].position_m,
                    end_m: samples[b].position_m,
                },
                trains,
                worst_conflict_mps2: worst,
            }
        })
        .collect()
}
