//! The horizon program in the conic standard form the interior-point loop works on, kept in
//! stage-wise pieces so that every operator (`M y`, `Mᵀz`, `E y`, `Eᵀν`) is an O(n) loop.
//!
//! ```text
//! minimise cᵀy  s.t.  E y = e,   s = M y − f ∈ K = ℝ₊^nn × SOC(3)^(2n)
//! ```
//!
//! Primal vector `y` (flat): `[u (n) | x₁..xₙ (2n) | t_abs (nabs) | t_soc (2n) | σ (ns)]`.
//! Cone vectors `s, z` (flat): `[box (2n) | abs (2·nabs) | hard (nh) | soft (2·ns) | soc (6n)]`
//! with rows
//!
//! * box k:   `u_k − lo_k`, `hi_k − u_k`
//! * abs k:   `t_k − |R| u_k`, `t_k + |R| u_k` (only if R ≠ 0)
//! * hard j:  `g·x_m − h`
//! * soft j:  `g·x_m + σ_j − h`, `σ_j`
//! * soc m:   `(t_{m,a}, W_a x_m)`, `(t_{m,b}, W_b (x_m − r_m))`, W_a = Q or P, W_b = F or P.
//!
//! `E y = e` is `x_{k+1} − A x_k − B u_k = d_k` (with `A x₀` moved into e₀).

use crate::solver::problem::{HorizonProblem, Mat2, Vec2};

/// A kept state inequality `g·x_stage (+σ) ≥ h`.
#[derive(Debug, Clone, Copy)]
pub struct Con {
    /// 1 ..= n.
    pub stage: usize,
    pub g: Vec2,
    pub h: f64,
    /// Index into `HorizonProblem::soft` (soft constraints only).
    pub orig: usize,
}

/// Offsets of the blocks of y and of the cone vectors.
#[derive(Debug, Clone, Copy, Default)]
pub struct Layout {
    pub n: usize,
    pub nabs: usize,
    pub nh: usize,
    pub ns: usize,
    pub ny: usize,
    /// Number of nonnegative-orthant rows (they come first in s, z).
    pub nn: usize,
    /// Total cone dimension.
    pub nc: usize,
    pub y_x: usize,
    pub y_tabs: usize,
    pub y_tsoc: usize,
    pub y_sig: usize,
    pub c_abs: usize,
    pub c_hard: usize,
    pub c_soft: usize,
    pub c_soc: usize,
}

impl Layout {
    pub fn new(n: usize, nabs: usize, nh: usize, ns: usize) -> Self {
        let y_x = n;
        let y_tabs = y_x + 2 * n;
        let y_tsoc = y_tabs + nabs;
        let y_sig = y_tsoc + 2 * n;
        let ny = y_sig + ns;
        let c_abs = 2 * n;
        let c_hard = c_abs + 2 * nabs;
        let c_soft = c_hard + nh;
        let c_soc = c_soft + 2 * ns;
        let nc = c_soc + 6 * n;
        Layout {
            n,
            nabs,
            nh,
            ns,
            ny,
            nn: c_soc,
            nc,
            y_x,
            y_tabs,
            y_tsoc,
            y_sig,
            c_abs,
            c_hard,
            c_soft,
            c_soc,
        }
    }

    /// Number of second-order cones.
    pub fn nsoc(&self) -> usize {
        2 * self.n
    }

    /// Barrier degree of the cone (each SOC counts 1).
    pub fn degree(&self) -> usize {
        self.nn + self.nsoc()
    }
}

#[inline]
pub fn mat_vec(m: &Mat2, v: Vec2) -> Vec2 {
    [
        m[0][0] * v[0] + m[0][1] * v[1],
        m[1][0] * v[0] + m[1][1] * v[1],
    ]
}

#[inline]
pub fn mat_t_vec(m: &Mat2, v: Vec2) -> Vec2 {
    [
        m[0][0] * v[0] + m[1][0] * v[1],
        m[0][1] * v[0] + m[1][1] * v[1],
    ]
}

#[inline]
pub fn x_at(y: &[f64], lay: &Layout, m: usize) -> Vec2 {
    let i = lay.y_x + 2 * (m - 1);
    [y[i], y[i + 1]]
}

/// The problem data in internal form; buffers are reused across solves.
#[derive(Debug, Default)]
pub struct Data {
    pub lay: Layout,
    pub a: Mat2,
    pub b: Vec2,
    pub q: Mat2,
    pub f: Mat2,
    pub p: Mat2,
    /// |R|.
    pub r: f64,
    pub slack_weight: f64,
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
    pub hard: Vec<Con>,
    pub soft: Vec<Con>,
    /// Right-hand side of the dynamics, one 2-vector per block.
    pub e: Vec<f64>,
    /// Cone offset f (s = M y − f).
    pub fv: Vec<f64>,
    /// The m = 0 state terms (constant).
    pub constant: f64,
    pub norm_e: f64,
    pub norm_f: f64,
    pub norm_c: f64,
}

impl Data {
    /// Weight matrices (W_a, W_b) of the two SOC epigraphs at stage m.
    #[inline]
    pub fn soc_mats(&self, m: usize) -> (&Mat2, &Mat2) {
        if m < self.lay.n {
            (&self.q, &self.f)
        } else {
            (&self.p, &self.p)
        }
    }

    /// Loads a validated problem; `keep_hard[j]`/`keep_soft[j]` select the constraints that the
    /// presolve could not prove inactive.
    pub fn load(&mut self, p: &HorizonProblem, keep_hard: &[bool], keep_soft: &[bool]) {
        let n = p.horizon;
        self.a = p.a;
        self.b = p.b;
        self.q = p.q;
        self.f = p.f;
        self.p = p.p;
        self.r = p.r.abs();
        self.slack_weight = p.slack_weight;
        self.lo.clear();
        self.lo.extend_from_slice(&p.u_lo);
        self.hi.clear();
        self.hi.extend_from_slice(&p.u_hi);
        self.hard.clear();
        for (j, c) in p.hard.iter().enumerate() {
            if keep_hard[j] {
                self.hard.push(Con {
                    stage: c.stage,
                    g: c.g,
                    h: c.h,
                    orig: j,
                });
            }
        }
        self.soft.clear();
        for (j, c) in p.soft.iter().enumerate() {
            if keep_soft[j] {
                self.soft.push(Con {
                    stage: c.stage,
                    g: c.g,
                    h: c.h,
                    orig: j,
                });
            }
        }
        let nabs = if self.r > 0.0 { n } else { 0 };
        let lay = Layout::new(n, nabs, self.hard.len(), self.soft.len());
        self.lay = lay;

        self.e.clear();
        self.e.resize(2 * n, 0.0);
        let ax0 = mat_vec(&p.a, p.x0);
        for k in 0..n {
            let d = p.affine[k];
            let (e0, e1) = if k == 0 {
                (ax0[0] + d[0], ax0[1] + d[1])
            } else {
                (d[0], d[1])
            };
            self.e[2 * k] = e0;
            self.e[2 * k + 1] = e1;
        }

        self.fv.clear();
        self.fv.resize(lay.nc, 0.0);
        for k in 0..n {
            self.fv[2 * k] = self.lo[k];
            self.fv[2 * k + 1] = -self.hi[k];
        }
        for (j, c) in self.hard.iter().enumerate() {
            self.fv[lay.c_hard + j] = c.h;
        }
        for (j, c) in self.soft.iter().enumerate() {
            self.fv[lay.c_soft + 2 * j] = c.h;
        }
        for m in 1..=n {
            let (_, wb) = self.soc_mats(m);
            let wr = mat_vec(wb, p.reference[m]);
            let i = lay.c_soc + 6 * (m - 1) + 3;
            self.fv[i + 1] = wr[0];
            self.fv[i + 2] = wr[1];
        }

        let r0 = [p.x0[0] - p.reference[0][0], p.x0[1] - p.reference[0][1]];
        let qx = mat_vec(&p.q, p.x0);
        let fr = mat_vec(&p.f, r0);
        self.constant = qx[0].hypot(qx[1]) + fr[0].hypot(fr[1]);
        self.norm_e = inf_norm(&self.e);
        self.norm_f = inf_norm(&self.fv);
        self.norm_c = if lay.ns > 0 {
            self.slack_weight.max(1.0)
        } else {
            1.0
        };
    }

    /// `cᵀy`.
    pub fn dot_c(&self, y: &[f64]) -> f64 {
        let l = &self.lay;
        let t: f64 = y[l.y_tabs..l.y_sig].iter().sum();
        let s: f64 = y[l.y_sig..l.ny].iter().sum();
        t + self.slack_weight * s
    }

    /// `out = c`.
    pub fn fill_c(&self, out: &mut [f64]) {
        let l = &self.lay;
        out[..l.y_tabs].fill(0.0);
        out[l.y_tabs..l.y_sig].fill(1.0);
        out[l.y_sig..l.ny].fill(self.slack_weight);
    }

    /// `out += alpha · c`.
    pub fn add_c(&self, alpha: f64, out: &mut [f64]) {
        let l = &self.lay;
        for v in &mut out[l.y_tabs..l.y_sig] {
            *v += alpha;
        }
        let w = alpha * self.slack_weight;
        for v in &mut out[l.y_sig..l.ny] {
            *v += w;
        }
    }

    /// `out = M y`.
    pub fn mul_m(&self, y: &[f64], out: &mut [f64]) {
        let l = &self.lay;
        let n = l.n;
        for k in 0..n {
            out[2 * k] = y[k];
            out[2 * k + 1] = -y[k];
        }
        for k in 0..l.nabs {
            let t = y[l.y_tabs + k];
            let ru = self.r * y[k];
            out[l.c_abs + 2 * k] = t - ru;
            out[l.c_abs + 2 * k + 1] = t + ru;
        }
        for (j, c) in self.hard.iter().enumerate() {
            let x = x_at(y, l, c.stage);
            out[l.c_hard + j] = c.g[0] * x[0] + c.g[1] * x[1];
        }
        for (j, c) in self.soft.iter().enumerate() {
            let x = x_at(y, l, c.stage);
            let sg = y[l.y_sig + j];
            out[l.c_soft + 2 * j] = c.g[0] * x[0] + c.g[1] * x[1] + sg;
            out[l.c_soft + 2 * j + 1] = sg;
        }
        for m in 1..=n {
            let x = x_at(y, l, m);
            let (wa, wb) = self.soc_mats(m);
            let i = l.c_soc + 6 * (m - 1);
            let t = l.y_tsoc + 2 * (m - 1);
            let va = mat_vec(wa, x);
            let vb = mat_vec(wb, x);
            out[i] = y[t];
            out[i + 1] = va[0];
            out[i + 2] = va[1];
            out[i + 3] = y[t + 1];
            out[i + 4] = vb[0];
            out[i + 5] = vb[1];
        }
    }

    /// `out = Mᵀ z`.
    pub fn mul_mt(&self, z: &[f64], out: &mut [f64]) {
        let l = &self.lay;
        let n = l.n;
        for k in 0..n {
            out[k] = z[2 * k] - z[2 * k + 1];
        }
        for k in 0..l.nabs {
            let za = z[l.c_abs + 2 * k];
            let zb = z[l.c_abs + 2 * k + 1];
            out[k] += self.r * (zb - za);
            out[l.y_tabs + k] = za + zb;
        }
        for m in 1..=n {
            let (wa, wb) = self.soc_mats(m);
            let i = l.c_soc + 6 * (m - 1);
            let ga = mat_t_vec(wa, [z[i + 1], z[i + 2]]);
            let gb = mat_t_vec(wb, [z[i + 4], z[i + 5]]);
            let xi = l.y_x + 2 * (m - 1);
            out[xi] = ga[0] + gb[0];
            out[xi + 1] = ga[1] + gb[1];
            let t = l.y_tsoc + 2 * (m - 1);
            out[t] = z[i];
            out[t + 1] = z[i + 3];
        }
        for (j, c) in self.hard.iter().enumerate() {
            let v = z[l.c_hard + j];
            let xi = l.y_x + 2 * (c.stage - 1);
            out[xi] += c.g[0] * v;
            out[xi + 1] += c.g[1] * v;
        }
        for (j, c) in self.soft.iter().enumerate() {
            let va = z[l.c_soft + 2 * j];
            let vb = z[l.c_soft + 2 * j + 1];
            let xi = l.y_x + 2 * (c.stage - 1);
            out[xi] += c.g[0] * va;
            out[xi + 1] += c.g[1] * va;
            out[l.y_sig + j] = va + vb;
        }
    }

    /// `out = E y`.
    pub fn mul_e(&self, y: &[f64], out: &mut [f64]) {
        let l = &self.lay;
        let (a, b) = (&self.a, &self.b);
        for k in 0..l.n {
            let x1 = x_at(y, l, k + 1);
            let u = y[k];
            let mut r0 = x1[0] - b[0] * u;
            let mut r1 = x1[1] - b[1] * u;
            if k > 0 {
                let ax = mat_vec(a, x_at(y, l, k));
                r0 -= ax[0];
                r1 -= ax[1];
            }
            out[2 * k] = r0;
            out[2 * k + 1] = r1;
        }
    }

    /// `out = Eᵀ ν` (written over the u and x blocks, zero elsewhere).
    pub fn mul_et(&self, nu: &[f64], out: &mut [f64]) {
        let l = &self.lay;
        let (a, b) = (&self.a, &self.b);
        let n = l.n;
        for k in 0..n {
            let v = [nu[2 * k], nu[2 * k + 1]];
            out[k] = -(b[0] * v[0] + b[1] * v[1]);
            let xi = l.y_x + 2 * k;
            let mut g = v;
            if k + 1 < n {
                let at = mat_t_vec(a, [nu[2 * k + 2], nu[2 * k + 3]]);
                g[0] -= at[0];
                g[1] -= at[1];
            }
            out[xi] = g[0];
            out[xi + 1] = g[1];
        }
        out[l.y_tabs..l.ny].fill(0.0);
    }
}

pub fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
