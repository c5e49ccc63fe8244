//! The horizon program in the conic form the interior-point method works on, stored stage-wise
//! so that every operator is one O(n) sweep.
//!
//! ```text
//! minimise cᵀy  s.t.  E y = e,   s = M y − f ∈ K
//! ```
//!
//! Primal blocks ([`YVec`]): inputs u_k, states x_m (m = 1..n), |R u| epigraphs `ta_k`, SOC
//! epigraphs `ts_m = (t_a, t_b)`, soft slacks σ_j. Cone rows ([`CVec`]):
//!
//! * `bx[k]`  = (u_k − lo_k, hi_k − u_k)
//! * `ab[k]`  = (ta_k − |R|u_k, ta_k + |R|u_k)          (only if R ≠ 0)
//! * `hd[j]`  = g·x_m − h                                 (hard)
//! * `sf[j]`  = (g·x_m + σ_j − h, σ_j)                    (soft)
//! * `sc[2(m−1)]`, `sc[2(m−1)+1]` = (t_a, W_a x_m), (t_b, W_b (x_m − r_m)), W_a = Q or P,
//!   W_b = F or P (P at m = n).
//!
//! `E y = e` is `x_{k+1} − A x_k − B u_k = d_k` with `A x₀` moved into `e₀`. Hard and soft
//! constraints are sorted by stage (`*_at[m]..*_at[m+1]` are those of stage m).

use crate::algebra::{dot, mat_t_vec, mat_vec, norm, sub, Mat2, Vec2};
use crate::problem::HorizonProblem;

pub type V3 = [f64; 3];

/// A kept state inequality `g·x_stage (+σ) ≥ h`.
#[derive(Debug, Clone, Copy)]
pub struct Con {
    pub stage: usize,
    pub g: Vec2,
    pub h: f64,
    /// Index in the problem's `hard`/`soft` list.
    pub orig: usize,
}

/// A vector over the primal variables y.
#[derive(Debug, Clone, Default)]
pub struct YVec {
    pub u: Vec<f64>,
    pub x: Vec<Vec2>,
    pub ta: Vec<f64>,
    pub ts: Vec<Vec2>,
    pub sg: Vec<f64>,
}

/// A vector over the cone rows (slacks s, duals z, or anything of that shape).
#[derive(Debug, Clone, Default)]
pub struct CVec {
    pub bx: Vec<Vec2>,
    pub ab: Vec<Vec2>,
    pub hd: Vec<f64>,
    pub sf: Vec<Vec2>,
    pub sc: Vec<V3>,
}

// Max-abs reductions written as plain compare-and-select so that they vectorise; like
// `f64::max` they skip NaN (non-finite iterates are caught through μ and the objective).
#[inline(always)]
fn amax(m: f64, x: f64) -> f64 {
    let a = x.abs();
    if a > m {
        a
    } else {
        m
    }
}
fn inf1(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, &x| amax(m, x))
}
fn inf2(v: &[Vec2]) -> f64 {
    inf1(v.as_flattened())
}
fn inf3(v: &[V3]) -> f64 {
    inf1(v.as_flattened())
}
fn dot1(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
fn dotv2(a: &[Vec2], b: &[Vec2]) -> f64 {
    a.iter().zip(b).map(|(x, y)| dot(*x, *y)).sum()
}
fn dotv3(a: &[V3], b: &[V3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| x[0] * y[0] + x[1] * y[1] + x[2] * y[2])
        .sum()
}
fn axpy1(a: f64, x: &[f64], y: &mut [f64]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y += a * x;
    }
}
fn axpy2(a: f64, x: &[Vec2], y: &mut [Vec2]) {
    for (y, x) in y.iter_mut().zip(x) {
        y[0] += a * x[0];
        y[1] += a * x[1];
    }
}
fn axpy3(a: f64, x: &[V3], y: &mut [V3]) {
    for (y, x) in y.iter_mut().zip(x) {
        y[0] += a * x[0];
        y[1] += a * x[1];
        y[2] += a * x[2];
    }
}

impl YVec {
    pub fn resize(&mut self, d: &Data) {
        self.u.resize(d.n, 0.0);
        self.x.resize(d.n, [0.0; 2]);
        self.ta.resize(if d.has_abs { d.n } else { 0 }, 0.0);
        self.ts.resize(d.n, [0.0; 2]);
        self.sg.resize(d.soft.len(), 0.0);
    }
    pub fn inf_norm(&self) -> f64 {
        inf1(&self.u)
            .max(inf2(&self.x))
            .max(inf1(&self.ta))
            .max(inf2(&self.ts))
            .max(inf1(&self.sg))
    }
    /// `self += a · x`.
    pub fn axpy(&mut self, a: f64, x: &YVec) {
        axpy1(a, &x.u, &mut self.u);
        axpy2(a, &x.x, &mut self.x);
        axpy1(a, &x.ta, &mut self.ta);
        axpy2(a, &x.ts, &mut self.ts);
        axpy1(a, &x.sg, &mut self.sg);
    }
    pub fn copy_from(&mut self, o: &YVec) {
        self.u.copy_from_slice(&o.u);
        self.x.copy_from_slice(&o.x);
        self.ta.copy_from_slice(&o.ta);
        self.ts.copy_from_slice(&o.ts);
        self.sg.copy_from_slice(&o.sg);
    }
    /// `self = a · x`.
    pub fn scaled_from(&mut self, a: f64, x: &YVec) {
        self.copy_from(x);
        self.scale(a);
    }
    pub fn set_zero(&mut self) {
        self.u.fill(0.0);
        self.x.fill([0.0; 2]);
        self.ta.fill(0.0);
        self.ts.fill([0.0; 2]);
        self.sg.fill(0.0);
    }
    pub fn scale(&mut self, a: f64) {
        self.u.iter_mut().for_each(|v| *v *= a);
        self.x.iter_mut().for_each(|v| {
            v[0] *= a;
            v[1] *= a
        });
        self.ta.iter_mut().for_each(|v| *v *= a);
        self.ts.iter_mut().for_each(|v| {
            v[0] *= a;
            v[1] *= a
        });
        self.sg.iter_mut().for_each(|v| *v *= a);
    }
}

impl CVec {
    pub fn resize(&mut self, d: &Data) {
        self.bx.resize(d.n, [0.0; 2]);
        self.ab.resize(if d.has_abs { d.n } else { 0 }, [0.0; 2]);
        self.hd.resize(d.hard.len(), 0.0);
        self.sf.resize(d.soft.len(), [0.0; 2]);
        self.sc.resize(2 * d.n, [0.0; 3]);
    }
    pub fn inf_norm(&self) -> f64 {
        inf2(&self.bx)
            .max(inf2(&self.ab))
            .max(inf1(&self.hd))
            .max(inf2(&self.sf))
            .max(inf3(&self.sc))
    }
    pub fn dot(&self, o: &CVec) -> f64 {
        dotv2(&self.bx, &o.bx)
            + dotv2(&self.ab, &o.ab)
            + dot1(&self.hd, &o.hd)
            + dotv2(&self.sf, &o.sf)
            + dotv3(&self.sc, &o.sc)
    }
    pub fn axpy(&mut self, a: f64, x: &CVec) {
        axpy2(a, &x.bx, &mut self.bx);
        axpy2(a, &x.ab, &mut self.ab);
        axpy1(a, &x.hd, &mut self.hd);
        axpy2(a, &x.sf, &mut self.sf);
        axpy3(a, &x.sc, &mut self.sc);
    }
    pub fn scale(&mut self, a: f64) {
        for v in [&mut self.bx, &mut self.ab, &mut self.sf] {
            v.iter_mut().for_each(|x| {
                x[0] *= a;
                x[1] *= a
            });
        }
        self.hd.iter_mut().for_each(|x| *x *= a);
        self.sc.iter_mut().for_each(|x| {
            x[0] *= a;
            x[1] *= a;
            x[2] *= a
        });
    }
    pub fn set_zero(&mut self) {
        self.bx.fill([0.0; 2]);
        self.ab.fill([0.0; 2]);
        self.hd.fill(0.0);
        self.sf.fill([0.0; 2]);
        self.sc.fill([0.0; 3]);
    }
    pub fn copy_from(&mut self, o: &CVec) {
        self.bx.copy_from_slice(&o.bx);
        self.ab.copy_from_slice(&o.ab);
        self.hd.copy_from_slice(&o.hd);
        self.sf.copy_from_slice(&o.sf);
        self.sc.copy_from_slice(&o.sc);
    }
}

/// The loaded problem; buffers are reused across solves.
#[derive(Debug, Default)]
pub struct Data {
    pub n: usize,
    pub a: Mat2,
    pub b: Vec2,
    pub q: Mat2,
    pub f: Mat2,
    pub p: Mat2,
    /// |R|.
    pub r: f64,
    pub has_abs: bool,
    /// ‖W_a B‖ + ‖W_b B‖ when stage 1's norm arguments are exactly `W B u_0` (x₀ = 0, d₀ = 0,
    /// r₁ = 0: the leading stage of a lifted free initial state), else 0. Those two terms are
    /// then `kink0·|u_0|`, a second kink at u_0 = 0, which the active set folds into |R u_0|
    /// (at their apex they would otherwise stop it).
    pub kink0: f64,
    pub w: f64,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    /// Dynamics right-hand side per block.
    pub e: Vec<Vec2>,
    /// `W_b r_m` (stage m at index m − 1): the offset of the second SOC epigraph.
    pub wr: Vec<Vec2>,
    pub hard: Vec<Con>,
    pub hard_at: Vec<usize>,
    pub soft: Vec<Con>,
    pub soft_at: Vec<usize>,
    /// The m = 0 state terms (constant).
    pub constant: f64,
    pub norm_e: f64,
    pub norm_f: f64,
    pub norm_c: f64,
}

fn sort_by_stage(list: &mut [Con], at: &mut Vec<usize>, n: usize) {
    // In-place (no allocation); (stage, index) makes the order deterministic.
    list.sort_unstable_by_key(|c| (c.stage, c.orig));
    at.clear();
    at.resize(n + 2, 0);
    for c in list.iter() {
        at[c.stage + 1] += 1;
    }
    for m in 0..=n {
        at[m + 1] += at[m];
    }
}

impl Data {
    /// (W_a, W_b) of stage m.
    #[inline(always)]
    pub fn soc_mats(&self, m: usize) -> (&Mat2, &Mat2) {
        if m < self.n {
            (&self.q, &self.f)
        } else {
            (&self.p, &self.p)
        }
    }

    /// `x_{k+1} = A x_k + B u_k + e_k` from `x_k = prev` (x₀ is folded into e₀, so `prev` is
    /// ignored at k = 0).
    #[inline(always)]
    pub fn next_state(&self, k: usize, prev: Vec2, u: f64) -> Vec2 {
        let ax = if k == 0 {
            [0.0; 2]
        } else {
            mat_vec(&self.a, prev)
        };
        [
            ax[0] + self.b[0] * u + self.e[k][0],
            ax[1] + self.b[1] * u + self.e[k][1],
        ]
    }

    /// The vectors under the two norms of stage m at state x: `(W_a x, W_b x − W_b r_m)`.
    #[inline(always)]
    pub fn norm_args(&self, m: usize, x: Vec2) -> (Vec2, Vec2) {
        let (wa, wb) = self.soc_mats(m);
        let va = mat_vec(wa, x);
        let w = mat_vec(wb, x);
        let r = self.wr[m - 1];
        (va, sub(w, r))
    }

    /// Barrier degree (each SOC counts 1).
    pub fn degree(&self) -> usize {
        2 * self.n + 2 * self.ab_len() + self.hard.len() + 2 * self.soft.len() + 2 * self.n
    }

    /// The weight of the kink of `|u_k|` in the objective: |R|, plus `kink0` at k = 0.
    #[inline(always)]
    pub fn r_at(&self, k: usize) -> f64 {
        if k == 0 {
            self.r + self.kink0
        } else {
            self.r
        }
    }

    pub fn ab_len(&self) -> usize {
        if self.has_abs {
            self.n
        } else {
            0
        }
    }

    /// Loads a validated problem, keeping the constraints the presolve could not drop.
    pub fn load(&mut self, p: &HorizonProblem, keep_hard: &[bool], keep_soft: &[bool]) {
        let n = p.horizon;
        self.n = n;
        self.a = p.a;
        self.b = p.b;
        self.q = p.q;
        self.f = p.f;
        self.p = p.p;
        self.r = p.r.abs();
        self.has_abs = self.r > 0.0;
        self.w = p.slack_weight;
        self.lo.clear();
        self.lo.extend_from_slice(&p.u_lo);
        self.hi.clear();
        self.hi.extend_from_slice(&p.u_hi);
        let take = |list: &[crate::problem::StateConstraint], keep: &[bool], out: &mut Vec<Con>| {
            out.clear();
            for (j, c) in list.iter().enumerate() {
                if keep[j] {
                    out.push(Con {
                        stage: c.stage,
                        g: c.g,
                        h: c.h,
                        orig: j,
                    });
                }
            }
        };
        take(&p.hard, keep_hard, &mut self.hard);
        take(&p.soft, keep_soft, &mut self.soft);
        sort_by_stage(&mut self.hard, &mut self.hard_at, n);
        sort_by_stage(&mut self.soft, &mut self.soft_at, n);

        self.e.clear();
        let ax0 = mat_vec(&p.a, p.x0);
        for k in 0..n {
            let d = p.affine[k];
            self.e.push(if k == 0 {
                [ax0[0] + d[0], ax0[1] + d[1]]
            } else {
                d
            });
        }
        self.wr.clear();
        for m in 1..=n {
            let (_, wb) = self.soc_mats(m);
            self.wr.push(mat_vec(wb, p.reference[m]));
        }
        self.kink0 = if self.e[0] == [0.0; 2] && self.wr[0] == [0.0; 2] {
            let (wa, wb) = self.soc_mats(1);
            norm(mat_vec(wa, self.b)) + norm(mat_vec(wb, self.b))
        } else {
            0.0
        };
        let r0 = [p.x0[0] - p.reference[0][0], p.x0[1] - p.reference[0][1]];
        let qx = mat_vec(&p.q, p.x0);
        let fr = mat_vec(&p.f, r0);
        self.constant = norm(qx) + norm(fr);

        self.norm_e = inf2(&self.e);
        let mut nf = inf1(&self.lo).max(inf1(&self.hi)).max(inf2(&self.wr));
        for c in self.hard.iter().chain(&self.soft) {
            nf = nf.max(c.h.abs());
        }
        self.norm_f = nf;
        self.norm_c = if self.soft.is_empty() {
            1.0
        } else {
            self.w.max(1.0)
        };
    }

    /// `cᵀy`.
    pub fn dot_c(&self, y: &YVec) -> f64 {
        let t: f64 = y.ta.iter().sum::<f64>() + y.ts.iter().map(|t| t[0] + t[1]).sum::<f64>();
        t + self.w * y.sg.iter().sum::<f64>()
    }

    /// `eᵀν`.
    pub fn dot_e(&self, nu: &[Vec2]) -> f64 {
        dotv2(&self.e, nu)
    }

    /// `fᵀz` (f = cone offsets: lo, −hi, h, (h, 0), (0, W_b r)).
    pub fn dot_f(&self, z: &CVec) -> f64 {
        let mut acc = 0.0;
        for k in 0..self.n {
            acc += self.lo[k] * z.bx[k][0] - self.hi[k] * z.bx[k][1];
        }
        for (c, zh) in self.hard.iter().zip(&z.hd) {
            acc += c.h * zh;
        }
        for (c, zs) in self.soft.iter().zip(&z.sf) {
            acc += c.h * zs[0];
        }
        for (m, wr) in self.wr.iter().enumerate() {
            let zb = &z.sc[2 * m + 1];
            acc += wr[0] * zb[1] + wr[1] * zb[2];
        }
        acc
    }

    /// `y = c`.
    pub fn fill_c(&self, y: &mut YVec) {
        y.u.fill(0.0);
        y.x.fill([0.0; 2]);
        y.ta.fill(1.0);
        y.ts.fill([1.0; 2]);
        y.sg.fill(self.w);
    }

    /// `out = f`.
    pub fn fill_f(&self, out: &mut CVec) {
        for k in 0..self.n {
            out.bx[k] = [self.lo[k], -self.hi[k]];
        }
        out.ab.fill([0.0; 2]);
        for (o, c) in out.hd.iter_mut().zip(&self.hard) {
            *o = c.h;
        }
        for (o, c) in out.sf.iter_mut().zip(&self.soft) {
            *o = [c.h, 0.0];
        }
        for (m, wr) in self.wr.iter().enumerate() {
            out.sc[2 * m] = [0.0; 3];
            out.sc[2 * m + 1] = [0.0, wr[0], wr[1]];
        }
    }

    /// `out = Mᵀ z`.
    pub fn mul_mt(&self, z: &CVec, out: &mut YVec) {
        for k in 0..self.n {
            out.u[k] = z.bx[k][0] - z.bx[k][1];
        }
        for k in 0..self.ab_len() {
            let [za, zb] = z.ab[k];
            out.u[k] += self.r * (zb - za);
            out.ta[k] = za + zb;
        }
        for m in 1..=self.n {
            let (wa, wb) = self.soc_mats(m);
            let za = &z.sc[2 * (m - 1)];
            let zb = &z.sc[2 * (m - 1) + 1];
            let ga = mat_t_vec(wa, [za[1], za[2]]);
            let gb = mat_t_vec(wb, [zb[1], zb[2]]);
            out.x[m - 1] = [ga[0] + gb[0], ga[1] + gb[1]];
            out.ts[m - 1] = [za[0], zb[0]];
        }
        for (c, zh) in self.hard.iter().zip(&z.hd) {
            let x = &mut out.x[c.stage - 1];
            x[0] += c.g[0] * zh;
            x[1] += c.g[1] * zh;
        }
        for (j, c) in self.soft.iter().enumerate() {
            let [za, zb] = z.sf[j];
            let x = &mut out.x[c.stage - 1];
            x[0] += c.g[0] * za;
            x[1] += c.g[1] * za;
            out.sg[j] = za + zb;
        }
    }
}

impl Data {
    /// `out = M y` (the cone rows without their offsets f).
    pub fn mul_m(&self, y: &YVec, out: &mut CVec) {
        let n = self.n;
        let r = self.r;
        for (o, &u) in out.bx[..n].iter_mut().zip(&y.u[..n]) {
            *o = [u, -u];
        }
        for ((o, &u), &t) in out.ab.iter_mut().zip(&y.u[..n]).zip(&y.ta) {
            *o = [t - r * u, t + r * u];
        }
        let sc = out.sc[..2 * n].as_chunks_mut::<2>().0;
        for (m, ((o, x), t)) in sc.iter_mut().zip(&y.x[..n]).zip(&y.ts[..n]).enumerate() {
            let (wa, wb) = self.soc_mats(m + 1);
            let va = mat_vec(wa, *x);
            let vb = mat_vec(wb, *x);
            *o = [[t[0], va[0], va[1]], [t[1], vb[0], vb[1]]];
        }
        for (o, c) in out.hd.iter_mut().zip(&self.hard) {
            *o = dot(c.g, y.x[c.stage - 1]);
        }
        for ((o, c), &sg) in out.sf.iter_mut().zip(&self.soft).zip(&y.sg) {
            *o = [dot(c.g, y.x[c.stage - 1]) + sg, sg];
        }
    }

    /// `(Eᵀν + Mᵀz, E y, M y)`: one stage-wise sweep for the first two, [`Self::mul_m`] for the
    /// cone rows (the KKT operator without its W² block).
    pub fn apply(
        &self,
        y: &YVec,
        nu: &[Vec2],
        z: &CVec,
        oy: &mut YVec,
        onu: &mut [Vec2],
        oc: &mut CVec,
    ) {
        let n = self.n;
        let (a, b, r) = (&self.a, &self.b, self.r);
        for m in 0..=n {
            if m >= 1 {
                let i = m - 1;
                let (wa, wb) = self.soc_mats(m);
                let za = &z.sc[2 * i];
                let zb = &z.sc[2 * i + 1];
                let ga = mat_t_vec(wa, [za[1], za[2]]);
                let gb = mat_t_vec(wb, [zb[1], zb[2]]);
                let mut gx = [ga[0] + gb[0] + nu[i][0], ga[1] + gb[1] + nu[i][1]];
                if m < n {
                    let at = mat_t_vec(a, nu[m]);
                    gx[0] -= at[0];
                    gx[1] -= at[1];
                }
                oy.ts[i] = [za[0], zb[0]];
                for j in self.hard_at[m]..self.hard_at[m + 1] {
                    let g = self.hard[j].g;
                    let zh = z.hd[j];
                    gx[0] += g[0] * zh;
                    gx[1] += g[1] * zh;
                }
                for j in self.soft_at[m]..self.soft_at[m + 1] {
                    let g = self.soft[j].g;
                    let [z0, z1] = z.sf[j];
                    gx[0] += g[0] * z0;
                    gx[1] += g[1] * z0;
                    oy.sg[j] = z0 + z1;
                }
                oy.x[i] = gx;
            }
            if m < n {
                let u = y.u[m];
                let [z0, z1] = z.bx[m];
                let mut gu = z0 - z1 - dot(*b, nu[m]);
                if self.has_abs {
                    let [za, zb] = z.ab[m];
                    gu += r * (zb - za);
                    oy.ta[m] = za + zb;
                }
                oy.u[m] = gu;
                let x1 = y.x[m];
                let mut e = [x1[0] - b[0] * u, x1[1] - b[1] * u];
                if m > 0 {
                    let ax = mat_vec(a, y.x[m - 1]);
                    e[0] -= ax[0];
                    e[1] -= ax[1];
                }
                onu[m] = e;
            }
        }
        self.mul_m(y, oc);
    }
}

pub fn inf_norm_v2(v: &[Vec2]) -> f64 {
    inf2(v)
}
