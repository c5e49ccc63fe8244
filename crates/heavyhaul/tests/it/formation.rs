//! The formation against its plan: the true errors of a train held back far beyond the
//! controllers' recovery clip, the gap-plan deviation cross-checked against the rows, and the
//! trip.

use crate::common::*;
use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::{
    new_follower, ControlContext, ControllerKind, FollowerCommand, FollowerController,
    FollowerObservation, Tube,
};
use heavyhaul::error::Result;
use heavyhaul::metrics::FORMATION_LOST_M;
use heavyhaul::sim::{self, record::Row, RunResult, RunSpec};

/// A follower whose train is held back by a fault: between steps `from` and `to` it brakes
/// with its full electric brake whatever its controller asks; otherwise its controller drives.
struct HeldBack {
    inner: Box<dyn FollowerController>,
    from: usize,
    to: usize,
}

impl FollowerController for HeldBack {
    fn tube(&self) -> Tube {
        self.inner.tube()
    }

    fn command(
        &mut self,
        ctx: &ControlContext,
        obs: &FollowerObservation,
    ) -> Result<FollowerCommand> {
        let cmd = self.inner.command(ctx, obs)?;
        if (self.from..self.to).contains(&obs.step) {
            let u_min = ctx.nominal_limits(obs.speed_mps).u_min;
            return Ok(FollowerCommand {
                u_commanded: u_min,
                ..cmd
            });
        }
        Ok(cmd)
    }
}

/// Runs `spec` with train 2 held back over steps `from..to`.
fn held_back_run(spec: RunSpec, from: usize, to: usize) -> RunResult {
    let s = paper();
    let kind = spec.controller;
    let mut made = 0;
    let mut sim = sim::ClosedLoop::with_followers(&s, spec, |ctx, options| {
        made += 1;
        let inner = new_follower(kind, ctx.scenario, ctx.design, options);
        if made == 1 {
            Box::new(HeldBack { inner, from, to })
        } else {
            inner
        }
    })
    .unwrap();
    while !sim.is_done() {
        sim.step().unwrap();
    }
    sim.finish()
}

fn rows_of(run: &RunResult, train: usize) -> impl Iterator<Item = &Row> {
    run.rows.iter().filter(move |r| r.train == train)
}

/// A train held back ~1 km: its row keeps the true error, the controller's column the clip, and
/// |gap − desired gap| equals the true adjacent error at every follower step.
#[test]
fn a_train_held_back_beyond_the_clip_reports_its_true_error() {
    let s = paper();
    let spec = spec(&s, ControllerKind::Mpc, RailCondition::Dry, 1.0, 7, 700);
    let run = held_back_run(spec, 20, 200);
    let worst = rows_of(&run, 2)
        .max_by(|a, b| a.delta_s_m.total_cmp(&b.delta_s_m))
        .unwrap();
    assert!(worst.delta_s_m > 700.0, "held back {} m", worst.delta_s_m);
    assert_eq!(
        worst.controller_delta_s_m, 500.0,
        "the controller sees the clip"
    );
    assert!(run.counters.recovery_steps > 0);
    // Below the clip the two columns agree.
    let first = rows_of(&run, 2).nth(5).unwrap();
    assert_eq!(first.delta_s_m, first.controller_delta_s_m);

    let trains = run.trains;
    for k in 0..run.rows.len() / trains {
        for j in 1..trains {
            let (r, p) = (&run.rows[k * trains + j], &run.rows[k * trains + j - 1]);
            let adjacent = r.delta_s_m - if j == 1 { 0.0 } else { p.delta_s_m };
            let deviation = r.gap_m - r.desired_spacing_m;
            assert!(
                (deviation - adjacent).abs() < 1e-6,
                "step {k} train {}: gap − desired {deviation} against Δs_i − Δs_i−1 {adjacent}",
                j + 1
            );
        }
    }

    let m = heavyhaul::compute_metrics(&run, s.metrics.steady_state_start_s);
    let f2 = &m.followers[0];
    let window = |r: &&Row| r.time_s >= m.window.start_s - 1e-9;
    let by_hand = rows_of(&run, 2)
        .filter(window)
        .map(|r| (r.gap_m - r.desired_spacing_m).abs())
        .fold(0.0, f64::max);
    assert_eq!(f2.gap_plan.max_gap_plan_deviation_m, by_hand);
    assert!(f2.gap_plan.max_gap_plan_deviation_m > 700.0);
    let lost = rows_of(&run, 2)
        .filter(window)
        .filter(|r| (r.gap_m - r.desired_spacing_m).abs() > FORMATION_LOST_M)
        .count();
    assert_eq!(f2.gap_plan.formation_lost_steps, lost);
    assert!(m.gap_plan.formation_lost_steps >= lost);
    assert_eq!(
        m.gap_plan.max_gap_plan_deviation_m,
        m.followers
            .iter()
            .map(|f| f.gap_plan.max_gap_plan_deviation_m)
            .fold(0.0, f64::max)
    );
    // The adjacent error is no longer the clip's 500 m.
    assert!(m.adjacent.max_spacing_error_m > 700.0);
    // The paper's line opens no gap.
    assert_eq!(m.mean_gap_opening_m, 0.0);

    // Train 2 (and the trains behind it) covered less than the leader.
    let t = &m.trip;
    let by_hand: Vec<f64> = (1..=trains)
        .map(|i| {
            let mut rs = rows_of(&run, i);
            let first = rs.next().unwrap().position_m;
            rs.last().unwrap().position_m - first
        })
        .collect();
    assert_eq!(t.distance_m, by_hand);
    assert_eq!(t.leader_distance_m, by_hand[0]);
    // The held-back train is the one that covered least (~700 m short of ~6.6 km).
    assert_eq!(t.min_distance_ratio, by_hand[1] / by_hand[0], "{t:?}");
    assert!(
        t.min_distance_ratio > 0.8 && t.min_distance_ratio < 0.95,
        "{t:?}"
    );
}

/// A follower held back about 300 m by a fault (full electric brake for 57.5 s) is brought back
/// within 30 m of its planned gap (60 m for PID), with no safety violation, in a time each
/// controller reports. Not the paper's Tube-MPC: its ancillary law feeds no spacing error back
/// and its nominal state is never re-set, so it keeps an offset (about 100 m here after 900 s).
#[test]
fn a_follower_held_back_300_m_is_brought_back_into_formation() {
    let s = paper();
    for (kind, band_m) in [
        (ControllerKind::Mpc, 30.0),
        (ControllerKind::RpiTubeMpc, 30.0),
        (ControllerKind::Pid, 60.0),
    ] {
        let spec = spec(&s, kind, RailCondition::Dry, 1.0, 7, 2000);
        let (from, to) = (20, 135);
        let run = held_back_run(spec, from, to);
        let pair = |r: &Row| (r.gap_m - r.desired_spacing_m).abs();
        let held = rows_of(&run, 2).map(pair).fold(0.0, f64::max);
        assert!((250.0..450.0).contains(&held), "{kind}: held back {held} m");
        let released = rows_of(&run, 2).find(|r| r.step == to).unwrap().time_s;
        // The first step from which every later step of the pair stays within the band.
        let rows: Vec<&Row> = rows_of(&run, 2).collect();
        let back = (0..rows.len())
            .rev()
            .take_while(|&k| pair(rows[k]) <= band_m)
            .last()
            .map(|k| rows[k].time_s);
        let last = pair(rows[rows.len() - 1]);
        let back = back.unwrap_or_else(|| {
            panic!("{kind}: never back within {band_m} m ({last:.1} m at the end)")
        });
        assert!(back > released, "{kind}");
        assert!(
            back - released < 400.0,
            "{kind}: back within {band_m} m after {} s",
            back - released
        );
        eprintln!(
            "{kind}: held back {held:.0} m, back within {band_m} m {:.0} s after the release",
            back - released
        );
        assert!(run.rows.iter().all(|r| !r.safety_violation), "{kind}");
        let m = heavyhaul::compute_metrics(&run, s.metrics.steady_state_start_s);
        assert_eq!(m.safety_violations, 0, "{kind}");
    }
}
