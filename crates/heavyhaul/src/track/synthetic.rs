//! Synthetic gradient profiles. The paper's line (its Fig. 5) is not public, so the default profile
//! is generated here, deterministically, from long-wavelength sinusoids plus short Gaussian humps
//! and dips: gradients vary continuously within ±4 ‰ (sampled in short constant steps), with a few
//! curves. The `gentle` preset keeps the gradient difference across the 4.5 km platoon small
//! enough that the formation stays string-feasible (SPEC §5) in all three rail conditions most of
//! the time (its steep parts are shorter than the train spacing, so one train at a time stands on
//! them); the `harsh` preset (±4 ‰ over a 6 km period, SPEC's reference) shows what happens beyond.

use super::{Segment, TrackProfile};
use crate::error::Result;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A named generator setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    Gentle,
    Harsh,
}

/// One sinusoidal component of the gradient, i(s) = amplitude · sin(2π s / wavelength + phase).
#[derive(Debug, Clone, Copy)]
pub struct Wave {
    pub amplitude_permille: f64,
    pub wavelength_m: f64,
    pub phase_rad: f64,
}

/// A short hump (positive) or dip (negative): amplitude · exp(−((s − centre)/width)²/2).
#[derive(Debug, Clone, Copy)]
pub struct Hump {
    pub amplitude_permille: f64,
    pub centre_m: f64,
    pub width_m: f64,
}

/// A curve: a stretch of constant radius, with its own speed limit.
#[derive(Debug, Clone, Copy)]
pub struct Curve {
    pub start_m: f64,
    pub length_m: f64,
    pub radius_m: f64,
    pub speed_limit_kmh: f64,
}

/// Everything that defines a synthetic profile.
#[derive(Debug, Clone)]
pub struct SyntheticSpec {
    pub length_m: f64,
    pub step_m: f64,
    pub waves: Vec<Wave>,
    pub humps: Vec<Hump>,
    /// The gradient is clipped to ±this, ‰.
    pub clip_permille: f64,
    pub curves: Vec<Curve>,
    pub speed_limit_kmh: f64,
}

impl SyntheticSpec {
    pub fn preset(preset: Preset) -> Self {
        let w = |a, l, p| Wave {
            amplitude_permille: a,
            wavelength_m: l,
            phase_rad: p,
        };
        let h = |a, c, w| Hump {
            amplitude_permille: a,
            centre_m: c,
            width_m: w,
        };
        let c = |s, l, r, v| Curve {
            start_m: s,
            length_m: l,
            radius_m: r,
            speed_limit_kmh: v,
        };
        match preset {
            Preset::Gentle => SyntheticSpec {
                length_m: 40_000.0,
                step_m: 50.0,
                waves: vec![w(0.8, 14_000.0, 0.3), w(0.4, 4_700.0, 1.9)],
                humps: vec![
                    h(3.4, 7_000.0, 300.0),
                    h(-3.5, 11_500.0, 300.0),
                    h(3.2, 17_500.0, 250.0),
                    h(-3.4, 23_000.0, 300.0),
                    h(3.5, 28_500.0, 300.0),
                    h(-3.2, 34_000.0, 250.0),
                ],
                clip_permille: 4.0,
                curves: vec![
                    c(7_200.0, 900.0, 1_200.0, 80.0),
                    c(15_400.0, 700.0, 800.0, 75.0),
                    c(24_100.0, 1_100.0, 1_500.0, 80.0),
                    c(33_000.0, 600.0, 1_000.0, 80.0),
                ],
                speed_limit_kmh: 80.0,
            },
            Preset::Harsh => SyntheticSpec {
                length_m: 40_000.0,
                step_m: 50.0,
                waves: vec![w(4.0, 6_000.0, 0.0)],
                humps: Vec::new(),
                clip_permille: 4.0,
                curves: vec![
                    c(9_000.0, 800.0, 800.0, 75.0),
                    c(21_000.0, 800.0, 800.0, 75.0),
                ],
                speed_limit_kmh: 80.0,
            },
        }
    }

    /// The continuous gradient before sampling, ‰.
    pub fn gradient_permille(&self, s: f64) -> f64 {
        let raw: f64 = self
            .waves
            .iter()
            .map(|w| w.amplitude_permille * (2.0 * PI * s / w.wavelength_m + w.phase_rad).sin())
            .sum::<f64>()
            + self
                .humps
                .iter()
                .map(|h| {
                    h.amplitude_permille * (-0.5 * ((s - h.centre_m) / h.width_m).powi(2)).exp()
                })
                .sum::<f64>();
        raw.clamp(-self.clip_permille, self.clip_permille)
    }

    /// Samples the profile: each step takes the gradient at its midpoint (rounded to 0.01 ‰).
    pub fn build(&self) -> Result<TrackProfile> {
        let n = (self.length_m / self.step_m).round() as usize;
        let segments: Vec<Segment> = (0..n)
            .map(|k| {
                let start = k as f64 * self.step_m;
                let mid = start + 0.5 * self.step_m;
                let curve = self
                    .curves
                    .iter()
                    .find(|c| mid >= c.start_m && mid < c.start_m + c.length_m);
                Segment {
                    start_m: start,
                    gradient_permille: (self.gradient_permille(mid) * 100.0).round() / 100.0,
                    curve_radius_m: curve.map(|c| c.radius_m),
                    speed_limit_kmh: curve.map_or(self.speed_limit_kmh, |c| c.speed_limit_kmh),
                }
            })
            .collect();
        TrackProfile::new(&segments, n as f64 * self.step_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_stay_within_four_permille_and_vary() {
        for preset in [Preset::Gentle, Preset::Harsh] {
            let p = SyntheticSpec::preset(preset).build().unwrap();
            assert!(p.length_m() >= 20_000.0);
            let g: Vec<f64> = p.gradient_steps().iter().map(|x| x.1).collect();
            let (lo, hi) = g
                .iter()
                .fold((f64::MAX, f64::MIN), |a, &x| (a.0.min(x), a.1.max(x)));
            assert!(lo >= -4.0 && hi <= 4.0, "{lo} {hi}");
            assert!(
                hi - lo > 5.0,
                "profile should use most of the range: {lo} {hi}"
            );
            // Continuously varying: neighbouring steps differ little.
            let max_jump = g
                .windows(2)
                .map(|w| (w[1] - w[0]).abs())
                .fold(0.0, f64::max);
            assert!(max_jump < 0.5, "jump {max_jump}");
        }
    }
}
