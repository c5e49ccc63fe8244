//! The fast backend against the Clarabel reference on random instances of the horizon program.
//!
//! Instances are drawn from a seeded ChaCha8 stream (portable, reproducible): horizons 1, 5 and
//! 40, random x0, affine terms, references, general Q/F, general symmetric positive-definite P,
//! input weights including R = 0, input boxes that are sometimes narrow or exclude 0, soft
//! constraints placed around a random admissible trajectory (so that many are active and carry
//! non-zero slacks) and, in a third of the instances, hard constraints that a known admissible
//! trajectory satisfies (some with zero margin, i.e. active). The shares of instances with active
//! input bounds, non-zero slacks and active hard constraints are printed and asserted.
//!
//! A unit-test module rather than an integration test because some tests switch the fast
//! backend's parts (presolve, embedding, polish, feasible phase) and read which method decided a
//! solve, which are crate-private.

use crate::algebra::{Mat2, Vec2};
use crate::fast::Method;
use crate::{
    evaluate_objective, instances, max_constraint_violation, new_solver, rollout, Backend,
    FastSolver, HorizonProblem, HorizonSolution, HorizonSolver, SolveStatus, SolverSettings,
    StateConstraint,
};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N_FEASIBLE: usize = 1200;
const N_INFEASIBLE: usize = 200;

fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// Spectral radius of a 2×2 matrix.
fn spectral_radius(a: &Mat2) -> f64 {
    let tr = a[0][0] + a[1][1];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let disc = 0.25 * tr * tr - det;
    if disc >= 0.0 {
        (0.5 * tr).abs() + disc.sqrt()
    } else {
        det.sqrt()
    }
}

/// Dynamics near the train model, or (sometimes) a random one with spectral radius ≤ 1.02:
/// strongly unstable dynamics blow the states up by orders of magnitude over 40 stages, which
/// says nothing about this controller and only measures floating-point limits.
fn random_dynamics(rng: &mut ChaCha8Rng) -> (Mat2, Vec2) {
    if rng.random_bool(0.8) {
        let dt = uniform(rng, 0.3, 0.7);
        let a = [[1.0, dt], [0.0, uniform(rng, 0.99, 1.0)]];
        let b1 = uniform(rng, -0.7, -0.3);
        let b0 = if rng.random_bool(0.5) {
            0.0
        } else {
            0.25 * dt * b1
        };
        (a, [b0, b1])
    } else {
        loop {
            let mut a = [[0.0; 2]; 2];
            for row in &mut a {
                for v in row.iter_mut() {
                    *v = uniform(rng, -0.6, 0.6);
                }
            }
            a[0][0] += 0.5;
            a[1][1] += 0.5;
            if spectral_radius(&a) <= 1.02 {
                return (a, [uniform(rng, -0.5, 0.5), uniform(rng, -0.8, -0.2)]);
            }
        }
    }
}

fn random_weight(rng: &mut ChaCha8Rng, scale: f64) -> Mat2 {
    let mut m = [[0.0; 2]; 2];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = if i == j {
                scale * uniform(rng, 0.2, 1.5)
            } else {
                scale * uniform(rng, -0.4, 0.4)
            };
        }
    }
    m
}

/// General symmetric positive-definite P = L Lᵀ + εI.
fn random_spd(rng: &mut ChaCha8Rng) -> Mat2 {
    let l00 = uniform(rng, 0.5, 3.0);
    let l10 = uniform(rng, -2.0, 2.0);
    let l11 = uniform(rng, 0.5, 3.0);
    let eps = 0.05;
    [
        [l00 * l00 + eps, l00 * l10],
        [l00 * l10, l10 * l10 + l11 * l11 + eps],
    ]
}

/// An admissible input sequence: a random walk inside the box.
fn admissible_inputs(rng: &mut ChaCha8Rng, lo: &[f64], hi: &[f64]) -> Vec<f64> {
    let mut u = Vec::with_capacity(lo.len());
    let mut v = uniform(rng, 0.0, 1.0);
    for k in 0..lo.len() {
        v = (v + uniform(rng, -0.3, 0.3)).clamp(0.0, 1.0);
        u.push(lo[k] + v * (hi[k] - lo[k]));
    }
    u
}

fn random_direction(rng: &mut ChaCha8Rng) -> Vec2 {
    match rng.random_range(0..4) {
        0 => [1.0, 0.0],
        1 => [0.0, 1.0],
        2 => [1.0, uniform(rng, 50.0, 400.0)],
        _ => {
            let t = uniform(rng, 0.0, std::f64::consts::TAU);
            [t.cos(), t.sin()]
        }
    }
}

fn random_instance(rng: &mut ChaCha8Rng) -> HorizonProblem {
    let n = [1usize, 5, 40, 40][rng.random_range(0..4)];
    let (a, b) = random_dynamics(rng);
    let wide = rng.random_bool(0.2);
    let (sx, sv) = if wide { (10.0, 1.0) } else { (5.0, 0.5) };
    let x0 = [uniform(rng, -sx, sx), uniform(rng, -sv, sv)];
    let affine: Vec<Vec2> = (0..n)
        .map(|_| [uniform(rng, -0.02, 0.02), uniform(rng, -0.05, 0.05)])
        .collect();
    let reference: Vec<Vec2> = (0..=n)
        .map(|_| [uniform(rng, -sx, sx), uniform(rng, -sv, sv)])
        .collect();
    // Input box: usually around 0, sometimes narrow (active), sometimes excluding 0.
    let base_lo = uniform(rng, -0.08, -0.01);
    let base_hi = uniform(rng, 0.01, 0.08);
    let shift = if rng.random_bool(0.15) {
        uniform(rng, -0.05, 0.05)
    } else {
        0.0
    };
    let narrow = if rng.random_bool(0.2) {
        uniform(rng, 0.1, 0.5)
    } else {
        1.0
    };
    let tighten = uniform(rng, 0.0, 0.0005);
    let mut u_lo = Vec::with_capacity(n);
    let mut u_hi = Vec::with_capacity(n);
    for k in 0..n {
        let lo = narrow * base_lo + shift + tighten * k as f64;
        let hi = (narrow * base_hi + shift - tighten * k as f64).max(lo + 1e-3);
        u_lo.push(lo);
        u_hi.push(hi);
    }
    let r = match rng.random_range(0..20) {
        0 => 0.0,
        1 => -uniform(rng, 1.0, 100.0), // |R u| with negative R is |R||u|
        _ => uniform(rng, 1.0, 100.0),
    };
    let q = random_weight(rng, 0.5);
    let f = if rng.random_bool(0.1) {
        [[0.5, 0.0], [0.0, 0.0]] // singular F
    } else {
        random_weight(rng, 0.5)
    };
    let p = random_spd(rng);
    let slack_weight = 10f64.powf(uniform(rng, 2.0, 5.0));

    // A reference admissible trajectory around which the state constraints are placed.
    let u_adm = admissible_inputs(rng, &u_lo, &u_hi);
    let mut prob = HorizonProblem {
        horizon: n,
        a,
        b,
        x0,
        affine,
        q,
        f,
        p,
        r,
        reference,
        u_lo,
        u_hi,
        hard: Vec::new(),
        soft: Vec::new(),
        slack_weight,
    };
    let x_adm = rollout(&prob, &u_adm);
    let n_soft_per_stage = rng.random_range(0..=3);
    for (m, xm) in x_adm.iter().enumerate().skip(1) {
        for _ in 0..n_soft_per_stage {
            if rng.random_bool(0.5) {
                continue;
            }
            let g = random_direction(rng);
            let gx = g[0] * xm[0] + g[1] * xm[1];
            let scale = g[0].abs() * sx + g[1].abs() * sv;
            // Around the admissible trajectory: often violated by other trajectories.
            let h = gx + scale * uniform(rng, -0.6, 0.3);
            prob.soft.push(StateConstraint { stage: m, g, h });
        }
    }
    if rng.random_bool(0.5) {
        let g = [uniform(rng, -0.05, 0.05), uniform(rng, -0.05, 0.05)];
        let gx = g[0] * x_adm[n][0] + g[1] * x_adm[n][1];
        prob.soft.push(StateConstraint {
            stage: n,
            g,
            h: gx - uniform(rng, -0.01, 0.02),
        });
    }
    if rng.random_bool(0.35) {
        // Hard constraints satisfied by the admissible trajectory (margin 0 ⇒ may be active).
        let count = rng.random_range(1..=3);
        for _ in 0..count {
            let m = rng.random_range(1..=n);
            let g = random_direction(rng);
            let gx = g[0] * x_adm[m][0] + g[1] * x_adm[m][1];
            let scale = g[0].abs() * sx + g[1].abs() * sv;
            let margin = if rng.random_bool(0.5) {
                0.0
            } else {
                scale * uniform(rng, 0.0, 0.3)
            };
            prob.hard.push(StateConstraint {
                stage: m,
                g,
                h: gx - margin,
            });
        }
    }
    prob
}

/// Range of `g·x_m` over all admissible input sequences (inputs independent in their boxes):
/// `g·x_m(mid) ± Σ_k |g A^{m−1−k} B| (hi_k − lo_k)/2`.
fn reach_range(p: &HorizonProblem, g: Vec2, m: usize) -> (f64, f64) {
    let mid: Vec<f64> = (0..p.horizon)
        .map(|k| 0.5 * (p.u_lo[k] + p.u_hi[k]))
        .collect();
    let x = rollout(p, &mid);
    let c = g[0] * x[m][0] + g[1] * x[m][1];
    let mut v = g;
    let mut spread = 0.0;
    for k in (0..m).rev() {
        let psi = v[0] * p.b[0] + v[1] * p.b[1];
        spread += psi.abs() * 0.5 * (p.u_hi[k] - p.u_lo[k]);
        v = [
            v[0] * p.a[0][0] + v[1] * p.a[1][0],
            v[0] * p.a[0][1] + v[1] * p.a[1][1],
        ];
    }
    (c - spread, c + spread)
}

/// Makes a feasible instance infeasible in one of five ways. Only the first and third are
/// visible constraint by constraint; the others need the dynamics (and the solvers' certificates).
fn make_infeasible(rng: &mut ChaCha8Rng, mut p: HorizonProblem) -> HorizonProblem {
    let n = p.horizon;
    let m = rng.random_range(1..=n);
    // Weighted towards the kinds only a certificate can decide.
    let kind = [0, 1, 1, 2, 3, 4, 4, 4][rng.random_range(0..8)];
    match kind {
        4 if n >= 2 => {
            // Pin x_m to a small box around the u = 0 rollout, then ask x_{m+1} for a speed
            // beyond what one input step can reach from that box.
            let m = rng.random_range(1..n);
            let x = rollout(&p, &vec![0.0; n]);
            let eps = 1e-3;
            for (i, g) in [[1.0, 0.0], [0.0, 1.0]].into_iter().enumerate() {
                p.hard.push(StateConstraint {
                    stage: m,
                    g,
                    h: x[m][i] - eps,
                });
                p.hard.push(StateConstraint {
                    stage: m,
                    g: [-g[0], -g[1]],
                    h: -(x[m][i] + eps),
                });
            }
            let a1 = p.a[1];
            let reach = a1[0] * x[m][0]
                + a1[1] * x[m][1]
                + (a1[0].abs() + a1[1].abs()) * eps
                + p.affine[m][1]
                + (p.b[1] * p.u_lo[m]).max(p.b[1] * p.u_hi[m]);
            // Halfway between the reach from the box and the global reach (if any gap).
            let (_, global) = reach_range(&p, [0.0, 1.0], m + 1);
            p.hard.push(StateConstraint {
                stage: m + 1,
                g: [0.0, 1.0],
                h: reach + (0.5 * (global - reach)).max(0.05),
            });
        }
        0 => {
            let k = rng.random_range(0..n);
            let mid = 0.5 * (p.u_lo[k] + p.u_hi[k]);
            p.u_lo[k] = mid + 0.01;
            p.u_hi[k] = mid - 0.01;
        }
        1 => {
            // g·x ≥ h and g·x ≤ h − δ at the same stage, each alone reachable when the reachable
            // width allows, δ half that width.
            let g = random_direction(rng);
            let (lo, hi) = reach_range(&p, g, m);
            let h = hi - 0.25 * (hi - lo);
            // Clearly infeasible, not borderline: at least 0.1‖g‖₁ (relative to states of O(1)).
            let delta = (0.5 * (hi - lo)).max(0.1 * (g[0].abs() + g[1].abs()));
            p.hard.push(StateConstraint { stage: m, g, h });
            p.hard.push(StateConstraint {
                stage: m,
                g: [-g[0], -g[1]],
                h: -(h - delta),
            });
        }
        2 => {
            // Out of reach: the speed error cannot be driven that high.
            p.hard.push(StateConstraint {
                stage: m,
                g: [0.0, 1.0],
                h: 1e3,
            });
        }
        _ => {
            // Across stages: x_m and x_{m+1} pinned apart beyond what one input step can do.
            let m = rng.random_range(1..=n.max(2) - 1).min(n - 1).max(1);
            if n < 2 {
                p.hard.push(StateConstraint {
                    stage: 1,
                    g: [1.0, 0.0],
                    h: 1e4,
                });
            } else {
                let x = rollout(&p, &vec![0.0; n]);
                let v = x[m][1];
                p.hard.push(StateConstraint {
                    stage: m,
                    g: [0.0, 1.0],
                    h: v + 5.0,
                });
                p.hard.push(StateConstraint {
                    stage: m + 1,
                    g: [0.0, -1.0],
                    h: -(v - 5.0),
                });
            }
        }
    }
    p
}

fn reference_settings() -> SolverSettings {
    // The reference is solved a little tighter than the default so that its own error does not
    // eat into the 1e-6 agreement budget on ill-conditioned (flat) instances.
    SolverSettings {
        tol_gap_abs: 1e-11,
        tol_gap_rel: 1e-11,
        tol_feas: 1e-11,
        ..SolverSettings::default()
    }
}

#[derive(Default, Debug)]
struct Shares {
    total: usize,
    active_bounds: usize,
    nonzero_slack: usize,
    with_hard: usize,
    active_hard: usize,
    kink_zero: usize,
    by_horizon: [usize; 3],
}

fn record(s: &mut Shares, p: &HorizonProblem, sol: &HorizonSolution) {
    s.total += 1;
    let x = rollout(p, &sol.u);
    let n = p.horizon;
    if (0..n).any(|k| sol.u[k] - p.u_lo[k] < 1e-7 || p.u_hi[k] - sol.u[k] < 1e-7) {
        s.active_bounds += 1;
    }
    if sol.slack.iter().any(|&v| v > 1e-6) {
        s.nonzero_slack += 1;
    }
    if !p.hard.is_empty() {
        s.with_hard += 1;
        if p.hard
            .iter()
            .any(|c| (c.g[0] * x[c.stage][0] + c.g[1] * x[c.stage][1] - c.h).abs() < 1e-7)
        {
            s.active_hard += 1;
        }
    }
    if sol.u.iter().any(|v| v.abs() < 1e-9) {
        s.kink_zero += 1;
    }
    s.by_horizon[match n {
        1 => 0,
        5 => 1,
        _ => 2,
    }] += 1;
}

/// True if the objective is flat (to rounding) between the two input sequences: then the
/// minimiser is not unique and the inputs may legitimately differ.
fn flat_between(p: &HorizonProblem, a: &HorizonSolution, b: &HorizonSolution) -> bool {
    let mid: Vec<f64> = a.u.iter().zip(&b.u).map(|(x, y)| 0.5 * (x + y)).collect();
    let xm = rollout(p, &mid);
    let slack: Vec<f64> = p
        .soft
        .iter()
        .map(|c| (c.h - c.g[0] * xm[c.stage][0] - c.g[1] * xm[c.stage][1]).max(0.0))
        .collect();
    let jm = evaluate_objective(p, &mid, &slack);
    let j = a.objective.min(b.objective);
    let tol = 1e-10 * j.abs().max(1.0);
    (a.objective - b.objective).abs() <= tol && (jm - j).abs() <= tol
}

/// How an instance's comparison ended.
#[derive(Debug, PartialEq)]
enum Outcome {
    Agree,
    /// |Δu0| > 1e-6 but the objective is flat between the two plans: non-unique minimiser.
    Flat,
    /// |Δu0| > 1e-6 and the fast plan has a strictly lower (exactly evaluated) objective than the
    /// reference plan: the reference did not reach the minimiser.
    ReferenceLimited,
    Disagree(String),
}

fn compare(p: &HorizonProblem, f: &HorizonSolution, c: &HorizonSolution) -> Outcome {
    let dobj = (f.objective - c.objective).abs() / c.objective.abs().max(1.0);
    let du0 = (f.u[0] - c.u[0]).abs();
    let vf = max_constraint_violation(p, f);
    let vc = max_constraint_violation(p, c);
    if vf > 1e-8 || vc > 1e-8 {
        return Outcome::Disagree(format!(
            "constraint violation fast {vf:.2e}, Clarabel {vc:.2e}"
        ));
    }
    if dobj > 1e-6 {
        return Outcome::Disagree(format!("relative objective difference {dobj:.2e}"));
    }
    if du0 <= 1e-6 {
        return Outcome::Agree;
    }
    if flat_between(p, f, c) {
        return Outcome::Flat;
    }
    if f.objective < c.objective - 1e-12 * c.objective.abs().max(1.0) {
        return Outcome::ReferenceLimited;
    }
    Outcome::Disagree(format!("|Δu0| = {du0:.2e}"))
}

/// Prints what [`fast_agrees_with_clarabel_on_random_instances`] saw: the shares of the instance
/// features, the mean iterations `(cold, warm)`, the worst `(objective, |Δu0|, violation)` and
/// the exclusions `(non-unique, reference short, reference loose, fast AlmostSolved)`.
fn print_summary(
    shares: &Shares,
    (fast_iters, warm_iters): (u64, u64),
    (worst_obj, worst_u0, worst_viol): (f64, f64, f64),
    (flat, reference_limited, reference_loose, fast_almost): (usize, usize, usize, usize),
) {
    let pct = |k: usize| 100.0 * k as f64 / shares.total.max(1) as f64;
    println!(
        "{} feasible instances (n=1: {}, n=5: {}, n=40: {}); fast path {:.1} iterations on average",
        shares.total,
        shares.by_horizon[0],
        shares.by_horizon[1],
        shares.by_horizon[2],
        fast_iters as f64 / shares.total.max(1) as f64
    );
    println!(
        "active input bound: {:.1}%, non-zero slack: {:.1}%, hard constraints: {:.1}% (active in {:.1}%), some u = 0: {:.1}%",
        pct(shares.active_bounds),
        pct(shares.nonzero_slack),
        pct(shares.with_hard),
        pct(shares.active_hard),
        pct(shares.kink_zero)
    );
    println!(
        "warm-started (shifted reference plan): {:.1} iterations on average",
        warm_iters as f64 / shares.total.max(1) as f64
    );
    println!(
        "worst relative objective difference {worst_obj:.2e}, worst |Δu0| {worst_u0:.2e}, worst fast violation {worst_viol:.2e}"
    );
    println!(
        "excluded from the u0 check: non-unique {flat}, reference short of the minimiser {reference_limited}; \
         reference at default tolerance {reference_loose}; fast AlmostSolved {fast_almost}"
    );
}

#[test]
fn fast_agrees_with_clarabel_on_random_instances() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5EED_CAFE);
    // Each backend with the defaults the controllers use.
    let settings = SolverSettings::for_backend(Backend::Fast);
    let mut fast = new_solver(Backend::Fast, &settings);
    let mut reference = new_solver(Backend::Clarabel, &reference_settings());
    let mut fallback = new_solver(
        Backend::Clarabel,
        &SolverSettings::for_backend(Backend::Clarabel),
    );
    let mut warm = new_solver(Backend::Fast, &settings);
    let mut warm_iters = 0u64;
    let mut shares = Shares::default();
    let (mut worst_obj, mut worst_u0, mut worst_viol) = (0.0f64, 0.0f64, 0.0f64);
    let (mut flat, mut reference_limited, mut reference_loose, mut fast_almost) = (0, 0, 0, 0);
    let mut fast_iters = 0u64;
    let mut failures = Vec::new();
    for i in 0..N_FEASIBLE {
        let p = random_instance(&mut rng);
        let f = fast.solve(&p, None);
        let mut c = reference.solve(&p, None);
        if c.status != SolveStatus::Solved {
            // Clarabel cannot always reach 1e-11; its default-tolerance answer is the reference.
            reference_loose += 1;
            c = fallback.solve(&p, None);
        }
        assert_eq!(
            c.status,
            SolveStatus::Solved,
            "instance {i}: reference failed"
        );
        match f.status {
            SolveStatus::Solved => {}
            SolveStatus::AlmostSolved => {
                fast_almost += 1;
                println!("instance {i}: fast AlmostSolved");
            }
            s => {
                failures.push(format!(
                    "instance {i} (n = {}): fast status {s:?}",
                    p.horizon
                ));
                continue;
            }
        }
        fast_iters += f.iterations as u64;
        record(&mut shares, &p, &c);
        // Warm start from the reference plan shifted by one stage (what a receding-horizon
        // controller passes): same answer.
        let mut guess = c.clone();
        guess.u.rotate_left(1);
        let fw = warm.solve(&p, Some(&guess));
        warm_iters += fw.iterations as u64;
        if !fw.status.is_usable()
            || compare(&p, &fw, &c) != Outcome::Agree && compare(&p, &f, &c) == Outcome::Agree
        {
            failures.push(format!(
                "instance {i}: warm-started fast {:?}: {:?}",
                fw.status,
                compare(&p, &fw, &c)
            ));
        }
        worst_obj = worst_obj.max((f.objective - c.objective).abs() / c.objective.abs().max(1.0));
        worst_viol = worst_viol.max(max_constraint_violation(&p, &f));
        match compare(&p, &f, &c) {
            Outcome::Agree => worst_u0 = worst_u0.max((f.u[0] - c.u[0]).abs()),
            Outcome::Flat => {
                flat += 1;
                println!(
                    "instance {i}: non-unique minimiser, |Δu0| = {:.2e}",
                    (f.u[0] - c.u[0]).abs()
                );
            }
            Outcome::ReferenceLimited => {
                reference_limited += 1;
                println!(
                    "instance {i}: reference short of the minimiser (J_fast = {:.12e} < J_ref = {:.12e}), |Δu0| = {:.2e}",
                    f.objective,
                    c.objective,
                    (f.u[0] - c.u[0]).abs()
                );
            }
            Outcome::Disagree(why) => {
                failures.push(format!("instance {i} (n = {}): {why}", p.horizon))
            }
        }
    }
    print_summary(
        &shares,
        (fast_iters, warm_iters),
        (worst_obj, worst_u0, worst_viol),
        (flat, reference_limited, reference_loose, fast_almost),
    );
    let pct = |k: usize| 100.0 * k as f64 / shares.total.max(1) as f64;
    assert!(
        failures.is_empty(),
        "{} disagreements:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(shares.total >= 1000);
    assert!(
        pct(shares.active_bounds) >= 30.0,
        "too few active input bounds"
    );
    assert!(pct(shares.nonzero_slack) >= 20.0, "too few non-zero slacks");
    assert!(
        pct(shares.active_hard) >= 5.0,
        "too few active hard constraints"
    );
    assert!(
        flat + reference_limited <= shares.total / 100,
        "too many exclusions"
    );
    assert!(
        fast_almost <= shares.total / 100,
        "too many reduced-accuracy fast solves"
    );
}

#[test]
fn infeasible_instances_are_reported_by_both() {
    let mut rng = ChaCha8Rng::seed_from_u64(0xBAD_F00D);
    let settings = SolverSettings::default();
    let mut fast = new_solver(Backend::Fast, &settings);
    let mut clarabel = new_solver(Backend::Clarabel, &settings);
    let mut count = 0;
    let mut certified_by_ipm = 0;
    let mut clarabel_certified = 0;
    while count < N_INFEASIBLE {
        let base = random_instance(&mut rng);
        let p = make_infeasible(&mut rng, base);
        let f = fast.solve(&p, None);
        let c = clarabel.solve(&p, None);
        assert_eq!(
            f.status,
            SolveStatus::Infeasible,
            "fast on infeasible instance {count}"
        );
        // Clarabel occasionally runs out of iterations on a strongly penalised instance instead of
        // certifying it; it must never claim a usable solution.
        assert!(
            !c.status.is_usable(),
            "Clarabel {:?} on infeasible instance {count}",
            c.status
        );
        if c.status == SolveStatus::Infeasible {
            clarabel_certified += 1;
        }
        for s in [&f, &c] {
            assert_eq!(s.u.len(), p.horizon);
            assert!(s.u.iter().all(|v| v.is_finite()));
            assert!(s.objective.is_finite());
        }
        if f.iterations > 0 {
            certified_by_ipm += 1;
        }
        count += 1;
    }
    // The rest were decided by inspection (empty interval) or the exact reachable-set presolve.
    println!(
        "infeasible: fast {count}/{count} ({certified_by_ipm} by its IPM certificate, the rest by \
         inspection or the exact presolve), Clarabel {clarabel_certified}/{count}"
    );
    assert!(
        clarabel_certified * 100 >= count * 97,
        "Clarabel certified too few"
    );
    assert!(
        certified_by_ipm >= count / 5,
        "too few instances exercise the certificates"
    );
}

#[test]
fn presolve_and_embedding_do_not_change_the_solution() {
    // The reachable-set presolve drops constraints it proves inactive and the plain
    // (non-homogeneous) mode is used when the problem is feasible by construction: check both
    // against the full homogeneous solve.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut plain = FastSolver::new(SolverSettings::default());
    let mut full = FastSolver::new(SolverSettings::default());
    full.presolve_enabled = false;
    full.force_homogeneous = true;
    for seed in 0..40 {
        let p = if seed % 2 == 0 {
            instances::typical(seed, 40)
        } else {
            random_instance(&mut rng)
        };
        let a = plain.solve(&p, None);
        let b = full.solve(&p, None);
        assert_eq!(a.status, SolveStatus::Solved);
        assert_eq!(b.status, SolveStatus::Solved);
        assert!((a.objective - b.objective).abs() <= 1e-7 * a.objective.abs().max(1.0));
        assert!((a.u[0] - b.u[0]).abs() <= 1e-6, "{} vs {}", a.u[0], b.u[0]);
    }
}

#[test]
fn typical_instances_agree_and_solver_objects_are_reusable() {
    // Same solver objects across horizons and structures (Clarabel's data-update path and its
    // rebuild path; the fast path's workspace growth and reuse).
    let settings = SolverSettings::default();
    let mut fast = new_solver(Backend::Fast, &settings);
    let mut clarabel = new_solver(Backend::Clarabel, &reference_settings());
    for seed in 0..30 {
        let n = [40, 40, 5, 40, 1][seed as usize % 5];
        let p = instances::typical(seed, n);
        let f = fast.solve(&p, None);
        let c = clarabel.solve(&p, None);
        assert_eq!(f.status, SolveStatus::Solved);
        assert_eq!(c.status, SolveStatus::Solved);
        assert!((f.objective - c.objective).abs() <= 1e-6 * c.objective.abs().max(1.0));
        assert!((f.u[0] - c.u[0]).abs() <= 1e-6);
        assert!(max_constraint_violation(&p, &f) <= 1e-8);
        // The reported point is consistent: states rolled out, objective evaluated.
        assert_eq!(f.x, rollout(&p, &f.u));
        assert!(
            (evaluate_objective(&p, &f.u, &f.slack) - f.objective).abs()
                < 1e-12 * f.objective.max(1.0)
        );
    }
}

#[test]
fn clarabel_data_updates_match_rebuilds() {
    // Same structure (horizon, R ≠ 0, constraint stages) ⇒ the Clarabel object is updated in
    // place rather than rebuilt; the answers must be those of a fresh object.
    use crate::ClarabelSolver;
    let settings = reference_settings();
    let mut reused = ClarabelSolver::new(settings.clone());
    for seed in 0..12 {
        let p = instances::typical(seed, 40);
        let a = reused.solve(&p, None);
        let b = ClarabelSolver::new(settings.clone()).solve(&p, None);
        assert_eq!(a.status, SolveStatus::Solved);
        assert_eq!(b.status, SolveStatus::Solved);
        assert!((a.objective - b.objective).abs() <= 1e-8 * b.objective.abs().max(1.0));
        assert!(
            (a.u[0] - b.u[0]).abs() <= 1e-6,
            "seed {seed}: {} vs {}",
            a.u[0],
            b.u[0]
        );
    }
    assert_eq!(reused.rebuilds, 1);
    assert_eq!(reused.updates, 11);
}

/// The fast path with its default settings, and the same without the active-set polish.
fn fast_and_interior_point_alone() -> (FastSolver, FastSolver) {
    let settings = SolverSettings::for_backend(Backend::Fast);
    let fast = FastSolver::new(settings.clone());
    let mut ipm = FastSolver::new(settings);
    ipm.active_set_enabled = false;
    (fast, ipm)
}

/// The polish (active-set Newton method, accepted only through the certificate) against the
/// interior-point method alone, on random and on typical follower instances: the same answers,
/// never a worse objective, and the polish is actually used.
#[test]
fn polished_solves_agree_with_the_interior_point_method_alone() {
    let (mut polish, mut ipm) = fast_and_interior_point_alone();
    let mut rng = ChaCha8Rng::seed_from_u64(0x0090_115E);
    let mut problems: Vec<HorizonProblem> = (0..400).map(|_| random_instance(&mut rng)).collect();
    problems.extend((0..200).map(|seed| instances::typical(seed, 40)));
    let (mut polished, mut compared, mut flat) = (0, 0, 0);
    let mut worst_obj = 0.0f64;
    let mut failures = Vec::new();
    for (i, p) in problems.iter().enumerate() {
        let a = polish.solve(p, None);
        if polish.last_method != Method::Polish {
            continue;
        }
        polished += 1;
        assert_eq!(a.status, SolveStatus::Solved, "instance {i}");
        let b = ipm.solve(p, None);
        if b.status != SolveStatus::Solved {
            continue;
        }
        compared += 1;
        let scale = b.objective.abs().max(1.0);
        worst_obj = worst_obj.max((a.objective - b.objective).abs() / scale);
        if a.objective > b.objective + 1e-7 * scale {
            failures.push(format!(
                "instance {i}: polished objective {:.12e} above the interior point's {:.12e}",
                a.objective, b.objective
            ));
        }
        match compare(p, &a, &b) {
            Outcome::Agree | Outcome::ReferenceLimited => {}
            Outcome::Flat => flat += 1,
            Outcome::Disagree(why) => failures.push(format!("instance {i}: {why}")),
        }
    }
    println!(
        "polished {polished} of {} solves; compared {compared}, non-unique {flat}, worst relative \
         objective difference {worst_obj:.2e}",
        problems.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        polished >= problems.len() / 5,
        "the polish decided only {polished} solves"
    );
    assert!(flat <= compared / 50, "too many non-unique minimisers");
}

/// The feasible phase (the plain mode's residuals held at zero while the iterate keeps the linear
/// equations) against residuals evaluated every iteration, with and without the polish: the same
/// status, the same answer to well within the tolerances, and the phase actually used.
#[test]
fn feasible_phase_changes_no_answer() {
    let settings = SolverSettings::for_backend(Backend::Fast);
    let mut rng = ChaCha8Rng::seed_from_u64(0x00FE_A51B);
    let mut problems: Vec<HorizonProblem> = (0..300).map(|_| random_instance(&mut rng)).collect();
    problems.extend((0..150).map(|seed| instances::typical(seed, 40)));
    for polish in [false, true] {
        let mut lazy = FastSolver::new(settings.clone());
        let mut eager = FastSolver::new(settings.clone());
        lazy.active_set_enabled = polish;
        eager.active_set_enabled = polish;
        eager.feasible_phase_enabled = false;
        let (mut used, mut compared) = (0usize, 0usize);
        let mut failures = Vec::new();
        for (i, p) in problems.iter().enumerate() {
            let a = lazy.solve(p, None);
            let phase = lazy.last_feasible_iterations;
            let b = eager.solve(p, None);
            assert_eq!(eager.last_feasible_iterations, 0);
            if a.status != b.status {
                failures.push(format!("instance {i}: {:?} vs {:?}", a.status, b.status));
                continue;
            }
            if a.status != SolveStatus::Solved {
                continue;
            }
            compared += 1;
            used += usize::from(phase > 0);
            let scale = b.objective.abs().max(1.0);
            if (a.objective - b.objective).abs() > 1e-8 * scale {
                failures.push(format!(
                    "instance {i}: objective {:.12e} vs {:.12e}",
                    a.objective, b.objective
                ));
            }
            if (a.u[0] - b.u[0]).abs() > 1e-6 {
                failures.push(format!("instance {i}: u0 {} vs {}", a.u[0], b.u[0]));
            }
            // (With the polish, a rounding-level difference can flip whether it is accepted,
            // and its Newton steps count as iterations: there only the answers are compared.)
            if !polish && a.iterations.abs_diff(b.iterations) > 2 {
                failures.push(format!(
                    "instance {i}: {} vs {} iterations",
                    a.iterations, b.iterations
                ));
            }
        }
        println!("polish {polish}: feasible phase in {used} of {compared} solved instances");
        assert!(
            failures.is_empty(),
            "polish {polish}:\n{}",
            failures.join("\n")
        );
        // (With the polish most solves end at the start, before any interior-point iteration.)
        assert!(
            polish || used >= compared / 2,
            "the feasible phase ran in only {used} of {compared}"
        );
    }
}

/// The polish from a warm start's structure (before any interior-point iteration) against the
/// interior-point method alone: receding-horizon pairs (the shifted plan of a program as the
/// warm start of the same program from a moved state) and arbitrary warm starts. The same
/// answers, and the warm polish decides many of the pairs.
#[test]
fn warm_polished_solves_agree_with_the_interior_point_method_alone() {
    let (mut fast, mut ipm) = fast_and_interior_point_alone();
    let mut rng = ChaCha8Rng::seed_from_u64(0x0057_A27E);
    let (mut warm_polished, mut pairs) = (0, 0);
    let mut failures = Vec::new();
    for seed in 0..240u64 {
        let first = instances::typical(seed, 40);
        let prev = ipm.solve(&first, None);
        assert_eq!(prev.status, SolveStatus::Solved);
        let mut p = first.clone();
        p.x0 = prev.x[1];
        p.x0[0] += uniform(&mut rng, -0.05, 0.05);
        let mut warm = prev.clone();
        if seed % 4 == 3 {
            // An arbitrary plan: the certificate, not the guess, decides.
            warm.u = (0..p.horizon)
                .map(|k| uniform(&mut rng, p.u_lo[k], p.u_hi[k]))
                .collect();
        } else {
            warm.u.remove(0);
            warm.u.push(*warm.u.last().unwrap());
        }
        let a = fast.solve(&p, Some(&warm));
        let b = ipm.solve(&p, None);
        pairs += 1;
        if fast.last_method == Method::WarmPolish {
            warm_polished += 1;
        }
        if a.status != SolveStatus::Solved || b.status != SolveStatus::Solved {
            failures.push(format!("seed {seed}: {:?} vs {:?}", a.status, b.status));
            continue;
        }
        match compare(&p, &a, &b) {
            Outcome::Agree | Outcome::ReferenceLimited | Outcome::Flat => {}
            Outcome::Disagree(why) => failures.push(format!("seed {seed}: {why}")),
        }
        let scale = b.objective.abs().max(1.0);
        if a.objective > b.objective + 1e-7 * scale {
            failures.push(format!(
                "seed {seed}: objective {:.12e} above the interior point's {:.12e}",
                a.objective, b.objective
            ));
        }
    }
    println!("warm polish decided {warm_polished} of {pairs} solves");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        warm_polished >= pairs / 4,
        "the warm polish decided only {warm_polished} of {pairs}"
    );
}

/// `p` with its initial state made free within `x0 ⊕ P`, P the polygon `|n·e| ≤ h_n` over the
/// normals below (a box of half-widths `half` with its corners cut), as a controller with a
/// free nominal x̄(0) poses it (heavyhaul's `rpi_horizon`): two leading stages from x_0 = 0,
/// x_2 = x0 + [AB, B]·(u_0, u_1), the facets as soft constraints at stage 2 and the leading
/// inputs bounded by the box's reach through [AB, B]⁻¹. None if (A, B) is not controllable
/// enough to lift.
fn lifted(p: &HorizonProblem, half: Vec2) -> Option<HorizonProblem> {
    let ab = crate::algebra::mat_vec(&p.a, p.b);
    let det = ab[0] * p.b[1] - p.b[0] * ab[1];
    if det.abs() < 1e-3 * (1.0 + ab[0].hypot(ab[1]) * p.b[0].hypot(p.b[1])) {
        return None;
    }
    // [AB, B]⁻¹ row by row: (u_0, u_1) = inv · (x_2 − x0).
    let inv = [[p.b[1] / det, -p.b[0] / det], [-ab[1] / det, ab[0] / det]];
    let reach = |row: Vec2| row[0].abs() * half[0] + row[1].abs() * half[1];
    let mut q = p.clone();
    q.horizon += 2;
    q.x0 = [0.0, 0.0];
    q.affine.splice(0..0, [[0.0, 0.0], p.x0]);
    q.reference.splice(0..0, [[0.0, 0.0], [0.0, 0.0]]);
    q.u_lo.splice(0..0, [-reach(inv[0]), -reach(inv[1])]);
    q.u_hi.splice(0..0, [reach(inv[0]), reach(inv[1])]);
    for c in q.soft.iter_mut().chain(q.hard.iter_mut()) {
        c.stage += 2;
    }
    let diagonal = [1.0 / half[0], 1.0 / half[1]];
    for (n, h) in [
        ([1.0, 0.0], half[0]),
        ([0.0, 1.0], half[1]),
        (diagonal, 1.5),
        ([diagonal[0], -diagonal[1]], 1.5),
    ] {
        let nx = n[0] * p.x0[0] + n[1] * p.x0[1];
        q.soft.push(StateConstraint {
            stage: 2,
            g: n,
            h: nx - h,
        });
        q.soft.push(StateConstraint {
            stage: 2,
            g: [-n[0], -n[1]],
            h: -nx - h,
        });
    }
    Some(q)
}

/// [`compare`] on a lifted program, where u_0 and u_1 only place x_2 (the free initial state)
/// through [AB, B]⁻¹, which can magnify their differences far beyond x_2's: a |Δu0| beyond
/// 1e-6 counts as agreement when x_2 and the first input of the original program, u_2, agree
/// to 1e-6, or to 1e-9 of the objective where that is larger (the relative gap tolerance of
/// 1e-8 then admits such moves along a flat direction).
fn compare_lifted(p: &HorizonProblem, f: &HorizonSolution, c: &HorizonSolution) -> Outcome {
    match compare(p, f, c) {
        Outcome::Disagree(why) if why.starts_with("|Δu0|") => {
            let dx = (f.x[2][0] - c.x[2][0])
                .abs()
                .max((f.x[2][1] - c.x[2][1]).abs());
            let tol = 1e-6f64.max(1e-9 * c.objective.abs());
            if dx <= tol && (f.u[2] - c.u[2]).abs() <= tol {
                Outcome::Agree
            } else {
                Outcome::Disagree(format!("{why}, |Δx_2| = {dx:.2e}"))
            }
        }
        other => other,
    }
}

/// Lifted programs (a free initial state, see [`lifted`]): the fast path agrees with Clarabel
/// and with its interior-point method alone, and its polish decides most of them although stage
/// 1's norm terms sit at their apex whenever u_0 = 0 (they are folded into the kink of |u_0|:
/// `Data::kink0`); without the fold every such polish declined.
#[test]
fn lifted_free_initial_states_are_polished_and_agree() {
    let (mut fast, mut ipm) = fast_and_interior_point_alone();
    let mut reference = new_solver(Backend::Clarabel, &reference_settings());
    let mut rng = ChaCha8Rng::seed_from_u64(0x0F12_EE00);
    let mut problems: Vec<HorizonProblem> = (0..150)
        .filter_map(|seed| lifted(&instances::typical(seed, 40), [2.0, 0.2]))
        .collect();
    let typical = problems.len();
    problems.extend((0..300).filter_map(|_| {
        lifted(
            &random_instance(&mut rng),
            [uniform(&mut rng, 0.5, 5.0), 0.3],
        )
    }));
    let (mut polished, mut at_kink, mut compared) = (0, 0, 0);
    let mut failures = Vec::new();
    for (i, p) in problems.iter().enumerate() {
        let a = fast.solve(p, None);
        let by_polish = fast.last_method == Method::Polish;
        if i < typical && by_polish {
            polished += 1;
            at_kink += usize::from(a.u[0] == 0.0);
        }
        let b = ipm.solve(p, None);
        let c = reference.solve(p, None);
        if !a.status.is_usable() {
            failures.push(format!("instance {i}: fast {:?}", a.status));
            continue;
        }
        compared += 1;
        // Each reference only where it reached its own tolerances.
        for (other, name) in [(&b, "interior point"), (&c, "Clarabel")] {
            if other.status != SolveStatus::Solved {
                continue;
            }
            match compare_lifted(p, &a, other) {
                Outcome::Agree | Outcome::Flat | Outcome::ReferenceLimited => {}
                Outcome::Disagree(why) => failures.push(format!("instance {i} vs {name}: {why}")),
            }
        }
    }
    println!("lifted: polish decided {polished} of {typical} typical ({at_kink} with u_0 = 0); compared {compared} of {}", problems.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(compared >= problems.len() * 9 / 10);
    assert!(
        polished >= typical * 4 / 5,
        "the polish decided only {polished} of {typical}"
    );
    assert!(
        at_kink >= polished / 4,
        "too few polished optima at the folded kink"
    );
}
