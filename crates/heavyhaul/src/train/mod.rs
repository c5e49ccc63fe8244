//! One train: its consist (docs/method.md §3.1), running resistance (eq. 2, §3.2) and the gradient force
//! summed over its vehicles at their own positions (eqs. 3–4, §3.3).

pub(crate) mod consist;
pub(crate) mod grade_map;
pub(crate) mod resistance;

pub use consist::{Consist, Vehicle};
pub use grade_map::GradeForceMap;
pub use resistance::Davis;

use crate::error::Result;
use crate::track::TrackProfile;
use crate::units::G;

/// The physical train: consist plus resistance law. Immutable during a run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Train {
    /// The vehicles, locomotive first, and the adhesive mass.
    pub consist: Consist,
    /// The Davis running-resistance coefficients (eq. 2), N/kN.
    pub resistance: Davis,
    /// (offset of vehicle centre behind the head in m, vehicle weight m·g/1000 in kN) pairs,
    /// precomputed for the per-vehicle gradient sum.
    #[serde(skip)]
    grade_points: Vec<(f64, f64)>,
}

impl Train {
    /// A train of this consist and resistance law, with the per-vehicle gradient sum prepared.
    pub fn new(consist: Consist, resistance: Davis) -> Self {
        let grade_points = consist
            .vehicle_centre_offsets_m()
            .into_iter()
            .zip(&consist.vehicles)
            .map(|(o, v)| (o, v.mass_kg * G / 1000.0))
            .collect();
        Train {
            consist,
            resistance,
            grade_points,
        }
    }

    /// Train mass M, the sum of the vehicles' masses, kg (5584 t by default).
    pub fn mass_kg(&self) -> f64 {
        self.consist.total_mass_kg()
    }
    /// Train length from the vehicles, m (686.2 m by default; Table 2's S_l is 686.4 m).
    pub fn length_m(&self) -> f64 {
        self.consist.total_length_m()
    }

    /// Basic running resistance in N at speed v (m/s).
    pub fn running_resistance_n(&self, v_mps: f64) -> f64 {
        self.resistance.force_n(v_mps, self.mass_kg())
    }

    /// Gradient and curve force F_g in N with the head at `head_m`: Σ_j (i + 600/R)(x_j)·m_j·g/1000,
    /// each vehicle at its own position x_j (its centre). Positive opposes forward motion.
    pub fn grade_force_n(&self, track: &TrackProfile, head_m: f64) -> Result<f64> {
        track.weighted_grade_sum(head_m, &self.grade_points)
    }

    /// The gradient acceleration p = −F_g/M of the paper's model (6), m/s².
    pub fn grade_acceleration(&self, track: &TrackProfile, head_m: f64) -> Result<f64> {
        Ok(-self.grade_force_n(track, head_m)? / self.mass_kg())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::Segment;

    fn flat(g: f64) -> TrackProfile {
        TrackProfile::new(
            &[Segment {
                start_m: 0.0,
                gradient_permille: g,
                curve_radius_m: None,
                speed_limit_kmh: 80.0,
            }],
            5000.0,
        )
        .unwrap()
    }

    #[test]
    fn default_train_resistance_at_68_kmh_is_1_817_n_per_kn() {
        let t = Train::new(Consist::default(), Davis::default());
        let weight_kn = t.mass_kg() * G / 1000.0;
        let r = t.running_resistance_n(68.0 / 3.6);
        assert!((r / weight_kn - 1.817).abs() < 5e-4, "{}", r / weight_kn);
    }

    #[test]
    fn constant_grade_feels_exactly_the_grade() {
        let t = Train::new(Consist::default(), Davis::default());
        let weight_kn = t.mass_kg() * G / 1000.0;
        let f = t.grade_force_n(&flat(4.0), 2000.0).unwrap();
        assert!((f / weight_kn - 4.0).abs() < 1e-12);
    }

    #[test]
    fn straddling_train_feels_mass_weighted_blend() {
        // Grade changes from +4 to −2 ‰ at 1000 m; head at 1300 m.
        let seg = |s, g| Segment {
            start_m: s,
            gradient_permille: g,
            curve_radius_m: None,
            speed_limit_kmh: 80.0,
        };
        let track = TrackProfile::new(&[seg(0.0, 4.0), seg(1000.0, -2.0)], 3000.0).unwrap();
        let t = Train::new(Consist::default(), Davis::default());
        let head = 1300.0;
        // Hand sum: loco centre at 16.4 m behind head; wagon k centre at 32.8 + 12.1 k + 6.05.
        let mut sum = 0.0;
        let grade = |x: f64| if x < 1000.0 { 4.0 } else { -2.0 };
        sum += 184.0e3 * G / 1000.0 * grade(head - 16.4);
        for k in 0..54 {
            let x = head - (32.8 + 12.1 * k as f64 + 6.05);
            sum += 100.0e3 * G / 1000.0 * grade(x);
        }
        let f = t.grade_force_n(&track, head).unwrap();
        assert!((f - sum).abs() < 1e-6 * sum.abs(), "{f} vs {sum}");
        // And it is a blend: strictly between the two pure values.
        let w = t.mass_kg() * G / 1000.0;
        assert!(f / w < 4.0 && f / w > -2.0);
        // Head at 1300 m: loco + wagons up to 300 m behind are on −2 ‰: 184 t + 22 wagons
        // (centres at ≤ 300 m: 32.8 + 12.1k + 6.05 ≤ 300 → k ≤ 21).
        let on_down = 184.0 + 22.0 * 100.0;
        let expect = (on_down * -2.0 + (5584.0 - on_down) * 4.0) / 5584.0;
        assert!((f / w - expect).abs() < 1e-9, "{} vs {expect}", f / w);
    }

    #[test]
    fn tail_off_the_profile_is_an_error() {
        let t = Train::new(Consist::default(), Davis::default());
        assert!(t.grade_force_n(&flat(0.0), 600.0).is_err());
        assert!(t.grade_force_n(&flat(0.0), 700.0).is_ok());
    }
}
