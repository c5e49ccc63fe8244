//! The air brake's parameters in SI (the `[air_brake]` section converted) and the steady
//! retarding force they give, for planning: braking curves, feasibility maps. Defaults and their
//! sources: `data/README.md`, section "Air brake".

use super::shoe::ShoeFriction;
use serde::{Deserialize, Serialize};

/// What an application commanded before the auxiliary reservoirs have recharged does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EarlyApplication {
    /// The brake stays released; the caller is told how long the recharge still takes.
    Refuse,
    /// The application goes ahead with its cylinder pressure scaled by the recharged share.
    Reduce,
}

/// Reductions are chosen (and deepened) in steps of this much, Pa.
pub const REDUCTION_STEP_PA: f64 = 10e3;

/// One train's pneumatic brake, SI. A command is a brake-pipe reduction r ∈ {0} ∪ [r_min,
/// r_full]; the cylinder pressure it aims at is `cylinder_pressure_per_reduction`·r and the shoe
/// force is proportional to the cylinder pressure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AirBrakeSettings {
    /// Without an air brake the trains brake electrically only (the paper's setup).
    pub enabled: bool,
    /// Speed at which a brake-pipe change travels along the train, m/s.
    pub propagation_speed_mps: f64,
    /// The brake pipe's charged pressure, Pa (a reduction cannot exceed it).
    pub brake_pipe_pressure_pa: f64,
    /// r_min, the smallest reduction that applies the brake, Pa.
    pub min_reduction_pa: f64,
    /// r_full, the full-service reduction, Pa.
    pub full_service_reduction_pa: f64,
    /// Cylinder pressure per unit of reduction (dimensionless, Pa per Pa).
    pub cylinder_pressure_per_reduction: f64,
    /// First-order time constant of a rising cylinder pressure, s.
    pub application_time_constant_s: f64,
    /// First-order time constant of a falling cylinder pressure (release), s.
    pub release_time_constant_s: f64,
    /// After a release, time before an application reaches full effect, s.
    pub recharge_time_s: f64,
    /// What an application before the reservoirs have recharged does: refused or reduced.
    pub early_application: EarlyApplication,
    /// Shoe normal force of one wagon at full-service cylinder pressure, N.
    pub shoe_force_full_service_n: f64,
    /// Composite-shoe friction φ(v) that turns the shoe normal force into a retarding force.
    pub friction: ShoeFriction,
    /// Documented bound on a train's brake efficiency, ±fraction of the nominal force: the
    /// controllers add it to their design, and each train's plant draws its efficiency uniformly
    /// in 1 ± this fraction from the run's seed.
    pub pressure_spread_fraction: f64,
}

impl AirBrakeSettings {
    /// The cylinder pressure a reduction aims at, Pa (0 for release).
    pub fn cylinder_pressure_pa(&self, reduction_pa: f64) -> f64 {
        self.cylinder_pressure_per_reduction * reduction_pa.max(0.0)
    }

    /// The cylinder pressure of full service, Pa.
    pub fn full_service_cylinder_pressure_pa(&self) -> f64 {
        self.cylinder_pressure_pa(self.full_service_reduction_pa)
    }

    /// Shoe normal force of one wagon at a cylinder pressure, N (K_j ∝ p_j).
    pub fn shoe_force_at_pressure_n(&self, cylinder_pa: f64) -> f64 {
        self.shoe_force_full_service_n * cylinder_pa / self.full_service_cylinder_pressure_pa()
    }

    /// Whether a reduction is a command the brake valve can give: 0 or within [r_min, r_full]
    /// (to a relative 1e-9, for values that went through unit conversions).
    pub fn is_admissible(&self, reduction_pa: f64) -> bool {
        let tol = 1e-9 * self.full_service_reduction_pa;
        reduction_pa == 0.0
            || (reduction_pa >= self.min_reduction_pa - tol
                && reduction_pa <= self.full_service_reduction_pa + tol)
    }

    /// The lightest reduction from `from_pa` up, in steps of [`REDUCTION_STEP_PA`] and at most
    /// full service, whose steady deceleration at `speed_mps` covers `decel_mps2`.
    pub fn reduction_covering(
        &self,
        decel_mps2: f64,
        from_pa: f64,
        speed_mps: f64,
        wagons: usize,
        train_mass_kg: f64,
    ) -> f64 {
        let full = self.full_service_reduction_pa;
        let mut r = from_pa;
        while r < full && self.steady_decel_mps2(r, speed_mps, wagons, train_mass_kg) < decel_mps2 {
            r = (r + REDUCTION_STEP_PA).min(full);
        }
        r
    }

    /// The admissible reduction nearest to `reduction_pa` (below half of r_min: release).
    pub fn nearest_admissible_pa(&self, reduction_pa: f64) -> f64 {
        if reduction_pa.is_nan() || reduction_pa < 0.5 * self.min_reduction_pa {
            0.0
        } else {
            reduction_pa.clamp(self.min_reduction_pa, self.full_service_reduction_pa)
        }
    }

    /// Steady retarding force of `wagons` wagons under a held reduction at a speed, N: every
    /// cylinder at its target, reservoirs recharged. 0 when the air brake is disabled.
    pub fn steady_force_n(&self, reduction_pa: f64, speed_mps: f64, wagons: usize) -> f64 {
        if !self.enabled {
            return 0.0;
        }
        let k = self.shoe_force_at_pressure_n(self.cylinder_pressure_pa(reduction_pa));
        wagons as f64 * k * self.friction.at(speed_mps)
    }

    /// [`Self::steady_force_n`] as a deceleration of a train of `train_mass_kg`, m/s².
    pub fn steady_decel_mps2(
        &self,
        reduction_pa: f64,
        speed_mps: f64,
        wagons: usize,
        train_mass_kg: f64,
    ) -> f64 {
        self.steady_force_n(reduction_pa, speed_mps, wagons) / train_mass_kg
    }

    /// Steady force of full service, N.
    pub fn full_service_force_n(&self, speed_mps: f64, wagons: usize) -> f64 {
        self.steady_force_n(self.full_service_reduction_pa, speed_mps, wagons)
    }

    /// Steady deceleration of full service, m/s².
    pub fn full_service_decel_mps2(&self, speed_mps: f64, wagons: usize, mass_kg: f64) -> f64 {
        self.full_service_force_n(speed_mps, wagons) / mass_kg
    }

    /// Steady force of the minimum reduction, N.
    pub fn min_reduction_force_n(&self, speed_mps: f64, wagons: usize) -> f64 {
        self.steady_force_n(self.min_reduction_pa, speed_mps, wagons)
    }

    /// Steady deceleration of the minimum reduction, m/s².
    pub fn min_reduction_decel_mps2(&self, speed_mps: f64, wagons: usize, mass_kg: f64) -> f64 {
        self.min_reduction_force_n(speed_mps, wagons) / mass_kg
    }

    /// Time for a change at the locomotive to reach a point `distance_m` behind it, s.
    pub fn delay_s(&self, distance_m: f64) -> f64 {
        distance_m / self.propagation_speed_mps
    }
}

impl Default for AirBrakeSettings {
    /// The `[air_brake]` defaults, converted (so the brake is disabled).
    fn default() -> Self {
        crate::scenario::AirBrakeConfig::default().settings()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::Consist;
    use crate::units::kmh_to_mps;

    fn enabled() -> AirBrakeSettings {
        AirBrakeSettings {
            enabled: true,
            ..AirBrakeSettings::default()
        }
    }

    /// docs/method.md §12: full service ≈ 0.3–0.5 m/s² for the loaded train (54 × 100 t +
    /// 184 t), a minimum reduction about a quarter to a third of that, over the running speeds.
    #[test]
    fn defaults_give_the_sanity_decelerations_of_a_loaded_train() {
        let s = enabled();
        let consist = Consist::default();
        let (wagons, mass) = (consist.wagon_count(), consist.total_mass_kg());
        assert_eq!((wagons, mass), (54, 5_584_000.0));
        for v_kmh in [30.0, 50.0, 68.0, 80.0] {
            let v = kmh_to_mps(v_kmh);
            let full = s.full_service_decel_mps2(v, wagons, mass);
            let min = s.min_reduction_decel_mps2(v, wagons, mass);
            assert!(
                (0.3..=0.5).contains(&full),
                "{v_kmh} km/h: full service {full}"
            );
            let share = min / full;
            assert!(
                (0.25..=1.0 / 3.0).contains(&share),
                "{v_kmh} km/h: share {share}"
            );
        }
    }

    #[test]
    fn steady_force_is_the_shoe_force_times_the_friction() {
        let s = enabled();
        let v = kmh_to_mps(60.0);
        let phi = 0.322 * 210.0 / 270.0;
        let per_wagon = s.shoe_force_full_service_n * phi;
        assert!((s.full_service_force_n(v, 1) - per_wagon).abs() < 1e-9 * per_wagon);
        assert!((s.full_service_force_n(v, 54) - 54.0 * per_wagon).abs() < 1e-9 * per_wagon);
        // Proportional to the reduction: half of r_full, half the force.
        let half = s.steady_force_n(0.5 * s.full_service_reduction_pa, v, 54);
        assert!((half - 27.0 * per_wagon).abs() < 1e-9 * per_wagon);
        assert_eq!(s.steady_force_n(0.0, v, 54), 0.0);
        let off = AirBrakeSettings::default();
        assert_eq!(off.full_service_force_n(v, 54), 0.0);
    }

    #[test]
    fn admissible_commands_are_release_or_between_min_and_full() {
        let s = enabled();
        let (lo, hi) = (s.min_reduction_pa, s.full_service_reduction_pa);
        for (r, ok) in [
            (0.0, true),
            (lo, true),
            (hi, true),
            (0.5 * lo, false),
            (1.01 * hi, false),
        ] {
            assert_eq!(s.is_admissible(r), ok, "{r}");
        }
        assert_eq!(s.nearest_admissible_pa(0.4 * lo), 0.0);
        assert_eq!(s.nearest_admissible_pa(0.6 * lo), lo);
        assert_eq!(s.nearest_admissible_pa(2.0 * hi), hi);
        assert_eq!(s.nearest_admissible_pa(f64::NAN), 0.0);
    }
}
