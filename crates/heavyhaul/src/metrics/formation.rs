//! The formation against its plan (docs/method.md §9): how far each gap is from the planned
//! gap, how long the formation was lost, how much gap the plan opened, and how far each train
//! got. These use the true gaps, never the errors clipped for the controllers.

use super::Samples;
use serde::Serialize;

/// A gap more than this far from its planned value counts as formation lost, m.
pub const FORMATION_LOST_M: f64 = 50.0;

/// One follower's gap against the plan over the statistics window.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Default)]
pub struct GapPlanDeviation {
    /// Largest |gap − desired gap| over the window, m.
    pub max_gap_plan_deviation_m: f64,
    /// Mean |gap − desired gap| over the window, m.
    pub mean_gap_plan_deviation_m: f64,
    /// Window steps with |gap − desired gap| above [`FORMATION_LOST_M`].
    pub formation_lost_steps: usize,
}

/// How far the trains got: the leader's distance and the least share of it any train covered.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Trip {
    /// The leader's distance from the first step's start to the last step's start, m.
    pub leader_distance_m: f64,
    /// Each train's distance over the same steps, leader first, m.
    pub distance_m: Vec<f64>,
    /// The least distance any train covered over the leader's (1 when the leader stood still).
    pub min_distance_ratio: f64,
}

/// Accumulates |gap − desired| samples.
#[derive(Default)]
struct Deviation {
    max: f64,
    sum: f64,
    lost: usize,
    n: usize,
}

impl Deviation {
    fn add(&mut self, d: f64) {
        let d = d.abs();
        self.max = self.max.max(d);
        self.sum += d;
        self.lost += usize::from(d > FORMATION_LOST_M);
        self.n += 1;
    }

    fn merge(&mut self, o: &Deviation) {
        self.max = self.max.max(o.max);
        self.sum += o.sum;
        self.lost += o.lost;
        self.n += o.n;
    }

    fn finish(&self) -> GapPlanDeviation {
        GapPlanDeviation {
            max_gap_plan_deviation_m: self.max,
            mean_gap_plan_deviation_m: self.sum / self.n.max(1) as f64,
            formation_lost_steps: self.lost,
        }
    }
}

fn follower_deviation(s: &Samples, j: usize) -> Deviation {
    let mut d = Deviation::default();
    for (_, r) in s.window_rows(j) {
        d.add(r.gap_m - r.desired_spacing_m);
    }
    d
}

/// Per follower (train 2 first), then pooled over the platoon.
pub(super) fn gap_plan_deviation(s: &Samples) -> (Vec<GapPlanDeviation>, GapPlanDeviation) {
    let mut all = Deviation::default();
    let per: Vec<GapPlanDeviation> = (1..s.trains)
        .map(|j| {
            let d = follower_deviation(s, j);
            all.merge(&d);
            d.finish()
        })
        .collect();
    (per, all.finish())
}

/// The planned opening (desired gap − t_d·v_1 − S_d) averaged over followers and the window, m.
pub(super) fn mean_gap_opening_m(s: &Samples) -> f64 {
    let (mut sum, mut n) = (0.0, 0usize);
    for j in 1..s.trains {
        for (_, r) in s.window_rows(j) {
            sum += r.gap_opening_m;
            n += 1;
        }
    }
    sum / n.max(1) as f64
}

/// Every train's distance over the run's steps and the least share of the leader's.
pub(super) fn trip(s: &Samples) -> Trip {
    let distance_m: Vec<f64> = (0..s.trains)
        .map(|j| match s.steps {
            0 => 0.0,
            n => s.at(n - 1, j).position_m - s.at(0, j).position_m,
        })
        .collect();
    let leader = distance_m.first().copied().unwrap_or(0.0);
    let min_distance_ratio = if leader > 0.0 {
        distance_m
            .iter()
            .map(|d| d / leader)
            .fold(f64::INFINITY, f64::min)
    } else {
        1.0
    };
    Trip {
        leader_distance_m: leader,
        distance_m,
        min_distance_ratio,
    }
}
