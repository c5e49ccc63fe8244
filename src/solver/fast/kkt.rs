//! Structured solution of the interior-point Newton (KKT) system
//!
//! ```text
//! [ 0  Eᵀ  Mᵀ ] [dy]   [r1]
//! [ E  0   0  ] [dν] = [r2]
//! [ M  0   W² ] [dz]   [r3]
//! ```
//!
//! in O(n): eliminate dz (`dz = W⁻²(r3 − M dy)`), which leaves `H dy − Eᵀdν = Mᵀ W⁻² r3 − r1`
//! with `H = Mᵀ W⁻² M`. Every epigraph variable (t, σ) lives in a single cone, so it is eliminated
//! by a scalar Schur complement; what remains is block diagonal (a scalar per input, 2×2 per
//! state) plus the dynamics: an equality-constrained LQ problem, solved by a Riccati recursion.
//! The input pivots are ≥ the box-constraint terms > 0, so the recursion never breaks down.

use super::cones::{get3, set3, SocScaling};
use super::data::{mat_t_vec, mat_vec, Data};
use crate::solver::problem::Vec2;

/// The cone scaling the KKT matrix is built from.
#[derive(Debug, Default)]
pub struct Scaling {
    /// W⁻² = z/s of each nonnegative row.
    pub nn_g: Vec<f64>,
    /// NT scaling of each SOC(3) cone, in stage order (a, b, a, b, ...).
    pub soc: Vec<SocScaling>,
}

impl Scaling {
    pub fn resize(&mut self, nn: usize, nsoc: usize) {
        self.nn_g.resize(nn, 1.0);
        self.soc.resize(nsoc, SocScaling::default());
    }

    pub fn set_identity(&mut self) {
        self.nn_g.fill(1.0);
        self.soc.fill(SocScaling::default());
    }

    /// `out = W² v` over the whole cone vector (`nn` nonnegative rows first).
    pub fn apply_w2(&self, v: &[f64], out: &mut [f64]) {
        let nn = self.nn_g.len();
        for i in 0..nn {
            out[i] = v[i] / self.nn_g[i];
        }
        for (c, sc) in self.soc.iter().enumerate() {
            let i = nn + 3 * c;
            set3(out, i, sc.apply_w2(&get3(v, i)));
        }
    }

    /// `out = W⁻² v`.
    pub fn apply_winv2(&self, v: &[f64], out: &mut [f64]) {
        let nn = self.nn_g.len();
        for i in 0..nn {
            out[i] = v[i] * self.nn_g[i];
        }
        for (c, sc) in self.soc.iter().enumerate() {
            let i = nn + 3 * c;
            set3(out, i, sc.apply_winv2(&get3(v, i)));
        }
    }
}

type Sym2 = [f64; 3];

#[inline]
fn sym_vec(p: &Sym2, v: Vec2) -> Vec2 {
    [p[0] * v[0] + p[1] * v[1], p[1] * v[0] + p[2] * v[1]]
}

/// Adds `Wᵀ S W` (S symmetric) to `h`.
#[inline]
fn add_congruence(h: &mut Sym2, w: &[[f64; 2]; 2], s: &Sym2) {
    // SW columns
    let sw00 = s[0] * w[0][0] + s[1] * w[1][0];
    let sw10 = s[1] * w[0][0] + s[2] * w[1][0];
    let sw01 = s[0] * w[0][1] + s[1] * w[1][1];
    let sw11 = s[1] * w[0][1] + s[2] * w[1][1];
    h[0] += w[0][0] * sw00 + w[1][0] * sw10;
    h[1] += w[0][0] * sw01 + w[1][0] * sw11;
    h[2] += w[0][1] * sw01 + w[1][1] * sw11;
}

/// Factorisation and solve workspace, sized once per problem structure.
#[derive(Debug, Default)]
pub struct Kkt {
    /// Reduced Hessian of each input (after eliminating the |R u| epigraph).
    hu: Vec<f64>,
    /// Reduced Hessian of each state x_m, m = 1..n (index m − 1).
    hx: Vec<Sym2>,
    abs_piv: Vec<f64>,
    abs_cross: Vec<f64>,
    soc_piv: Vec<f64>,
    soc_cross: Vec<Vec2>,
    soft_piv: Vec<f64>,
    /// Riccati cost-to-go P_m, m = 1..n (index m − 1).
    pm: Vec<Sym2>,
    /// 1 / (h_m + BᵀP_{m+1}B), m = 0..n−1.
    dinv: Vec<f64>,
    /// Feedback gain K_m (row), m = 0..n−1.
    gain: Vec<Vec2>,
    /// P_{m+1} B, m = 0..n−1.
    pb: Vec<Vec2>,
    /// Solve workspace: affine cost-to-go p_m and feed-forward k_m.
    pv: Vec<Vec2>,
    kff: Vec<f64>,
}

impl Kkt {
    pub fn resize(&mut self, d: &Data) {
        let l = &d.lay;
        let n = l.n;
        self.hu.resize(n, 0.0);
        self.hx.resize(n, [0.0; 3]);
        self.abs_piv.resize(l.nabs, 0.0);
        self.abs_cross.resize(l.nabs, 0.0);
        self.soc_piv.resize(l.nsoc(), 0.0);
        self.soc_cross.resize(l.nsoc(), [0.0; 2]);
        self.soft_piv.resize(l.ns, 0.0);
        self.pm.resize(n, [0.0; 3]);
        self.dinv.resize(n, 0.0);
        self.gain.resize(n, [0.0; 2]);
        self.pb.resize(n, [0.0; 2]);
        self.pv.resize(n, [0.0; 2]);
        self.kff.resize(n, 0.0);
    }

    /// Builds the reduced Hessian from the scaling and runs the Riccati factorisation.
    /// Returns false on a non-positive or non-finite pivot.
    pub fn factor(&mut self, d: &Data, sc: &Scaling) -> bool {
        let l = &d.lay;
        let n = l.n;
        let g = &sc.nn_g;
        for k in 0..n {
            self.hu[k] = g[2 * k] + g[2 * k + 1];
        }
        let r2 = d.r * d.r;
        for k in 0..l.nabs {
            let ga = g[l.c_abs + 2 * k];
            let gb = g[l.c_abs + 2 * k + 1];
            let piv = ga + gb;
            self.abs_piv[k] = piv;
            self.abs_cross[k] = d.r * (gb - ga);
            self.hu[k] += 4.0 * r2 * ga * gb / piv;
        }
        for m in 1..=n {
            let (wa, wb) = d.soc_mats(m);
            let mut h = [0.0; 3];
            for (c, w) in [(2 * (m - 1), wa), (2 * (m - 1) + 1, wb)] {
                let (g00, g01, s) = sc.soc[c].winv2_blocks();
                add_congruence(&mut h, w, &s);
                self.soc_piv[c] = g00;
                self.soc_cross[c] = mat_t_vec(w, g01);
            }
            self.hx[m - 1] = h;
        }
        for (j, c) in d.hard.iter().enumerate() {
            let gh = g[l.c_hard + j];
            let h = &mut self.hx[c.stage - 1];
            h[0] += gh * c.g[0] * c.g[0];
            h[1] += gh * c.g[0] * c.g[1];
            h[2] += gh * c.g[1] * c.g[1];
        }
        for (j, c) in d.soft.iter().enumerate() {
            let ga = g[l.c_soft + 2 * j];
            let gb = g[l.c_soft + 2 * j + 1];
            let piv = ga + gb;
            self.soft_piv[j] = piv;
            let w = ga * gb / piv;
            let h = &mut self.hx[c.stage - 1];
            h[0] += w * c.g[0] * c.g[0];
            h[1] += w * c.g[0] * c.g[1];
            h[2] += w * c.g[1] * c.g[1];
        }

        self.riccati(d)
    }

    /// Riccati factorisation of the reduced system from `hu`, `hx`.
    fn riccati(&mut self, d: &Data) -> bool {
        let n = d.lay.n;
        // Riccati recursion, backwards.
        let (a, b) = (&d.a, &d.b);
        self.pm[n - 1] = self.hx[n - 1];
        for m in (0..n).rev() {
            let p = self.pm[m]; // P_{m+1}
            let pb = sym_vec(&p, *b);
            let den = self.hu[m] + b[0] * pb[0] + b[1] * pb[1];
            if !(den > 0.0 && den.is_finite()) {
                return false;
            }
            let dinv = 1.0 / den;
            self.dinv[m] = dinv;
            self.pb[m] = pb;
            // Bᵀ P A as a row: (A ᵀ P B)ᵀ
            let bpa = mat_t_vec(a, pb);
            self.gain[m] = [-dinv * bpa[0], -dinv * bpa[1]];
            if m >= 1 {
                // Aᵀ P A
                let pa0 = sym_vec(&p, [a[0][0], a[1][0]]);
                let pa1 = sym_vec(&p, [a[0][1], a[1][1]]);
                let apa00 = a[0][0] * pa0[0] + a[1][0] * pa0[1];
                let apa01 = a[0][0] * pa1[0] + a[1][0] * pa1[1];
                let apa11 = a[0][1] * pa1[0] + a[1][1] * pa1[1];
                let h = &self.hx[m - 1];
                let next = [
                    h[0] + apa00 - dinv * bpa[0] * bpa[0],
                    h[1] + apa01 - dinv * bpa[0] * bpa[1],
                    h[2] + apa11 - dinv * bpa[1] * bpa[1],
                ];
                if !(next[0].is_finite() && next[1].is_finite() && next[2].is_finite()) {
                    return false;
                }
                self.pm[m - 1] = next;
            }
        }
        true
    }

    /// Input guess from a smooth surrogate: the LQ problem with stage weights QᵀQ + FᵀF (PᵀP
    /// twice at the end), input weight R² and the same references, solved by the same Riccati
    /// recursion and clamped into `[lo + margin, hi − margin]` in the forward pass. It keeps the
    /// start away from the large soft-constraint violations of u = 0, which otherwise make the
    /// initial duals (and μ₀) huge.
    pub fn lq_guess(&mut self, d: &Data, reference: &[Vec2], u_out: &mut [f64]) -> bool {
        let n = d.lay.n;
        let gram = |w: &[[f64; 2]; 2]| -> Sym2 {
            [
                w[0][0] * w[0][0] + w[1][0] * w[1][0],
                w[0][0] * w[0][1] + w[1][0] * w[1][1],
                w[0][1] * w[0][1] + w[1][1] * w[1][1],
            ]
        };
        let (qq, ff, pp) = (gram(&d.q), gram(&d.f), gram(&d.p));
        let hstage = [qq[0] + ff[0], qq[1] + ff[1], qq[2] + ff[2]];
        let hterm = [2.0 * pp[0], 2.0 * pp[1], 2.0 * pp[2]];
        let ru = (d.r * d.r).max(1e-12);
        for m in 1..=n {
            self.hx[m - 1] = if m < n { hstage } else { hterm };
        }
        for k in 0..n {
            self.hu[k] = ru;
        }
        if !self.riccati(d) {
            return false;
        }
        let (a, b) = (&d.a, &d.b);
        // Linear terms: FᵀF r_m (PᵀP r_n at the end).
        let lin = |m: usize| -> Vec2 {
            let w = if m < n { &ff } else { &pp };
            sym_vec(w, reference[m])
        };
        self.pv[n - 1] = lin(n);
        for m in (0..n).rev() {
            let p = self.pm[m];
            let rm = [d.e[2 * m], d.e[2 * m + 1]];
            let pr = sym_vec(&p, rm);
            let pn = self.pv[m];
            let q = [pn[0] - pr[0], pn[1] - pr[1]];
            let k = self.dinv[m] * (b[0] * q[0] + b[1] * q[1]);
            self.kff[m] = k;
            if m >= 1 {
                let pb = self.pb[m];
                let v = [q[0] - pb[0] * k, q[1] - pb[1] * k];
                let at = mat_t_vec(a, v);
                let l = lin(m);
                self.pv[m - 1] = [l[0] + at[0], l[1] + at[1]];
            }
        }
        let mut xp = [0.0; 2];
        for m in 0..n {
            let g = &self.gain[m];
            let (lo, hi) = (d.lo[m], d.hi[m]);
            let margin = 0.1 * (hi - lo);
            let raw = g[0] * xp[0] + g[1] * xp[1] + self.kff[m];
            let u = if hi > lo {
                raw.clamp(lo + margin, hi - margin)
            } else {
                lo
            };
            u_out[m] = u;
            let ax = mat_vec(a, xp);
            xp = [
                ax[0] + b[0] * u + d.e[2 * m],
                ax[1] + b[1] * u + d.e[2 * m + 1],
            ];
        }
        true
    }

    /// Solves the KKT system for the factorised scaling. `dy`, `dnu`, `dz` are outputs
    /// (`dz` doubles as scratch before it is written).
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        d: &Data,
        sc: &Scaling,
        r1: &[f64],
        r2: &[f64],
        r3: &[f64],
        dy: &mut [f64],
        dnu: &mut [f64],
        dz: &mut [f64],
    ) {
        let l = &d.lay;
        let n = l.n;
        // ρ = Mᵀ W⁻² r3 − r1
        sc.apply_winv2(r3, dz);
        d.mul_mt(dz, dy);
        for (v, r) in dy.iter_mut().zip(r1) {
            *v -= r;
        }
        // Eliminate the epigraph variables from the state/input right-hand sides.
        for k in 0..l.nabs {
            dy[k] -= self.abs_cross[k] * dy[l.y_tabs + k] / self.abs_piv[k];
        }
        for m in 1..=n {
            let xi = l.y_x + 2 * (m - 1);
            for c in [2 * (m - 1), 2 * (m - 1) + 1] {
                let f = dy[l.y_tsoc + c] / self.soc_piv[c];
                let cr = self.soc_cross[c];
                dy[xi] -= cr[0] * f;
                dy[xi + 1] -= cr[1] * f;
            }
        }
        for (j, c) in d.soft.iter().enumerate() {
            let ga = sc.nn_g[l.c_soft + 2 * j];
            let f = ga * dy[l.y_sig + j] / self.soft_piv[j];
            let xi = l.y_x + 2 * (c.stage - 1);
            dy[xi] -= c.g[0] * f;
            dy[xi + 1] -= c.g[1] * f;
        }

        // Riccati solve: backward pass for the affine terms.
        let (a, b) = (&d.a, &d.b);
        let xn = l.y_x + 2 * (n - 1);
        self.pv[n - 1] = [dy[xn], dy[xn + 1]];
        for m in (0..n).rev() {
            let p = self.pm[m];
            let pn = self.pv[m];
            let rm = [r2[2 * m], r2[2 * m + 1]];
            let pr = sym_vec(&p, rm);
            let q = [pn[0] - pr[0], pn[1] - pr[1]];
            let k = self.dinv[m] * (dy[m] + b[0] * q[0] + b[1] * q[1]);
            self.kff[m] = k;
            if m >= 1 {
                let pb = self.pb[m];
                let v = [q[0] - pb[0] * k, q[1] - pb[1] * k];
                let at = mat_t_vec(a, v);
                let xi = l.y_x + 2 * (m - 1);
                self.pv[m - 1] = [dy[xi] + at[0], dy[xi + 1] + at[1]];
            }
        }
        // Forward pass.
        let mut xp = [0.0; 2];
        for m in 0..n {
            let k = &self.gain[m];
            let du = k[0] * xp[0] + k[1] * xp[1] + self.kff[m];
            let ax = mat_vec(a, xp);
            let xn = [
                ax[0] + b[0] * du + r2[2 * m],
                ax[1] + b[1] * du + r2[2 * m + 1],
            ];
            let pxn = sym_vec(&self.pm[m], xn);
            let pn = self.pv[m];
            // dν = −λ with λ_m = p_{m+1} − P_{m+1} x_{m+1}
            dnu[2 * m] = pxn[0] - pn[0];
            dnu[2 * m + 1] = pxn[1] - pn[1];
            dy[m] = du;
            let xi = l.y_x + 2 * m;
            dy[xi] = xn[0];
            dy[xi + 1] = xn[1];
            xp = xn;
        }

        // Back-substitute the epigraph variables.
        for k in 0..l.nabs {
            let t = l.y_tabs + k;
            dy[t] = (dy[t] - self.abs_cross[k] * dy[k]) / self.abs_piv[k];
        }
        for m in 1..=n {
            let xi = l.y_x + 2 * (m - 1);
            let x = [dy[xi], dy[xi + 1]];
            for c in [2 * (m - 1), 2 * (m - 1) + 1] {
                let t = l.y_tsoc + c;
                let cr = self.soc_cross[c];
                dy[t] = (dy[t] - cr[0] * x[0] - cr[1] * x[1]) / self.soc_piv[c];
            }
        }
        for (j, c) in d.soft.iter().enumerate() {
            let ga = sc.nn_g[l.c_soft + 2 * j];
            let xi = l.y_x + 2 * (c.stage - 1);
            let gx = c.g[0] * dy[xi] + c.g[1] * dy[xi + 1];
            let t = l.y_sig + j;
            dy[t] = (dy[t] - ga * gx) / self.soft_piv[j];
        }

        // dz = W⁻² (r3 − M dy)
        d.mul_m(dy, dz);
        let nn = l.nn;
        for i in 0..nn {
            dz[i] = sc.nn_g[i] * (r3[i] - dz[i]);
        }
        for (c, s) in sc.soc.iter().enumerate() {
            let i = nn + 3 * c;
            let v = [r3[i] - dz[i], r3[i + 1] - dz[i + 1], r3[i + 2] - dz[i + 2]];
            set3(dz, i, s.apply_winv2(&v));
        }
    }
}

/// Residual of the full KKT system: `(r1 − Eᵀdν − Mᵀdz, r2 − E dy, r3 − M dy − W² dz)`.
/// `tmp` is cone-sized scratch.
#[allow(clippy::too_many_arguments)]
pub fn kkt_residual(
    d: &Data,
    sc: &Scaling,
    (r1, r2, r3): (&[f64], &[f64], &[f64]),
    (dy, dnu, dz): (&[f64], &[f64], &[f64]),
    o1: &mut [f64],
    o2: &mut [f64],
    o3: &mut [f64],
    tmp: &mut [f64],
) {
    d.mul_et(dnu, o1);
    d.mul_mt(dz, tmp_y(tmp, d.lay.ny));
    for i in 0..d.lay.ny {
        o1[i] = r1[i] - o1[i] - tmp[i];
    }
    d.mul_e(dy, o2);
    for (o, r) in o2.iter_mut().zip(r2) {
        *o = r - *o;
    }
    d.mul_m(dy, o3);
    sc.apply_w2(dz, tmp);
    for i in 0..d.lay.nc {
        o3[i] = r3[i] - o3[i] - tmp[i];
    }
}

#[inline]
fn tmp_y(tmp: &mut [f64], ny: usize) -> &mut [f64] {
    &mut tmp[..ny]
}
