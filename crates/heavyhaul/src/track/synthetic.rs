//! Synthetic gradient profiles. The paper's line (its Fig. 5) is not public, so the default profile
//! is generated here, deterministically, from long-wavelength sinusoids plus short Gaussian humps
//! and dips: gradients vary continuously within ±4 ‰ (sampled in short constant steps), with a few
//! curves. The `gentle` preset keeps the gradient difference across the 4.5 km platoon small
//! enough that the formation stays string-feasible (docs/method.md §5) in all three rail conditions most of
//! the time (its steep parts are shorter than the train spacing, so one train at a time stands on
//! them); the `harsh` preset (±4 ‰ over a 6 km period, the method's reference) shows what happens beyond.
//! The `heavy_haul` preset is a 64 km line of a real heavy-haul kind (docs/method.md §12): a
//! piecewise-linear profile with long descents at −10 ‰, a short +6 ‰ climb, long gentle climbs, a
//! 60 km/h stretch and curves.

use super::{Segment, TrackProfile};
use crate::error::Result;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A named generator setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The default profile (`data/tracks/default.csv`): waves and short humps within ±4 ‰,
    /// string-feasible on all three rail conditions most of the time.
    Gentle,
    /// One ±4 ‰ wave of 6 km period (`data/tracks/harsh.csv`): adjacent trains stand a quarter
    /// period apart, so under snow the formation has no common acceleration on parts of it.
    Harsh,
    /// A 64 km line of the heavy-haul kind (`data/tracks/heavy-haul-line.csv`): −10 ‰ descents,
    /// a +6 ‰ climb, a 60 km/h stretch and curves.
    HeavyHaul,
}

impl Preset {
    /// Every preset, in the order gentle, harsh, heavy-haul.
    pub const ALL: [Preset; 3] = [Preset::Gentle, Preset::Harsh, Preset::HeavyHaul];

    /// The name `make-track --preset` takes.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Gentle => "gentle",
            Preset::Harsh => "harsh",
            Preset::HeavyHaul => "heavy-haul",
        }
    }
}

/// One sinusoidal component of the gradient, i(s) = amplitude · sin(2π s / wavelength + phase).
#[derive(Debug, Clone, Copy)]
pub struct Wave {
    /// Amplitude of the component, ‰.
    pub amplitude_permille: f64,
    /// Wavelength, m.
    pub wavelength_m: f64,
    /// Phase at s = 0, rad.
    pub phase_rad: f64,
}

/// A short hump (positive) or dip (negative): amplitude · exp(−((s − centre)/width)²/2).
#[derive(Debug, Clone, Copy)]
pub struct Hump {
    /// Peak gradient, ‰ (positive: hump, negative: dip).
    pub amplitude_permille: f64,
    /// Position of the peak, m.
    pub centre_m: f64,
    /// Standard deviation of the Gaussian, m.
    pub width_m: f64,
}

/// A curve: a stretch of constant radius, with its own speed limit.
#[derive(Debug, Clone, Copy)]
pub struct Curve {
    /// Where the curve starts, m.
    pub start_m: f64,
    /// Length of the curve, m.
    pub length_m: f64,
    /// Curve radius, m.
    pub radius_m: f64,
    /// Speed limit in the curve, km/h (the line's applies where it is lower).
    pub speed_limit_kmh: f64,
}

/// A stretch with a lower speed limit than the line's.
#[derive(Debug, Clone, Copy)]
pub struct LimitStretch {
    /// Where the stretch starts, m.
    pub start_m: f64,
    /// Length of the stretch, m.
    pub length_m: f64,
    /// Speed limit over the stretch, km/h.
    pub speed_limit_kmh: f64,
}

/// Everything that defines a synthetic profile.
#[derive(Debug, Clone)]
pub struct SyntheticSpec {
    /// Length of the profile, m.
    pub length_m: f64,
    /// Length of each constant-gradient step the profile is sampled in, m.
    pub step_m: f64,
    /// Sinusoidal components of the gradient.
    pub waves: Vec<Wave>,
    /// Gaussian humps and dips added to the waves.
    pub humps: Vec<Hump>,
    /// A piecewise-linear base gradient through (position m, gradient ‰) knots, added to the
    /// waves and humps (0 without knots, held at the end values beyond them).
    pub knots: Vec<(f64, f64)>,
    /// The gradient is clipped to ±this, ‰.
    pub clip_permille: f64,
    /// Curves of constant radius (where they overlap, the first listed applies).
    pub curves: Vec<Curve>,
    /// Lower limits over stretches; a curve's own limit applies where it is lower.
    pub limits: Vec<LimitStretch>,
    /// Line speed limit outside the curves and limit stretches, km/h.
    pub speed_limit_kmh: f64,
}

impl SyntheticSpec {
    /// The generator settings of a named preset.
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
                knots: Vec::new(),
                clip_permille: 4.0,
                curves: vec![
                    c(7_200.0, 900.0, 1_200.0, 80.0),
                    c(15_400.0, 700.0, 800.0, 75.0),
                    c(24_100.0, 1_100.0, 1_500.0, 80.0),
                    c(33_000.0, 600.0, 1_000.0, 80.0),
                ],
                limits: Vec::new(),
                speed_limit_kmh: 80.0,
            },
            Preset::Harsh => SyntheticSpec {
                length_m: 40_000.0,
                step_m: 50.0,
                waves: vec![w(4.0, 6_000.0, 0.0)],
                humps: Vec::new(),
                knots: Vec::new(),
                clip_permille: 4.0,
                curves: vec![
                    c(9_000.0, 800.0, 800.0, 75.0),
                    c(21_000.0, 800.0, 800.0, 75.0),
                ],
                limits: Vec::new(),
                speed_limit_kmh: 80.0,
            },
            Preset::HeavyHaul => heavy_haul(),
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
                .sum::<f64>()
            + piecewise_linear(&self.knots, s);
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
                let stretch_limit = self
                    .limits
                    .iter()
                    .filter(|l| mid >= l.start_m && mid < l.start_m + l.length_m)
                    .fold(self.speed_limit_kmh, |v, l| v.min(l.speed_limit_kmh));
                Segment {
                    start_m: start,
                    gradient_permille: (self.gradient_permille(mid) * 100.0).round() / 100.0,
                    curve_radius_m: curve.map(|c| c.radius_m),
                    speed_limit_kmh: curve
                        .map_or(stretch_limit, |c| c.speed_limit_kmh.min(stretch_limit)),
                }
            })
            .collect();
        TrackProfile::new(&segments, n as f64 * self.step_m)
    }
}

/// The `heavy_haul` preset: 64 km in 50 m steps, km 0–11 gentle (a 5 km climb at +1.5 ‰),
/// km 14.5–18.5 at −10 ‰, km 23.3–24.3 at +6 ‰ (the steepest, short enough to be carried over
/// by momentum under snow), km 27–31 at +2 ‰, km 34.5–37.5 at −10 ‰, a 60 km/h stretch at
/// km 40.5–43.5, km 46–50 at +1.8 ‰, km 53–56 at −6 ‰; ramps of 0.3–1 km between.
fn heavy_haul() -> SyntheticSpec {
    let km = |points: &[(f64, f64)]| points.iter().map(|&(x, g)| (x * 1000.0, g)).collect();
    let c = |s, l, r, v| Curve {
        start_m: s,
        length_m: l,
        radius_m: r,
        speed_limit_kmh: v,
    };
    SyntheticSpec {
        length_m: 64_000.0,
        step_m: 50.0,
        waves: Vec::new(),
        humps: Vec::new(),
        knots: km(&[
            (0.0, 0.0),
            (5.0, 0.3),
            (6.0, 1.5),
            (11.0, 1.5),
            (11.5, 0.0),
            (13.0, -2.0),
            (14.0, -6.0),
            (14.5, -10.0),
            (18.5, -10.0),
            (19.5, -3.0),
            (20.5, -1.0),
            (23.0, -0.5),
            (23.3, 6.0),
            (24.3, 6.0),
            (24.6, 0.0),
            (26.0, 0.0),
            (27.0, 2.0),
            (31.0, 2.0),
            (31.5, 0.0),
            (33.0, -1.0),
            (34.0, -8.0),
            (34.5, -10.0),
            (37.5, -10.0),
            (38.5, -4.0),
            (39.5, 0.0),
            (45.0, 0.0),
            (46.0, 1.8),
            (50.0, 1.8),
            (51.0, 0.0),
            (52.0, -4.0),
            (53.0, -6.0),
            (56.0, -6.0),
            (57.0, -1.0),
            (60.0, 0.0),
            (61.0, 0.5),
            (63.0, 0.5),
            (64.0, 0.0),
        ]),
        clip_permille: 10.0,
        curves: vec![
            c(8_000.0, 900.0, 1_200.0, 80.0),
            c(16_000.0, 800.0, 800.0, 75.0),
            c(28_500.0, 700.0, 1_000.0, 80.0),
            c(41_500.0, 800.0, 600.0, 60.0),
            c(54_000.0, 1_000.0, 1_500.0, 80.0),
        ],
        limits: vec![LimitStretch {
            start_m: 40_500.0,
            length_m: 3_000.0,
            speed_limit_kmh: 60.0,
        }],
        speed_limit_kmh: 80.0,
    }
}

/// Linear interpolation through `knots` (increasing positions), constant beyond the ends.
fn piecewise_linear(knots: &[(f64, f64)], s: f64) -> f64 {
    let (Some(first), Some(last)) = (knots.first(), knots.last()) else {
        return 0.0;
    };
    if s <= first.0 {
        return first.1;
    }
    if s >= last.0 {
        return last.1;
    }
    let k = knots.partition_point(|p| p.0 <= s);
    let ((x0, y0), (x1, y1)) = (knots[k - 1], knots[k]);
    y0 + (y1 - y0) * (s - x0) / (x1 - x0)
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

    /// A heavy-haul line as docs/method.md §12 asks for: at least 60 km, descents to −10 ‰ over several km, climbs to +6 ‰ with
    /// the steepest about 1–1.5 km long, a stretch below the 68 km/h cruise, a few curves.
    #[test]
    fn heavy_haul_preset_has_the_features_asked_for() {
        let p = SyntheticSpec::preset(Preset::HeavyHaul).build().unwrap();
        assert!(p.length_m() >= 60_000.0);
        let segs = p.segments();
        let g: Vec<f64> = segs.iter().map(|s| s.gradient_permille).collect();
        let (lo, hi) = g
            .iter()
            .fold((f64::MAX, f64::MIN), |a, &x| (a.0.min(x), a.1.max(x)));
        assert_eq!((lo, hi), (-10.0, 6.0));
        let length_where =
            |f: &dyn Fn(f64) -> bool| 50.0 * g.iter().filter(|&&x| f(x)).count() as f64;
        // Two descents of 3–4 km at −10 ‰; the +6 ‰ plateau is 1 km, ≥ 3 ‰ about 1.5 km.
        assert!(length_where(&|x| x <= -10.0) >= 6_000.0);
        assert_eq!(length_where(&|x| x >= 6.0), 1_000.0);
        let steep = length_where(&|x| x >= 3.0);
        assert!((1_000.0..=1_500.0).contains(&steep), "{steep}");
        // Long gentle climbs (1.5–2 ‰ over 4–5 km each).
        assert!(length_where(&|x| (1.4..=2.1).contains(&x)) >= 12_000.0);
        let slow: f64 = 50.0 * segs.iter().filter(|s| s.speed_limit_kmh < 60.5).count() as f64;
        assert_eq!(slow, 3_000.0);
        assert!(segs.iter().filter(|s| s.curve_radius_m.is_some()).count() >= 60);
        assert_eq!(piecewise_linear(&[(0.0, 1.0), (10.0, 3.0)], 2.5), 1.5);
        assert_eq!(piecewise_linear(&[(0.0, 1.0), (10.0, 3.0)], 20.0), 3.0);
        assert_eq!(piecewise_linear(&[], 5.0), 0.0);
    }
}
