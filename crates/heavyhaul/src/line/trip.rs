//! Trip feasibility (docs/method.md §12): can one train carry the line? A train on the adhesion
//! it can be sure of (the worst actual adhesion, `actual_min_factor`·μ0) runs the line from its
//! start at the best speed the line allows (the leader's cruise, below the line limit by its
//! margin), at the most traction the plan may use (its input set tightened by the tube margin
//! and the followers' reserve, as the leader plans), gaining speed where it can and losing it
//! on the climbs it cannot hold. Where its speed runs out, the plan cannot carry it: the trip
//! is not feasible there, and a stall is predicted, not a surprise. The same at full traction
//! says whether any plan could.

use super::stretch::{grid, Stretch};
use super::LINE_CHECK_STEP_M;
use crate::adhesion::RailCondition;
use crate::control::ControlContext;
use crate::error::Result;
use serde::Serialize;
use std::fmt::Write;

/// Below this speed a train counts as stopped, m/s (as the leader's nominal run).
pub const STOP_SPEED_MPS: f64 = 0.5;

/// One climb a train cannot clear even entering it at the best speed the line allows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TripStop {
    /// Where its head comes to a stop, m.
    pub stop_m: f64,
    /// The climb: the stretch around the stop where a standing train cannot gain speed, m.
    #[serde(flatten)]
    pub climb: Stretch,
    /// The speed it had where it began to lose the speed it stops with, m/s.
    pub entry_speed_mps: f64,
}

/// "stops at km A on the climb km B–C (entering at V km/h)", as `check` and the report say it.
impl std::fmt::Display for TripStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "stops at km {:.1} on the climb {} (entering at {:.0} km/h)",
            self.stop_m / 1000.0,
            self.climb.km(),
            self.entry_speed_mps * 3.6
        )
    }
}

/// Whether one train of the scenario's consist can carry the line under one rail condition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TripFeasibility {
    /// The rail condition.
    pub condition: RailCondition,
    /// The adhesion counted on: the worst actual adhesion of the condition, dimensionless.
    pub mu_counted: f64,
    /// The traction the plan leaves unused: the tube margin plus the followers' reserve, m/s².
    pub planning_margin_mps2: f64,
    /// No climb stops the train at the traction the plan may use.
    pub trip_feasible: bool,
    /// Every climb that does, in line order.
    pub stops: Vec<TripStop>,
    /// The climbs that stop it even at full traction (a subset, in line order).
    pub stops_at_full_traction: Vec<TripStop>,
}

/// The trip under every rail condition, in [`RailCondition::ALL`]'s order, each with its own
/// design's planning margin. `ctx` gives the train and the line.
pub fn trip_feasibility(ctx: &ControlContext) -> Result<Vec<TripFeasibility>> {
    RailCondition::ALL
        .iter()
        .map(|&c| {
            let design = crate::control::ControlDesign::new(ctx.scenario, c)?;
            let margin = design.tube.input_margin_mps2 + ctx.scenario.leader.follower_reserve_mps2;
            trip_for(ctx, c, margin)
        })
        .collect()
}

/// [`trip_feasibility`] of a scenario alone (with its own gradient map).
pub fn of_scenario(scenario: &crate::scenario::Scenario) -> Result<Vec<TripFeasibility>> {
    let design = crate::control::ControlDesign::new(scenario, scenario.condition)?;
    let map = crate::train::grade_map::GradeForceMap::new(&scenario.train, &scenario.track)?;
    trip_feasibility(&ControlContext::new(scenario, &design).with_grade_map(&map))
}

/// The trip under one rail condition, the plan leaving `margin_mps2` of traction unused.
pub fn trip_for(
    ctx: &ControlContext,
    condition: RailCondition,
    margin_mps2: f64,
) -> Result<TripFeasibility> {
    let mu = ctx.scenario.adhesion.mu0(condition) * ctx.scenario.adhesion.actual_min_factor;
    let stops = stops(ctx, mu, margin_mps2)?;
    Ok(TripFeasibility {
        condition,
        mu_counted: mu,
        planning_margin_mps2: margin_mps2,
        trip_feasible: stops.is_empty(),
        stops_at_full_traction: self::stops(ctx, mu, 0.0)?,
        stops,
    })
}

/// The climbs a train at `mu`, leaving `margin_mps2` of its traction unused, stops on.
fn stops(ctx: &ControlContext, mu: f64, margin_mps2: f64) -> Result<Vec<TripStop>> {
    let s = ctx.scenario;
    let behind = s.train.consist.vehicle_centre_offsets_m();
    let first = s.track.start_m() + behind.last().copied().unwrap_or(0.0);
    let heads = grid(s.track.start_m(), LINE_CHECK_STEP_M, first, s.track.end_m());
    let net = |h: f64, v: f64| -> Result<f64> {
        let u_max = (ctx.limits(mu, v).u_max - margin_mps2).max(0.0);
        Ok(u_max + ctx.passive_accel(h, v)?)
    };
    let cap = |h: f64| {
        let ls = &s.leader;
        ls.cruise_speed_mps
            .min(ctx.speed_limit(h) - ls.speed_limit_margin_mps)
            .max(STOP_SPEED_MPS)
    };
    let mut stops = Vec::new();
    let Some(&h0) = heads.first() else {
        return Ok(stops);
    };
    let mut v = cap(h0);
    // Where the speed started to fall before a stop, and the speed there.
    let mut climb: Option<(f64, f64)> = None;
    let mut k = 1;
    while k < heads.len() {
        let (from, h) = (heads[k - 1], heads[k]);
        let a = net(from, v)?;
        match (a < 0.0, climb) {
            (true, None) => climb = Some((from, v)),
            (false, _) => climb = None,
            _ => {}
        }
        let v2 = v * v + 2.0 * a * (h - from);
        if v2 > STOP_SPEED_MPS * STOP_SPEED_MPS {
            v = v2.sqrt().min(cap(h));
            k += 1;
            continue;
        }
        // Stopped: the climb is where a standing train cannot gain speed, around the stop.
        let standing = |i: usize| net(heads[i], STOP_SPEED_MPS).map(|a| a < 0.0);
        let mut j = k;
        while j + 1 < heads.len() && standing(j)? {
            j += 1;
        }
        let mut i = k;
        while i > 0 && standing(i - 1)? {
            i -= 1;
        }
        let (start, entry) = (heads[i], climb.map_or(v, |c| c.1));
        stops.push(TripStop {
            stop_m: h,
            climb: Stretch {
                start_m: start,
                end_m: heads[j],
            },
            entry_speed_mps: entry,
        });
        climb = None;
        v = STOP_SPEED_MPS;
        k = j + 1;
    }
    Ok(stops)
}

/// The trip check as `heavyhaul check` prints it: a line per rail condition with a stop,
/// naming the km where the train stops and the climb, or one line saying there is none.
pub fn describe(trips: &[TripFeasibility]) -> String {
    let mut out = String::from(
        "  trip check (one train on the worst actual adhesion at the traction the plan may use, entering every climb at the best speed the line allows):\n",
    );
    if trips.iter().all(|t| t.trip_feasible) {
        out.push_str("    every climb is cleared in every rail condition\n");
    }
    for t in trips.iter().filter(|t| !t.trip_feasible) {
        let stops: Vec<String> = t.stops.iter().map(TripStop::to_string).collect();
        let full = if t.stops_at_full_traction.is_empty() {
            "; at full traction it would clear them".to_string()
        } else {
            let kms: Vec<String> = t
                .stops_at_full_traction
                .iter()
                .map(|s| format!("km {:.1}", s.stop_m / 1000.0))
                .collect();
            format!("; even at full traction it stops at {}", kms.join(", "))
        };
        let _ = writeln!(
            out,
            "  warning: {}: not trip-feasible (mu {:.3}, {:.4} m/s² of traction kept back): the consist {}{full}",
            t.condition,
            t.mu_counted,
            t.planning_margin_mps2,
            stops.join("; ")
        );
    }
    out
}
