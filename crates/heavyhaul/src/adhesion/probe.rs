//! Adhesion probing (docs/adhesion-zones.md, "Probing"): a train proves what its rail carries with a
//! bounded test force on one axle, so that no design richer than the rail is used without
//! evidence. Once per preview cell the probing axle asks for a tractive force just above what a
//! poorer rail condition could carry at its peak, while the other axles take up the difference
//! so that the locomotive's total force stays as commanded:
//! - the rail carries it: μ′ exceeds that condition's peak μ0, so the rail is of a richer class,
//!   and μ′ is at least the poorest such class's least value (`actual_min_factor`·μ0);
//! - the axle slips: its anti-slip control reads μ′ at the peak it reached and cuts the axle's
//!   torque; until it reacts the train loses the part of the test force the rail did not carry,
//!   and after it the other axles take that up too.
//!
//! The test is the highest one the axle's share of the traction characteristic can apply at
//! the speed. The inference rests on the scenario's rail classes (every rail is dry, wet or
//! snowy, with μ′ within its band): on rail outside them it is an assumption.

use super::RailCondition;

/// Relative margin of a test force over the peak it must exceed (an assumption: twice the
/// default reading error).
pub const PROBE_MARGIN: f64 = 0.02;

/// What a probe needs to know of the rail classes and the locomotive.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeSettings {
    /// The rail classes and their peak μ0, richest first.
    pub classes: Vec<(RailCondition, f64)>,
    /// The least μ′ of a class is this share of its μ0 (`adhesion.actual_min_factor`).
    pub min_factor: f64,
    /// Relative error ε of the applied-force reading.
    pub force_error_fraction: f64,
    /// The probing axle's share of the adhesive weight.
    pub axle_share: f64,
    /// M_μ·g, N.
    pub adhesive_weight_n: f64,
    /// How long a slipping axle loses its uncarried force before its anti-slip control
    /// reacts, as a share of the step (the reaction time over the step, at most 1).
    pub slip_share_of_step: f64,
}

/// One planned test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Probe {
    /// The adhesion the axle asks of the rail, dimensionless.
    pub level_mu: f64,
    /// What passing proves of μ′ (net of the reading's error), dimensionless.
    pub floor_mu: f64,
}

/// How a test went.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ProbeOutcome {
    /// The rail carried the test force.
    Carried {
        /// What that proves: μ′ ≥ this.
        floor_mu: f64,
    },
    /// The axle slipped.
    Slipped {
        /// μ′ as the axle's anti-slip control read it at the peak.
        reading_mu: f64,
        /// Traction lost, averaged over the step, N.
        lost_force_n: f64,
    },
}

impl ProbeSettings {
    /// The most telling test the probing axle can apply when the locomotive's traction
    /// characteristic at the present speed is `traction_n` (the axle has its share of both the
    /// characteristic and the weight): the one that tells the richest class from the next
    /// poorer one, else the next, and so on; `None` when none fits.
    pub fn plan(&self, traction_n: f64) -> Option<Probe> {
        let cap_mu = traction_n / self.adhesive_weight_n;
        let e = self.force_error_fraction;
        self.classes.windows(2).find_map(|pair| {
            let (richer_mu0, poorer_mu0) = (pair[0].1, pair[1].1);
            let level_mu = poorer_mu0 * (1.0 + e) * (1.0 + PROBE_MARGIN);
            let floor_mu = (level_mu / (1.0 + e)).max(self.min_factor * richer_mu0);
            (level_mu <= cap_mu && poorer_mu0 < richer_mu0).then_some(Probe { level_mu, floor_mu })
        })
    }

    /// The outcome of `probe` on rail whose available adhesion is `mu_actual`.
    pub fn outcome(&self, probe: Probe, mu_actual: f64) -> ProbeOutcome {
        if mu_actual >= probe.level_mu {
            return ProbeOutcome::Carried {
                floor_mu: probe.floor_mu,
            };
        }
        let axle_weight_n = self.axle_share * self.adhesive_weight_n;
        ProbeOutcome::Slipped {
            reading_mu: mu_actual,
            lost_force_n: (probe.level_mu - mu_actual) * axle_weight_n * self.slip_share_of_step,
        }
    }

    /// What a lower bound `mu` on μ′ proves under the rail classes: a bound in the gap between
    /// two classes' bands can only be of the richer one, so it rises to that class's least
    /// value; a bound within a band, below every band or above them stays.
    pub fn class_floor(&self, mu: f64) -> f64 {
        let poorest_mu0 = self.classes.last().map_or(f64::INFINITY, |c| c.1);
        if mu <= poorest_mu0 {
            return mu;
        }
        self.classes
            .iter()
            .rev()
            .map(|&(_, mu0)| self.min_factor * mu0)
            .find(|&least| least >= mu)
            .filter(|_| !self.within_a_band(mu))
            .unwrap_or(mu)
    }

    fn within_a_band(&self, mu: f64) -> bool {
        let band = |mu0: f64| (self.min_factor * mu0..=mu0).contains(&mu);
        self.classes.iter().any(|&(_, mu0)| band(mu0))
    }

    /// The traction a failed test costs at most, averaged over its step, N: the richest test
    /// on the poorest rail's least adhesion.
    pub fn largest_loss_n(&self) -> f64 {
        let least = self.classes.last().map_or(0.0, |c| self.min_factor * c.1);
        let Some(top) = self.plan(f64::INFINITY) else {
            return 0.0;
        };
        let uncarried = (top.level_mu - least).max(0.0);
        uncarried * self.axle_share * self.adhesive_weight_n * self.slip_share_of_step
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 3's peaks (dry 0.291, wet 0.163, snow 0.096, rounded) on the SS4B's 184 t.
    fn settings() -> ProbeSettings {
        ProbeSettings {
            classes: vec![
                (RailCondition::Dry, 0.291),
                (RailCondition::Wet, 0.163),
                (RailCondition::Snow, 0.096),
            ],
            min_factor: 0.8,
            force_error_fraction: 0.02,
            axle_share: 0.125,
            adhesive_weight_n: 184_000.0 * 9.81,
            slip_share_of_step: 0.2,
        }
    }

    #[test]
    fn the_richest_test_tells_dry_from_wet_and_proves_dry_rails_least_value() {
        let s = settings();
        let p = s.plan(f64::INFINITY).unwrap();
        assert!((p.level_mu - 0.163 * 1.02 * 1.02).abs() < 1e-12);
        // Passing proves μ′ > 0.163, so the rail is dry: μ′ ≥ 0.8 · 0.291.
        assert!((p.floor_mu - 0.8 * 0.291).abs() < 1e-12);
        assert_eq!(
            s.outcome(p, 0.25),
            ProbeOutcome::Carried {
                floor_mu: p.floor_mu
            }
        );
    }

    #[test]
    fn a_weak_axle_at_speed_can_only_tell_wet_from_snow() {
        let s = settings();
        // The wet-dry test needs 0.1696·W; the axle can give 0.15·W here.
        let p = s.plan(0.15 * s.adhesive_weight_n).unwrap();
        assert!((p.level_mu - 0.096 * 1.02 * 1.02).abs() < 1e-12);
        assert!((p.floor_mu - 0.8 * 0.163).abs() < 1e-12);
        assert_eq!(s.plan(0.05 * s.adhesive_weight_n), None);
    }

    #[test]
    fn a_slip_reads_the_rail_and_loses_the_uncarried_part_of_the_axles_test_force() {
        let s = settings();
        let p = s.plan(f64::INFINITY).unwrap();
        let ProbeOutcome::Slipped {
            reading_mu,
            lost_force_n,
        } = s.outcome(p, 0.14)
        else {
            panic!("wet rail cannot carry the dry test");
        };
        assert_eq!(reading_mu, 0.14);
        let expected = (p.level_mu - 0.14) * 0.125 * s.adhesive_weight_n * 0.2;
        assert!((lost_force_n - expected).abs() < 1e-9);
        assert!(lost_force_n <= s.largest_loss_n());
    }

    #[test]
    fn a_bound_between_two_bands_rises_to_the_richer_bands_least_value() {
        let s = settings();
        // Snow's band is [0.0768, 0.096], wet's [0.1304, 0.163], dry's [0.2328, 0.291].
        assert!((s.class_floor(0.1294) - 0.8 * 0.163).abs() < 1e-15);
        assert!((s.class_floor(0.2) - 0.8 * 0.291).abs() < 1e-15);
        for within in [0.08, 0.14, 0.25, 0.3, 0.05] {
            assert_eq!(s.class_floor(within), within, "{within}");
        }
    }

    #[test]
    fn a_carried_test_never_claims_more_than_any_rail_that_could_carry_it() {
        // Every class richer than the one the test exceeds has its least value ≥ the floor,
        // or the floor is the test's own proof: no rail that carries the test is below it.
        let s = settings();
        for cap in [0.11, 0.15, 0.2, 1.0] {
            let p = s.plan(cap * s.adhesive_weight_n).unwrap();
            for &(_, mu0) in &s.classes {
                for f in [0.8, 0.9, 1.0] {
                    let mu = f * mu0;
                    if mu >= p.level_mu {
                        assert!(mu >= p.floor_mu - 1e-12, "cap {cap}: μ′ {mu} under {p:?}");
                    }
                }
            }
        }
    }
}
