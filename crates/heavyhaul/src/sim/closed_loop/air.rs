//! The closed loop's air-brake phases: the schedule applied at every train's head, each train's
//! air brake predicted along the horizon, the valves commanded and their outcomes logged, and the
//! air brake asked for where safety needs more than the electric brake (docs/method.md §12).

use super::*;

/// A train below this share of the planned speed at its position releases its air brake; below
/// the second share it does so where its electric brake (at the share given) holds it alone.
const AIR_RELEASE_SHARE: f64 = 0.6;
const AIR_RELEASE_SHARE_HELD: f64 = 0.8;
const ELECTRIC_HOLD_SHARE: f64 = 0.6;
/// How long a release that would leave a follower short of its safety spacing waits before it
/// is tried again, s.
const RELEASE_RECHECK_S: f64 = 10.0;

impl ClosedLoop {
    /// The air-brake phase at a step's start: every train's valve takes the schedule's reduction
    /// at its own head, and each train's air-brake acceleration is predicted along the horizon
    /// (at its current speed, with the reductions the schedule holds where it will be).
    pub(super) fn schedule_air_brakes(&mut self) -> Result<()> {
        let Some(schedule) = self.world.air_schedule.as_ref() else {
            return Ok(());
        };
        let sc = &self.world.scenario;
        let (n, dt, mass) = (
            sc.control.horizon_steps,
            sc.control.sampling_time_s,
            sc.train.mass_kg(),
        );
        let t0 = self.time_s(self.step);
        self.scratch.air_accel.resize(self.trains, Vec::new());
        let motion = self.world.nominal_motion.as_ref();
        let recharge_s = self.world.scenario.air_brake.recharge_time_s;
        let ctx = self.world.ctx();
        // Whether the electric brake alone (at the share the leader's policy applies at) holds
        // the train at (s, v): releasing there cannot run it away.
        let electric_holds = |s: f64, v: f64| {
            let u_min = ctx.nominal_limits(v).u_min;
            ctx.passive_accel(s, v)
                .is_ok_and(|p| p < -ELECTRIC_HOLD_SHARE * u_min)
        };
        // The schedule's reduction at a position, with two exceptions for a train that runs
        // otherwise than the plan: below the planned speed it releases (a slower train must not
        // be braked to a stop): well below where the electric brake holds it, and far below
        // anywhere; and it holds an application through a release whose next application it
        // would reach before its reservoirs recharged (the cyclic-braking rule).
        // A scheduled application waits for the reservoirs to recharge: one made before would
        // keep its reduced pressure until the next release (the filter may still apply early).
        let reduction = |s: f64, v: f64, held: f64, recharged: bool| {
            let planned = motion.map_or(v, |m| m.speed_at_position(s));
            let slow = v < AIR_RELEASE_SHARE * planned
                || v < AIR_RELEASE_SHARE_HELD * planned && electric_holds(s, v);
            if slow {
                return 0.0;
            }
            let r = schedule.reduction_at(s);
            let next = schedule.next_application_after(s);
            let too_soon = next.is_some_and(|n| (n - s) < v.max(1.0) * recharge_s);
            // A lighter non-zero reduction would release the valve fully (direct release): the
            // application held (e.g. deepened by the safety filter) stays until a release.
            let lighter = r > 0.0 && r < held;
            if lighter || r == 0.0 && held > 0.0 && too_soon {
                held
            } else if held == 0.0 && !recharged {
                0.0
            } else {
                r
            }
        };
        for j in 0..self.trains {
            let Some(air) = &self.slots[j].air else {
                continue;
            };
            // A valve set by hand (`set_air_brake_command`) keeps its command.
            let manual = air.manual;
            let st = self.slots[j].state;
            let held = air.brake.reduction_pa();
            let needs_air = held > 0.0 && self.release_needs_air(j)?;
            let air = self.slots[j].air.as_mut().expect("looked up above");
            if needs_air {
                air.hold_until_s = air.hold_until_s.max(t0 + RELEASE_RECHECK_S);
            }
            let hold_until = air.hold_until_s;
            let hold = |t: f64, r: f64, held: f64| if t < hold_until { r.max(held) } else { r };
            if !manual {
                let recharged = air.brake.is_recharged(t0);
                let r = reduction(st.position_m, st.speed_mps, held, recharged);
                air.command_pa = hold(t0, r, held);
            }
            let by_hand = air.command_pa;
            let mut brake = air.brake.clone();
            let accel = &mut self.scratch.air_accel[j];
            accel.clear();
            for m in 0..=n {
                let at = st.position_m + st.speed_mps * dt * m as f64;
                let held = brake.reduction_pa();
                let t = t0 + dt * m as f64;
                let r = if manual {
                    by_hand
                } else {
                    hold(
                        t,
                        reduction(at, st.speed_mps, held, brake.is_recharged(t)),
                        held,
                    )
                };
                brake.command(t, r)?;
                accel.push(-brake.retarding_force_n(st.speed_mps) / mass);
            }
        }
        Ok(())
    }

    /// Whether the safety filter would ask for the air brake of train `j` once released: a
    /// released brake gives little until its reservoirs recharge, so a release the filter would
    /// answer with a new application (at a fraction of the pressure) is not made.
    fn release_needs_air(&self, j: usize) -> Result<bool> {
        let ctx = self.world.ctx();
        let at = self.situation(&ctx, j, (0.0, 0.0), 0.0)?;
        let f = safety_filter::filter(&ctx, &at, 0.0)?;
        Ok(f.shortfall_mps2 > 0.0 || f.spacing_braked)
    }

    /// The air brake train `j` counts on for its safety spacing: the deceleration full service
    /// reaches from now, at the lower end of the shoe-force spread, and its build-up time (both
    /// zero without an air brake).
    pub(super) fn counted_air_brake(&self, j: usize) -> (f64, f64) {
        let Some(air) = &self.slots[j].air else {
            return (0.0, 0.0);
        };
        let brake = &air.brake;
        let sc = &self.world.scenario;
        let counted = 1.0 - sc.air_brake.pressure_spread_fraction;
        let v = self.slots[j].state.speed_mps;
        let decel = brake.available_decel_mps2(v, sc.train.mass_kg(), counted);
        (decel, brake.build_up_s())
    }

    /// Sets train `train`'s (1-based, leader 1) brake valve by hand, overriding the schedule for
    /// the rest of the run to `reduction_pa` from the next
    /// step on (0: release; else within [r_min, r_full]). Every valve starts at release.
    pub fn set_air_brake_command(&mut self, train: usize, reduction_pa: f64) -> Result<()> {
        let s = &self.world.scenario.air_brake;
        if !s.enabled {
            return Err(Error::Other(
                "the scenario has no air brake ([air_brake] enabled = false)".into(),
            ));
        }
        if !(1..=self.trains).contains(&train) || !s.is_admissible(reduction_pa) {
            return Err(Error::Other(format!(
                "air brake command {reduction_pa} Pa for train {train}: trains are 1..={}, reductions 0 or [{}, {}] Pa",
                self.trains, s.min_reduction_pa, s.full_service_reduction_pa
            )));
        }
        if let Some(air) = self.slots[train - 1].air.as_mut() {
            air.command_pa = reduction_pa;
            air.manual = true;
        }
        Ok(())
    }

    /// The trains' air brakes (empty without `[air_brake]`), leader first.
    pub fn air_brakes(&self) -> Vec<&AirBrake> {
        let air = self.slots.iter().filter_map(|t| t.air.as_ref());
        air.map(|a| &a.brake).collect()
    }

    /// Air brakes: each train's command goes to its brake valve (the outcome, e.g. an
    /// application refused before recharge, is the brake's answer); the force at the step's
    /// start is recorded.
    pub(super) fn command_air_brakes(&mut self) -> Result<()> {
        let time_s = self.time_s(self.step);
        for j in 0..self.trains {
            let slot = &mut self.slots[j];
            let Some(air) = slot.air.as_mut() else {
                continue;
            };
            let reduction_pa = air.command_pa;
            let outcome = air.brake.command(time_s, reduction_pa)?;
            let t = &mut self.scratch.trains[j];
            t.brake_pipe_reduction_pa = air.brake.reduction_pa();
            t.air_brake_n = air.brake.retarding_force_n(slot.state.speed_mps);
            let event = air_brake_event(outcome, reduction_pa);
            self.counters.air_brake_applications +=
                u64::from(matches!(outcome, CommandOutcome::Applied { .. }));
            if let Some((kind, detail)) = event {
                self.log(j + 1, kind, detail);
            }
        }
        Ok(())
    }

    /// Where the electric brake falls short of what safety asks, the train's air brake adds the
    /// rest: at least the reduction whose steady force covers the shortfall (docs/method.md §12). Whether
    /// the air brake was asked for.
    pub(super) fn escalate_to_air_brake(
        &mut self,
        j: usize,
        speed_mps: f64,
        shortfall_mps2: f64,
    ) -> bool {
        if shortfall_mps2 <= 0.0 {
            return false;
        }
        let Some(air) = self.slots[j].air.as_mut() else {
            return false;
        };
        let ab = &self.world.scenario.air_brake;
        let (wagons, mass) = (air.brake.wagon_count(), self.world.scenario.train.mass_kg());
        let from = ab.min_reduction_pa.max(air.command_pa);
        let r = ab.reduction_covering(shortfall_mps2, from, speed_mps, wagons, mass);
        let deeper = r > air.command_pa;
        air.command_pa = r;
        deeper || air.brake.reduction_pa() > 0.0
    }
}

/// One air brake per train when the scenario has them, each with its efficiency drawn
/// uniformly in 1 ± the configured spread from its own seeded stream.
pub(super) fn air_brakes(sc: &Scenario, trains: usize, seed: u64) -> Vec<AirBrake> {
    if !sc.air_brake.enabled {
        return Vec::new();
    }
    let mut rng = RandomStream::AirBrakeSpread.rng(seed);
    let spread = sc.air_brake.pressure_spread_fraction;
    (0..trains)
        .map(|_| {
            let efficiency = 1.0 + spread * (2.0 * rng.random::<f64>() - 1.0);
            AirBrake::new(&sc.air_brake, &sc.train.consist).with_efficiency(efficiency)
        })
        .collect()
}

/// The event an air-brake command is logged as (none when nothing changed).
pub(super) fn air_brake_event(
    outcome: CommandOutcome,
    reduction_pa: f64,
) -> Option<(EventKind, EventDetail)> {
    let reduction_kpa = reduction_pa / 1000.0;
    match outcome {
        CommandOutcome::Unchanged => None,
        CommandOutcome::Applied { recharge_fraction } => Some((
            EventKind::AirBrakeApply,
            EventDetail::AirBrakeApplied {
                reduction_kpa,
                recharge_fraction,
            },
        )),
        CommandOutcome::Deepened => Some((
            EventKind::AirBrakeApply,
            EventDetail::AirBrakeDeepened { reduction_kpa },
        )),
        CommandOutcome::Released | CommandOutcome::ReleasedByLighterReduction => {
            Some((EventKind::AirBrakeRelease, EventDetail::AirBrakeReleased))
        }
        CommandOutcome::Refused { recharged_in_s } => Some((
            EventKind::AirBrakeRefused,
            EventDetail::AirBrakeRefused {
                reduction_kpa,
                recharged_in_s,
            },
        )),
    }
}
