//! Exact reachable-set presolve.
//!
//! With u_k ∈ [lo_k, hi_k] independent, `g·x_m` ranges over exactly
//! `g·c_m ± Σ_{k<m} |g A^{m−1−k} B| ρ_k` (c_m the rollout of the mid inputs, ρ_k the half-widths).
//! A soft constraint whose lower end is ≥ h can never be violated, so its slack is 0 at every
//! feasible point and it is dropped (same optimum, fewer cones: the typical "spacing ≥ −800"
//! rows vanish); likewise a hard one. A hard constraint whose upper end is < h proves the
//! problem infeasible. Margins keep both decisions safe against rounding.

use crate::algebra::{dot, mat_t_vec, mat_vec, Vec2};
use crate::problem::{HorizonProblem, StateConstraint};

/// How many distinct constraint normals get a cached `g A^j B` table.
const CACHE: usize = 6;

/// Outcome for one constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Satisfied by every reachable state: drop.
    Redundant,
    /// May be active: keep.
    Keep,
    /// Violated by every reachable state.
    Impossible,
}

#[derive(Debug, Default)]
pub struct Presolve {
    center: Vec<Vec2>,
    rad: Vec<f64>,
    /// Largest input half-width.
    max_rad: f64,
    keys: Vec<Vec2>,
    tables: Vec<Vec<f64>>,
    /// Per table, `Σ_{j<i} |ψ_j|`: with `max_rad` an O(1) upper bound on the spread that settles
    /// most constraints without the O(m) sum.
    prefix: Vec<Vec<f64>>,
    pub keep_hard: Vec<bool>,
    pub keep_soft: Vec<bool>,
}

impl Presolve {
    /// Classifies all constraints of a validated problem with `u_lo ≤ u_hi`.
    /// Returns false if some hard constraint is provably impossible.
    pub fn run(&mut self, p: &HorizonProblem, enabled: bool) -> bool {
        self.keep_hard.clear();
        self.keep_hard.resize(p.hard.len(), true);
        self.keep_soft.clear();
        self.keep_soft.resize(p.soft.len(), true);
        if p.slack_weight == 0.0 {
            // σ is free: the soft constraints cannot influence the optimum.
            self.keep_soft.fill(false);
        }
        if !enabled {
            return true;
        }
        let n = p.horizon;
        self.center.clear();
        self.center.push(p.x0);
        self.rad.clear();
        for k in 0..n {
            let mid = 0.5 * (p.u_lo[k] + p.u_hi[k]);
            self.rad.push(0.5 * (p.u_hi[k] - p.u_lo[k]));
            let ax = mat_vec(&p.a, self.center[k]);
            let d = p.affine[k];
            self.center
                .push([ax[0] + p.b[0] * mid + d[0], ax[1] + p.b[1] * mid + d[1]]);
        }
        self.max_rad = self.rad.iter().fold(0.0, |m: f64, &r| m.max(r));
        self.keys.clear();
        let mut feasible = true;
        for j in 0..p.hard.len() {
            match self.classify(p, &p.hard[j]) {
                Verdict::Redundant => self.keep_hard[j] = false,
                Verdict::Keep => {}
                Verdict::Impossible => feasible = false,
            }
        }
        for j in 0..p.soft.len() {
            if self.classify(p, &p.soft[j]) == Verdict::Redundant {
                self.keep_soft[j] = false;
            }
        }
        feasible
    }

    fn classify(&mut self, p: &HorizonProblem, c: &StateConstraint) -> Verdict {
        let m = c.stage;
        let x = self.center[m];
        let mid = dot(c.g, x);
        let mut spread = 0.0;
        let mut size = mid.abs();
        // ψ_j = g A^j B; the input of stage k enters x_m through A^{m−1−k} B.
        let slot = self.keys.iter().position(|k| *k == c.g);
        let slot = match slot {
            Some(i) => Some(i),
            None if self.keys.len() < CACHE => {
                let i = self.keys.len();
                self.keys.push(c.g);
                if self.tables.len() <= i {
                    self.tables.push(Vec::with_capacity(p.horizon));
                    self.prefix.push(Vec::with_capacity(p.horizon + 1));
                }
                let (t, pre) = (&mut self.tables[i], &mut self.prefix[i]);
                t.clear();
                pre.clear();
                pre.push(0.0);
                let mut v = c.g;
                let mut acc = 0.0;
                for _ in 0..p.horizon {
                    let psi = dot(v, p.b);
                    t.push(psi);
                    acc += psi.abs();
                    pre.push(acc);
                    v = mat_t_vec(&p.a, v);
                }
                Some(i)
            }
            None => None,
        };
        match slot {
            Some(i) => {
                // Quick test: spread ≤ max_rad Σ_{j<m} |ψ_j| = bound. If the constraint holds
                // with the bound in place of the spread (and in the margin), it holds with the
                // spread: the same verdict as the exact sum, which is needed only otherwise.
                let bound = self.max_rad * self.prefix[i][m];
                let margin = 1e-9 * (1.0 + mid.abs() + bound + c.h.abs());
                if mid - bound >= c.h + margin {
                    return Verdict::Redundant;
                }
                let t = &self.tables[i];
                for k in 0..m {
                    let term = t[m - 1 - k].abs() * self.rad[k];
                    spread += term;
                }
            }
            None => {
                let mut v = c.g;
                for j in 0..m {
                    let psi = dot(v, p.b);
                    spread += psi.abs() * self.rad[m - 1 - j];
                    v = mat_t_vec(&p.a, v);
                }
            }
        }
        size += spread + c.h.abs();
        // Rounding in the rollout and the sums is far below this margin.
        let margin = 1e-9 * (1.0 + size);
        if mid - spread >= c.h + margin {
            Verdict::Redundant
        } else if mid + spread < c.h - margin {
            Verdict::Impossible
        } else {
            Verdict::Keep
        }
    }
}
