//! One train's air brake as a state that is commanded and advanced: the brake-pipe reduction the
//! locomotive holds, each wagon's cylinder (see [`super::wagon`]) and the recharge of the
//! auxiliary reservoirs after a release (the cyclic-braking rule).
//!
//! Valve behaviour, as on the Chinese 120-type and the AAR AB valves: release is direct (any
//! lighter reduction than the one held releases fully: there is no graduated release), while a
//! deeper reduction while applied deepens the application (graduated application). After a
//! release the reservoirs need `recharge_time_s` (a train-level clock started by the release
//! command) before a new application reaches full effect; an earlier one is refused or reduced
//! to the recharged share, as configured, and the caller learns which.

use super::settings::{AirBrakeSettings, EarlyApplication};
use super::wagon::{IssuedCommand, TimeConstants, WagonCylinder};
use crate::error::{Error, Result};
use crate::train::Consist;

/// What a command did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CommandOutcome {
    /// The reduction already held: nothing changes.
    Unchanged,
    /// A new application from release; `recharge_fraction` < 1 when the reservoirs had not
    /// recharged and the pressure was reduced to that share.
    Applied {
        /// Share of the full cylinder pressure the application gets, in [0, 1].
        recharge_fraction: f64,
    },
    /// A deeper reduction while applied (graduated application).
    Deepened,
    /// Release, commanded by a reduction of 0.
    Released,
    /// A lighter, non-zero reduction while applied: the valves release fully (direct release);
    /// commanding that reduction again is a new application, under the recharge rule.
    ReleasedByLighterReduction,
    /// An application before the reservoirs recharged, refused: the brake stays released.
    Refused {
        /// Time until the reservoirs have recharged, s.
        recharged_in_s: f64,
    },
}

/// One train's pneumatic brake. Cheap to clone (a few numbers per wagon), e.g. to predict it.
#[derive(Debug, Clone, PartialEq)]
pub struct AirBrake {
    settings: AirBrakeSettings,
    wagons: Vec<WagonCylinder>,
    /// Commands not yet seen by every wagon, oldest first.
    commands: Vec<IssuedCommand>,
    time_s: f64,
    reduction_pa: f64,
    /// Share of the full pressure the current application gets (the recharge rule).
    application_fraction: f64,
    /// When the last release was commanded; `None`: charged since the start.
    released_at_s: Option<f64>,
    /// Multiplier on every shoe force (1: nominal).
    efficiency: f64,
}

impl AirBrake {
    /// Released and charged at time 0; wagon j's delay is the length of the vehicles ahead of
    /// it (the locomotive's and the wagons' before it) over the propagation speed.
    pub fn new(settings: &AirBrakeSettings, consist: &Consist) -> Self {
        let mut distance_m = 0.0;
        let mut wagons = Vec::with_capacity(consist.wagon_count());
        for (j, v) in consist.vehicles.iter().enumerate() {
            if j > 0 {
                wagons.push(WagonCylinder::new(settings.delay_s(distance_m)));
            }
            distance_m += v.length_m;
        }
        AirBrake {
            settings: *settings,
            wagons,
            commands: Vec::new(),
            time_s: 0.0,
            reduction_pa: 0.0,
            application_fraction: 1.0,
            released_at_s: None,
            efficiency: 1.0,
        }
    }

    /// The same brake with every shoe force scaled by `efficiency` (e.g. a draw within
    /// 1 ± `pressure_spread_fraction`).
    pub fn with_efficiency(mut self, efficiency: f64) -> Self {
        self.efficiency = efficiency;
        self
    }

    /// The settings the brake was built with (SI).
    pub fn settings(&self) -> &AirBrakeSettings {
        &self.settings
    }

    /// The brake's own clock, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The reduction the locomotive holds now, Pa (0: released).
    pub fn reduction_pa(&self) -> f64 {
        self.reduction_pa
    }

    /// Number of braked wagons (the consist's vehicles behind the locomotive).
    pub fn wagon_count(&self) -> usize {
        self.wagons.len()
    }

    /// Wagon `j`'s (0-based, from the front) cylinder pressure, Pa.
    pub fn cylinder_pressure_pa(&self, j: usize) -> f64 {
        self.wagons[j].pressure_pa
    }

    /// Wagon `j`'s delay behind the locomotive, s.
    pub fn delay_s(&self, j: usize) -> f64 {
        self.wagons[j].delay_s
    }

    /// Time left at `time_s` before an application gets full effect, s (0 when recharged).
    pub fn recharge_remaining_s(&self, time_s: f64) -> f64 {
        match self.released_at_s {
            Some(t) => (t + self.settings.recharge_time_s - time_s).max(0.0),
            None => 0.0,
        }
    }

    /// Whether an application at `time_s` would get full effect (the reservoirs have recharged).
    pub fn is_recharged(&self, time_s: f64) -> bool {
        self.recharge_remaining_s(time_s) == 0.0
    }

    /// The share of full pressure an application at `time_s` would get, in [0, 1].
    pub fn recharge_fraction(&self, time_s: f64) -> f64 {
        let total = self.settings.recharge_time_s;
        if total <= 0.0 {
            return 1.0;
        }
        1.0 - self.recharge_remaining_s(time_s) / total
    }

    /// The deceleration a full-service application can reach from now at a speed, m/s², with
    /// the shoe force scaled by `counted_efficiency` (what the train counts on, not its drawn
    /// efficiency): an application in force can deepen to full service at its share of the
    /// pressure, a released brake applies at the share its reservoirs have recharged to.
    pub fn available_decel_mps2(
        &self,
        speed_mps: f64,
        mass_kg: f64,
        counted_efficiency: f64,
    ) -> f64 {
        let share = if self.reduction_pa > 0.0 {
            self.application_fraction
        } else {
            self.recharge_fraction(self.time_s)
        };
        let force = self
            .settings
            .full_service_force_n(speed_mps, self.wagons.len());
        share * counted_efficiency * force / mass_kg
    }

    /// From a command at the locomotive until the last wagon's cylinder has mostly followed it:
    /// the last wagon's delay plus one application time constant, s.
    pub fn build_up_s(&self) -> f64 {
        let last = self.wagons.last().map_or(0.0, |w| w.delay_s);
        last + self.settings.application_time_constant_s
    }

    /// Sum of the wagons' shoe normal forces now, N (K_j ∝ p_j).
    pub fn shoe_force_n(&self) -> f64 {
        let p_sum: f64 = self.wagons.iter().map(|w| w.pressure_pa).sum();
        self.efficiency * self.settings.shoe_force_at_pressure_n(p_sum)
    }

    /// The train's retarding force now at a speed, N: Σ K_j · φ(v).
    pub fn retarding_force_n(&self, speed_mps: f64) -> f64 {
        self.shoe_force_n() * self.settings.friction.at(speed_mps)
    }

    /// Commands a reduction at `time_s` (the brake is first advanced to it; an earlier time
    /// than the brake's clock is an error, as is a reduction outside {0} ∪ [r_min, r_full]).
    pub fn command(&mut self, time_s: f64, reduction_pa: f64) -> Result<CommandOutcome> {
        let s = &self.settings;
        if !(reduction_pa.is_finite() && s.is_admissible(reduction_pa)) {
            return Err(Error::Other(format!(
                "air brake: a brake-pipe reduction of {reduction_pa} Pa is not a command; allowed: 0 (release) or [{}, {}] Pa",
                s.min_reduction_pa, s.full_service_reduction_pa
            )));
        }
        if time_s.is_nan() || time_s < self.time_s - 1e-9 {
            return Err(Error::Other(format!(
                "air brake: command at {time_s} s, before the brake's time {} s",
                self.time_s
            )));
        }
        self.advance(time_s - self.time_s);
        let now = self.time_s;
        let held = self.reduction_pa;
        let outcome = if reduction_pa == held {
            CommandOutcome::Unchanged
        } else if held == 0.0 {
            let fraction = self.recharge_fraction(now);
            if fraction < 1.0 && self.settings.early_application == EarlyApplication::Refuse {
                let recharged_in_s = self.recharge_remaining_s(now);
                return Ok(CommandOutcome::Refused { recharged_in_s });
            }
            self.application_fraction = fraction;
            CommandOutcome::Applied {
                recharge_fraction: fraction,
            }
        } else if reduction_pa > held {
            CommandOutcome::Deepened
        } else {
            self.released_at_s = Some(now);
            let outcome = if reduction_pa == 0.0 {
                CommandOutcome::Released
            } else {
                CommandOutcome::ReleasedByLighterReduction
            };
            self.reduction_pa = 0.0;
            self.issue(0.0);
            return Ok(outcome);
        };
        if outcome != CommandOutcome::Unchanged {
            self.reduction_pa = reduction_pa;
            let target =
                self.settings.cylinder_pressure_pa(reduction_pa) * self.application_fraction;
            self.issue(target);
        }
        Ok(outcome)
    }

    fn issue(&mut self, target_pa: f64) {
        self.commands.push(IssuedCommand {
            time_s: self.time_s,
            target_pa,
        });
    }

    /// Advances every cylinder by `dt_s` exactly (exponentials split at each arrival).
    pub fn advance(&mut self, dt_s: f64) {
        if dt_s <= 0.0 {
            return;
        }
        let (from, to) = (self.time_s, self.time_s + dt_s);
        let tau = TimeConstants {
            application_s: self.settings.application_time_constant_s,
            release_s: self.settings.release_time_constant_s,
        };
        for w in &mut self.wagons {
            w.advance(from, to, &self.commands, tau);
        }
        self.time_s = to;
        self.forget_seen_commands();
    }

    /// Drops the commands every wagon has taken.
    fn forget_seen_commands(&mut self) {
        let seen = self.wagons.iter().map(|w| w.next_command).min();
        let seen = seen.unwrap_or(self.commands.len());
        if seen > 0 {
            self.commands.drain(..seen);
            for w in &mut self.wagons {
                w.next_command -= seen;
            }
        }
    }
}
