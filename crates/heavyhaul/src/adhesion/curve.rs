//! The empirical adhesion curve μ(v_s) = c·e^(−a·v_s) − d·e^(−b·v_s) (eq. 11).

use serde::{Deserialize, Serialize};

/// The parameters (a, b, c, d) of the adhesion curve (11) for one rail condition (Table 3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdhesionCurve {
    /// Decay rate a of the positive term, s/m (per m/s of creep speed).
    pub a: f64,
    /// Decay rate b of the negative term, s/m; b > a for a peaked curve.
    pub b: f64,
    /// Amplitude c of the positive term, dimensionless.
    pub c: f64,
    /// Amplitude d of the negative term, dimensionless.
    pub d: f64,
}

impl AdhesionCurve {
    /// μ at creep speed v_s (m/s).
    pub fn mu(&self, creep_mps: f64) -> f64 {
        self.c * (-self.a * creep_mps).exp() - self.d * (-self.b * creep_mps).exp()
    }

    /// dμ/dv_s.
    pub fn slope(&self, creep_mps: f64) -> f64 {
        -self.a * self.c * (-self.a * creep_mps).exp()
            + self.b * self.d * (-self.b * creep_mps).exp()
    }

    /// Why the curve cannot define a peak, if it cannot: a single interior maximum needs
    /// b > a > 0, c > 0, d > 0 and b·d > a·c (so that the peak creep speed is positive), and the
    /// peak μ must be positive.
    pub fn check(&self) -> Result<(), String> {
        let finite = [self.a, self.b, self.c, self.d]
            .iter()
            .all(|x| x.is_finite());
        if !finite {
            return Err("adhesion parameters must be finite numbers".into());
        }
        if !(self.a > 0.0 && self.b > self.a) {
            return Err(format!(
                "need b > a > 0 for a peaked curve (a = {}, b = {})",
                self.a, self.b
            ));
        }
        if !(self.c > 0.0 && self.d > 0.0) {
            return Err(format!(
                "need c > 0 and d > 0 (c = {}, d = {})",
                self.c, self.d
            ));
        }
        if self.b * self.d <= self.a * self.c {
            return Err(format!(
                "need b·d > a·c so the peak lies at a positive creep speed (b·d = {}, a·c = {})",
                self.b * self.d,
                self.a * self.c
            ));
        }
        let (_, mu0) = self.peak();
        if !(mu0 > 0.0 && mu0 < 1.0) {
            return Err(format!("the peak adhesion μ0 = {mu0} must lie in (0, 1)"));
        }
        Ok(())
    }

    /// The analytic peak: v_s* = ln(b·d / (a·c)) / (b − a) and μ0 = μ(v_s*).
    pub fn peak(&self) -> (f64, f64) {
        let vs = (self.b * self.d / (self.a * self.c)).ln() / (self.b - self.a);
        (vs, self.mu(vs))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adhesion::RailCondition;

    #[test]
    fn analytic_peak_is_the_maximum() {
        for cond in RailCondition::ALL {
            let c = cond.default_curve();
            c.check().unwrap();
            let (vs, mu0) = c.peak();
            assert!(c.slope(vs).abs() < 1e-12, "{cond}: slope {}", c.slope(vs));
            // Brute-force grid maximum agrees.
            let (gv, gm) = (0..200_000)
                .map(|k| k as f64 * 1e-5)
                .map(|v| (v, c.mu(v)))
                .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
            assert!((gm - mu0).abs() < 1e-9 && (gv - vs).abs() < 1e-4, "{cond}");
        }
    }

    #[test]
    fn table_3_peaks() {
        let (vs, mu) = RailCondition::Dry.default_curve().peak();
        assert!((vs - 6f64.ln() / 2.5).abs() < 1e-12);
        assert!((mu - 0.29123).abs() < 1e-4, "{mu}");
        let (_, mu) = RailCondition::Wet.default_curve().peak();
        assert!((mu - 0.16285).abs() < 1e-4, "{mu}");
        let (_, mu) = RailCondition::Snow.default_curve().peak();
        assert!((mu - 0.09623).abs() < 1e-4, "{mu}");
    }

    #[test]
    fn bad_curves_are_refused() {
        let bad = [
            AdhesionCurve {
                a: 3.0,
                b: 0.5,
                c: 0.5,
                d: 0.5,
            },
            AdhesionCurve {
                a: 0.5,
                b: 3.0,
                c: -0.5,
                d: 0.5,
            },
            AdhesionCurve {
                a: 1.0,
                b: 2.0,
                c: 1.0,
                d: 0.1,
            },
            AdhesionCurve {
                a: f64::NAN,
                b: 2.0,
                c: 1.0,
                d: 1.0,
            },
        ];
        for c in bad {
            assert!(c.check().is_err(), "{c:?}");
        }
    }
}
