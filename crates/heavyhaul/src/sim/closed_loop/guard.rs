//! Safety before formation in the closed loop (docs/method.md §12): the safety filter on every command, and
//! stalls logged where and why they happen.

use super::*;
use crate::sim::events::{OverrideCause, Stall};

/// A train below this speed while it applies traction has stalled, m/s.
const STALL_SPEED_MPS: f64 = 0.5;

impl ClosedLoop {
    /// Safety before formation: every train's command, capped where the line limit or the
    /// safety spacing is near (see [`safety_filter`]); each override is counted and logged.
    pub(super) fn enforce_safety(&mut self) -> Result<()> {
        let world = Arc::clone(&self.world);
        let ctx = world.ctx();
        for j in 0..self.trains {
            let st = self.slots[j].state;
            let t = self.scratch.trains[j];
            let air_now = self.scratch.air_accel.get(j).map_or(0.0, |a| a[0]);
            let at = self.situation(&ctx, j, self.counted_air_brake(j), air_now)?;
            let f = safety_filter::filter(&ctx, &at, t.u_commanded)?;
            let air = self.escalate_to_air_brake(j, st.speed_mps, f.shortfall_mps2);
            let overridden = f.speed_capped || f.spacing_braked || air;
            self.counters.momentum_floor_steps += u64::from(f.momentum_raised);
            // Whatever a controller asks, the command stays within its set U(μ0, v) (to the
            // monitor's tolerance: a solver's last digit is left alone).
            let lim = ctx.nominal_limits(st.speed_mps);
            let tol = safety::INPUT_TOLERANCE_MPS2;
            let inside = (lim.u_min - tol..=lim.u_max + tol).contains(&f.u_mps2);
            let u = if inside {
                f.u_mps2
            } else {
                lim.saturate(f.u_mps2)
            };
            self.scratch.trains[j].u_commanded = u;
            self.counters.safety_override_steps += u64::from(overridden);
            if let Some(kind) = self.slots[j].edges.safety_override.update(overridden) {
                let cause = if f.spacing_braked {
                    OverrideCause::SafetySpacing
                } else if f.speed_capped {
                    OverrideCause::LineLimit
                } else {
                    OverrideCause::SafetySpacingAhead
                };
                let detail = EventDetail::SafetyOverride {
                    cause,
                    with_air_brake: air,
                };
                self.log(j + 1, kind, detail);
            }
        }
        Ok(())
    }

    /// What the safety filter sees of train `j`, with the air brake it counts on (deceleration,
    /// build-up time) and the air brake's acceleration now.
    pub(super) fn situation(
        &self,
        ctx: &ControlContext,
        j: usize,
        (air_decel_mps2, air_build_up_s): (f64, f64),
        air_accel_mps2: f64,
    ) -> Result<Situation> {
        let world = &self.world;
        let st = self.slots[j].state;
        let (predecessor_speed_mps, gap_m) = match j.checked_sub(1).map(|i| self.slots[i].state) {
            Some(p) => (p.speed_mps, safety::gap_m(ctx, p.position_m, st.position_m)),
            None => (0.0, f64::INFINITY),
        };
        let at_speed = |e: &SpeedEnvelope, s: f64| (e.speed_at(s), e.slope_at(s));
        let ahead = st.position_m + st.speed_mps * world.scenario.leader.reaction_time_s;
        let passive = ctx.passive_accel(st.position_m, st.speed_mps)?;
        Ok(Situation {
            mu0: self.design_mu0(j),
            position_m: st.position_m,
            speed_mps: st.speed_mps,
            predecessor_speed_mps,
            gap_m,
            air_decel_mps2,
            air_build_up_s,
            descent_mps2: passive.max(0.0),
            passive_mps2: passive + air_accel_mps2,
            profile: world.train_envelope.as_ref().map(|e| at_speed(e, ahead)),
            momentum: world.momentum.as_ref().map(|e| at_speed(e, st.position_m)),
        })
    }

    /// The μ0 of the design train `j` plans with now (the run's, with a fixed design).
    pub(super) fn design_mu0(&self, j: usize) -> f64 {
        match &self.adaptation.designs {
            Some(d) => d.get(self.adaptation.current[j]).mu0,
            None => self.world.design.mu0,
        }
    }

    /// The electric brake's limit of train `j` on the rail it is on (the zone its locomotive is
    /// in), for the safety spacing the monitor checks; the design's without zones.
    pub(super) fn rail_u_min(&self, ctx: &ControlContext, j: usize) -> f64 {
        let sc = &self.world.scenario;
        let st = self.slots[j].state;
        if sc.adhesion.zones.is_empty() {
            return ctx.nominal_limits(st.speed_mps).u_min;
        }
        let base = sc.adhesion.mu0(self.spec.condition);
        let mu0 = mu0_at(
            &sc.adhesion.zones,
            st.position_m,
            self.time_s(self.step),
            base,
        );
        ctx.limits(mu0, st.speed_mps).u_min
    }

    /// Stalls: a train standing on the line is logged where it stopped and why (docs/method.md §12).
    pub(super) fn watch_stalls(&mut self) -> Result<()> {
        let world = Arc::clone(&self.world);
        let ctx = world.ctx();
        for j in 0..self.trains {
            let st = self.slots[j].state;
            let stalled = st.speed_mps < STALL_SPEED_MPS && self.scratch.trains[j].u_applied > 0.0;
            self.counters.stalled_steps += u64::from(stalled);
            if let Some(kind) = self.slots[j].edges.stall.update(stalled) {
                let detail = if stalled {
                    EventDetail::Stall(stall_reason(&ctx, st, self.scratch.trains[j].mu_actual)?)
                } else {
                    EventDetail::MovingAgain
                };
                self.log(j + 1, kind, detail);
            }
        }
        Ok(())
    }
}

/// Where a train stopped and why: its traction against the gradient and the resistance.
pub(super) fn stall_reason(ctx: &ControlContext, st: TrainState, mu: f64) -> Result<Stall> {
    let sc = ctx.scenario;
    let v = st.speed_mps;
    let traction_n = sc.locomotive.max_traction_n(mu, v);
    let adhesion = sc.locomotive.adhesion_force_n(mu);
    Ok(Stall {
        position_m: st.position_m,
        gradient_permille: sc.track.gradient_permille_at(st.position_m)?,
        traction_n,
        adhesion_bound: adhesion <= traction_n + 1e-6,
        mu,
        grade_n: -ctx.grade_accel(st.position_m)? * sc.train.mass_kg(),
        resistance_n: sc.train.running_resistance_n(v),
    })
}
