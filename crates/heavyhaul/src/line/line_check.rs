//! The line check of `heavyhaul check` : per rail condition, the stretches of
//! head positions where one train (a) cannot climb at its minimum speed, (b) cannot hold the
//! line limit on a descent with the electric brake alone, (c) nor with the air brake at full
//! service too. Warnings only: they never refuse a scenario.

use super::capability::{Capability, ExtraBraking};
use super::stretch::{grid, runs, Stretch};
use crate::adhesion::RailCondition;
use crate::control::ControlContext;
use crate::error::Result;
use crate::units::kmh_to_mps;
use serde::Serialize;
use std::fmt::Write;

/// The speed a climbing train must hold, km/h: the SS4's rated (continuous) speed, where the
/// `[traction]` table's linear part ends (docs/method.md §4.1). Chinese traction calculation sizes the
/// ruling gradient at the locomotive's calculation speed (TB/T 1407); taking the SS4B's as the
/// platoon's minimum is an assumption.
pub const MIN_CLIMB_SPEED_KMH: f64 = 51.5;

/// Grid step of the line check, m: head positions every 10 m, finer than the km to 100 m the
/// warnings print.
pub const LINE_CHECK_STEP_M: f64 = 10.0;

/// What a stretch asks that the train cannot give.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LineWarningKind {
    /// Full traction at μ0 does not hold the minimum speed against resistance and gradient.
    Climb,
    /// The full electric brake at μ0 does not hold the line limit.
    DescentElectric,
    /// The electric brake and the air brake at full service together do not hold it.
    DescentWithAirBrake,
}

impl LineWarningKind {
    pub(crate) fn describe(self) -> String {
        match self {
            LineWarningKind::Climb => {
                format!("cannot climb at {MIN_CLIMB_SPEED_KMH} km/h (full traction at mu0)")
            }
            LineWarningKind::DescentElectric => {
                "cannot hold the line limit on the descent with the electric brake alone".into()
            }
            LineWarningKind::DescentWithAirBrake => {
                "cannot hold the line limit on the descent even with the air brake at full service"
                    .into()
            }
        }
    }
}

/// One stretch a train cannot run as asked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LineWarning {
    /// The rail condition under which the train cannot run the stretch.
    pub condition: RailCondition,
    /// What the train cannot do there: climb, or hold the limit on a descent.
    pub kind: LineWarningKind,
    /// Head positions from the first to the last flagged sample, m.
    #[serde(flatten)]
    pub stretch: Stretch,
    /// The worst acceleration on it at full effort, m/s²: the most negative for a climb, the
    /// most positive for a descent.
    pub worst_accel_mps2: f64,
}

/// Every warning for every rail condition, in [`RailCondition::ALL`]'s order, then by kind and
/// position. `ctx` gives the train and line (its design is not used: μ0 comes from the
/// scenario per condition); `air` is the air brake, [`ExtraBraking::none`] skipping (c).
pub fn check_line(ctx: &ControlContext, air: &ExtraBraking) -> Result<Vec<LineWarning>> {
    let s = ctx.scenario;
    let behind = s.train.consist.vehicle_centre_offsets_m();
    let first = s.track.start_m() + behind.last().copied().unwrap_or(0.0);
    let heads = grid(s.track.start_m(), LINE_CHECK_STEP_M, first, s.track.end_m());
    let none = ExtraBraking::none();
    let mut out = Vec::new();
    for cond in RailCondition::ALL {
        let electric = Capability {
            ctx,
            mu: s.adhesion.mu0(cond),
            extra: &none,
            margin_mps2: 0.0,
        };
        let climb = |h: f64| {
            let v = kmh_to_mps(MIN_CLIMB_SPEED_KMH).min(ctx.speed_limit(h));
            Ok(-electric.interval(h, v)?.hi)
        };
        let hold = |c: Capability, h: f64| Ok(c.interval(h, ctx.speed_limit(h))?.lo);
        out.extend(warnings(cond, LineWarningKind::Climb, &heads, climb, -1.0)?);
        let kind = LineWarningKind::DescentElectric;
        out.extend(warnings(cond, kind, &heads, |h| hold(electric, h), 1.0)?);
        if air.is_given() {
            let both = Capability {
                extra: air,
                ..electric
            };
            let kind = LineWarningKind::DescentWithAirBrake;
            out.extend(warnings(cond, kind, &heads, |h| hold(both, h), 1.0)?);
        }
    }
    Ok(out)
}

/// The runs of heads where `excess(h) > 0`; `sign` turns the largest excess back into the
/// acceleration it stands for.
fn warnings(
    condition: RailCondition,
    kind: LineWarningKind,
    heads: &[f64],
    excess: impl Fn(f64) -> Result<f64>,
    sign: f64,
) -> Result<Vec<LineWarning>> {
    let values = heads
        .iter()
        .map(|&h| excess(h))
        .collect::<Result<Vec<_>>>()?;
    let flags: Vec<bool> = values.iter().map(|&x| x > 0.0).collect();
    Ok(runs(&flags)
        .into_iter()
        .map(|(a, b)| LineWarning {
            condition,
            kind,
            stretch: Stretch {
                start_m: heads[a],
                end_m: heads[b],
            },
            worst_accel_mps2: sign * values[a..=b].iter().copied().fold(f64::MIN, f64::max),
        })
        .collect())
}

/// The warnings as `heavyhaul check` prints them: one line per condition and kind, every
/// stretch named `km A.B–C.D`, or one line saying there are none.
pub fn describe(warnings: &[LineWarning], air_given: bool) -> String {
    let mut out = format!(
        "  line check (head positions; climbs at {MIN_CLIMB_SPEED_KMH} km/h, descents at the line limit; air brake: {}):\n",
        if air_given { "at full service" } else { "none given, not checked" }
    );
    if warnings.is_empty() {
        out.push_str("    every stretch can be climbed and held in every rail condition\n");
    }
    let mut k = 0;
    while k < warnings.len() {
        let (cond, kind) = (warnings[k].condition, warnings[k].kind);
        let group: Vec<&LineWarning> = warnings[k..]
            .iter()
            .take_while(|w| w.condition == cond && w.kind == kind)
            .collect();
        let kms: Vec<String> = group.iter().map(|w| w.stretch.km()).collect();
        let _ = writeln!(
            out,
            "  warning: {cond}: {}: {}",
            kind.describe(),
            kms.join(", ")
        );
        k += group.len();
    }
    out
}
