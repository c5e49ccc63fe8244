//! The acceleration interval one train can hold at head position s and speed v under adhesion
//! μ: [u_min(μ, v) − air(v) + passive(s, v), u_max(μ, v) + passive(s, v)], passive = −r(v)/M +
//! the per-vehicle gradient acceleration (docs/method.md §12, feasibility map).

use crate::control::ControlContext;
use crate::error::Result;
use crate::line::AccelInterval;
use std::fmt;
use std::sync::Arc;

/// Braking beyond the locomotive's electric brake: the steady full-service retarding
/// deceleration of one train at speed v, m/s² (≥ 0). It never enters the electric input set U,
/// so the global input bound does not apply to it. `none()` is zero.
#[derive(Clone, Default)]
pub struct ExtraBraking {
    full_service_decel: Option<Arc<dyn Fn(f64) -> f64 + Send + Sync>>,
}

impl ExtraBraking {
    /// No brake beyond the electric one.
    pub fn none() -> Self {
        ExtraBraking::default()
    }

    /// A brake whose steady full-service deceleration at speed v (m/s) is `decel(v)`, m/s².
    pub fn full_service(decel: impl Fn(f64) -> f64 + Send + Sync + 'static) -> Self {
        ExtraBraking {
            full_service_decel: Some(Arc::new(decel)),
        }
    }

    /// The scenario's air brake at full service (none when `[air_brake]` is disabled).
    pub fn of_scenario(scenario: &crate::scenario::Scenario) -> Self {
        if !scenario.air_brake.enabled {
            return Self::none();
        }
        let ab = scenario.air_brake;
        let wagons = scenario.train.consist.wagon_count();
        let mass = scenario.train.mass_kg();
        Self::full_service(move |v| ab.full_service_decel_mps2(v, wagons, mass))
    }

    /// Whether a brake was given (a given brake may still be weak).
    pub fn is_given(&self) -> bool {
        self.full_service_decel.is_some()
    }

    /// The deceleration at speed v, m/s²: 0 without a brake; negative or non-finite values of
    /// the given function count as 0, so a faulty curve can only make the check stricter.
    pub fn decel_mps2(&self, v_mps: f64) -> f64 {
        match &self.full_service_decel {
            Some(f) => {
                let a = f(v_mps.max(0.0));
                if a.is_finite() {
                    a.max(0.0)
                } else {
                    0.0
                }
            }
            None => 0.0,
        }
    }
}

impl fmt::Debug for ExtraBraking {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.is_given() {
            "ExtraBraking(full service)"
        } else {
            "ExtraBraking(none)"
        })
    }
}

/// One train's capability model: the electric limits under adhesion `mu`, the extra brake and
/// a margin taken off both sides of the electric set (the tube's, for Tube-MPC; 0 nominal).
#[derive(Clone, Copy)]
pub struct Capability<'a> {
    /// The train, the track map and the scenario's limits.
    pub ctx: &'a ControlContext<'a>,
    /// Adhesion coefficient the electric limits are taken at (μ0 of the condition, usually).
    pub mu: f64,
    /// Braking beyond the electric brake (the air brake at full service), on the low side only.
    pub extra: &'a ExtraBraking,
    /// Margin taken off both sides of U(μ, v), m/s² (the tube's input margin; 0 for nominal).
    pub margin_mps2: f64,
}

impl Capability<'_> {
    /// The accelerations the train can hold with its head at `position_m` at speed `v_mps`:
    /// u ∈ U(μ, v) ⊖ margin, plus the extra brake on the low side, plus the passive acceleration.
    pub fn interval(&self, position_m: f64, v_mps: f64) -> Result<AccelInterval> {
        let lim = self.ctx.limits(self.mu, v_mps).tightened(self.margin_mps2);
        let passive = self.ctx.passive_accel(position_m, v_mps)?;
        Ok(AccelInterval {
            lo: lim.u_min - self.extra.decel_mps2(v_mps) + passive,
            hi: lim.u_max + passive,
        })
    }
}
