//! The structure-exploiting backend: a homogeneous self-dual primal-dual interior-point method
//! (Mehrotra predictor–corrector, Nesterov–Todd scaling) on the conic form of [`data`].
//!
//! The homogeneous embedding costs one extra KKT back-solve per iteration and buys robust
//! infeasibility certificates (κ/τ → ∞ with a Farkas vector), which the hard state constraints
//! need. Per iteration: one Riccati factorisation and three O(n) solves ([`kkt`]).
//! All buffers live in the solver and are only resized when the problem structure grows.

pub mod cones;
pub mod data;
mod init;
pub mod kkt;
pub mod presolve;

use self::cones::{
    get3, nn_step_length, set3, soc_div, soc_min_eig, soc_prod, soc_step_length, SocScaling,
};
use self::data::{dot, inf_norm, Data};
use self::kkt::{kkt_residual, Kkt, Scaling};
use self::presolve::Presolve;
use super::{
    finish, invalid_solution, validate, Backend, HorizonProblem, HorizonSolution, HorizonSolver,
    SolveStatus, SolverSettings,
};

/// Fraction of the step to the cone boundary that is taken.
const STEP_FRACTION: f64 = 0.99;
/// Extra refinement of a KKT solve happens when its relative residual exceeds this.
const REFINE_TOL: f64 = 1e-12;
const MAX_REFINE: usize = 2;

/// One KKT solution (y, ν, z blocks).
#[derive(Debug, Default)]
struct Dir {
    y: Vec<f64>,
    nu: Vec<f64>,
    z: Vec<f64>,
}

impl Dir {
    fn resize(&mut self, ny: usize, ne: usize, nc: usize) {
        self.y.resize(ny, 0.0);
        self.nu.resize(ne, 0.0);
        self.z.resize(nc, 0.0);
    }
}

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

/// The fast backend. See the module documentation.
#[derive(Debug, Default)]
pub struct FastSolver {
    settings: SolverSettings,
    /// Enables the reachable-set presolve (on by default; off only to test that it is exact).
    pub presolve_enabled: bool,
    data: Data,
    pre: Presolve,
    kkt: Kkt,
    sc: Scaling,
    // iterate
    y: Vec<f64>,
    nu: Vec<f64>,
    z: Vec<f64>,
    s: Vec<f64>,
    tau: f64,
    kappa: f64,
    // residuals
    ry: Vec<f64>,
    rnu: Vec<f64>,
    rz: Vec<f64>,
    rtau: f64,
    // directions and scratch
    d1: Dir,
    d2: Dir,
    ds: Vec<f64>,
    lambda: Vec<f64>,
    dsv: Vec<f64>,
    rhs1: Vec<f64>,
    rhs2: Vec<f64>,
    rhs3: Vec<f64>,
    f1: Vec<f64>,
    f2: Vec<f64>,
    f3: Vec<f64>,
    fix: Dir,
    tmp: Vec<f64>,
    guess: Vec<f64>,
    reference: Vec<[f64; 2]>,
    /// Statistics of the last solve (for tests and benchmarks).
    pub last_refinements: u32,
}

impl FastSolver {
    pub fn new(settings: SolverSettings) -> Self {
        FastSolver {
            settings,
            presolve_enabled: true,
            ..Default::default()
        }
    }

    pub fn settings(&self) -> &SolverSettings {
        &self.settings
    }

    fn resize(&mut self) {
        let l = self.data.lay;
        let (ny, ne, nc) = (l.ny, 2 * l.n, l.nc);
        self.kkt.resize(&self.data);
        self.sc.resize(l.nn, l.nsoc());
        for v in [&mut self.y, &mut self.ry, &mut self.rhs1, &mut self.f1] {
            v.resize(ny, 0.0);
        }
        for v in [&mut self.nu, &mut self.rnu, &mut self.rhs2, &mut self.f2] {
            v.resize(ne, 0.0);
        }
        for v in [
            &mut self.z,
            &mut self.s,
            &mut self.rz,
            &mut self.ds,
            &mut self.lambda,
            &mut self.dsv,
            &mut self.rhs3,
            &mut self.f3,
            &mut self.tmp,
        ] {
            v.resize(nc, 0.0);
        }
        self.d1.resize(ny, ne, nc);
        self.d2.resize(ny, ne, nc);
        self.fix.resize(ny, ne, nc);
    }

    /// Solves the KKT system for (rhs1, rhs2, rhs3) into `out`, refining against the full
    /// system when the Riccati solve lost accuracy (large scaling ratios near the optimum).
    fn kkt_solve(&mut self, into_d1: bool) {
        let out = if into_d1 { &mut self.d1 } else { &mut self.d2 };
        self.kkt.solve(
            &self.data,
            &self.sc,
            &self.rhs1,
            &self.rhs2,
            &self.rhs3,
            &mut out.y,
            &mut out.nu,
            &mut out.z,
        );
        let scale = 1.0
            + inf_norm(&self.rhs1)
                .max(inf_norm(&self.rhs2))
                .max(inf_norm(&self.rhs3));
        for _ in 0..MAX_REFINE {
            kkt_residual(
                &self.data,
                &self.sc,
                (&self.rhs1, &self.rhs2, &self.rhs3),
                (&out.y, &out.nu, &out.z),
                &mut self.f1,
                &mut self.f2,
                &mut self.f3,
                &mut self.tmp,
            );
            let err = inf_norm(&self.f1)
                .max(inf_norm(&self.f2))
                .max(inf_norm(&self.f3));
            if std::env::var("HH_DEBUG2").is_ok() {
                let l = self.data.lay;
                let f1 = &self.f1;
                eprintln!("   res u {:.1e} x {:.1e} aux {:.1e} | e {:.1e} | nn {:.1e} soc {:.1e} | scale {:.1e}",
                    inf_norm(&f1[..l.n]), inf_norm(&f1[l.n..l.y_tabs]), inf_norm(&f1[l.y_tabs..]), inf_norm(&self.f2), inf_norm(&self.f3[..l.nn]), inf_norm(&self.f3[l.nn..]), scale);
            }
            if !(err > REFINE_TOL * scale) {
                break;
            }
            self.last_refinements += 1;
            self.kkt.solve(
                &self.data,
                &self.sc,
                &self.f1,
                &self.f2,
                &self.f3,
                &mut self.fix.y,
                &mut self.fix.nu,
                &mut self.fix.z,
            );
            for (a, b) in out.y.iter_mut().zip(&self.fix.y) {
                *a += b;
            }
            for (a, b) in out.nu.iter_mut().zip(&self.fix.nu) {
                *a += b;
            }
            for (a, b) in out.z.iter_mut().zip(&self.fix.z) {
                *a += b;
            }
        }
    }

    /// Moves a cone vector into the interior: if its smallest eigenvalue is below 1, shift all
    /// cones by the deficit (the Clarabel/ECOS rule).
    fn shift_into_cone(v: &mut [f64], nn: usize) {
        let mut min_eig = f64::INFINITY;
        for &x in &v[..nn] {
            min_eig = min_eig.min(x);
        }
        for c in (nn..v.len()).step_by(3) {
            min_eig = min_eig.min(soc_min_eig(&get3(v, c)));
        }
        if min_eig < 1.0 {
            let shift = 1.0 - min_eig;
            for x in &mut v[..nn] {
                *x += shift;
            }
            for c in (nn..v.len()).step_by(3) {
                v[c] += shift;
            }
        }
    }

    /// The standard initial point: least-squares primal and dual points from the KKT system with
    /// identity scaling, shifted into the cone interior.
    fn initial_point(&mut self) -> bool {
        let l = self.data.lay;
        self.sc.set_identity();
        if !self.kkt.factor(&self.data, &self.sc) {
            return false;
        }
        // Primal: min ‖M y − f‖ s.t. E y = e.
        self.rhs1.fill(0.0);
        self.rhs2.copy_from_slice(&self.data.e);
        self.rhs3.copy_from_slice(&self.data.fv);
        self.kkt_solve(true);
        self.y.copy_from_slice(&self.d1.y);
        for (s, z) in self.s.iter_mut().zip(&self.d1.z) {
            *s = -z;
        }
        // Dual: min ‖z‖ s.t. Eᵀν + Mᵀz = c.
        self.data.fill_c(&mut self.rhs1);
        self.rhs2.fill(0.0);
        self.rhs3.fill(0.0);
        self.kkt_solve(true);
        self.nu.copy_from_slice(&self.d1.nu);
        self.z.copy_from_slice(&self.d1.z);
        Self::shift_into_cone(&mut self.s, l.nn);
        Self::shift_into_cone(&mut self.z, l.nn);
        self.tau = 1.0;
        self.kappa = 1.0;
        true
    }

    fn residuals(&mut self) {
        let d = &self.data;
        let l = d.lay;
        // r_y = Eᵀν + Mᵀz − cτ
        d.mul_et(&self.nu, &mut self.ry);
        d.mul_mt(&self.z, &mut self.tmp[..l.ny]);
        for i in 0..l.ny {
            self.ry[i] += self.tmp[i];
        }
        d.add_c(-self.tau, &mut self.ry);
        // r_ν = E y − eτ
        d.mul_e(&self.y, &mut self.rnu);
        for (r, e) in self.rnu.iter_mut().zip(&d.e) {
            *r -= e * self.tau;
        }
        // r_z = M y − fτ − s
        d.mul_m(&self.y, &mut self.rz);
        for i in 0..l.nc {
            self.rz[i] -= d.fv[i] * self.tau + self.s[i];
        }
        // r_τ = cᵀy − eᵀν − fᵀz + κ
        self.rtau = d.dot_c(&self.y) - dot(&d.e, &self.nu) - dot(&d.fv, &self.z) + self.kappa;
    }

    fn info(&self) -> Info {
        let d = &self.data;
        let l = d.lay;
        let ti = 1.0 / self.tau;
        let cy = d.dot_c(&self.y);
        let bz = dot(&d.e, &self.nu) + dot(&d.fv, &self.z);
        let pcost = cy * ti + d.constant;
        let dcost = bz * ti + d.constant;
        let gap_abs = (cy - bz).abs() * ti;
        let gap_rel = gap_abs / pcost.abs().min(dcost.abs()).max(1.0);
        let res_p =
            inf_norm(&self.rnu).max(inf_norm(&self.rz)) * ti / (1.0 + d.norm_e.max(d.norm_f));
        let res_d = inf_norm(&self.ry) * ti / (1.0 + d.norm_c);
        let ktratio = self.kappa * ti;
        // Farkas certificate: Eᵀν + Mᵀz ≈ 0, z ∈ K*, eᵀν + fᵀz > 0.
        let mut infeasible = false;
        if bz > 0.0 && ktratio > 1.0 {
            let scale = inf_norm(&self.nu).max(inf_norm(&self.z)).max(1e-300);
            let mut r: f64 = 0.0;
            for i in 0..l.ny {
                r = r.max(self.ry[i].abs());
            }
            // r_y + cτ = Eᵀν + Mᵀz; cτ is tiny when κ/τ is large, include it exactly.
            let mut rp: f64 = 0.0;
            for i in 0..l.ny {
                let ci = if i < l.y_tabs {
                    0.0
                } else if i < l.y_sig {
                    1.0
                } else {
                    d.slack_weight
                };
                rp = rp.max((self.ry[i] + ci * self.tau).abs());
            }
            let _ = r;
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

    fn is_solved(&self, i: &Info, gap_abs: f64, gap_rel: f64, feas: f64) -> bool {
        (i.gap_abs < gap_abs || i.gap_rel < gap_rel)
            && i.res_p < feas
            && i.res_d < feas
            && i.ktratio <= 1.0
    }

    /// NT scalings and λ for the current (s, z). False if a point left the interior.
    fn update_scaling(&mut self) -> bool {
        let l = self.data.lay;
        for i in 0..l.nn {
            let (s, z) = (self.s[i], self.z[i]);
            if !(s > 0.0 && z > 0.0) {
                return false;
            }
            self.sc.nn_g[i] = z / s;
            self.lambda[i] = (s * z).sqrt();
        }
        for c in 0..l.nsoc() {
            let i = l.nn + 3 * c;
            match SocScaling::compute(&get3(&self.s, i), &get3(&self.z, i)) {
                Some((w, lam)) => {
                    self.sc.soc[c] = w;
                    set3(&mut self.lambda, i, lam);
                }
                None => return false,
            }
        }
        true
    }

    /// `rhs3 = −(1−σ)·r_z + W(λ \ dsv)` where `dsv` holds the complementarity target.
    fn set_rhs3(&mut self, factor: f64) {
        let l = self.data.lay;
        for i in 0..l.nn {
            // W(λ\v) = v / z for a nonnegative row.
            self.rhs3[i] = -factor * self.rz[i] + self.dsv[i] / self.z[i];
        }
        for c in 0..l.nsoc() {
            let i = l.nn + 3 * c;
            let u = soc_div(&get3(&self.lambda, i), &get3(&self.dsv, i));
            let w = self.sc.soc[c].apply_w(&u);
            set3(
                &mut self.rhs3,
                i,
                [
                    -factor * self.rz[i] + w[0],
                    -factor * self.rz[i + 1] + w[1],
                    -factor * self.rz[i + 2] + w[2],
                ],
            );
        }
    }

    /// Combines d2 + dτ·d1 for the τ-step of the homogeneous model and returns (dτ, dκ);
    /// `ds` is recovered from the linearised complementarity: `ds = W(λ\dsv) − W² dz`.
    fn combine(&mut self, factor: f64, dtau_target: f64, d1_den: f64) -> (f64, f64) {
        let d = &self.data;
        let l = d.lay;
        let c2 = d.dot_c(&self.d2.y) - dot(&d.e, &self.d2.nu) - dot(&d.fv, &self.d2.z);
        let den = d1_den - self.kappa / self.tau;
        let dtau = (-factor * self.rtau - dtau_target / self.tau - c2) / den;
        let dkappa = (dtau_target - self.kappa * dtau) / self.tau;
        for (a, b) in self.d2.y.iter_mut().zip(&self.d1.y) {
            *a += dtau * b;
        }
        for (a, b) in self.d2.nu.iter_mut().zip(&self.d1.nu) {
            *a += dtau * b;
        }
        for (a, b) in self.d2.z.iter_mut().zip(&self.d1.z) {
            *a += dtau * b;
        }
        // ds = W(λ\dsv) − W²dz = (rhs3 + (1−σ) r_z) − W² dz
        self.sc.apply_w2(&self.d2.z, &mut self.ds);
        for i in 0..l.nc {
            self.ds[i] = self.rhs3[i] + factor * self.rz[i] - self.ds[i];
        }
        (dtau, dkappa)
    }

    fn step_length(&self, dtau: f64, dkappa: f64) -> f64 {
        let l = self.data.lay;
        let nn = l.nn;
        let mut a = nn_step_length(&self.s[..nn], &self.ds[..nn])
            .min(nn_step_length(&self.z[..nn], &self.d2.z[..nn]));
        for c in 0..l.nsoc() {
            let i = nn + 3 * c;
            a = a
                .min(soc_step_length(&get3(&self.s, i), &get3(&self.ds, i)))
                .min(soc_step_length(&get3(&self.z, i), &get3(&self.d2.z, i)));
        }
        if dtau < 0.0 {
            a = a.min(-self.tau / dtau);
        }
        if dkappa < 0.0 {
            a = a.min(-self.kappa / dkappa);
        }
        a
    }

    /// Runs the interior-point iterations on the loaded data.
    fn iterate(&mut self) -> (SolveStatus, u32) {
        let st = self.settings.clone();
        if std::env::var("HH_INIT").map(|v| v == "ls").unwrap_or(false) {
            if !self.initial_point() {
                return (SolveStatus::NumericalError, 0);
            }
        } else {
            let mu0: f64 = std::env::var("HH_MU0")
                .ok()
                .and_then(|v| v.parse().ok())
                .unwrap_or(1.0);
            let mut guess = std::mem::take(&mut self.guess);
            guess.resize(self.data.lay.n, 0.0);
            let use_lq = std::env::var("HH_NOLQ").is_err()
                && self.kkt.lq_guess(&self.data, &self.reference, &mut guess);
            self.structured_start(if use_lq { Some(&guess) } else { None }, mu0);
            self.guess = guess;
        }
        let l = self.data.lay;
        let deg = l.degree() as f64 + 1.0;
        let mut iter = 0u32;
        loop {
            self.residuals();
            let mu = (dot(&self.s, &self.z) + self.tau * self.kappa) / deg;
            let info = self.info();
            if std::env::var("HH_DEBUG").is_ok() {
                eprintln!("it {iter:2} mu {mu:.3e} gap {:.2e}/{:.2e} rp {:.2e} rd {:.2e} kt {:.2e} tau {:.2e} ref {}", info.gap_abs, info.gap_rel, info.res_p, info.res_d, info.ktratio, self.tau, self.last_refinements);
            }
            if !(mu.is_finite() && info.res_p.is_finite() && info.res_d.is_finite()) {
                return (SolveStatus::NumericalError, iter);
            }
            if self.is_solved(&info, st.tol_gap_abs, st.tol_gap_rel, st.tol_feas) {
                return (SolveStatus::Solved, iter);
            }
            if info.infeasible {
                return (SolveStatus::Infeasible, iter);
            }
            let almost = |s: &Self| {
                s.is_solved(
                    &info,
                    st.reduced_tol_gap,
                    st.reduced_tol_gap,
                    st.reduced_tol_feas,
                )
            };
            if iter >= st.max_iterations {
                let status = if almost(self) {
                    SolveStatus::AlmostSolved
                } else {
                    SolveStatus::MaxIterations
                };
                return (status, iter);
            }
            if !self.update_scaling() || !self.kkt.factor(&self.data, &self.sc) {
                let status = if almost(self) {
                    SolveStatus::AlmostSolved
                } else {
                    SolveStatus::NumericalError
                };
                return (status, iter);
            }
            iter += 1;

            // Direction for the τ column: K d1 = (c, e, f).
            self.data.fill_c(&mut self.rhs1);
            self.rhs2.copy_from_slice(&self.data.e);
            self.rhs3.copy_from_slice(&self.data.fv);
            self.kkt_solve(true);
            let d = &self.data;
            let d1_den = d.dot_c(&self.d1.y) - dot(&d.e, &self.d1.nu) - dot(&d.fv, &self.d1.z);

            // Predictor (affine scaling): σ = 0, dsv = −λ∘λ.
            for i in 0..l.nn {
                self.dsv[i] = -self.lambda[i] * self.lambda[i];
            }
            for c in 0..l.nsoc() {
                let i = l.nn + 3 * c;
                let lam = get3(&self.lambda, i);
                let p = soc_prod(&lam, &lam);
                set3(&mut self.dsv, i, [-p[0], -p[1], -p[2]]);
            }
            for (r, v) in self.rhs1.iter_mut().zip(&self.ry) {
                *r = -v;
            }
            for (r, v) in self.rhs2.iter_mut().zip(&self.rnu) {
                *r = -v;
            }
            self.set_rhs3(1.0);
            self.kkt_solve(false);
            let tk = -self.tau * self.kappa;
            let (dtau_a, dkappa_a) = self.combine(1.0, tk, d1_den);
            let alpha_a = self.step_length(dtau_a, dkappa_a).min(1.0);
            let sigma = (1.0 - alpha_a).powi(3).clamp(0.0, 1.0);

            // Corrector: dsv = −λ∘λ − (W⁻¹ds_a)∘(W dz_a) + σμe.
            let smu = sigma * mu;
            for i in 0..l.nn {
                self.dsv[i] = -self.lambda[i] * self.lambda[i] - self.ds[i] * self.d2.z[i] + smu;
            }
            for c in 0..l.nsoc() {
                let i = l.nn + 3 * c;
                let sc = &self.sc.soc[c];
                let a = sc.apply_winv(&get3(&self.ds, i));
                let b = sc.apply_w(&get3(&self.d2.z, i));
                let corr = soc_prod(&a, &b);
                let lam = get3(&self.lambda, i);
                let p = soc_prod(&lam, &lam);
                set3(
                    &mut self.dsv,
                    i,
                    [-p[0] - corr[0] + smu, -p[1] - corr[1], -p[2] - corr[2]],
                );
            }
            let tk = -self.tau * self.kappa - dtau_a * dkappa_a + smu;
            let factor = 1.0 - sigma;
            for (r, v) in self.rhs1.iter_mut().zip(&self.ry) {
                *r = -factor * v;
            }
            for (r, v) in self.rhs2.iter_mut().zip(&self.rnu) {
                *r = -factor * v;
            }
            self.set_rhs3(factor);
            self.kkt_solve(false);
            let (dtau, dkappa) = self.combine(factor, tk, d1_den);
            let alpha = (STEP_FRACTION * self.step_length(dtau, dkappa)).min(1.0);
            if std::env::var("HH_DEBUG").is_ok() {
                self.blocking();
                eprintln!("     alpha_a {alpha_a:.3e} sigma {sigma:.3e} alpha {alpha:.3e}");
            }
            if !(alpha > 1e-10) {
                let status = if almost(self) {
                    SolveStatus::AlmostSolved
                } else {
                    SolveStatus::NumericalError
                };
                return (status, iter);
            }
            for (a, b) in self.y.iter_mut().zip(&self.d2.y) {
                *a += alpha * b;
            }
            for (a, b) in self.nu.iter_mut().zip(&self.d2.nu) {
                *a += alpha * b;
            }
            for (a, b) in self.z.iter_mut().zip(&self.d2.z) {
                *a += alpha * b;
            }
            for (a, b) in self.s.iter_mut().zip(&self.ds) {
                *a += alpha * b;
            }
            self.tau += alpha * dtau;
            self.kappa += alpha * dkappa;
        }
    }

    /// Solves a validated problem; returns (status, iterations) and leaves u/τ in `self.y`.
    fn solve_valid(&mut self, p: &HorizonProblem) -> (SolveStatus, u32) {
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
        self.iterate()
    }
}

impl HorizonSolver for FastSolver {
    fn solve(
        &mut self,
        problem: &HorizonProblem,
        _warm_start: Option<&HorizonSolution>,
    ) -> HorizonSolution {
        if validate(problem).is_err() {
            return invalid_solution(problem);
        }
        let (status, iters) = self.solve_valid(problem);
        let n = problem.horizon;
        let raw: Option<Vec<f64>> = match status {
            SolveStatus::Infeasible | SolveStatus::NumericalError => None,
            _ if self.tau > 0.0 && self.y.len() >= n => {
                Some(self.y[..n].iter().map(|u| u / self.tau).collect())
            }
            _ => None,
        };
        finish(problem, raw.as_deref(), status, iters)
    }

    fn backend(&self) -> Backend {
        Backend::Fast
    }
}

impl FastSolver {
    fn blocking(&self) {
        let l = self.data.lay;
        let mut best = (f64::INFINITY, String::new());
        for i in 0..l.nn {
            for (nm, x, d) in [("s", self.s[i], self.ds[i]), ("z", self.z[i], self.d2.z[i])] {
                if d < 0.0 && -x / d < best.0 {
                    let kind = if i < l.c_abs {
                        "box"
                    } else if i < l.c_hard {
                        "abs"
                    } else if i < l.c_soft {
                        "hard"
                    } else {
                        "soft"
                    };
                    best = (
                        -x / d,
                        format!(
                            "{kind}{nm} row {i} x {x:.2e} d {d:.2e} other {:.2e}",
                            if nm == "s" { self.z[i] } else { self.s[i] }
                        ),
                    );
                }
            }
        }
        for c in 0..l.nsoc() {
            let i = l.nn + 3 * c;
            let a = soc_step_length(&get3(&self.s, i), &get3(&self.ds, i));
            if a < best.0 {
                best = (a, format!("soc s cone {c} {:?}", get3(&self.s, i)));
            }
            let a = soc_step_length(&get3(&self.z, i), &get3(&self.d2.z, i));
            if a < best.0 {
                best = (a, format!("soc z cone {c} {:?}", get3(&self.z, i)));
            }
        }
        eprintln!("     block {:.3e}: {}", best.0, best.1);
    }
    #[doc(hidden)]
    pub fn debug_sizes(&self) -> String {
        let l = self.data.lay;
        format!(
            "n {} nabs {} nh {} ns {} ny {} nn {} nc {}",
            l.n, l.nabs, l.nh, l.ns, l.ny, l.nn, l.nc
        )
    }
}
