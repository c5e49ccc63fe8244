//! Nonnegative-orthant and 3-dimensional second-order cone algebra with Nesterov–Todd scaling.
//!
//! The horizon program only ever has scalar inequalities and SOC(3) epigraphs `t ≥ ‖v‖₂`
//! (v ∈ ℝ²), so the second-order cone code is written for dimension 3 with fixed-size arrays:
//! no loops over a cone dimension, no allocation.
//!
//! Conventions (Vandenberghe's CVXOPT notes): the NT scaling matrix W is symmetric with
//! `W z = W⁻¹ s = λ`. For SOC it is `W = η W̄`, `W̄` the hyperbolic reflection defined by a
//! vector `w̄` with `w̄ᵀJw̄ = 1`, `J = diag(1, −1, −1)`; then `W² = η²(2w̄w̄ᵀ − J)` and
//! `W⁻² = η⁻²(2Jw̄(Jw̄)ᵀ − J)`, which is what the KKT assembly uses in closed form.

use crate::algebra::Vec2;

/// NT scaling of one SOC(3) cone: `w = [w̄₀, w̄₁, w̄₂]`, `eta = η`, plus the reciprocals every
/// application needs (divisions are the expensive part of the per-cone work).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SocScaling {
    pub w: [f64; 3],
    pub eta: f64,
    inv_eta: f64,
    eta2: f64,
    inv_eta2: f64,
    /// 1 / (1 + w̄₀)
    inv_1pw0: f64,
    /// `λ₀² − ‖λ₁‖²` of the scaled point λ = W z, i.e. `√(det s · det z)`.
    pub det_lambda: f64,
}

impl Default for SocScaling {
    /// The identity scaling (used for the initial point).
    fn default() -> Self {
        SocScaling::from_parts([1.0, 0.0, 0.0], 1.0)
    }
}

/// `x₀² − ‖x₁‖²`, computed as a product to limit cancellation near the boundary.
#[inline(always)]
pub fn soc_residual(x: &[f64; 3]) -> f64 {
    let n1 = (x[1] * x[1] + x[2] * x[2]).sqrt();
    (x[0] - n1) * (x[0] + n1)
}

/// Smallest eigenvalue of x in the Jordan algebra of the cone: `x₀ − ‖x₁‖`.
#[cfg(test)]
pub fn soc_min_eig(x: &[f64; 3]) -> f64 {
    x[0] - (x[1] * x[1] + x[2] * x[2]).sqrt()
}

/// Jordan product `x ∘ y = (xᵀy, x₀y₁ + y₀x₁)`.
#[inline(always)]
pub fn soc_prod(x: &[f64; 3], y: &[f64; 3]) -> [f64; 3] {
    [
        x[0] * y[0] + x[1] * y[1] + x[2] * y[2],
        x[0] * y[1] + y[0] * x[1],
        x[0] * y[2] + y[0] * x[2],
    ]
}

/// Solves `λ ∘ u = v` for u (λ in the interior of the cone).
#[cfg(test)]
pub fn soc_div(l: &[f64; 3], v: &[f64; 3]) -> [f64; 3] {
    soc_div_det(l, soc_residual(l), v)
}

/// [`soc_div`] with `det = λ₀² − ‖λ₁‖²` known (for the NT point λ it is √(det s · det z), a
/// by-product of the scaling: one square root per cone and iteration saved).
#[inline(always)]
pub fn soc_div_det(l: &[f64; 3], det: f64, v: &[f64; 3]) -> [f64; 3] {
    let u0 = (l[0] * v[0] - l[1] * v[1] - l[2] * v[2]) / det;
    let il0 = 1.0 / l[0];
    [u0, (v[1] - u0 * l[1]) * il0, (v[2] - u0 * l[2]) * il0]
}

impl SocScaling {
    /// The scaling from w̄ and η with the reciprocals precomputed; `inv_eta` is passed in when
    /// it is available without a division.
    #[inline(always)]
    fn from_parts_with(w: [f64; 3], eta: f64, inv_eta: f64) -> Self {
        SocScaling {
            w,
            eta,
            inv_eta,
            eta2: eta * eta,
            inv_eta2: inv_eta * inv_eta,
            inv_1pw0: 1.0 / (1.0 + w[0]),
            det_lambda: 1.0,
        }
    }

    #[inline(always)]
    fn from_parts(w: [f64; 3], eta: f64) -> Self {
        Self::from_parts_with(w, eta, 1.0 / eta)
    }

    /// NT scaling of the interior pair (s, z) and the scaled point λ = W z.
    /// `None` if either point is not strictly interior (or the data is not finite).
    ///
    /// Square roots and divisions bound the cost of this routine (it runs for every cone in
    /// every iteration), so the formulas are arranged to need six and four of them.
    #[inline(always)]
    pub fn compute(s: &[f64; 3], z: &[f64; 3]) -> Option<(SocScaling, [f64; 3])> {
        let sr = soc_residual(s);
        let zr = soc_residual(z);
        // `!(x > 0)` also rejects NaN.
        if !(sr > 0.0 && zr > 0.0 && s[0] > 0.0 && z[0] > 0.0) {
            return None;
        }
        let sn = sr.sqrt();
        let zn = zr.sqrt();
        let (isn, izn) = (1.0 / sn, 1.0 / zn);
        let sb = [s[0] * isn, s[1] * isn, s[2] * isn];
        let zb = [z[0] * izn, z[1] * izn, z[2] * izn];
        let dot = sb[0] * zb[0] + sb[1] * zb[1] + sb[2] * zb[2];
        // s̄ᵀz̄ ≥ 1 for unit-J-norm interior points; guard rounding.
        let gamma = ((1.0 + dot.max(1.0)) * 0.5).sqrt();
        let inv2g = 0.5 / gamma;
        // w̄ = (s̄ + J z̄) / 2γ, which has w̄ᵀJw̄ = 1 exactly in exact arithmetic.
        let w = [
            (sb[0] + zb[0]) * inv2g,
            (sb[1] - zb[1]) * inv2g,
            (sb[2] - zb[2]) * inv2g,
        ];
        // η = √(sn/zn), 1/η = η zn/sn.
        let eta = (sn * izn).sqrt();
        let mut sc = SocScaling::from_parts_with(w, eta, eta * zn * isn);
        sc.det_lambda = sn * zn;
        let lambda = sc.apply_w(z);
        if !(lambda[0].is_finite() && lambda[1].is_finite() && lambda[2].is_finite()) {
            return None;
        }
        Some((sc, lambda))
    }

    /// `W x`.
    #[inline(always)]
    pub fn apply_w(&self, x: &[f64; 3]) -> [f64; 3] {
        let [w0, w1, w2] = self.w;
        let d = w1 * x[1] + w2 * x[2];
        let c = x[0] + d * self.inv_1pw0;
        [
            self.eta * (w0 * x[0] + d),
            self.eta * (x[1] + c * w1),
            self.eta * (x[2] + c * w2),
        ]
    }

    /// `W⁻¹ x = η⁻¹ J W̄ J x`.
    #[inline(always)]
    pub fn apply_winv(&self, x: &[f64; 3]) -> [f64; 3] {
        let [w0, w1, w2] = self.w;
        let d = w1 * x[1] + w2 * x[2];
        let c = -x[0] + d * self.inv_1pw0;
        let ie = self.inv_eta;
        [
            ie * (w0 * x[0] - d),
            ie * (x[1] + c * w1),
            ie * (x[2] + c * w2),
        ]
    }

    /// `W² x = η²(2 w̄ (w̄ᵀx) − J x)`.
    #[inline(always)]
    pub fn apply_w2(&self, x: &[f64; 3]) -> [f64; 3] {
        let [w0, w1, w2] = self.w;
        let e2 = self.eta2;
        let d = 2.0 * (w0 * x[0] + w1 * x[1] + w2 * x[2]);
        [
            e2 * (d * w0 - x[0]),
            e2 * (d * w1 + x[1]),
            e2 * (d * w2 + x[2]),
        ]
    }

    /// `W⁻² x = η⁻²(2 Jw̄ (Jw̄)ᵀx − J x)`.
    #[cfg(test)]
    pub fn apply_winv2(&self, x: &[f64; 3]) -> [f64; 3] {
        let [w0, w1, w2] = self.w;
        let ie2 = self.inv_eta2;
        let d = 2.0 * (w0 * x[0] - w1 * x[1] - w2 * x[2]);
        [
            ie2 * (d * w0 - x[0]),
            ie2 * (-d * w1 + x[1]),
            ie2 * (-d * w2 + x[2]),
        ]
    }

    /// The elimination of the epigraph variable t of `(t, v)` from the block
    /// `W⁻² = [[g00, g01ᵀ], [g01, G11]]`: returns `(1/g00, g01/g00, S)` with the Schur complement
    /// `S = G11 − g01 g01ᵀ / g00` as `[s00, s01, s11]`.
    ///
    /// With `q = 1 + 2‖w̄₁‖²` (so that `w̄₀² = 1 + ‖w̄₁‖²`) every entry has a closed form without
    /// cancellation: `S = η⁻² (I + 2 (w̄₁^⊥)(w̄₁^⊥)ᵀ) / q` with `w̄₁^⊥ = (−w̄₂, w̄₁)`, `g01/g00 = −2w̄₀w̄₁/q`
    /// (bounded by 1 in norm). Forming S as `G11 − g01g01ᵀ/g00` instead loses the digits that
    /// `w̄₁` gains near the end of a solve, and with them the accuracy of the Riccati solve.
    #[inline(always)]
    pub fn epigraph_elimination(&self) -> (f64, Vec2, [f64; 3]) {
        let [w0, w1, w2] = self.w;
        let q = 1.0 + 2.0 * (w1 * w1 + w2 * w2);
        let iq = 1.0 / q;
        let ipiv = self.eta2 * iq;
        let h = [-2.0 * w0 * w1 * iq, -2.0 * w0 * w2 * iq];
        let e = self.inv_eta2 * iq;
        let s = [
            e * (1.0 + 2.0 * w2 * w2),
            -2.0 * e * w1 * w2,
            e * (1.0 + 2.0 * w1 * w1),
        ];
        (ipiv, h, s)
    }
}

/// Largest α ≥ 0 (possibly +∞) with `x + α d` in the closed cone, for x strictly interior.
#[inline]
pub fn soc_step_length(x: &[f64; 3], d: &[f64; 3]) -> f64 {
    // q(α) = aα² + bα + c, the J-norm of x + αd; the cone is left at its first positive root.
    let a = d[0] * d[0] - d[1] * d[1] - d[2] * d[2];
    let b = 2.0 * (x[0] * d[0] - x[1] * d[1] - x[2] * d[2]);
    let c = soc_residual(x).max(0.0);
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        // No real root: q keeps the sign of c > 0 (only possible for a > 0, d in ±int K;
        // then d₀ > 0 since x₀ + αd₀ cannot change sign without crossing q = 0).
        return f64::INFINITY;
    }
    let sq = disc.sqrt();
    let qq = -0.5 * (b + b.signum() * sq);
    let mut alpha = f64::INFINITY;
    if qq != 0.0 {
        let r1 = qq / a;
        let r2 = c / qq;
        if r1 > 0.0 && r1.is_finite() {
            alpha = alpha.min(r1);
        }
        if r2 > 0.0 && r2.is_finite() {
            alpha = alpha.min(r2);
        }
    } else if a < 0.0 {
        // b = 0 and disc = −4ac ≥ 0.
        alpha = (-c / a).sqrt();
    }
    // d in −K direction with a numerically tiny quadratic: also bound by the first coordinate.
    if d[0] < 0.0 {
        alpha = alpha.min(-x[0] / d[0]);
    }
    alpha
}

/// `min(cap, largest α ≥ 0 with x + α d ≥ 0)` elementwise. Branch-free so that it vectorises.
#[inline]
pub fn nn_step_length(x: &[f64], d: &[f64], cap: f64) -> f64 {
    let mut alpha = cap;
    for (&xi, &di) in x.iter().zip(d) {
        // Divide only where the current step leaves the orthant (x > 0, so then d < 0 and
        // −x/d < α): a multiply-add per row instead of a division per row.
        if xi + alpha * di < 0.0 {
            alpha = -xi / di;
        }
    }
    alpha
}

/// `min(cap, largest α with x + α d in the cone)`. Most cones do not bind: a sqrt-free membership
/// test at α = cap skips the root computation for them (the feasible steps form an interval).
#[inline]
pub fn soc_step_capped(x: &[f64; 3], d: &[f64; 3], cap: f64) -> f64 {
    let p = [x[0] + cap * d[0], x[1] + cap * d[1], x[2] + cap * d[2]];
    if p[0] > 0.0 && p[0] * p[0] > p[1] * p[1] + p[2] * p[2] {
        return cap;
    }
    soc_step_length(x, d).min(cap)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
        a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * (1.0 + x.abs().max(y.abs())))
    }

    fn interior_points() -> Vec<[f64; 3]> {
        vec![
            [1.0, 0.0, 0.0],
            [2.0, 1.0, -0.5],
            [1.0, 0.999, 0.0],
            [3.0, -1.0, 2.5],
            [1e-3, 2e-4, -5e-4],
            [50.0, 30.0, 39.0],
        ]
    }

    #[test]
    fn nt_scaling_identities() {
        for s in interior_points() {
            for z in interior_points() {
                let (sc, lambda) = SocScaling::compute(&s, &z).unwrap();
                // W z = W⁻¹ s = λ
                assert!(close(&sc.apply_w(&z), &lambda, 1e-10), "{s:?} {z:?}");
                assert!(close(&sc.apply_winv(&s), &lambda, 1e-9), "{s:?} {z:?}");
                // W² z = s, W⁻² s = z
                assert!(close(&sc.apply_w2(&z), &s, 1e-9));
                assert!(close(&sc.apply_winv2(&s), &z, 1e-9));
                // W W⁻¹ = I
                let x = [0.3, -1.2, 0.7];
                assert!(close(&sc.apply_w(&sc.apply_winv(&x)), &x, 1e-10));
                // w̄ has unit J-norm, λ is interior
                assert!((soc_residual(&sc.w) - 1.0).abs() < 1e-10);
                assert!(soc_min_eig(&lambda) > 0.0);
                // det λ = √(det s · det z), kept by the scaling
                let det = soc_residual(&lambda);
                assert!((sc.det_lambda - det).abs() <= 1e-10 * det.abs().max(1.0));
                // Schur-complement blocks agree with the dense W⁻²
                let cols: Vec<[f64; 3]> = (0..3)
                    .map(|j| {
                        let mut e = [0.0; 3];
                        e[j] = 1.0;
                        sc.apply_winv2(&e)
                    })
                    .collect();
                let (ipiv, h, sch) = sc.epigraph_elimination();
                let g00 = cols[0][0];
                assert!(close(
                    &[ipiv * g00, h[0] * g00, h[1] * g00],
                    &[1.0, cols[0][1], cols[0][2]],
                    1e-10
                ));
                let dense = [
                    cols[1][1] - cols[0][1] * cols[0][1] / cols[0][0],
                    cols[2][1] - cols[0][1] * cols[0][2] / cols[0][0],
                    cols[2][2] - cols[0][2] * cols[0][2] / cols[0][0],
                ];
                assert!(close(&sch, &dense, 1e-8), "{sch:?} {dense:?}");
            }
        }
    }

    #[test]
    fn jordan_division_inverts_product() {
        for l in interior_points() {
            let v = [0.4, -2.0, 1.1];
            let u = soc_div(&l, &v);
            assert!(close(&soc_prod(&l, &u), &v, 1e-9));
        }
        // λ \ (λ∘λ) = λ
        let l = [2.0, 0.5, -1.0];
        assert!(close(&soc_div(&l, &soc_prod(&l, &l)), &l, 1e-12));
    }

    #[test]
    fn rejects_boundary_and_nan() {
        assert!(SocScaling::compute(&[1.0, 1.0, 0.0], &[1.0, 0.0, 0.0]).is_none());
        assert!(SocScaling::compute(&[f64::NAN, 0.0, 0.0], &[1.0, 0.0, 0.0]).is_none());
        assert!(SocScaling::compute(&[-1.0, 0.0, 0.0], &[1.0, 0.0, 0.0]).is_none());
    }

    /// Bisection reference for the step to the boundary.
    fn step_by_bisection(x: &[f64; 3], d: &[f64; 3]) -> f64 {
        let inside = |a: f64| {
            let p = [x[0] + a * d[0], x[1] + a * d[1], x[2] + a * d[2]];
            soc_min_eig(&p) >= 0.0
        };
        if inside(1e6) {
            return f64::INFINITY;
        }
        let (mut lo, mut hi) = (0.0, 1e6);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if inside(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    #[test]
    fn soc_step_matches_bisection() {
        let dirs = [
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 0.5, 0.0],
            [-0.5, 2.0, -3.0],
            [0.1, -0.1, 0.05],
            [-1.0, 0.5, 0.5],
            [2.0, -2.0, 0.0],
        ];
        for x in interior_points() {
            for d in dirs {
                let a = soc_step_length(&x, &d);
                let r = step_by_bisection(&x, &d);
                if r.is_infinite() {
                    assert!(a > 1e5, "{x:?} {d:?}: {a} vs ∞");
                } else {
                    assert!((a - r).abs() <= 1e-7 * (1.0 + r), "{x:?} {d:?}: {a} vs {r}");
                }
            }
        }
    }

    #[test]
    fn nn_step() {
        assert_eq!(nn_step_length(&[1.0, 2.0], &[1.0, -4.0], 10.0), 0.5);
        assert_eq!(nn_step_length(&[1.0], &[0.0], 3.0), 3.0);
        // Against the textbook min over the rows that decrease, on random interior data.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let x: Vec<f64> = (0..9)
                .map(|_| 1e-6 + 10f64.powf(4.0 * next() - 2.0))
                .collect();
            let d: Vec<f64> = (0..9).map(|_| 20.0 * next() - 10.0).collect();
            let cap = 0.5 + next();
            let want = x
                .iter()
                .zip(&d)
                .filter(|(_, &di)| di < 0.0)
                .map(|(&xi, &di)| -xi / di)
                .fold(cap, f64::min);
            let got = nn_step_length(&x, &d, cap);
            assert!((got - want).abs() <= 1e-15 * want, "{got} vs {want}");
            // Never leaves the orthant.
            assert!(x
                .iter()
                .zip(&d)
                .all(|(&xi, &di)| xi + got * di >= -1e-15 * xi));
        }
    }
}
