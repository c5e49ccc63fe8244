//! Plans the platoon's gaps (docs/method.md §12) from the leader's nominal motion along the line.
//!
//! Where gradients differ along the platoon, no common acceleration may exist: a rigid formation
//! (same speed at the same time) is then impossible. The plan instead has every follower repeat
//! the leader's planned motion at the same places, τ_i = (i − 1)·τ later: each train then meets
//! the grades the leader met, with the speeds the leader could hold there, so what the leader can
//! do every train can. At constant speed this is exactly the rigid formation (τ = t_d + (S_d + L)/v),
//! so the plan differs from it only where the speed changes. Where the replica's gaps would still
//! come within a margin of the safety spacing (25), that pair's spacing is opened by the deficit
//! along a ramp that starts before the stretch and closes after it.

use crate::control::context::ControlContext;
use crate::control::leader::gap_plan::{GapPlan, GapReference, OffsetTable, Opening};
use crate::control::leader::nominal_run::LeaderMotion;
use crate::error::{Error, Result};

/// Passes over the deficits at most.
const MAX_PASSES: usize = 4;
/// Grid step of the offset table, m.
const TABLE_STEP_M: f64 = 10.0;
/// Half-width of the moving average that smooths the table before differentiating it, points.
const SMOOTH_POINTS: usize = 5;
/// Openings ramp over at least this much leader travel, m.
const MIN_RAMP_M: f64 = 500.0;

/// What the planner aims for.
#[derive(Debug, Clone, Copy)]
pub struct GapPlanner {
    /// Keep each gap this far above the safety spacing, m.
    pub margin_m: f64,
    /// The largest acceleration an opening may ask of a follower (Ë), m/s².
    pub opening_accel_mps2: f64,
    /// What the followers' places replicate during the run.
    pub reference: GapReference,
}

impl GapPlanner {
    /// The plan for the leader's nominal `motion`.
    pub fn plan(&self, ctx: &ControlContext, motion: &LeaderMotion) -> Result<GapPlan> {
        let tau = self.headway_s(ctx, motion.speed_mps[0])?;
        let mut plan = GapPlan {
            table: Some(replica_table(ctx, motion, tau)),
            openings: Vec::new(),
            headway_s: tau,
            reference: self.reference,
        };
        for _ in 0..MAX_PASSES {
            let added = self.openings(ctx, motion, tau, &plan);
            if added.is_empty() {
                break;
            }
            plan.openings.extend(added);
        }
        Ok(plan)
    }

    /// τ: the time the rigid formation's spacing takes at the initial speed.
    fn headway_s(&self, ctx: &ControlContext, v0: f64) -> Result<f64> {
        if v0 < 1.0 {
            return Err(Error::Other(format!(
                "gap planning needs a moving platoon: initial speed {v0:.2} m/s"
            )));
        }
        Ok(ctx.desired_gap(v0) / v0)
    }

    /// New openings where the replica's gaps (with the openings so far) come short.
    fn openings(
        &self,
        ctx: &ControlContext,
        m: &LeaderMotion,
        tau: f64,
        plan: &GapPlan,
    ) -> Vec<Opening> {
        let trains = ctx.scenario.platoon.trains;
        let length = ctx.scenario.train.length_m();
        let v = ctx.scenario.leader.cruise_speed_mps;
        let mut added = Vec::new();
        for i in 2..=trains {
            let deficit: Vec<f64> = (0..m.position_m.len())
                .map(|k| {
                    let t = k as f64 * m.dt;
                    let (sp, vp) = m.at(t - (i - 2) as f64 * tau);
                    let (so, vo) = m.at(t - (i - 1) as f64 * tau);
                    let extra = plan.openings.iter().filter(|o| o.train == i);
                    let opened: f64 = extra.map(|o| o.value_at(m.position_m[k])).sum();
                    let gap = sp - so - length + opened;
                    ctx.safety_spacing(vp, vo) + self.margin_m - gap
                })
                .collect();
            for (a, b, height) in short_stretches(&deficit) {
                let ramp =
                    std::f64::consts::PI * v * (height / (2.0 * self.opening_accel_mps2)).sqrt();
                let ramp = ramp.max(MIN_RAMP_M);
                // An opening that would have to start before the run is open from the start.
                let start = m.position_m[a];
                let start = if start - ramp < m.position_m[0] {
                    m.position_m[0]
                } else {
                    start
                };
                added.push(Opening {
                    train: i,
                    start_m: start,
                    end_m: m.position_m[b].max(start),
                    height_m: height,
                    ramp_m: ramp,
                });
            }
        }
        added
    }
}

/// E_i(s) = s − s_1(t(s) − τ_i) − (i − 1)·(t_d·v_1 + S_d + L) on a grid of leader positions,
/// smoothed, with its derivatives by central differences.
fn replica_table(ctx: &ControlContext, m: &LeaderMotion, tau: f64) -> OffsetTable {
    let trains = ctx.scenario.platoon.trains;
    let start = m.position_m[0];
    let end = *m.position_m.last().expect("two samples");
    let n = ((end - start) / TABLE_STEP_M).floor() as usize + 1;
    let mut values = vec![Vec::new(); trains];
    for (j, row) in values.iter_mut().enumerate().skip(1) {
        let raw: Vec<f64> = (0..n)
            .map(|k| {
                let s = start + k as f64 * TABLE_STEP_M;
                let t = m.time_at(s);
                let (_, v1) = m.at(t);
                let (behind, _) = m.at(t - j as f64 * tau);
                s - behind - j as f64 * ctx.desired_gap(v1)
            })
            .collect();
        *row = differentiate(&smooth(&raw), TABLE_STEP_M);
    }
    OffsetTable {
        start_m: start,
        step_m: TABLE_STEP_M,
        values,
    }
}

fn smooth(x: &[f64]) -> Vec<f64> {
    (0..x.len())
        .map(|k| {
            let (a, b) = (
                k.saturating_sub(SMOOTH_POINTS),
                (k + SMOOTH_POINTS).min(x.len() - 1),
            );
            x[a..=b].iter().sum::<f64>() / (b - a + 1) as f64
        })
        .collect()
}

/// (value, first, second derivative) per point; one-sided at the ends.
fn differentiate(x: &[f64], h: f64) -> Vec<[f64; 3]> {
    let n = x.len();
    (0..n)
        .map(|k| {
            if n < 3 {
                return [x[k], 0.0, 0.0];
            }
            let c = k.clamp(1, n - 2);
            let d1 = (x[c + 1] - x[c - 1]) / (2.0 * h);
            let d2 = (x[c + 1] - 2.0 * x[c] + x[c - 1]) / (h * h);
            [x[k], d1, d2]
        })
        .collect()
}

/// Runs of positive deficit as (first step, last step, largest deficit); runs closer than a
/// minute of steps are merged, so that ramps do not overlap.
fn short_stretches(deficit: &[f64]) -> Vec<(usize, usize, f64)> {
    const MERGE_STEPS: usize = 120;
    let mut runs: Vec<(usize, usize, f64)> = Vec::new();
    for (k, &d) in deficit.iter().enumerate() {
        if d <= 0.0 {
            continue;
        }
        match runs.last_mut() {
            Some(run) if k <= run.1 + MERGE_STEPS => {
                run.1 = k;
                run.2 = run.2.max(d);
            }
            _ => runs.push((k, k, d)),
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_stretches_are_found_and_merged() {
        let mut d = vec![-1.0; 1000];
        d[10..20].fill(5.0);
        d[15] = 8.0;
        d[100..110].fill(1.0);
        d[500..510].fill(2.0);
        assert_eq!(short_stretches(&d), vec![(10, 109, 8.0), (500, 509, 2.0)]);
        assert!(short_stretches(&[-1.0; 10]).is_empty());
    }

    #[test]
    fn derivatives_of_a_parabola_are_exact() {
        let x: Vec<f64> = (0..50)
            .map(|k| 0.5 * 3.0 * (k as f64 * 10.0).powi(2))
            .collect();
        for (k, d) in differentiate(&x, 10.0).iter().enumerate().skip(1).take(47) {
            assert!((d[1] - 3.0 * k as f64 * 10.0).abs() < 1e-9);
            assert!((d[2] - 3.0).abs() < 1e-9);
        }
    }

    /// At constant speed the replica is the rigid formation: E = 0.
    #[test]
    fn the_replica_of_a_constant_speed_is_the_rigid_formation() {
        let sc = crate::scenario::load("../../scenarios/paper.toml".as_ref()).unwrap();
        let design =
            crate::control::ControlDesign::new(&sc, crate::adhesion::RailCondition::Dry).unwrap();
        let ctx = ControlContext::new(&sc, &design);
        let v = 19.0;
        let m = LeaderMotion {
            dt: 0.5,
            position_m: (0..2000).map(|k| 5000.0 + v * 0.5 * k as f64).collect(),
            speed_mps: vec![v; 2000],
        };
        let tau = ctx.desired_gap(v) / v;
        let t = replica_table(&ctx, &m, tau);
        for row in &t.values[1..] {
            assert!(row.iter().all(|e| e[0].abs() < 1e-6 && e[1].abs() < 1e-9));
        }
    }
}
