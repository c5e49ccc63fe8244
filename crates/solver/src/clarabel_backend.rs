//! Reference backend: Clarabel 0.11 on the epigraph formulation of [`HorizonProblem`].
//!
//! Variables and cone rows are those of `fast::data` (without its presolve),
//! written as Clarabel's `A y + s = b, s ∈ {0}^{2n} × ℝ₊^nn × SOC(3)^{2n}` with
//! `A = [E; −M]`, `b = [e; −f]`, `q = c`, `P = 0`.
//!
//! Clarabel 0.11 can overwrite `A`, `b`, `q` of an existing solver for a fixed sparsity pattern
//! (`update_A/update_b/update_q`, allowed with presolve off and structural zeros kept). The
//! pattern depends only on the horizon, on whether R ≠ 0 and on the stages of the hard and soft
//! constraints, so the solver object is kept and updated while these stay the same (the KKT
//! symbolic factorisation and equilibration are reused), and rebuilt otherwise. Clarabel has no
//! warm start; the warm-start argument is ignored.

use super::{
    finish, invalid_solution, validate, Backend, HorizonProblem, HorizonSolution, HorizonSolver,
    SolveStatus, SolverSettings,
};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Column (variable) and row offsets: `y = [u | x₁..xₙ | t_abs | t_soc | σ]`, cone rows
/// `[box (2n) | abs (2·nabs) | hard | soft (2 each) | soc (6n)]` after the 2n dynamics rows.
#[derive(Debug, Clone, Copy)]
struct Layout {
    n: usize,
    nabs: usize,
    ny: usize,
    nn: usize,
    nc: usize,
    y_x: usize,
    y_tabs: usize,
    y_tsoc: usize,
    y_sig: usize,
    c_abs: usize,
    c_hard: usize,
    c_soft: usize,
    c_soc: usize,
}

impl Layout {
    fn new(n: usize, nabs: usize, nh: usize, ns: usize) -> Self {
        let y_x = n;
        let y_tabs = y_x + 2 * n;
        let y_tsoc = y_tabs + nabs;
        let y_sig = y_tsoc + 2 * n;
        let c_abs = 2 * n;
        let c_hard = c_abs + 2 * nabs;
        let c_soft = c_hard + nh;
        let c_soc = c_soft + 2 * ns;
        Layout {
            n,
            nabs,
            ny: y_sig + ns,
            nn: c_soc,
            nc: c_soc + 6 * n,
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
}

/// What determines the sparsity pattern of the Clarabel problem.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Structure {
    n: usize,
    has_abs: bool,
    hard_stages: Vec<usize>,
    soft_stages: Vec<usize>,
}

impl Structure {
    fn of(p: &HorizonProblem) -> Self {
        Structure {
            n: p.horizon,
            has_abs: p.r != 0.0,
            hard_stages: p.hard.iter().map(|c| c.stage).collect(),
            soft_stages: p.soft.iter().map(|c| c.stage).collect(),
        }
    }
}

/// The assembled problem: triplets in a fixed order, plus their positions in CSC order.
struct Assembly {
    lay: Layout,
    rows: Vec<usize>,
    cols: Vec<usize>,
    vals: Vec<f64>,
    b: Vec<f64>,
    q: Vec<f64>,
}

impl Assembly {
    fn new(p: &HorizonProblem) -> Self {
        let n = p.horizon;
        let nabs = if p.r != 0.0 { n } else { 0 };
        let lay = Layout::new(n, nabs, p.hard.len(), p.soft.len());
        let mut a = Assembly {
            lay,
            rows: Vec::new(),
            cols: Vec::new(),
            vals: Vec::new(),
            b: vec![0.0; 2 * n + lay.nc],
            q: vec![0.0; lay.ny],
        };
        a.fill(p);
        a
    }

    fn push(&mut self, r: usize, c: usize, v: f64) {
        self.rows.push(r);
        self.cols.push(c);
        self.vals.push(v);
    }

    /// Writes all entries (always the same pattern for the same [`Structure`], zeros included).
    fn fill(&mut self, p: &HorizonProblem) {
        let l = self.lay;
        let n = l.n;
        let r_abs = p.r.abs();
        self.rows.clear();
        self.cols.clear();
        self.vals.clear();
        let xc = |m: usize| l.y_x + 2 * (m - 1);
        // Dynamics: x_{k+1} − A x_k − B u_k = d_k (+ A x0 for k = 0).
        for k in 0..n {
            for i in 0..2 {
                self.push(2 * k + i, xc(k + 1) + i, 1.0);
                if k >= 1 {
                    for j in 0..2 {
                        self.push(2 * k + i, xc(k) + j, -p.a[i][j]);
                    }
                }
                self.push(2 * k + i, k, -p.b[i]);
            }
            let d = p.affine[k];
            let (e0, e1) = if k == 0 {
                (
                    p.a[0][0] * p.x0[0] + p.a[0][1] * p.x0[1] + d[0],
                    p.a[1][0] * p.x0[0] + p.a[1][1] * p.x0[1] + d[1],
                )
            } else {
                (d[0], d[1])
            };
            self.b[2 * k] = e0;
            self.b[2 * k + 1] = e1;
        }
        // Cone rows: A = −M, b = −f.
        let r0 = 2 * n;
        for k in 0..n {
            self.push(r0 + 2 * k, k, -1.0);
            self.b[r0 + 2 * k] = -p.u_lo[k];
            self.push(r0 + 2 * k + 1, k, 1.0);
            self.b[r0 + 2 * k + 1] = p.u_hi[k];
        }
        for k in 0..l.nabs {
            let row = r0 + l.c_abs + 2 * k;
            self.push(row, l.y_tabs + k, -1.0);
            self.push(row, k, r_abs);
            self.push(row + 1, l.y_tabs + k, -1.0);
            self.push(row + 1, k, -r_abs);
            self.b[row] = 0.0;
            self.b[row + 1] = 0.0;
        }
        for (j, c) in p.hard.iter().enumerate() {
            let row = r0 + l.c_hard + j;
            self.push(row, xc(c.stage), -c.g[0]);
            self.push(row, xc(c.stage) + 1, -c.g[1]);
            self.b[row] = -c.h;
        }
        for (j, c) in p.soft.iter().enumerate() {
            let row = r0 + l.c_soft + 2 * j;
            self.push(row, xc(c.stage), -c.g[0]);
            self.push(row, xc(c.stage) + 1, -c.g[1]);
            self.push(row, l.y_sig + j, -1.0);
            self.push(row + 1, l.y_sig + j, -1.0);
            self.b[row] = -c.h;
            self.b[row + 1] = 0.0;
        }
        for m in 1..=n {
            let (wa, wb) = if m < n { (&p.q, &p.f) } else { (&p.p, &p.p) };
            let row = r0 + l.c_soc + 6 * (m - 1);
            let t = l.y_tsoc + 2 * (m - 1);
            self.push(row, t, -1.0);
            self.push(row + 3, t + 1, -1.0);
            for i in 0..2 {
                for j in 0..2 {
                    self.push(row + 1 + i, xc(m) + j, -wa[i][j]);
                    self.push(row + 4 + i, xc(m) + j, -wb[i][j]);
                }
            }
            let r = p.reference[m];
            self.b[row] = 0.0;
            self.b[row + 1] = 0.0;
            self.b[row + 2] = 0.0;
            self.b[row + 3] = 0.0;
            self.b[row + 4] = -(wb[0][0] * r[0] + wb[0][1] * r[1]);
            self.b[row + 5] = -(wb[1][0] * r[0] + wb[1][1] * r[1]);
        }
        self.q.fill(0.0);
        self.q[l.y_tabs..l.y_sig].fill(1.0);
        self.q[l.y_sig..].fill(p.slack_weight);
    }

    fn cones(&self) -> Vec<SupportedConeT<f64>> {
        let mut c = vec![
            SupportedConeT::ZeroConeT(2 * self.lay.n),
            SupportedConeT::NonnegativeConeT(self.lay.nn),
        ];
        c.extend((0..2 * self.lay.n).map(|_| SupportedConeT::SecondOrderConeT(3)));
        c
    }

    fn nrows(&self) -> usize {
        2 * self.lay.n + self.lay.nc
    }
}

/// CSC layout of the triplets: `pos[i]` is where triplet i lives in `nzval`.
struct Pattern {
    colptr: Vec<usize>,
    rowval: Vec<usize>,
    pos: Vec<usize>,
}

impl Pattern {
    fn new(a: &Assembly) -> Self {
        let ncol = a.lay.ny;
        let mut order: Vec<usize> = (0..a.vals.len()).collect();
        order.sort_by_key(|&i| (a.cols[i], a.rows[i]));
        let mut colptr = vec![0usize; ncol + 1];
        for &c in &a.cols {
            colptr[c + 1] += 1;
        }
        for c in 0..ncol {
            colptr[c + 1] += colptr[c];
        }
        let mut pos = vec![0usize; order.len()];
        let mut rowval = vec![0usize; order.len()];
        for (k, &i) in order.iter().enumerate() {
            pos[i] = k;
            rowval[k] = a.rows[i];
        }
        Pattern {
            colptr,
            rowval,
            pos,
        }
    }

    fn values(&self, a: &Assembly, out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.pos.len(), 0.0);
        for (i, &k) in self.pos.iter().enumerate() {
            out[k] = a.vals[i];
        }
    }
}

struct Cached {
    structure: Structure,
    pattern: Pattern,
    solver: DefaultSolver<f64>,
}

/// The Clarabel backend.
pub struct ClarabelSolver {
    settings: SolverSettings,
    cached: Option<Cached>,
    nzval: Vec<f64>,
    /// Number of solves that reused the Clarabel object through its data-update API.
    pub(crate) updates: u64,
    /// Number of solves that (re)built it.
    pub(crate) rebuilds: u64,
}

impl ClarabelSolver {
    /// A solver with these settings; the Clarabel object is built on the first solve and reused
    /// through its data-update API while the problem's structure stays the same.
    pub fn new(settings: SolverSettings) -> Self {
        ClarabelSolver {
            settings,
            cached: None,
            nzval: Vec::new(),
            updates: 0,
            rebuilds: 0,
        }
    }

    fn clarabel_settings(&self) -> DefaultSettings<f64> {
        let s = &self.settings;
        DefaultSettings {
            max_iter: s.max_iterations,
            verbose: false,
            tol_gap_abs: s.tol_gap_abs,
            tol_gap_rel: s.tol_gap_rel,
            tol_feas: s.tol_feas,
            tol_infeas_abs: s.tol_infeas_abs,
            tol_infeas_rel: s.tol_infeas_rel,
            reduced_tol_gap_abs: s.reduced_tol_gap,
            reduced_tol_gap_rel: s.reduced_tol_gap,
            reduced_tol_feas: s.reduced_tol_feas,
            // Needed for the data-update API (and there are no infinite bounds to presolve).
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..DefaultSettings::default()
        }
    }

    /// Updates the cached solver in place or builds a new one; returns it ready to solve.
    fn prepare(&mut self, p: &HorizonProblem) -> Option<&mut DefaultSolver<f64>> {
        let structure = Structure::of(p);
        let asm = Assembly::new(p);
        let reuse = matches!(&self.cached, Some(c) if c.structure == structure);
        if reuse {
            let cached = self.cached.as_mut()?;
            cached.pattern.values(&asm, &mut self.nzval);
            let s = &mut cached.solver;
            let ok = s.update_A(&self.nzval).is_ok()
                && s.update_b(&asm.b).is_ok()
                && s.update_q(&asm.q).is_ok();
            if ok {
                self.updates += 1;
                return Some(&mut self.cached.as_mut()?.solver);
            }
            self.cached = None;
        }
        let pattern = Pattern::new(&asm);
        pattern.values(&asm, &mut self.nzval);
        let a = CscMatrix::new(
            asm.nrows(),
            asm.lay.ny,
            pattern.colptr.clone(),
            pattern.rowval.clone(),
            self.nzval.clone(),
        );
        let pm = CscMatrix::<f64>::zeros((asm.lay.ny, asm.lay.ny));
        let solver = DefaultSolver::new(
            &pm,
            &asm.q,
            &a,
            &asm.b,
            &asm.cones(),
            self.clarabel_settings(),
        )
        .ok()?;
        self.rebuilds += 1;
        self.cached = Some(Cached {
            structure,
            pattern,
            solver,
        });
        Some(&mut self.cached.as_mut()?.solver)
    }
}

/// Clarabel's status in the crate's terms. Dual infeasibility cannot occur (the objective is
/// bounded below by 0), so reporting it means numerical trouble.
fn map_status(s: SolverStatus) -> SolveStatus {
    match s {
        SolverStatus::Solved => SolveStatus::Solved,
        SolverStatus::AlmostSolved => SolveStatus::AlmostSolved,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            SolveStatus::Infeasible
        }
        SolverStatus::MaxIterations | SolverStatus::MaxTime => SolveStatus::MaxIterations,
        _ => SolveStatus::NumericalError,
    }
}

impl HorizonSolver for ClarabelSolver {
    fn solve(
        &mut self,
        problem: &HorizonProblem,
        _warm_start: Option<&HorizonSolution>,
    ) -> HorizonSolution {
        if validate(problem).is_err() {
            return invalid_solution(problem);
        }
        let n = problem.horizon;
        // An empty input interval is infeasible by inspection; Clarabel sometimes stalls on it
        // (InsufficientProgress) instead of certifying it, so it is reported directly.
        if problem
            .u_lo
            .iter()
            .zip(&problem.u_hi)
            .any(|(lo, hi)| lo > hi)
        {
            return finish(problem, None, SolveStatus::Infeasible, 0, 0.0);
        }
        // Clarabel does not panic on valid finite data as far as we know; a panic would leave the
        // cached object in an unknown state, so it is dropped and reported as a numerical error.
        let outcome = catch_unwind(AssertUnwindSafe(|| {
            let solver = self.prepare(problem)?;
            solver.solve();
            let sol = &solver.solution;
            let status = map_status(sol.status);
            let u: Vec<f64> = sol.x[..n].to_vec();
            Some((status, u, sol.iterations))
        }));
        match outcome {
            Ok(Some((status, u, iters))) => {
                let raw = match status {
                    SolveStatus::Infeasible | SolveStatus::NumericalError => None,
                    _ => Some(u),
                };
                finish(
                    problem,
                    raw.as_deref(),
                    status,
                    iters,
                    self.settings.reduced_tol_feas,
                )
            }
            Ok(None) => {
                self.cached = None;
                finish(problem, None, SolveStatus::NumericalError, 0, 0.0)
            }
            Err(_) => {
                self.cached = None;
                finish(problem, None, SolveStatus::NumericalError, 0, 0.0)
            }
        }
    }

    fn backend(&self) -> Backend {
        Backend::Clarabel
    }
}
