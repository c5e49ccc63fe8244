//! Structured solution of the interior-point Newton (KKT) system
//!
//! ```text
//! [ 0  Eᵀ  Mᵀ ] [dy]   [r1]
//! [ E  0   0  ] [dν] = [r2]
//! [ M  0   W² ] [dz]   [r3]
//! ```
//!
//! in O(n). Eliminating `dz = W⁻²(r3 − M dy)` leaves `H dy − Eᵀdν = Mᵀ W⁻² r3 − r1` with
//! `H = Mᵀ W⁻² M`. Every epigraph variable (t, σ) lives in one cone only, so it drops out by a
//! scalar Schur complement; what remains is an equality-constrained LQ problem in (u, x) —
//! block diagonal (a scalar per input, 2×2 per state) plus the dynamics — solved by a Riccati
//! recursion. The input pivots contain the box-constraint terms (> 0), so the recursion cannot
//! break down. A solve is one backward sweep (right-hand sides, eliminations, Riccati) and one
//! forward sweep (states, costates, back-substitution of t, σ and dz), stage by stage.

use super::cones::SocScaling;
use super::data::{CVec, Data, YVec};
use crate::algebra::{
    add_congruence, add_rank1, dot, mat_t_vec, mat_vec, sub, sym_vec, Mat2, Sym2, Vec2,
};

/// One backward Riccati step: eliminating u_m (pivot `hu` + BᵀP_{m+1}B) from the cost-to-go
/// `P_{m+1}`; with the state Hessian `hx` of x_m (m ≥ 1) also the next `P_m`.
struct RiccatiStep {
    dinv: f64,
    pb: Vec2,
    gain: Vec2,
    next: Option<Sym2>,
}

/// See [`RiccatiStep`]; `None` on a non-positive or non-finite pivot or a non-finite P_m.
#[inline(always)]
fn riccati_step(d: &Data, p: &Sym2, hu: f64, hx: Option<Sym2>) -> Option<RiccatiStep> {
    let (a, b) = (&d.a, &d.b);
    let pb = sym_vec(p, *b);
    let den = hu + dot(*b, pb);
    if !(den > 0.0 && den.is_finite()) {
        return None;
    }
    let dinv = 1.0 / den;
    let bpa = mat_t_vec(a, pb);
    let gain = [-dinv * bpa[0], -dinv * bpa[1]];
    let next = match hx {
        Some(h) => {
            let pa0 = sym_vec(p, [a[0][0], a[1][0]]);
            let pa1 = sym_vec(p, [a[0][1], a[1][1]]);
            let next = [
                h[0] + a[0][0] * pa0[0] + a[1][0] * pa0[1] - dinv * bpa[0] * bpa[0],
                h[1] + a[0][0] * pa1[0] + a[1][0] * pa1[1] - dinv * bpa[0] * bpa[1],
                h[2] + a[0][1] * pa1[0] + a[1][1] * pa1[1] - dinv * bpa[1] * bpa[1],
            ];
            if !(next[0].is_finite() && next[1].is_finite() && next[2].is_finite()) {
                return None;
            }
            Some(next)
        }
        None => None,
    };
    Some(RiccatiStep {
        dinv,
        pb,
        gain,
        next,
    })
}

/// `[g_a g_b/(g_a+g_b), g_a/(g_a+g_b), 1/(g_a+g_b)]` of a nonnegative pair eliminated through
/// its shared variable.
#[inline(always)]
fn pair_elimination([ga, gb]: Vec2) -> [f64; 3] {
    let ipiv = 1.0 / (ga + gb);
    let fa = ga * ipiv;
    [gb * fa, fa, ipiv]
}

/// The cone scaling the KKT matrix is built from: `W⁻² = z/s` (`g*`) and `W² = s/z` (`w*`) per
/// nonnegative row, NT scalings per SOC.
#[derive(Debug, Default, Clone)]
pub struct Scaling {
    pub gbx: Vec<Vec2>,
    pub gab: Vec<Vec2>,
    pub ghd: Vec<f64>,
    pub gsf: Vec<Vec2>,
    pub wbx: Vec<Vec2>,
    pub wab: Vec<Vec2>,
    pub whd: Vec<f64>,
    pub wsf: Vec<Vec2>,
    pub soc: Vec<SocScaling>,
}

impl Scaling {
    pub fn resize(&mut self, d: &Data) {
        self.gbx.resize(d.n, [1.0; 2]);
        self.gab.resize(d.ab_len(), [1.0; 2]);
        self.ghd.resize(d.hard.len(), 1.0);
        self.gsf.resize(d.soft.len(), [1.0; 2]);
        self.wbx.resize(d.n, [1.0; 2]);
        self.wab.resize(d.ab_len(), [1.0; 2]);
        self.whd.resize(d.hard.len(), 1.0);
        self.wsf.resize(d.soft.len(), [1.0; 2]);
        self.soc.resize(2 * d.n, SocScaling::default());
    }

    /// `out = W² v` (the tests' reference for the scaled rows).
    #[cfg(test)]
    pub fn apply_w2(&self, v: &CVec, out: &mut CVec) {
        let mul2 = |w: &[Vec2], v: &[Vec2], o: &mut [Vec2]| {
            for ((o, v), w) in o.iter_mut().zip(v).zip(w) {
                *o = [v[0] * w[0], v[1] * w[1]];
            }
        };
        mul2(&self.wbx, &v.bx, &mut out.bx);
        mul2(&self.wab, &v.ab, &mut out.ab);
        mul2(&self.wsf, &v.sf, &mut out.sf);
        for ((o, v), w) in out.hd.iter_mut().zip(&v.hd).zip(&self.whd) {
            *o = v * w;
        }
        for ((o, v), w) in out.sc.iter_mut().zip(&v.sc).zip(&self.soc) {
            *o = w.apply_w2(v);
        }
    }
}

/// One solution (dy, dν, dz) of the KKT system.
#[derive(Debug, Default, Clone)]
pub struct Dir {
    pub y: YVec,
    pub nu: Vec<Vec2>,
    pub z: CVec,
}

impl Dir {
    pub fn resize(&mut self, d: &Data) {
        self.y.resize(d);
        self.nu.resize(d.n, [0.0; 2]);
        self.z.resize(d);
    }
    pub fn axpy(&mut self, a: f64, o: &Dir) {
        self.y.axpy(a, &o.y);
        for (x, v) in self.nu.iter_mut().zip(&o.nu) {
            x[0] += a * v[0];
            x[1] += a * v[1];
        }
        self.z.axpy(a, &o.z);
    }
}

/// Factorisation and per-solve workspace, sized once per problem structure.
#[derive(Debug, Default)]
pub struct Kkt {
    /// Eliminated nonnegative pairs (|R u| epigraphs, soft slacks) with scalings (g_a, g_b):
    /// `[g_a g_b/(g_a+g_b), g_a/(g_a+g_b), 1/(g_a+g_b)]`. Written in these bounded or harmonic
    /// forms, the eliminations stay accurate when g_a and g_b are orders of magnitude apart.
    abs_el: Vec<[f64; 3]>,
    soft_el: Vec<[f64; 3]>,
    /// SOC epigraphs of stage m (cones a, b): `1/g00`, `g01/g00` and the Schur complement
    /// (see [`SocScaling::epigraph_elimination`]).
    soc_ipiv: Vec<Vec2>,
    soc_h: Vec<[Vec2; 2]>,
    soc_s: Vec<[Sym2; 2]>,
    /// Riccati: P_m (index m = 1..n), 1/(h_m + BᵀP_{m+1}B), gains K_m, P_{m+1}B.
    pm: Vec<Sym2>,
    dinv: Vec<f64>,
    gain: Vec<Vec2>,
    pb: Vec<Vec2>,
    /// Solve workspace: affine cost-to-go p_m and feed-forward k_m.
    pv: Vec<Vec2>,
    kff: Vec<f64>,
}

impl Kkt {
    pub fn resize(&mut self, d: &Data) {
        let n = d.n;
        self.abs_el.resize(d.ab_len(), [0.0; 3]);
        self.soft_el.resize(d.soft.len(), [0.0; 3]);
        self.soc_ipiv.resize(n + 1, [0.0; 2]);
        self.soc_h.resize(n + 1, [[0.0; 2]; 2]);
        self.soc_s.resize(n + 1, [[0.0; 3]; 2]);
        self.pm.resize(n + 1, [0.0; 3]);
        self.dinv.resize(n, 0.0);
        self.gain.resize(n, [0.0; 2]);
        self.pb.resize(n, [0.0; 2]);
        self.pv.resize(n + 1, [0.0; 2]);
        self.kff.resize(n, 0.0);
    }

    /// Builds the reduced Hessian from the scaling and factorises it (one backward sweep).
    /// Returns false on a non-positive or non-finite pivot.
    pub fn factor(&mut self, d: &Data, sc: &Scaling) -> bool {
        let n = d.n;
        let r2 = d.r * d.r;
        let na = d.ab_len();
        // Exact-length slices, so that most per-access bounds checks fold away.
        let socs = sc.soc[..2 * n].as_chunks::<2>().0;
        let (gbx, gab) = (&sc.gbx[..n], &sc.gab[..na]);
        let (soc_ipiv, soc_h, soc_s) = (
            &mut self.soc_ipiv[..=n],
            &mut self.soc_h[..=n],
            &mut self.soc_s[..=n],
        );
        let abs_el = &mut self.abs_el[..na];
        let (pm, dinv, pb, gain) = (
            &mut self.pm[..=n],
            &mut self.dinv[..n],
            &mut self.pb[..n],
            &mut self.gain[..n],
        );
        let (hard_at, soft_at) = (&d.hard_at[..n + 2], &d.soft_at[..n + 2]);
        for m in (0..=n).rev() {
            // Reduced Hessian of x_m (m ≥ 1).
            let mut h = [0.0; 3];
            if m >= 1 {
                let (wa, wb) = d.soc_mats(m);
                let pair = &socs[m - 1];
                for (c, w) in [(0usize, wa), (1usize, wb)] {
                    let (ipiv, hv, s) = pair[c].epigraph_elimination();
                    add_congruence(&mut h, w, &s);
                    soc_ipiv[m][c] = ipiv;
                    soc_h[m][c] = hv;
                    soc_s[m][c] = s;
                }
                for j in hard_at[m]..hard_at[m + 1] {
                    add_rank1(&mut h, d.hard[j].g, sc.ghd[j]);
                }
                for j in soft_at[m]..soft_at[m + 1] {
                    let el = pair_elimination(sc.gsf[j]);
                    self.soft_el[j] = el;
                    add_rank1(&mut h, d.soft[j].g, el[0]);
                }
            }
            if m == n {
                pm[n] = h;
                continue;
            }
            let [gl, gh] = gbx[m];
            let mut hu = gl + gh;
            if m < na {
                let el = pair_elimination(gab[m]);
                abs_el[m] = el;
                hu += 4.0 * r2 * el[0];
            }
            let step = riccati_step(d, &pm[m + 1], hu, (m >= 1).then_some(h));
            let Some(st) = step else {
                return false;
            };
            (dinv[m], pb[m], gain[m]) = (st.dinv, st.pb, st.gain);
            if let Some(next) = st.next {
                pm[m] = next;
            }
        }
        true
    }

    /// Solves the KKT system for the factorised scaling into `out`: one backward sweep (the
    /// affine cost-to-go and feed-forward) and one forward sweep (the direction itself).
    ///
    /// Every per-stage array is sliced to its exact length once at the top of each sweep, so
    /// that the compiler can drop most per-access bounds checks; both sweeps are inlined here.
    pub fn solve(
        &mut self,
        d: &Data,
        sc: &Scaling,
        r1: &YVec,
        r2: &[Vec2],
        r3: &CVec,
        out: &mut Dir,
    ) {
        self.backward_sweep(d, sc, r1, r2, r3);
        self.forward_sweep(d, sc, r1, r2, r3, out);
    }

    /// The backward sweep of [`Self::solve`]: the affine cost-to-go `pv` and feed-forward `kff`.
    #[inline(always)]
    fn backward_sweep(&mut self, d: &Data, sc: &Scaling, r1: &YVec, r2: &[Vec2], r3: &CVec) {
        let n = d.n;
        let (a, b) = (&d.a, &d.b);
        let r = d.r;
        let na = d.ab_len();
        let (r1u, r1x, r1ts, r1ta) = (&r1.u[..n], &r1.x[..n], &r1.ts[..n], &r1.ta[..na]);
        let r2 = &r2[..n];
        let (r3bx, r3ab) = (&r3.bx[..n], &r3.ab[..na]);
        let r3sc = r3.sc[..2 * n].as_chunks::<2>().0;
        let gbx = &sc.gbx[..n];
        let (soc_h, soc_s) = (&self.soc_h[..=n], &self.soc_s[..=n]);
        let abs_el = &self.abs_el[..na];
        let (pm, dinv, pb) = (&self.pm[..=n], &self.dinv[..n], &self.pb[..n]);
        let pv = &mut self.pv[..=n];
        let kff = &mut self.kff[..n];
        let hard_at = &d.hard_at[..n + 2];
        let soft_at = &d.soft_at[..n + 2];

        // Reduced right-hand side of x_m (m ≥ 1): −r1_x plus the eliminated rows of stage m.
        let rho_x = |m: usize| -> Vec2 {
            let (wa, wb) = d.soc_mats(m);
            let rx = r1x[m - 1];
            let mut rho = [-rx[0], -rx[1]];
            let rs = &r3sc[m - 1];
            let rt = r1ts[m - 1];
            for (c, w) in [(0usize, wa), (1usize, wb)] {
                // Wᵀ (S r_v + (g01/g00) r1_t)
                let sv = sym_vec(&soc_s[m][c], [rs[c][1], rs[c][2]]);
                let hv = soc_h[m][c];
                let wt = mat_t_vec(w, [sv[0] + hv[0] * rt[c], sv[1] + hv[1] * rt[c]]);
                rho[0] += wt[0];
                rho[1] += wt[1];
            }
            let (h0, h1) = (hard_at[m], hard_at[m + 1]);
            for j in h0..h1 {
                let g = d.hard[j].g;
                let v = sc.ghd[j] * r3.hd[j];
                rho[0] += g[0] * v;
                rho[1] += g[1] * v;
            }
            let (s0, s1) = (soft_at[m], soft_at[m + 1]);
            for j in s0..s1 {
                let g = d.soft[j].g;
                let [hh, fa, _] = self.soft_el[j];
                let [ra, rb] = r3.sf[j];
                let e = hh * (ra - rb) + fa * r1.sg[j];
                rho[0] += g[0] * e;
                rho[1] += g[1] * e;
            }
            rho
        };

        // Backward sweep: affine cost-to-go p_m and feed-forward k_m. (One call site per closure,
        // so that both are inlined.)
        for m in (0..=n).rev() {
            let rx = if m >= 1 { rho_x(m) } else { [0.0; 2] };
            if m == n {
                pv[n] = rx;
                continue;
            }
            let [gl, gh] = gbx[m];
            let [rl, rh] = r3bx[m];
            let mut rho_u = gl * rl - gh * rh - r1u[m];
            if m < na {
                let [hh, fa, _] = abs_el[m];
                let [ra, rb] = r3ab[m];
                // r (g_b − g_a)/(g_a + g_b) = r (1 − 2 f_a)
                rho_u += 2.0 * r * hh * (rb - ra) + r * (1.0 - 2.0 * fa) * r1ta[m];
            }
            let pr = sym_vec(&pm[m + 1], r2[m]);
            let pn = pv[m + 1];
            let q = sub(pn, pr);
            let k = dinv[m] * (rho_u + dot(*b, q));
            kff[m] = k;
            if m >= 1 {
                let pbm = pb[m];
                let at = mat_t_vec(a, [q[0] - pbm[0] * k, q[1] - pbm[1] * k]);
                pv[m] = [rx[0] + at[0], rx[1] + at[1]];
            }
        }
    }

    /// The forward sweep of [`Self::solve`]: inputs, states, costates, then each stage's
    /// epigraphs, slacks and dz, from the backward sweep's `pv` and `kff`.
    #[inline(always)]
    fn forward_sweep(
        &mut self,
        d: &Data,
        sc: &Scaling,
        r1: &YVec,
        r2: &[Vec2],
        r3: &CVec,
        out: &mut Dir,
    ) {
        let n = d.n;
        let (a, b) = (&d.a, &d.b);
        let r = d.r;
        let na = d.ab_len();
        let (r1ts, r1ta) = (&r1.ts[..n], &r1.ta[..na]);
        let r2 = &r2[..n];
        let (r3bx, r3ab) = (&r3.bx[..n], &r3.ab[..na]);
        let r3sc = r3.sc[..2 * n].as_chunks::<2>().0;
        let gbx = &sc.gbx[..n];
        let (soc_ipiv, soc_h, soc_s) = (&self.soc_ipiv[..=n], &self.soc_h[..=n], &self.soc_s[..=n]);
        let abs_el = &self.abs_el[..na];
        let (pm, gain) = (&self.pm[..=n], &self.gain[..n]);
        let pv = &self.pv[..=n];
        let kff = &self.kff[..n];
        let hard_at = &d.hard_at[..n + 2];
        let soft_at = &d.soft_at[..n + 2];

        // Forward sweep: inputs, states, costates, then the stage's epigraphs, slacks and dz.
        let oy = &mut out.y;
        let (ou, ox, ots, ota) = (
            &mut oy.u[..n],
            &mut oy.x[..n],
            &mut oy.ts[..n],
            &mut oy.ta[..na],
        );
        let osg = &mut oy.sg;
        let oz = &mut out.z;
        let (obx, oab) = (&mut oz.bx[..n], &mut oz.ab[..na]);
        let osc = oz.sc[..2 * n].as_chunks_mut::<2>().0;
        let (ohd, osf) = (&mut oz.hd, &mut oz.sf);
        let onu = &mut out.nu[..n];
        // Back-substitution of the epigraphs, slacks and duals attached to x_m.
        let mut recover_x = |m: usize, dx: Vec2| {
            let (wa, wb) = d.soc_mats(m);
            let rs = &r3sc[m - 1];
            let rt = r1ts[m - 1];
            let zs = &mut osc[m - 1];
            let mut dt = [0.0; 2];
            for (c, w) in [(0usize, wa), (1usize, wb)] {
                // With e = r_v − W dx: dt = r_t + (g01/g00)ᵀe − r1_t/g00 and
                // dz = (r1_t, S e + (g01/g00) r1_t).
                let wx = mat_vec(w, dx);
                let rr = rs[c];
                let e = [rr[1] - wx[0], rr[2] - wx[1]];
                let hv = soc_h[m][c];
                dt[c] = rr[0] + dot(hv, e) - rt[c] * soc_ipiv[m][c];
                let se = sym_vec(&soc_s[m][c], e);
                zs[c] = [rt[c], se[0] + hv[0] * rt[c], se[1] + hv[1] * rt[c]];
            }
            ots[m - 1] = dt;
            let (h0, h1) = (hard_at[m], hard_at[m + 1]);
            for (((o, c), gh), rh) in ohd[h0..h1]
                .iter_mut()
                .zip(&d.hard[h0..h1])
                .zip(&sc.ghd[h0..h1])
                .zip(&r3.hd[h0..h1])
            {
                *o = gh * (rh - dot(c.g, dx));
            }
            let (s0, s1) = (soft_at[m], soft_at[m + 1]);
            for j in s0..s1 {
                let g = d.soft[j].g;
                let [hh, fa, ipiv] = self.soft_el[j];
                let fb = 1.0 - fa;
                let gx = dot(g, dx);
                let [ra, rb] = r3.sf[j];
                let rs = r1.sg[j];
                osg[j] = fa * (ra - gx) + fb * rb - ipiv * rs;
                let q = ra - gx - rb;
                osf[j] = [hh * q + fa * rs, -hh * q + fb * rs];
            }
        };
        let mut dx = [0.0; 2];
        for m in 0..=n {
            if m >= 1 {
                recover_x(m, dx);
            }
            if m == n {
                break;
            }
            let g = gain[m];
            let du = dot(g, dx) + kff[m];
            ou[m] = du;
            if m < na {
                let [hh, fa, ipiv] = abs_el[m];
                let fb = 1.0 - fa;
                let [ra, rb] = r3ab[m];
                let rt = r1ta[m];
                ota[m] = fa * ra + fb * rb - ipiv * rt - r * (fb - fa) * du;
                let q = ra - rb + 2.0 * r * du;
                oab[m] = [hh * q + fa * rt, -hh * q + fb * rt];
            }
            let [gl, gh] = gbx[m];
            let [rl, rh] = r3bx[m];
            obx[m] = [gl * (rl - du), gh * (rh + du)];
            let ax = mat_vec(a, dx);
            let rm = r2[m];
            let xn = [ax[0] + b[0] * du + rm[0], ax[1] + b[1] * du + rm[1]];
            let px = sym_vec(&pm[m + 1], xn);
            let pn = pv[m + 1];
            onu[m] = sub(px, pn);
            ox[m] = xn;
            dx = xn;
        }
    }

    /// Input guess from a smooth surrogate: the LQ problem with stage weights QᵀQ + FᵀF (PᵀP
    /// twice at the end), input weight R² and the same references, solved by the same Riccati
    /// recursion and clamped into `[lo, hi]` in the forward pass. It keeps the start
    /// away from the large soft-constraint violations that u = 0 often has, which would make the
    /// initial duals (and μ₀) huge.
    pub fn lq_guess(&mut self, d: &Data, reference: &[Vec2], u_out: &mut [f64]) -> bool {
        let n = d.n;
        let gram = |w: &Mat2| -> Sym2 {
            [
                w[0][0] * w[0][0] + w[1][0] * w[1][0],
                w[0][0] * w[0][1] + w[1][0] * w[1][1],
                w[0][1] * w[0][1] + w[1][1] * w[1][1],
            ]
        };
        let (qq, ff, pp) = (gram(&d.q), gram(&d.f), gram(&d.p));
        let lin = |m: usize| -> Vec2 { sym_vec(if m < n { &ff } else { &pp }, reference[m]) };
        let ru = (d.r * d.r).max(1e-12);
        let hx_stage = [qq[0] + ff[0], qq[1] + ff[1], qq[2] + ff[2]];
        self.pm[n] = [2.0 * pp[0], 2.0 * pp[1], 2.0 * pp[2]];
        for m in (0..n).rev() {
            let Some(st) = riccati_step(d, &self.pm[m + 1], ru, (m >= 1).then_some(hx_stage))
            else {
                return false;
            };
            (self.dinv[m], self.pb[m], self.gain[m]) = (st.dinv, st.pb, st.gain);
            if let Some(next) = st.next {
                self.pm[m] = next;
            }
        }
        let (a, b) = (&d.a, &d.b);
        self.pv[n] = lin(n);
        for m in (0..n).rev() {
            let pr = sym_vec(&self.pm[m + 1], d.e[m]);
            let pn = self.pv[m + 1];
            let q = sub(pn, pr);
            let k = self.dinv[m] * dot(*b, q);
            self.kff[m] = k;
            if m >= 1 {
                let pb = self.pb[m];
                let at = mat_t_vec(a, [q[0] - pb[0] * k, q[1] - pb[1] * k]);
                let l = lin(m);
                self.pv[m] = [l[0] + at[0], l[1] + at[1]];
            }
        }
        let mut x = [0.0; 2];
        for (m, u_slot) in u_out.iter_mut().enumerate().take(n) {
            let g = self.gain[m];
            let (lo, hi) = (d.lo[m], d.hi[m]);
            let raw = dot(g, x) + self.kff[m];
            let u = if hi > lo && raw.is_finite() {
                raw.clamp(lo, hi)
            } else {
                0.5 * (lo + hi)
            };
            *u_slot = u;
            x = d.next_state(m, x, u);
        }
        true
    }
}

/// Residual of the full KKT system: `(r1 − Eᵀdν − Mᵀdz, r2 − E dy, r3 − M dy − W² dz)`.
pub fn kkt_residual(
    d: &Data,
    sc: &Scaling,
    (r1, r2, r3): (&YVec, &[Vec2], &CVec),
    sol: &Dir,
    o1: &mut YVec,
    o2: &mut [Vec2],
    o3: &mut CVec,
) {
    d.apply(&sol.y, &sol.nu, &sol.z, o1, o2, o3);
    o1.scale(-1.0);
    o1.axpy(1.0, r1);
    for (o, r) in o2.iter_mut().zip(r2) {
        *o = sub(*r, *o);
    }
    // o3 = r3 − M dy − W² dz
    let sub2 = |o: &mut [Vec2], r: &[Vec2], dz: &[Vec2], w: &[Vec2]| {
        for (((o, r), dz), w) in o.iter_mut().zip(r).zip(dz).zip(w) {
            *o = [r[0] - o[0] - dz[0] * w[0], r[1] - o[1] - dz[1] * w[1]];
        }
    };
    sub2(&mut o3.bx, &r3.bx, &sol.z.bx, &sc.wbx);
    sub2(&mut o3.ab, &r3.ab, &sol.z.ab, &sc.wab);
    sub2(&mut o3.sf, &r3.sf, &sol.z.sf, &sc.wsf);
    for (((o, r), dz), w) in o3.hd.iter_mut().zip(&r3.hd).zip(&sol.z.hd).zip(&sc.whd) {
        *o = r - *o - dz * w;
    }
    for (((o, r), dz), w) in o3.sc.iter_mut().zip(&r3.sc).zip(&sol.z.sc).zip(&sc.soc) {
        let w2 = w.apply_w2(dz);
        *o = [
            r[0] - o[0] - w2[0],
            r[1] - o[1] - w2[1],
            r[2] - o[2] - w2[2],
        ];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instances;
    use crate::problem::StateConstraint;
    use nalgebra::{DMatrix, DVector};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn flatten(y: &YVec, nu: &[Vec2], z: &CVec) -> Vec<f64> {
        let mut v = Vec::new();
        v.extend_from_slice(&y.u);
        v.extend_from_slice(y.x.as_flattened());
        v.extend_from_slice(&y.ta);
        v.extend_from_slice(y.ts.as_flattened());
        v.extend_from_slice(&y.sg);
        v.extend_from_slice(nu.as_flattened());
        v.extend_from_slice(z.bx.as_flattened());
        v.extend_from_slice(z.ab.as_flattened());
        v.extend_from_slice(&z.hd);
        v.extend_from_slice(z.sf.as_flattened());
        v.extend_from_slice(z.sc.as_flattened());
        v
    }

    fn unflatten(v: &[f64], y: &mut YVec, nu: &mut [Vec2], z: &mut CVec) {
        let mut it = v.iter().copied();
        let mut take = |dst: &mut [f64]| dst.iter_mut().for_each(|d| *d = it.next().unwrap());
        take(&mut y.u);
        take(y.x.as_flattened_mut());
        take(&mut y.ta);
        take(y.ts.as_flattened_mut());
        take(&mut y.sg);
        take(nu.as_flattened_mut());
        take(z.bx.as_flattened_mut());
        take(z.ab.as_flattened_mut());
        take(&mut z.hd);
        take(z.sf.as_flattened_mut());
        take(z.sc.as_flattened_mut());
    }

    /// A loaded problem with hard and soft constraints at several stages, and a random interior
    /// (s, z) with a wide spread of scalings (as late in a solve).
    fn setup(n: usize, seed: u64) -> (Data, Scaling) {
        let mut p = instances::typical(seed, n);
        p.hard.push(StateConstraint {
            stage: n.min(2),
            g: [1.0, 3.0],
            h: -50.0,
        });
        p.hard.push(StateConstraint {
            stage: n,
            g: [0.0, 1.0],
            h: -5.0,
        });
        p.soft.truncate(7);
        let mut d = Data::default();
        d.load(&p, &vec![true; p.hard.len()], &vec![true; p.soft.len()]);
        let mut sc = Scaling::default();
        sc.resize(&d);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut r = |lo: f64, hi: f64| 10f64.powf(rng.random_range(lo..hi));
        for g in sc
            .gbx
            .iter_mut()
            .chain(sc.gab.iter_mut())
            .chain(sc.gsf.iter_mut())
        {
            *g = [r(-4.0, 4.0), r(-4.0, 4.0)];
        }
        for g in sc.ghd.iter_mut() {
            *g = r(-4.0, 4.0);
        }
        for (w, g) in sc
            .wbx
            .iter_mut()
            .zip(&sc.gbx)
            .chain(sc.wab.iter_mut().zip(&sc.gab))
            .chain(sc.wsf.iter_mut().zip(&sc.gsf))
        {
            *w = [1.0 / g[0], 1.0 / g[1]];
        }
        for (w, g) in sc.whd.iter_mut().zip(&sc.ghd) {
            *w = 1.0 / g;
        }
        for w in sc.soc.iter_mut() {
            let s = [r(0.0, 1.0), 0.3, -0.2];
            let s = [s[0] + 0.5, s[1], s[2]];
            let z = [r(-1.0, 1.0) + 0.8, -0.5, 0.1];
            *w = SocScaling::compute(&s, &z).unwrap().0;
        }
        (d, sc)
    }

    #[test]
    fn riccati_solve_matches_dense_lu() {
        for (n, seed) in [(1usize, 1u64), (2, 2), (5, 3), (12, 4)] {
            let (d, sc) = setup(n, seed);
            let mut kkt = Kkt::default();
            kkt.resize(&d);
            assert!(kkt.factor(&d, &sc));
            let mut sol = Dir::default();
            sol.resize(&d);
            // Dense K, column by column: K e_j = (Eᵀν + Mᵀz, E y, M y + W² z).
            let dim = flatten(&sol.y, &sol.nu, &sol.z).len();
            let mut k = DMatrix::<f64>::zeros(dim, dim);
            let mut e = Dir::default();
            e.resize(&d);
            let mut out = Dir::default();
            out.resize(&d);
            let mut w2 = CVec::default();
            w2.resize(&d);
            for j in 0..dim {
                let mut unit = vec![0.0; dim];
                unit[j] = 1.0;
                unflatten(&unit, &mut e.y, &mut e.nu, &mut e.z);
                d.apply(&e.y, &e.nu, &e.z, &mut out.y, &mut out.nu, &mut out.z);
                sc.apply_w2(&e.z, &mut w2);
                out.z.axpy(1.0, &w2);
                let col = flatten(&out.y, &out.nu, &out.z);
                for i in 0..dim {
                    k[(i, j)] = col[i];
                }
            }
            let mut rng = ChaCha8Rng::seed_from_u64(99 + seed);
            let rhs: Vec<f64> = (0..dim).map(|_| rng.random_range(-1.0..1.0)).collect();
            let mut r = Dir::default();
            r.resize(&d);
            unflatten(&rhs, &mut r.y, &mut r.nu, &mut r.z);
            kkt.solve(&d, &sc, &r.y, &r.nu, &r.z, &mut sol);
            let got = flatten(&sol.y, &sol.nu, &sol.z);
            let want = k
                .clone()
                .lu()
                .solve(&DVector::from_vec(rhs.clone()))
                .unwrap();
            let scale = want.amax().max(1.0);
            for i in 0..dim {
                assert!(
                    (got[i] - want[i]).abs() <= 1e-8 * scale,
                    "n = {n}, entry {i}: {} vs {}",
                    got[i],
                    want[i]
                );
            }
            // And the structured residual agrees with the dense one.
            let mut o = Dir::default();
            o.resize(&d);
            kkt_residual(
                &d,
                &sc,
                (&r.y, &r.nu, &r.z),
                &sol,
                &mut o.y,
                &mut o.nu,
                &mut o.z,
            );
            let dense = DVector::from_vec(rhs) - &k * DVector::from_vec(got);
            let res = flatten(&o.y, &o.nu, &o.z);
            for i in 0..dim {
                assert!((res[i] - dense[i]).abs() <= 1e-9 * scale * k.amax().max(1.0));
            }
        }
    }

    #[test]
    fn mul_m_is_the_adjoint_of_mul_mt() {
        // ⟨M y, z⟩ = ⟨y, Mᵀ z⟩ for random y, z: M (also inside `apply`) against the
        // independently written Mᵀ.
        let (d, _) = setup(12, 7);
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        let (mut y, mut z, mut my, mut mtz) = (
            YVec::default(),
            CVec::default(),
            CVec::default(),
            YVec::default(),
        );
        y.resize(&d);
        z.resize(&d);
        my.resize(&d);
        mtz.resize(&d);
        for _ in 0..20 {
            let ny = flatten(&y, &[], &CVec::default()).len();
            let nz = flatten(&YVec::default(), &[], &z).len();
            let vy: Vec<f64> = (0..ny).map(|_| rng.random_range(-2.0..2.0)).collect();
            let vz: Vec<f64> = (0..nz).map(|_| rng.random_range(-2.0..2.0)).collect();
            unflatten(&vy, &mut y, &mut [], &mut CVec::default());
            unflatten(&vz, &mut YVec::default(), &mut [], &mut z);
            d.mul_m(&y, &mut my);
            d.mul_mt(&z, &mut mtz);
            let lhs = my.dot(&z);
            let rhs: f64 = flatten(&mtz, &[], &CVec::default())
                .iter()
                .zip(&vy)
                .map(|(a, b)| a * b)
                .sum();
            assert!(
                (lhs - rhs).abs() <= 1e-12 * (1.0 + lhs.abs()),
                "{lhs} vs {rhs}"
            );
        }
    }

    #[test]
    fn lq_guess_respects_the_bounds() {
        let (d, _) = setup(40, 5);
        let mut kkt = Kkt::default();
        kkt.resize(&d);
        let reference = instances::typical(5, 40).reference;
        let mut u = vec![0.0; 40];
        assert!(kkt.lq_guess(&d, &reference, &mut u));
        for (k, u) in u.iter().enumerate() {
            assert!(*u >= d.lo[k] && *u <= d.hi[k]);
        }
    }
}
