//! The per-train cone program built from real platoon states: every backend's solution satisfies
//! every constraint it was given, and its objective matches an independent formulation of the same
//! problem — built here a second way, with the states eliminated (condensed) and handed to
//! Clarabel directly — to 1e-6. The built constraints are also checked against ϕ1–ϕ3 of eq. (28).

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::context::ControlContext;
use heavyhaul::control::design::tube::Tube;
use heavyhaul::control::design::ControlDesign;
use heavyhaul::control::follower::program;
use heavyhaul::control::follower::FollowerObservation;
use heavyhaul::control::leader::broadcast::NominalTrajectory;
use heavyhaul::control::leader::LeaderController;
use heavyhaul::plant::TrainState;
use heavyhaul::solver::algebra::{mat_vec, Mat2, Vec2};
use heavyhaul::solver::HorizonProblem;
use heavyhaul::solver::{max_constraint_violation, new_solver, Backend, SolverSettings};
use std::path::Path;

/// Minimises the same objective with x_m = c_m + G_m·v substituted; returns the optimum.
fn condensed_objective(p: &HorizonProblem) -> f64 {
    let x = condense(p);
    let mut prog = ConeProgram::new(p);
    prog.push_norm_cones(p, &x);
    prog.push_nonnegative_rows(p, &x);
    prog.solve()
}

/// The predicted states as affine functions of the inputs: x_m = c_m + G_m·v.
struct Condensed {
    c: Vec<Vec2>,
    /// G_m, 2 × n, as its two rows.
    g: Vec<[Vec<f64>; 2]>,
}

/// c_m and G_m by forward recursion.
#[allow(clippy::needless_range_loop)]
fn condense(p: &HorizonProblem) -> Condensed {
    let n = p.horizon;
    let mut c = vec![p.x0];
    let mut g: Vec<[Vec<f64>; 2]> = vec![[vec![0.0; n], vec![0.0; n]]];
    for m in 0..n {
        let cm = mat_vec(&p.a, c[m]);
        c.push([cm[0] + p.affine[m][0], cm[1] + p.affine[m][1]]);
        let mut gm = [vec![0.0; n], vec![0.0; n]];
        for j in 0..n {
            let col = mat_vec(&p.a, [g[m][0][j], g[m][1][j]]);
            gm[0][j] = col[0];
            gm[1][j] = col[1];
        }
        gm[0][m] += p.b[0];
        gm[1][m] += p.b[1];
        g.push(gm);
    }
    Condensed { c, g }
}

/// The condensed problem as a Clarabel cone program: minimise qᵀz subject to b − A z in the cones.
///
/// Variables: v (n), τ (n), t for ‖Q x_m‖ and ‖F(x_m − r_m)‖ at m = 1..n−1 and the two terminal
/// norms (2n), σ (ns).
struct ConeProgram {
    n: usize,
    nv: usize,
    rows: Vec<Vec<f64>>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    q: Vec<f64>,
    /// The stage-0 norms, which do not depend on v.
    constant: f64,
}

/// Index of v_0 in the variables.
const IV: usize = 0;

impl ConeProgram {
    fn new(p: &HorizonProblem) -> Self {
        let n = p.horizon;
        let nv = 4 * n + p.soft.len();
        let norm = |m: &Mat2, x: Vec2| {
            let y = mat_vec(m, x);
            (y[0] * y[0] + y[1] * y[1]).sqrt()
        };
        let mut constant = 0.0;
        constant += norm(&p.q, p.x0)
            + norm(
                &p.f,
                [p.x0[0] - p.reference[0][0], p.x0[1] - p.reference[0][1]],
            );
        ConeProgram {
            n,
            nv,
            rows: Vec::new(),
            b: Vec::new(),
            cones: Vec::new(),
            q: vec![0.0; nv],
            constant,
        }
    }

    /// Second-order cones: (t, W·(c_m − r + G_m v)) with s = b − A z.
    #[allow(clippy::needless_range_loop)]
    fn push_norm_cones(&mut self, p: &HorizonProblem, x: &Condensed) {
        let (n, nv, inorm) = (self.n, self.nv, 2 * self.n);
        let (c, g) = (&x.c, &x.g);
        let mut k = 0;
        for m in 1..=n {
            let pairs: Vec<(Mat2, Vec2)> = if m < n {
                vec![(p.q, [0.0, 0.0]), (p.f, p.reference[m])]
            } else {
                vec![(p.p, [0.0, 0.0]), (p.p, p.reference[n])]
            };
            for (w, r) in pairs {
                let t = inorm + k;
                k += 1;
                self.q[t] = 1.0;
                let mut row = vec![0.0; nv];
                row[t] = -1.0;
                self.rows.push(row);
                self.b.push(0.0);
                let off = [c[m][0] - r[0], c[m][1] - r[1]];
                for i in 0..2 {
                    let mut row = vec![0.0; nv];
                    for j in 0..n {
                        row[IV + j] = -(w[i][0] * g[m][0][j] + w[i][1] * g[m][1][j]);
                    }
                    self.rows.push(row);
                    self.b.push(w[i][0] * off[0] + w[i][1] * off[1]);
                }
                self.cones.push(SupportedConeT::SecondOrderConeT(3));
            }
        }
    }

    /// Nonnegative rows: |R v| ≤ τ, the input bounds, the softened and the hard constraints.
    fn push_nonnegative_rows(&mut self, p: &HorizonProblem, x: &Condensed) {
        let (n, nv, it, isig) = (self.n, self.nv, self.n, 4 * self.n);
        let (c, g) = (&x.c, &x.g);
        let (q, rows, b) = (&mut self.q, &mut self.rows, &mut self.b);
        let mut nonneg = 0;
        let mut push = |row: Vec<f64>, rhs: f64| {
            rows.push(row);
            b.push(rhs);
            nonneg += 1;
        };
        for m in 0..n {
            q[it + m] = 1.0;
            for s in [1.0, -1.0] {
                // τ ≥ ±R v  ⇔  s·R v − τ ≤ 0
                let mut row = vec![0.0; nv];
                row[IV + m] = s * p.r;
                row[it + m] = -1.0;
                push(row, 0.0);
            }
            let mut row = vec![0.0; nv];
            row[IV + m] = 1.0;
            push(row, p.u_hi[m]);
            let mut row = vec![0.0; nv];
            row[IV + m] = -1.0;
            push(row, -p.u_lo[m]);
        }
        for (j, sc) in p.soft.iter().enumerate() {
            q[isig + j] = p.slack_weight;
            // g·(c + G v) + σ ≥ h  ⇔  −g·G v − σ ≤ g·c − h
            let mut row = vec![0.0; nv];
            for l in 0..n {
                row[IV + l] = -(sc.g[0] * g[sc.stage][0][l] + sc.g[1] * g[sc.stage][1][l]);
            }
            row[isig + j] = -1.0;
            push(
                row,
                sc.g[0] * c[sc.stage][0] + sc.g[1] * c[sc.stage][1] - sc.h,
            );
            let mut row = vec![0.0; nv];
            row[isig + j] = -1.0;
            push(row, 0.0);
        }
        for sc in &p.hard {
            let mut row = vec![0.0; nv];
            for l in 0..n {
                row[IV + l] = -(sc.g[0] * g[sc.stage][0][l] + sc.g[1] * g[sc.stage][1][l]);
            }
            push(
                row,
                sc.g[0] * c[sc.stage][0] + sc.g[1] * c[sc.stage][1] - sc.h,
            );
        }
        self.cones.push(SupportedConeT::NonnegativeConeT(nonneg));
    }

    /// Solves with Clarabel to tight tolerances; the optimum including the constant part.
    fn solve(&self) -> f64 {
        let a = CscMatrix::from(self.rows.iter().map(|r| r.iter()));
        let pm = CscMatrix::zeros((self.nv, self.nv));
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .tol_gap_abs(1e-10)
            .tol_gap_rel(1e-10)
            .tol_feas(1e-10)
            .build()
            .unwrap();
        let mut solver =
            DefaultSolver::new(&pm, &self.q, &a, &self.b, &self.cones, settings).unwrap();
        solver.solve();
        assert_eq!(solver.solution.status, SolverStatus::Solved);
        solver.solution.obj_val + self.constant
    }
}

struct Instance {
    name: &'static str,
    problem: HorizonProblem,
}

fn instances() -> Vec<Instance> {
    let s = heavyhaul::scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml"),
    )
    .unwrap();
    let mut out = Vec::new();
    for cond in RailCondition::ALL {
        let design = ControlDesign::new(&s, cond).unwrap();
        let ctx = ControlContext::new(&s, &design);
        let v1 = s.platoon.initial_speed_mps;
        let lead = TrainState {
            position_m: s.platoon.leader_start_m,
            speed_mps: v1,
        };
        let gap = ctx.desired_gap(v1);
        let others: Vec<(f64, f64)> = (1..4)
            .map(|j| (lead.position_m - j as f64 * gap, v1))
            .collect();
        let (plan, _) = LeaderController { envelope: None }
            .plan(&ctx, 0, lead, &others, &[])
            .unwrap();
        let n = s.control.horizon_steps;
        let pred = NominalTrajectory {
            step: 0,
            states: (0..=n)
                .map(|m| [2.0 - 0.04 * m as f64, -0.1 + 0.002 * m as f64])
                .collect(),
            inputs: vec![0.0; n],
        };
        let cases: [(&'static str, usize, Vec2, bool, bool); 4] = [
            ("initial transient, train 2", 2, [5.0, -0.5], false, true),
            (
                "train 3 against a moving predecessor",
                3,
                [1.0, 0.05],
                true,
                true,
            ),
            (
                "too close: spacing constraint active",
                3,
                [-735.0, 0.0],
                true,
                true,
            ),
            (
                "standard MPC, large speed error",
                4,
                [0.0, -2.5],
                true,
                false,
            ),
        ];
        for (name, i, x0, with_pred, tube) in cases {
            let t = if tube { design.tube } else { Tube::none(n) };
            let obs = FollowerObservation {
                step: 0,
                index: i,
                state: x0,
                position_m: lead.position_m - (i - 1) as f64 * gap - x0[0],
                speed_mps: v1 - x0[1],
                leader: &plan,
                predecessor: if with_pred { Some(&pred) } else { None },
                predecessor_tube: if with_pred && tube {
                    (design.tube.spacing_bound_m, design.tube.speed_bound_mps)
                } else {
                    (0.0, 0.0)
                },
                gap_m: 800.0,
                safety_spacing_m: 110.0,
                inject_solver_failure: false,
                recovering: false,
                air_accel_mps2: &[],
            };
            out.push(Instance {
                name,
                problem: program::build(&ctx, &obs, x0, &t).unwrap().problem,
            });
        }
    }
    out
}

#[test]
fn backends_match_an_independent_condensed_formulation() {
    let mut active_slack = 0;
    for inst in instances() {
        let reference = condensed_objective(&inst.problem);
        for backend in [Backend::Clarabel, Backend::Fast] {
            let mut solver = new_solver(backend, &SolverSettings::default());
            let sol = solver.solve(&inst.problem, None);
            assert!(
                sol.status.is_usable(),
                "{} ({backend}): {:?}",
                inst.name,
                sol.status
            );
            let viol = max_constraint_violation(&inst.problem, &sol);
            assert!(
                viol < 1e-7,
                "{} ({backend}): constraint violation {viol}",
                inst.name
            );
            let rel = (sol.objective - reference).abs() / reference.abs().max(1.0);
            assert!(
                rel < 1e-6,
                "{} ({backend}): objective {} vs condensed {reference} (rel {rel:.2e})",
                inst.name,
                sol.objective
            );
            if sol.slack.iter().any(|&s| s > 1e-6) {
                active_slack += 1;
            }
        }
    }
    assert!(
        active_slack >= 2,
        "some instance must exercise the softened constraints"
    );
}

/// The built soft constraints are ϕ1–ϕ3 of eq. (28): at x_i = x_{i−1} = 0 and the leader's speed,
/// ϕ1 = t_d·v_1 + S_d − S_m minus the tightening, and so on.
#[test]
fn built_constraints_are_the_papers_phi() {
    let s = heavyhaul::scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml"),
    )
    .unwrap();
    let design = ControlDesign::new(&s, RailCondition::Dry).unwrap();
    let ctx = ControlContext::new(&s, &design);
    let v1 = s.platoon.initial_speed_mps;
    let lead = TrainState {
        position_m: s.platoon.leader_start_m,
        speed_mps: v1,
    };
    let (plan, _) = LeaderController { envelope: None }
        .plan(&ctx, 0, lead, &[], &[])
        .unwrap();
    let obs = FollowerObservation {
        step: 0,
        index: 2,
        state: [0.0, 0.0],
        position_m: lead.position_m - ctx.desired_gap(v1),
        speed_mps: v1,
        leader: &plan,
        predecessor: None,
        predecessor_tube: (0.0, 0.0),
        gap_m: 800.0,
        safety_spacing_m: 110.0,
        inject_solver_failure: false,
        recovering: false,
        air_accel_mps2: &[],
    };
    let t = design.tube;
    let p = program::build(&ctx, &obs, [0.0, 0.0], &t).unwrap().problem;
    let c1 = &p.soft[0];
    assert_eq!(c1.stage, 1);
    let v = plan.speed_mps[1];
    let phi1 = s.platoon.time_headway_s * v + s.platoon.standstill_spacing_m
        - s.platoon.safety_margin_m
        - t.spacing_bound_m;
    // g·0 − h is the constraint's value at zero error.
    assert!((-c1.h - phi1).abs() < 1e-9, "{} vs {phi1}", -c1.h);
    let c3 = &p.soft[2];
    assert_eq!(c3.g, [0.0, 1.0]);
    let phi3 = -v + 80.0 / 3.6 - t.speed_bound_mps;
    assert!((-c3.h - phi3).abs() < 1e-9);
    let c2 = &p.soft[1];
    assert!(
        c2.g[1] > 100.0,
        "ϕ2 weighs Δv by −v_lim/U_min > 0: {:?}",
        c2.g
    );
}
