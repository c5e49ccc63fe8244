//! The structure-exploiting backend: a primal-dual interior-point method (Mehrotra
//! predictor–corrector, Nesterov–Todd scaling) on the conic form of [`data`], with the KKT
//! systems solved by a Riccati recursion in O(n) ([`kkt`]).
//!
//! Two modes share all code:
//!
//! * **Homogeneous self-dual embedding** (τ, κ) when hard state constraints survive the presolve
//!   (or an input interval is degenerate): the only way the problem can be infeasible, and the
//!   embedding gives robust infeasibility certificates (κ/τ → ∞ with a Farkas vector) at the
//!   price of one more KKT back-solve per iteration.
//! * **Plain infeasible-start** (τ ≡ 1, κ ≡ 0) otherwise: the problem is then feasible by
//!   construction (non-empty input boxes, soft constraints absorbed by their slacks) and bounded
//!   (the objective is ≥ 0), so the certificate machinery is dead weight. Its slack directions
//!   come from the linearised primal rows, so its KKT solves need no iterative refinement; and
//!   as its start and its steps keep the linear equations to rounding, it does not evaluate
//!   their residuals until the gap nears the stopping test (the *feasible phase*).
//!
//! In the plain mode a structure (which inputs sit on the kink of |R u| or on a bound, which soft
//! constraints are violated) is handed to an active-set Newton method ([`active_set`]) that
//! solves the program exactly from it: first that of the warm start, or without one that of the
//! interior-point start; then, if refused, that of the iterate once the relative gap is below
//! 1e-2. Its point is accepted only if the primal–dual certificate built from it (`certify`)
//! passes this method's own convergence test, else the iterations go on. On the closed-loop
//! programs the first attempt decides most solves, so the interior-point method is chiefly the
//! fallback that makes the answer certain (and the embedding's infeasibility detector).
//!
//! All buffers live in the solver and are only resized when the problem structure grows; an
//! interior-point iteration allocates nothing. The polish's Newton steps are Riccati solves in
//! O(n) on reused buffers (`newton_lq`); only tight soft constraints add a few-row Schur system
//! (nalgebra's owned matrices, recycled, and a small Cholesky factor).

mod active_set;
mod certify;
mod cones;
mod data;
mod init;
mod kkt;
mod newton_lq;
mod presolve;

use self::active_set::{ActiveSet, Budget, InputState, SoftState};
use self::cones::{nn_step_length, soc_div_det, soc_prod, soc_step_capped, SocScaling};
use self::data::{CVec, Data, YVec};
use self::kkt::{kkt_residual, Dir, Kkt, Scaling};
use self::presolve::Presolve;
use super::{
    finish, invalid_solution, validate, Backend, HorizonProblem, HorizonSolution, HorizonSolver,
    SolveStatus, SolverSettings,
};
use crate::algebra::{dot, Vec2};

/// Fraction of the step to the cone boundary that is taken.
const STEP_FRACTION: f64 = 0.99;
/// In the embedding, a KKT solve is refined against the full system when its residual exceeds
/// this (relative to the right-hand side) ...
const REFINE_TOL: f64 = 1e-12;
/// ... at most this many times ...
const MAX_REFINE: usize = 2;
/// ... and only once μ has dropped below this fraction of μ₀: before that the Riccati solve is
/// accurate enough and the residual check would cost as much as the solve.
const REFINE_FROM: f64 = 1e-6;
/// Barrier target of the structured start (cold): `MU0_PER_COST` times the objective of the
/// guessed plan per unit of barrier degree, within `[MU0_MIN, MU0_MAX]` — a start far above the
/// objective's scale wastes iterations, one below it starts badly centred. And the fraction of
/// each input interval kept free at either end.
const MU0_PER_COST: f64 = 3.0;
const MU0_MIN: f64 = 1e-3;
const MU0_MAX: f64 = 1.0;
const MARGIN: f64 = 0.02;
/// The same for a warm start: the guess is close to optimal, so it is recentred at a smaller μ
/// and pushed less far from bounds that were active (measured: ~10% fewer iterations on
/// receding-horizon sequences; larger μ or margins lose that gain).
const WARM_MU0: f64 = 0.01;
const WARM_MARGIN: f64 = 0.01;
/// The start counts as feasible (and the feasible phase begins) when both scaled residuals
/// (see [`FastSolver::info`]) are below this.
const FEASIBLE_START: f64 = 1e-12;
/// Polish (plain mode). A structure is handed to the active-set Newton method (accepted only
/// through the certificate) at most twice per solve: first that of the warm start before any
/// interior-point iteration, or without one that of the interior-point start (where the LQ
/// guess puts it); then, if that was refused, that of the iterate once the relative gap is below
/// `POLISH_GAP`. `POLISH_NEAR` and `POLISH_THETA` read an iterate's structure (see
/// [`FastSolver::polish`]). Each attempt may take `POLISH_BUDGET`: with Newton steps in O(n)
/// (about a seventh of an interior-point iteration) a wide budget pays, as the structure of the start
/// or of the shifted previous plan often differs from the optimum's in ten inputs or more
/// (receding-horizon plans alternate). Chosen on the captured closed-loop programs by instruction
/// counts (callgrind), against the IPM at a gap of 1e-3 with 6 rounds (the earlier scheme):
/// −20 / −15 / −19 % without a warm start, −24 / −25 / −38 % with one (dry / wet / snow); 30 and
/// 40 rounds were worse than 60, 80 to 200 no better; a second attempt at 1e-2 matched 1e-3 and
/// 1e-1, and after a refused warm attempt another one at the start cost more than it saved.
const POLISH_GAP: f64 = 1e-2;
const POLISH_NEAR: f64 = 1e-2;
const POLISH_THETA: f64 = 0.05;
const POLISH_BUDGET: Budget = Budget {
    rounds: 60,
    newton: 120,
    free: usize::MAX,
};
/// A warm start's input counts as at 0 or at a bound within this fraction of its interval.
const WARM_AT: f64 = 1e-7;
/// A warm start's soft constraint counts as tight within this times `1 + |h|`.
const WARM_TIGHT: f64 = 1e-7;

/// Convergence measures of the current iterate.
#[derive(Debug, Clone, Copy, Default)]
struct Info {
    gap_abs: f64,
    gap_rel: f64,
    res_p: f64,
    res_d: f64,
    ktratio: f64,
    infeasible: bool,
}

/// The method of the fast backend that decided a solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) enum Method {
    /// Decided before any iteration (inspection or presolve).
    #[default]
    Inspection,
    /// The interior-point method.
    InteriorPoint,
    /// The active-set Newton method from the structure of an interior-point iterate: its start
    /// or (after a refused first attempt) an iterate at a moderate gap.
    Polish,
    /// The active-set Newton method from the structure of the warm start, before any
    /// interior-point iteration.
    WarmPolish,
}

/// Buffers of the primal–dual point built by [`certify`].
#[derive(Debug, Default)]
struct Certificate {
    y: YVec,
    nu: Vec<Vec2>,
    s: CVec,
    z: CVec,
}

/// The fast backend: a primal-dual interior-point method on the program's conic form with its
/// KKT systems solved by a Riccati recursion in O(n), and an active-set Newton polish whose
/// point is accepted only through a primal–dual certificate. Hard state constraints (or a
/// degenerate input interval) switch it to the homogeneous self-dual embedding, which detects
/// infeasibility. Reuse one solver for many programs: its buffers only grow.
#[derive(Debug, Default)]
pub struct FastSolver {
    settings: SolverSettings,
    /// Enables the reachable-set presolve (on by default; switchable to test that it is exact).
    pub(crate) presolve_enabled: bool,
    /// Forces the homogeneous embedding even when the problem is feasible by construction.
    pub(crate) force_homogeneous: bool,
    /// Polishes the interior-point iterate with the active-set Newton method ([`active_set`],
    /// accepted only through `certify`) on programs without hard constraints (on by default;
    /// switchable so that the interior-point method can be tested and measured alone).
    pub(crate) active_set_enabled: bool,
    /// Lets the plain mode skip the residual evaluation while its iterate is feasible (the
    /// feasible phase of the module docs; on by default, switchable to test that it changes
    /// nothing).
    pub(crate) feasible_phase_enabled: bool,
    /// Which method produced the last solution.
    pub(crate) last_method: Method,
    active: ActiveSet,
    /// The iterate's inputs and structure handed to the polish.
    plan: Vec<f64>,
    plan_inputs: Vec<InputState>,
    plan_soft: Vec<SoftState>,
    plan_tight: Vec<Option<f64>>,
    /// The rollout of a warm start's plan (its soft constraints' sides).
    plan_x: Vec<Vec2>,
    /// The certified point's buffers (swapped with the iterate's while it is tested).
    cert: Certificate,
    data: Data,
    pre: Presolve,
    kkt: Kkt,
    sc: Scaling,
    hsde: bool,
    // iterate
    y: YVec,
    nu: Vec<Vec2>,
    s: CVec,
    z: CVec,
    tau: f64,
    kappa: f64,
    lam: CVec,
    /// The linear residuals are zero to rounding and not evaluated (r_y, r_ν, r_z, r1, r2 are
    /// held at zero).
    feasible_phase: bool,
    // residuals
    ry: YVec,
    rnu: Vec<Vec2>,
    rz: CVec,
    rtau: f64,
    // right-hand sides, directions
    r1: YVec,
    r2: Vec<Vec2>,
    r3: CVec,
    d1: Dir,
    d2: Dir,
    ds: CVec,
    // refinement scratch
    e1: YVec,
    e2: Vec<Vec2>,
    e3: CVec,
    fix: Dir,
    ty: YVec,
    guess: Vec<f64>,
    reference: Vec<Vec2>,
    best_u: Vec<f64>,
    has_best: bool,
    /// KKT refinement steps taken in the last solve (diagnostics).
    pub(crate) last_refinements: u32,
    /// Iterations of the last solve taken in the feasible phase (diagnostics).
    pub(crate) last_feasible_iterations: u32,
}

impl FastSolver {
    /// A solver with these settings, presolve and active-set polish on; workspace is sized on the
    /// first solve and reused.
    pub fn new(settings: SolverSettings) -> Self {
        FastSolver {
            settings,
            presolve_enabled: true,
            active_set_enabled: true,
            feasible_phase_enabled: true,
            ..Default::default()
        }
    }

    /// The settings the solver was built with.
    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }

    fn resize(&mut self) {
        let d = &self.data;
        let n = d.n;
        self.kkt.resize(d);
        self.sc.resize(d);
        for v in [
            &mut self.y,
            &mut self.ry,
            &mut self.r1,
            &mut self.e1,
            &mut self.ty,
        ] {
            v.resize(d);
        }
        for v in [&mut self.nu, &mut self.rnu, &mut self.r2, &mut self.e2] {
            v.resize(n, [0.0; 2]);
        }
        for v in [
            &mut self.s,
            &mut self.z,
            &mut self.lam,
            &mut self.rz,
            &mut self.r3,
            &mut self.ds,
            &mut self.e3,
        ] {
            v.resize(d);
        }
        for v in [&mut self.d1, &mut self.d2, &mut self.fix] {
            v.resize(d);
        }
        self.best_u.resize(n, 0.0);
        self.guess.resize(n, 0.0);
    }

    /// Solves the KKT system for (r1, r2, r3) into d1 or d2, refining against the full system
    /// when asked to and the Riccati solve lost accuracy (large scaling ratios near the optimum).
    fn kkt_solve(&mut self, into_d1: bool, refine: bool) {
        let out = if into_d1 { &mut self.d1 } else { &mut self.d2 };
        let d = &self.data;
        self.kkt
            .solve(d, &self.sc, &self.r1, &self.r2, &self.r3, out);
        if !refine {
            return;
        }
        let scale = 1.0
            + self
                .r1
                .inf_norm()
                .max(data::inf_norm_v2(&self.r2))
                .max(self.r3.inf_norm());
        let mut err = f64::INFINITY;
        for step in 0..=MAX_REFINE {
            kkt_residual(
                d,
                &self.sc,
                (&self.r1, &self.r2, &self.r3),
                out,
                &mut self.e1,
                &mut self.e2,
                &mut self.e3,
            );
            let e = self
                .e1
                .inf_norm()
                .max(data::inf_norm_v2(&self.e2))
                .max(self.e3.inf_norm());
            if step > 0 && (e >= err || e.is_nan()) {
                // The correction did not help (the residual itself is rounding noise at this
                // conditioning): undo it and keep the better solution.
                out.axpy(-1.0, &self.fix);
                break;
            }
            err = e;
            if err <= REFINE_TOL * scale || err.is_nan() || step == MAX_REFINE {
                break;
            }
            self.last_refinements += 1;
            self.kkt
                .solve(d, &self.sc, &self.e1, &self.e2, &self.e3, &mut self.fix);
            out.axpy(1.0, &self.fix);
        }
    }

    /// Residuals of the (homogeneous) linear equations at the current iterate:
    /// `r_y = Eᵀν + Mᵀz − cτ`, `r_ν = E y − eτ`, `r_z = M y − fτ − s`, `r_τ = cᵀy − eᵀν − fᵀz + κ`.
    /// Returns `(cᵀy, eᵀν + fᵀz)` for the convergence test.
    fn residuals(&mut self) -> (f64, f64) {
        let d = &self.data;
        let tau = self.tau;
        d.apply(
            &self.y,
            &self.nu,
            &self.z,
            &mut self.ry,
            &mut self.rnu,
            &mut self.rz,
        );
        // c: 1 on the epigraphs, w on the slacks.
        self.ry.ta.iter_mut().for_each(|v| *v -= tau);
        self.ry.ts.iter_mut().for_each(|v| {
            v[0] -= tau;
            v[1] -= tau
        });
        let wt = d.w * tau;
        self.ry.sg.iter_mut().for_each(|v| *v -= wt);
        for (r, e) in self.rnu.iter_mut().zip(&d.e) {
            r[0] -= e[0] * tau;
            r[1] -= e[1] * tau;
        }
        // f: (lo, −hi), 0, h, (h, 0), (0, 0, 0) and (0, W_b r).
        let rz = &mut self.rz;
        let s = &self.s;
        for k in 0..d.n {
            let q = &mut rz.bx[k];
            q[0] -= d.lo[k] * tau + s.bx[k][0];
            q[1] -= -d.hi[k] * tau + s.bx[k][1];
        }
        for (q, sv) in rz.ab.iter_mut().zip(&s.ab) {
            q[0] -= sv[0];
            q[1] -= sv[1];
        }
        for ((q, sv), c) in rz.hd.iter_mut().zip(&s.hd).zip(&d.hard) {
            *q -= c.h * tau + sv;
        }
        for ((q, sv), c) in rz.sf.iter_mut().zip(&s.sf).zip(&d.soft) {
            q[0] -= c.h * tau + sv[0];
            q[1] -= sv[1];
        }
        for (m, wr) in d.wr.iter().enumerate() {
            let sa = &s.sc[2 * m];
            let qa = &mut rz.sc[2 * m];
            qa[0] -= sa[0];
            qa[1] -= sa[1];
            qa[2] -= sa[2];
            let sb = &s.sc[2 * m + 1];
            let qb = &mut rz.sc[2 * m + 1];
            qb[0] -= sb[0];
            qb[1] -= wr[0] * tau + sb[1];
            qb[2] -= wr[1] * tau + sb[2];
        }
        let (cy, bz) = self.objectives();
        self.rtau = cy - bz + self.kappa;
        (cy, bz)
    }

    /// `(cᵀy, eᵀν + fᵀz)` at the current iterate.
    fn objectives(&self) -> (f64, f64) {
        let d = &self.data;
        (d.dot_c(&self.y), d.dot_e(&self.nu) + d.dot_f(&self.z))
    }

    /// Holds the residuals and the linear right-hand sides at zero (feasible phase).
    fn clear_residuals(&mut self) {
        self.ry.set_zero();
        self.r1.set_zero();
        self.rnu.fill([0.0; 2]);
        self.r2.fill([0.0; 2]);
        self.rz.set_zero();
        self.rtau = 0.0;
    }

    /// Convergence measures, from the residuals and the `(cᵀy, eᵀν + fᵀz)` that
    /// [`Self::residuals`] returns.
    fn info(&mut self, (cy, bz): (f64, f64)) -> Info {
        let d = &self.data;
        let ti = 1.0 / self.tau;
        let pcost = cy * ti + d.constant;
        let dcost = bz * ti + d.constant;
        let gap_abs = (cy - bz).abs() * ti;
        let gap_rel = gap_abs / pcost.abs().min(dcost.abs()).max(1.0);
        let (res_p, res_d) = if self.feasible_phase {
            (0.0, 0.0)
        } else {
            (
                data::inf_norm_v2(&self.rnu).max(self.rz.inf_norm()) * ti
                    / (1.0 + d.norm_e.max(d.norm_f)),
                self.ry.inf_norm() * ti / (1.0 + d.norm_c),
            )
        };
        let ktratio = self.kappa * ti;
        // Farkas certificate: Eᵀν + Mᵀz ≈ 0 with z ∈ K* and eᵀν + fᵀz > 0.
        let mut infeasible = false;
        if self.hsde && bz > 0.0 && ktratio > 1.0 {
            let scale = data::inf_norm_v2(&self.nu)
                .max(self.z.inf_norm())
                .max(1e-300);
            // Eᵀν + Mᵀz = r_y + cτ
            d.fill_c(&mut self.ty);
            self.ty.scale(self.tau);
            self.ty.axpy(1.0, &self.ry);
            let rp = self.ty.inf_norm();
            infeasible = bz / scale > self.settings.tol_infeas_abs
                && rp / scale < self.settings.tol_infeas_rel * (bz / scale);
        }
        Info {
            gap_abs,
            gap_rel,
            res_p,
            res_d,
            ktratio,
            infeasible,
        }
    }

    fn is_solved(i: &Info, gap: (f64, f64), feas: f64) -> bool {
        (i.gap_abs < gap.0 || i.gap_rel < gap.1)
            && i.res_p < feas
            && i.res_d < feas
            && i.ktratio <= 1.0
    }

    /// NT scalings (and λ for the SOCs: on a nonnegative row λ² = s z is all that is needed)
    /// for the current (s, z). False if a point left the interior.
    fn update_scaling(&mut self) -> bool {
        fn nn2(s: &[Vec2], z: &[Vec2], g: &mut [Vec2], w: &mut [Vec2]) -> bool {
            let mut ok = true;
            for (((s, z), g), w) in s.iter().zip(z).zip(g.iter_mut()).zip(w.iter_mut()) {
                ok &= s[0] > 0.0 && s[1] > 0.0 && z[0] > 0.0 && z[1] > 0.0;
                let i = [1.0 / (s[0] * z[0]), 1.0 / (s[1] * z[1])];
                *g = [z[0] * z[0] * i[0], z[1] * z[1] * i[1]];
                *w = [s[0] * s[0] * i[0], s[1] * s[1] * i[1]];
            }
            ok
        }
        let (s, z, sc, lam) = (&self.s, &self.z, &mut self.sc, &mut self.lam);
        let mut ok = nn2(&s.bx, &z.bx, &mut sc.gbx, &mut sc.wbx);
        ok &= nn2(&s.ab, &z.ab, &mut sc.gab, &mut sc.wab);
        ok &= nn2(&s.sf, &z.sf, &mut sc.gsf, &mut sc.wsf);
        for (((s, z), g), w) in s.hd.iter().zip(&z.hd).zip(&mut sc.ghd).zip(&mut sc.whd) {
            ok &= *s > 0.0 && *z > 0.0;
            *g = z / s;
            *w = s / z;
        }
        for (((s, z), w), l) in s.sc.iter().zip(&z.sc).zip(&mut sc.soc).zip(&mut lam.sc) {
            match SocScaling::compute(s, z) {
                Some((ww, ll)) => {
                    *w = ww;
                    *l = ll;
                }
                None => ok = false,
            }
        }
        ok
    }

    /// The slack direction. In the plain mode `ds = M dy + factor·r_z`: the linearised primal
    /// equations hold to rounding, whatever accuracy the KKT solve lost in the W²-scaled rows
    /// (that error then only perturbs the linearised complementarity, which the next iteration
    /// recomputes from the new point anyway). The embedding keeps the complementarity form
    /// (its primal rows also carry the τ column).
    fn recover_ds(&mut self, factor: f64) {
        if !self.hsde {
            self.data.mul_m(&self.d2.y, &mut self.ds);
            if !self.feasible_phase {
                self.ds.axpy(factor, &self.rz);
            }
            return;
        }
        self.recover_ds_complementarity(factor);
    }

    /// `ds = r3 + factor·r_z − W² dz` (the linearised complementarity `W(λ\dsv) − W²dz`).
    fn recover_ds_complementarity(&mut self, factor: f64) {
        let (r3, rz, dz, sc) = (&self.r3, &self.rz, &self.d2.z, &self.sc);
        let ds = &mut self.ds;
        fn nn2(r3: &[Vec2], rz: &[Vec2], dz: &[Vec2], w: &[Vec2], f: f64, out: &mut [Vec2]) {
            for ((((o, r), q), dz), w) in out.iter_mut().zip(r3).zip(rz).zip(dz).zip(w) {
                *o = [
                    r[0] + f * q[0] - dz[0] * w[0],
                    r[1] + f * q[1] - dz[1] * w[1],
                ];
            }
        }
        nn2(&r3.bx, &rz.bx, &dz.bx, &sc.wbx, factor, &mut ds.bx);
        nn2(&r3.ab, &rz.ab, &dz.ab, &sc.wab, factor, &mut ds.ab);
        nn2(&r3.sf, &rz.sf, &dz.sf, &sc.wsf, factor, &mut ds.sf);
        for ((((o, r), q), dz), w) in ds
            .hd
            .iter_mut()
            .zip(&r3.hd)
            .zip(&rz.hd)
            .zip(&dz.hd)
            .zip(&sc.whd)
        {
            *o = r + factor * q - dz * w;
        }
        for ((((o, r), q), dz), w) in ds
            .sc
            .iter_mut()
            .zip(&r3.sc)
            .zip(&rz.sc)
            .zip(&dz.sc)
            .zip(&sc.soc)
        {
            let w2 = w.apply_w2(dz);
            *o = [
                r[0] + factor * q[0] - w2[0],
                r[1] + factor * q[1] - w2[1],
                r[2] + factor * q[2] - w2[2],
            ];
        }
    }

    /// `min(cap, largest step keeping s, z (and τ, κ) in their cones)`.
    fn step_length(&self, dtau: f64, dkappa: f64, cap: f64) -> f64 {
        fn flat(v: &[Vec2]) -> &[f64] {
            v.as_flattened()
        }
        let (s, z, ds, dz) = (&self.s, &self.z, &self.ds, &self.d2.z);
        let mut a = cap;
        a = nn_step_length(flat(&s.bx), flat(&ds.bx), a);
        a = nn_step_length(flat(&z.bx), flat(&dz.bx), a);
        a = nn_step_length(flat(&s.ab), flat(&ds.ab), a);
        a = nn_step_length(flat(&z.ab), flat(&dz.ab), a);
        a = nn_step_length(flat(&s.sf), flat(&ds.sf), a);
        a = nn_step_length(flat(&z.sf), flat(&dz.sf), a);
        a = nn_step_length(&s.hd, &ds.hd, a);
        a = nn_step_length(&z.hd, &dz.hd, a);
        for (((s, ds), z), dz) in s.sc.iter().zip(&ds.sc).zip(&z.sc).zip(&dz.sc) {
            a = soc_step_capped(s, ds, a);
            a = soc_step_capped(z, dz, a);
        }
        if dtau < 0.0 {
            a = a.min(-self.tau / dtau);
        }
        if dkappa < 0.0 {
            a = a.min(-self.kappa / dkappa);
        }
        a
    }

    /// Corrector right-hand side: `dsv = −λ∘λ − (W⁻¹ds_a)∘(W dz_a) + σμe` and
    /// `r3 = −(1−σ) r_z + W(λ\dsv)` (W(λ\v) = v/z on a nonnegative row).
    fn corrector_rhs(&mut self, sigma: f64, mu: f64) {
        let smu = sigma * mu;
        let f = 1.0 - sigma;
        let (lam, s, z, ds, dz, rz, sc) = (
            &self.lam, &self.s, &self.z, &self.ds, &self.d2.z, &self.rz, &self.sc,
        );
        let r3 = &mut self.r3;
        // On a nonnegative row λ∘λ = s z.
        #[allow(clippy::too_many_arguments)]
        fn nn2(
            s: &[Vec2],
            z: &[Vec2],
            ds: &[Vec2],
            dz: &[Vec2],
            rz: &[Vec2],
            smu: f64,
            f: f64,
            o: &mut [Vec2],
        ) {
            for (((((o, s), z), ds), dz), rz) in o.iter_mut().zip(s).zip(z).zip(ds).zip(dz).zip(rz)
            {
                for i in 0..2 {
                    let v = -s[i] * z[i] - ds[i] * dz[i] + smu;
                    o[i] = -f * rz[i] + v / z[i];
                }
            }
        }
        nn2(&s.bx, &z.bx, &ds.bx, &dz.bx, &rz.bx, smu, f, &mut r3.bx);
        nn2(&s.ab, &z.ab, &ds.ab, &dz.ab, &rz.ab, smu, f, &mut r3.ab);
        nn2(&s.sf, &z.sf, &ds.sf, &dz.sf, &rz.sf, smu, f, &mut r3.sf);
        for (((((o, s), z), ds), dz), rz) in r3
            .hd
            .iter_mut()
            .zip(&s.hd)
            .zip(&z.hd)
            .zip(&ds.hd)
            .zip(&dz.hd)
            .zip(&rz.hd)
        {
            let v = -s * z - ds * dz + smu;
            *o = -f * rz + v / z;
        }
        for (((((o, l), w), ds), dz), rz) in r3
            .sc
            .iter_mut()
            .zip(&lam.sc)
            .zip(&sc.soc)
            .zip(&ds.sc)
            .zip(&dz.sc)
            .zip(&rz.sc)
        {
            let a = w.apply_winv(ds);
            let b = w.apply_w(dz);
            let corr = soc_prod(&a, &b);
            let ll = soc_prod(l, l);
            let v = [-ll[0] - corr[0] + smu, -ll[1] - corr[1], -ll[2] - corr[2]];
            let wv = w.apply_w(&soc_div_det(l, w.det_lambda, &v));
            *o = [-f * rz[0] + wv[0], -f * rz[1] + wv[1], -f * rz[2] + wv[2]];
        }
    }

    /// The τ-step of the homogeneous model: with d2 solved for the current right-hand side and d1
    /// for (c, e, f), sets d2 += dτ·d1 and returns (dτ, dκ).
    fn tau_step(&mut self, factor: f64, dtau_target: f64, d1_den: f64) -> (f64, f64) {
        let d = &self.data;
        let c2 = d.dot_c(&self.d2.y) - d.dot_e(&self.d2.nu) - d.dot_f(&self.d2.z);
        let den = d1_den - self.kappa / self.tau;
        let dtau = (-factor * self.rtau - dtau_target / self.tau - c2) / den;
        let dkappa = (dtau_target - self.kappa * dtau) / self.tau;
        self.d2.axpy(dtau, &self.d1);
        (dtau, dkappa)
    }

    /// The right-hand side `(−f·r_y, −f·r_ν)` of the linear equations.
    fn linear_rhs(&mut self, f: f64) {
        if self.feasible_phase {
            return;
        }
        self.r1.scaled_from(-f, &self.ry);
        for (r, v) in self.r2.iter_mut().zip(&self.rnu) {
            *r = [-f * v[0], -f * v[1]];
        }
    }

    fn failure(&self, fallback: SolveStatus) -> SolveStatus {
        if self.has_best {
            SolveStatus::AlmostSolved
        } else {
            fallback
        }
    }

    /// Runs the interior-point iterations on the loaded data; the solution's u is left in
    /// `best_u` (status usable) or in y/τ.
    fn iterate(&mut self, warm_u: Option<&[f64]>) -> (SolveStatus, u32) {
        let st = self.settings.clone();
        let tol = (st.tol_gap_abs, st.tol_gap_rel);
        let reduced = (st.reduced_tol_gap, st.reduced_tol_gap);
        self.has_best = false;
        // (Set for the interior-point iterations below; never during a polish's certificate.)
        self.feasible_phase = false;
        let mut polish_steps = 0;
        let warm_tried = warm_u.is_some() && !self.hsde && self.active_set_enabled;
        if let Some(w) = warm_u.filter(|_| warm_tried) {
            let found = self.polish_from_plan(w, Self::polish_budget(st.max_iterations));
            polish_steps = self.active.newton_steps;
            if found {
                self.last_method = Method::WarmPolish;
                return (SolveStatus::Solved, polish_steps);
            }
        }
        self.start(warm_u);
        let deg = self.data.degree() as f64 + if self.hsde { 1.0 } else { 0.0 };
        let mut mu0 = f64::NAN;
        let mut iter = 0u32;
        let mut refine_on = false;
        let mut prev = Info::default();
        let mut du_last = f64::INFINITY;
        let mut du_prev = f64::INFINITY;
        // The next polish attempt: at the start (no warm start was tried), then at `POLISH_GAP`.
        let mut next_polish = Some(if warm_tried {
            POLISH_GAP
        } else {
            f64::INFINITY
        });
        // Feasible phase (plain mode): the structured start satisfies the linear equations to
        // rounding, and every step keeps them (exact Riccati directions, ds = M dy). So once the
        // start is checked, the residuals are held at zero and not evaluated, until the gap
        // nears the stopping test; from then on they are evaluated every iteration, and their
        // (rounding-level) drift is corrected by the right-hand sides and checked by the test.
        let endgame = (tol.0.max(reduced.0), tol.1.max(reduced.1));
        loop {
            let (mu, info) = self.measure(deg, iter == 0, endgame);
            if iter == 0 {
                mu0 = mu;
            }
            if !(mu.is_finite() && info.res_p.is_finite() && info.res_d.is_finite()) {
                return (
                    self.failure(SolveStatus::NumericalError),
                    iter + polish_steps,
                );
            }
            // Input test: the remaining error in u₀ if the last steps keep contracting at the
            // observed rate, and in any case a last step ≤ 10·tol_input.
            let rho = (du_last / du_prev).min(0.99);
            let du_err = du_last * rho / (1.0 - rho);
            if Self::is_solved(&info, tol, st.tol_feas)
                && du_err.max(du_last * 0.1) <= st.tol_input
                && self.hard_ok(st.tol_feas)
            {
                self.save_best();
                return (SolveStatus::Solved, iter + polish_steps);
            }
            if info.infeasible {
                return (SolveStatus::Infeasible, iter + polish_steps);
            }
            if self.polish_if_due(info.gap_rel, &mut next_polish, &mut polish_steps) {
                self.last_method = Method::Polish;
                return (SolveStatus::Solved, iter + polish_steps);
            }
            if Self::is_solved(&info, reduced, st.reduced_tol_feas) {
                self.save_best();
            }
            if iter >= st.max_iterations {
                return (
                    self.failure(SolveStatus::MaxIterations),
                    iter + polish_steps,
                );
            }
            self.last_feasible_iterations += u32::from(self.feasible_phase);
            if !self.update_scaling() || !self.kkt.factor(&self.data, &self.sc) {
                return (
                    self.failure(SolveStatus::NumericalError),
                    iter + polish_steps,
                );
            }
            iter += 1;
            // Exact directions shrink the linear residuals every step; growth means the Riccati
            // solve lost accuracy, so refinement stays on from then on.
            let grew = |now: f64, before: f64| now > 1e-12 && now > 2.0 * before;
            if iter > 1 && (grew(info.res_p, prev.res_p) || grew(info.res_d, prev.res_d)) {
                refine_on = true;
            }
            prev = info;
            // The plain mode needs no refinement: its slack directions satisfy the primal rows
            // exactly (see `recover_ds`), and the rows the Riccati solve leaves inexact are the
            // W²-scaled ones whose error only perturbs the centring (measured: same iteration
            // counts as with refinement, none of its cost).
            let refine = self.hsde && (refine_on || mu < REFINE_FROM * mu0);
            match self.predictor_corrector(mu, refine) {
                Some(du) => {
                    du_prev = du_last;
                    du_last = du;
                }
                None => {
                    return (
                        self.failure(SolveStatus::NumericalError),
                        iter + polish_steps,
                    )
                }
            }
        }
    }

    /// Polishes the iterate (plain mode) when its relative gap `gap_rel` is below the gap of
    /// the `next` attempt, and moves `next` on; adds the Newton steps to `polish_steps`. True
    /// if the polished point was certified.
    fn polish_if_due(
        &mut self,
        gap_rel: f64,
        next: &mut Option<f64>,
        polish_steps: &mut u32,
    ) -> bool {
        let due = next.is_some_and(|gap| gap_rel < gap);
        if self.hsde || !self.active_set_enabled || !due {
            return false;
        }
        let at_start = *next == Some(f64::INFINITY);
        *next = at_start.then_some(POLISH_GAP);
        let left = self.settings.max_iterations.saturating_sub(*polish_steps);
        let found = self.polish(Self::polish_budget(left), at_start);
        *polish_steps += self.active.newton_steps;
        if !found && self.feasible_phase {
            // The refused certificate left the iterate's residuals evaluated.
            self.clear_residuals();
        }
        found
    }

    /// The interior-point start: from the LQ surrogate's inputs, or from the warm start when it
    /// is at least as good (a poor guess would cost more iterations than it saves).
    fn start(&mut self, warm_u: Option<&[f64]>) {
        let mut guess = std::mem::take(&mut self.guess);
        let have_lq = self.kkt.lq_guess(&self.data, &self.reference, &mut guess);
        let use_warm = match warm_u {
            Some(w) => {
                !have_lq || self.guess_cost(w, WARM_MARGIN) <= self.guess_cost(&guess, MARGIN)
            }
            None => false,
        };
        let start = if use_warm {
            warm_u
        } else if have_lq {
            Some(&guess[..])
        } else {
            None
        };
        let (mu0, margin) = if use_warm {
            (WARM_MU0, WARM_MARGIN)
        } else {
            let j = if have_lq {
                self.guess_cost(&guess, MARGIN)
            } else {
                f64::INFINITY
            };
            let mu0 = MU0_PER_COST * j / self.data.degree() as f64;
            (mu0.clamp(MU0_MIN, MU0_MAX), MARGIN)
        };
        self.structured_start(start, mu0, margin);
        self.guess = guess;
        if !self.hsde {
            self.kappa = 0.0;
        }
    }

    /// μ and the convergence measures of the current iterate (barrier degree `deg`). At the
    /// `first` iterate the feasible phase begins if the start is feasible; it ends (and the
    /// residuals are evaluated again) once the gap is below `endgame`.
    fn measure(&mut self, deg: f64, first: bool, endgame: (f64, f64)) -> (f64, Info) {
        let mut objectives = if self.feasible_phase {
            self.objectives()
        } else {
            self.residuals()
        };
        let mu = (self.s.dot(&self.z) + self.tau * self.kappa) / deg;
        let mut info = self.info(objectives);
        if first
            && !self.hsde
            && self.feasible_phase_enabled
            && info.res_p <= FEASIBLE_START
            && info.res_d <= FEASIBLE_START
        {
            self.feasible_phase = true;
            self.clear_residuals();
        }
        if self.feasible_phase && (info.gap_abs < endgame.0 || info.gap_rel < endgame.1) {
            self.feasible_phase = false;
            objectives = self.residuals();
            info = self.info(objectives);
        }
        (mu, info)
    }

    /// One Mehrotra predictor–corrector step from the factorised KKT system: returns the change
    /// of the first input (the one a controller applies), or `None` if the step collapsed.
    fn predictor_corrector(&mut self, mu: f64, refine: bool) -> Option<f64> {
        let mut d1_den = 0.0;
        if self.hsde {
            // Direction of the τ column: K d1 = (c, e, f).
            self.data.fill_c(&mut self.r1);
            self.r2.copy_from_slice(&self.data.e);
            self.data.fill_f(&mut self.r3);
            self.kkt_solve(true, refine);
            let d = &self.data;
            d1_den = d.dot_c(&self.d1.y) - d.dot_e(&self.d1.nu) - d.dot_f(&self.d1.z);
        }

        // Predictor (affine scaling): σ = 0, W(λ\(−λ∘λ)) = −s.
        self.linear_rhs(1.0);
        self.r3.copy_from(&self.s);
        if !self.feasible_phase {
            self.r3.axpy(1.0, &self.rz);
        }
        self.r3.scale(-1.0);
        // Refined too: although it only sets σ and the second-order term, skipping it was
        // measured to cost iterations and accuracy on hard instances.
        self.kkt_solve(false, refine);
        let (dtau_a, dkappa_a) = if self.hsde {
            self.tau_step(1.0, -self.tau * self.kappa, d1_den)
        } else {
            (0.0, 0.0)
        };
        self.recover_ds(1.0);
        let alpha_a = self.step_length(dtau_a, dkappa_a, 1.0);
        let sigma = (1.0 - alpha_a).powi(3).clamp(0.0, 1.0);

        // Corrector.
        self.corrector_rhs(sigma, mu);
        let factor = 1.0 - sigma;
        self.linear_rhs(factor);
        self.kkt_solve(false, refine);
        let (dtau, dkappa) = if self.hsde {
            let target = -self.tau * self.kappa - dtau_a * dkappa_a + sigma * mu;
            self.tau_step(factor, target, d1_den)
        } else {
            (0.0, 0.0)
        };
        self.recover_ds(factor);
        let alpha = (STEP_FRACTION * self.step_length(dtau, dkappa, 1.0 / STEP_FRACTION)).min(1.0);
        if alpha <= 1e-10 || alpha.is_nan() {
            return None;
        }
        let (tau_old, tau_new) = (
            self.tau,
            self.tau + if self.hsde { alpha * dtau } else { 0.0 },
        );
        // Only the first input is applied by a receding-horizon controller; later ones are
        // often poorly determined (flat objective) and would stall the test.
        let (u, du) = (self.y.u[0], self.d2.y.u[0]);
        let du_step = ((u + alpha * du) / tau_new - u / tau_old).abs();
        self.y.axpy(alpha, &self.d2.y);
        for (v, dv) in self.nu.iter_mut().zip(&self.d2.nu) {
            v[0] += alpha * dv[0];
            v[1] += alpha * dv[1];
        }
        self.z.axpy(alpha, &self.d2.z);
        self.s.axpy(alpha, &self.ds);
        if self.hsde {
            self.tau += alpha * dtau;
            self.kappa += alpha * dkappa;
        }
        Some(du_step)
    }

    /// `POLISH_BUDGET` with at most `left` Newton steps. The Newton steps of all attempts count
    /// in the reported iterations and together stay within the iteration limit; the
    /// interior-point iterations have the same limit of their own (a refused polish must not
    /// cut the method that makes the answer certain), so a solve does at most twice the
    /// limit's work.
    fn polish_budget(left: u32) -> Budget {
        Budget {
            newton: POLISH_BUDGET.newton.min(left),
            ..POLISH_BUDGET
        }
    }

    /// Hands the iterate's structure to the active-set Newton method. The |R u| pair is well
    /// scaled (its duals sum to 1), so a row of it binds where its slack is below its dual
    /// (s² < μ_row): both rows bind at the kink u = 0, one row gives the sign of a free input.
    /// Box rows and soft rows are not (their duals carry the scale of the objective), so an input
    /// is taken at a bound when it is within `POLISH_NEAR` of the interval width from it, and a
    /// soft constraint by its dual's share θ = z/w of the slack weight: satisfied below
    /// `POLISH_THETA`, violated above `1 − POLISH_THETA`, tight between. Wrong guesses cost a
    /// Newton step or a round each, or a decline; a wrong point cannot pass the certificate.
    /// At the interior-point start (`at_start`), a reading with every input free carries no
    /// structure (the LQ guess is smooth and nowhere at a kink) and would cost a blocked Newton
    /// step per input to undo, so the inputs whose interval holds the kink start there instead
    /// (the others stay free; without an |R u| term there is no kink and nothing changes).
    /// Measured against the all-free reading: −4 / −3 / −14 % instructions per cold solve
    /// (dry / wet / snow).
    /// True if the polished point was certified (its inputs are then in `best_u`).
    fn polish(&mut self, budget: Budget, at_start: bool) -> bool {
        let d = &self.data;
        let (s, z) = (&self.s, &self.z);
        let bind = |s: f64, z: f64| s < z;
        self.plan.clear();
        self.plan.extend_from_slice(&self.y.u);
        self.plan_inputs.clear();
        for k in 0..d.n {
            let u = self.y.u[k];
            let near = POLISH_NEAR * (d.hi[k] - d.lo[k]);
            let state = if d.has_abs && bind(s.ab[k][0], z.ab[k][0]) && bind(s.ab[k][1], z.ab[k][1])
            {
                InputState::Zero
            } else if s.bx[k][0] < near {
                InputState::Lower
            } else if s.bx[k][1] < near {
                InputState::Upper
            } else if u < 0.0 {
                InputState::Negative
            } else {
                InputState::Positive
            };
            self.plan_inputs.push(state);
        }
        if at_start && d.has_abs && self.plan_inputs.iter().all(|s| s.is_free()) {
            for (k, s) in self.plan_inputs.iter_mut().enumerate() {
                if d.lo[k] < 0.0 && 0.0 < d.hi[k] {
                    *s = InputState::Zero;
                }
            }
        }
        self.plan_soft.clear();
        for zv in &z.sf {
            let theta = zv[0] / d.w;
            self.plan_soft.push(if theta < POLISH_THETA {
                SoftState::Satisfied
            } else if theta > 1.0 - POLISH_THETA {
                SoftState::Violated
            } else {
                SoftState::Tight
            });
        }
        self.run_polish(budget)
    }

    /// Hands the structure of a plan `u` (a warm start) to the active-set method: an input is at
    /// 0 or at a bound within `WARM_AT` of its interval, a soft constraint violated, satisfied
    /// or (within `WARM_TIGHT`) tight by its residual along the rollout. True if the polished
    /// point was certified (its inputs are then in `best_u`).
    fn polish_from_plan(&mut self, u: &[f64], budget: Budget) -> bool {
        let d = &self.data;
        self.plan.clear();
        self.plan_inputs.clear();
        self.plan_x.clear();
        let mut x = [0.0; 2];
        for (k, &uk) in u.iter().enumerate().take(d.n) {
            let (lo, hi) = (d.lo[k], d.hi[k]);
            let v = uk.clamp(lo, hi);
            let at = WARM_AT * (hi - lo);
            self.plan_inputs.push(if v - lo <= at {
                InputState::Lower
            } else if hi - v <= at {
                InputState::Upper
            } else if v.abs() <= at {
                InputState::Zero
            } else if v < 0.0 {
                InputState::Negative
            } else {
                InputState::Positive
            });
            self.plan.push(v);
            x = d.next_state(k, x, v);
            self.plan_x.push(x);
        }
        self.plan_soft.clear();
        for c in &d.soft {
            let res = c.h - dot(c.g, self.plan_x[c.stage - 1]);
            let tight = WARM_TIGHT * (1.0 + c.h.abs());
            self.plan_soft.push(if res > tight {
                SoftState::Violated
            } else if res < -tight {
                SoftState::Satisfied
            } else {
                SoftState::Tight
            });
        }
        self.run_polish(budget)
    }

    /// Runs the active-set method on the structure in `plan*` and certifies its point.
    fn run_polish(&mut self, budget: Budget) -> bool {
        let d = &self.data;
        let res = self
            .active
            .solve(d, &self.plan, &self.plan_inputs, &self.plan_soft, budget);
        if res.is_err() {
            return false;
        }
        // The active set proposes; the interior-point method's own test decides.
        let mut u = std::mem::take(&mut self.plan);
        u.copy_from_slice(self.active.inputs());
        let mut tight = std::mem::take(&mut self.plan_tight);
        self.active.tight_duals(&mut tight);
        let certified = self.certify(&u, &tight);
        if certified {
            self.best_u.copy_from_slice(&u);
            self.has_best = true;
        }
        self.plan = u;
        self.plan_tight = tight;
        certified
    }

    /// Whether the plan rolled out from the current inputs (clamped, as reported) satisfies every
    /// kept hard constraint to `5·tol·(1 + 10⁻³|h|)`: the interior-point residuals alone bound
    /// the violation only relative to the data scale.
    fn hard_ok(&mut self, tol: f64) -> bool {
        let d = &self.data;
        if d.hard.is_empty() {
            return true;
        }
        let ti = 1.0 / self.tau;
        let mut x = [0.0; 2];
        let mut j = 0;
        for m in 1..=d.n {
            let u = (self.y.u[m - 1] * ti).clamp(d.lo[m - 1], d.hi[m - 1]);
            x = d.next_state(m - 1, x, u);
            while j < d.hard.len() && d.hard[j].stage == m {
                let c = &d.hard[j];
                if c.h - dot(c.g, x) > 5.0 * tol * (1.0 + 1e-3 * c.h.abs()) {
                    return false;
                }
                j += 1;
            }
        }
        true
    }

    fn save_best(&mut self) {
        let ti = 1.0 / self.tau;
        for (b, u) in self.best_u.iter_mut().zip(&self.y.u) {
            *b = u * ti;
        }
        self.has_best = true;
    }

    /// Solves a validated problem; returns (status, iterations).
    fn solve_valid(
        &mut self,
        p: &HorizonProblem,
        warm: Option<&HorizonSolution>,
    ) -> (SolveStatus, u32) {
        self.last_method = Method::Inspection;
        self.last_feasible_iterations = 0;
        if p.u_lo.iter().zip(&p.u_hi).any(|(lo, hi)| lo > hi) {
            return (SolveStatus::Infeasible, 0);
        }
        if !self.pre.run(p, self.presolve_enabled) {
            return (SolveStatus::Infeasible, 0);
        }
        self.data.load(p, &self.pre.keep_hard, &self.pre.keep_soft);
        self.reference.clear();
        self.reference.extend_from_slice(&p.reference);
        self.resize();
        self.last_refinements = 0;
        // Degenerate boxes have no strictly feasible point: use the embedding there too.
        let degenerate = p
            .u_lo
            .iter()
            .zip(&p.u_hi)
            .any(|(lo, hi)| hi - lo <= 1e-9 * (1.0 + lo.abs().max(hi.abs())));
        self.hsde = self.force_homogeneous || !self.data.hard.is_empty() || degenerate;
        let warm_u = match warm {
            Some(w)
                if self.settings.warm_start
                    && w.u.len() == p.horizon
                    && w.u.iter().all(|v| v.is_finite()) =>
            {
                Some(w.u.as_slice())
            }
            _ => None,
        };
        self.last_method = Method::InteriorPoint;
        self.iterate(warm_u)
    }
}

impl HorizonSolver for FastSolver {
    fn solve(
        &mut self,
        problem: &HorizonProblem,
        warm_start: Option<&HorizonSolution>,
    ) -> HorizonSolution {
        if validate(problem).is_err() {
            return invalid_solution(problem);
        }
        let (status, iters) = self.solve_valid(problem, warm_start);
        let raw = if status.is_usable() {
            Some(&self.best_u[..])
        } else if status == SolveStatus::MaxIterations && self.tau > 0.0 {
            // Not converged: the current iterate is still the best finite guess we have.
            let ti = 1.0 / self.tau;
            for (b, u) in self.best_u.iter_mut().zip(&self.y.u) {
                *b = u * ti;
            }
            Some(&self.best_u[..])
        } else {
            None
        };
        finish(problem, raw, status, iters, self.settings.reduced_tol_feas)
    }

    fn backend(&self) -> Backend {
        Backend::Fast
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instances::typical;

    /// Loads `p` and builds the interior-point start from `guess` as `solve_valid` does.
    fn started(p: &HorizonProblem, guess: &[f64]) -> FastSolver {
        let mut s = FastSolver::new(SolverSettings::for_backend(Backend::Fast));
        assert!(s.pre.run(p, true));
        s.data.load(p, &s.pre.keep_hard, &s.pre.keep_soft);
        s.reference.clear();
        s.reference.extend_from_slice(&p.reference);
        s.resize();
        s.structured_start(Some(guess), MU0_MAX, MARGIN);
        s
    }

    #[test]
    fn an_all_free_start_is_handed_over_at_the_kinks() {
        let budget = FastSolver::polish_budget(200);
        for seed in 0..10 {
            let p = typical(seed, 40);
            // Every input well inside its interval and far from the kink: the start reads
            // every input free.
            let guess: Vec<f64> = (0..p.horizon)
                .map(|k| 0.5 * p.u_lo[k].min(-1e-3).max(p.u_lo[k] * 0.5))
                .collect();
            let mut s = started(&p, &guess);
            if !s.data.has_abs {
                continue;
            }
            s.polish(budget, false);
            assert!(
                s.plan_inputs.iter().all(|i| i.is_free()),
                "seed {seed}: the reading was not all free"
            );
            let mut s = started(&p, &guess);
            s.polish(budget, true);
            for (k, i) in s.plan_inputs.iter().enumerate() {
                let kink = s.data.lo[k] < 0.0 && 0.0 < s.data.hi[k];
                assert_eq!(
                    *i == InputState::Zero,
                    kink,
                    "seed {seed}, input {k}: {i:?}"
                );
            }
        }
    }
}
