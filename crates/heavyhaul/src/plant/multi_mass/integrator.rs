//! The chain's implicit step: the two-stage, L-stable, stiffly accurate SDIRK method of
//! Alexander (1977), γ = 1 − 1/√2, order 2 on smooth dynamics. Each stage is a nonlinear system
//! in the masses' accelerations only (the positions and speeds follow from them), solved by
//! Newton's method; its Jacobian M − (hγ)²·∂F/∂x − hγ·∂F/∂v is tridiagonal (each coupling
//! touches two neighbours), so a Newton iteration costs O(n) with the Thomas algorithm. L-stability
//! damps the locked stage's unresolved modes (~1e8 N/m against 1e5 kg) instead of letting them
//! ring. The draft gear's kinks (slack closing, the locked stage) are crossed inside steps, where
//! the order drops locally: the tests measure the order on a smooth case and a kinked one.

use super::draft_gear::GearForce;
use super::vehicle_chain::{brake_force, VehicleChain};
use crate::brake::ShoeFriction;
use crate::error::{PlantError, Result};
use crate::track::TrackProfile;

/// γ of the SDIRK2 tableau.
pub const GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;
/// Newton stops when no acceleration moves by more than this, m/s². Far below what matters
/// (over a 0.02 s step 2e-9 m/s), and above the rounding floor: at 4e4 m one ulp of position
/// times the locked stiffness over a wagon's mass is ~1e-9 m/s².
const NEWTON_TOLERANCE_MPS2: f64 = 1e-7;
const NEWTON_MAX_ITERATIONS: usize = 30;

/// What acts on the chain over a sub-step, besides the couplings.
#[derive(Debug, Clone, Copy)]
pub struct Loads<'a> {
    /// Traction (+) or braking (−) of the locomotive, on mass 0, N.
    pub locomotive_force_n: f64,
    /// Additive disturbance, the same acceleration on every mass, m/s².
    pub extra_mps2: f64,
    /// Air-brake shoe force per mass, N (empty: no air brake).
    pub shoe_n: &'a [f64],
    pub friction: ShoeFriction,
}

/// Buffers of one chain, reused from step to step (no allocation per step).
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    stage_accel: [Vec<f64>; 2],
    base_x: Vec<f64>,
    base_v: Vec<f64>,
    newton_step: Vec<f64>,
    previous: Vec<f64>,
    pub(super) x: Vec<f64>,
    pub(super) v: Vec<f64>,
    residual: Vec<f64>,
    diag: Vec<f64>,
    off: Vec<f64>,
    scratch: Vec<f64>,
    grade_n: Vec<f64>,
    /// Coupling forces after the last stage, N (tension +).
    pub(super) tension_n: Vec<f64>,
}

impl Workspace {
    pub fn new(n: usize) -> Self {
        let z = vec![0.0; n];
        Workspace {
            stage_accel: [z.clone(), z.clone()],
            base_x: z.clone(),
            base_v: z.clone(),
            newton_step: z.clone(),
            previous: z.clone(),
            x: z.clone(),
            v: z.clone(),
            residual: z.clone(),
            diag: z.clone(),
            off: z.clone(),
            scratch: z.clone(),
            grade_n: z.clone(),
            tension_n: z,
        }
    }
}

/// One SDIRK2 step of length `h` from (x, v), in place. The accelerations of the last step
/// (`accel`) start Newton and are updated. Returns false when Newton did not converge (the state
/// is then left unchanged).
pub fn sdirk2_step(
    chain: &VehicleChain,
    track: &TrackProfile,
    loads: &Loads,
    (x, v, accel): (&mut [f64], &mut [f64], &mut [f64]),
    h: f64,
    ws: &mut Workspace,
) -> Result<bool> {
    let n = chain.len();
    let a = h * GAMMA;
    // Stage 1 from (x, v).
    let mut k1 = std::mem::take(&mut ws.stage_accel[0]);
    k1.copy_from_slice(accel);
    let ok1 = stage(chain, track, loads, (x, v), a, &mut k1, ws)?;
    // Stage 2 from y + h(1−γ)K1, where K1 = (V1, k1).
    let mut k2 = std::mem::take(&mut ws.stage_accel[1]);
    k2.copy_from_slice(&k1);
    let b = h * (1.0 - GAMMA);
    let mut xb = std::mem::take(&mut ws.base_x);
    let mut vb = std::mem::take(&mut ws.base_v);
    for j in 0..n {
        xb[j] = x[j] + b * ws.v[j];
        vb[j] = v[j] + b * k1[j];
    }
    let ok2 = ok1 && stage(chain, track, loads, (&xb, &vb), a, &mut k2, ws)?;
    if ok2 {
        // Stiffly accurate: the step's result is stage 2's value.
        x.copy_from_slice(&ws.x);
        v.copy_from_slice(&ws.v);
        accel.copy_from_slice(&k2);
    }
    ws.stage_accel = [k1, k2];
    ws.base_x = xb;
    ws.base_v = vb;
    Ok(ok2)
}

/// Solves one stage for the accelerations `k`: m·k = F(xb + a·vb + a²·k, vb + a·k). Leaves the
/// stage's positions and speeds in `ws.x`, `ws.v` and the coupling forces in `ws.tension_n`.
fn stage(
    chain: &VehicleChain,
    track: &TrackProfile,
    loads: &Loads,
    (xb, vb): (&[f64], &[f64]),
    a: f64,
    k: &mut [f64],
    ws: &mut Workspace,
) -> Result<bool> {
    let n = chain.len();
    let set_state = |ws: &mut Workspace, k: &[f64]| {
        for j in 0..n {
            ws.x[j] = xb[j] + a * vb[j] + a * a * k[j];
            ws.v[j] = vb[j] + a * k[j];
        }
    };
    set_state(ws, k);
    // The gradient force is piecewise constant in position: taken at the predicted stage
    // positions and held through Newton (its slope is zero where it is defined).
    for j in 0..n {
        ws.grade_n[j] = chain.grade_force_n(track, j, ws.x[j])?;
    }
    let mut norm = assemble(chain, loads, a, k, ws);
    for _ in 0..NEWTON_MAX_ITERATIONS {
        solve_tridiagonal(ws);
        ws.newton_step.copy_from_slice(&ws.residual);
        ws.previous.copy_from_slice(k);
        // Damped Newton: the tanh of the rate transition sends a full step far past the root
        // from where it is saturated, so a step that does not lower the residual is halved.
        let mut fraction = 1.0;
        loop {
            for ((k, p), d) in k.iter_mut().zip(&ws.previous).zip(&ws.newton_step) {
                *k = p + fraction * d;
            }
            set_state(ws, k);
            let trial = assemble(chain, loads, a, k, ws);
            if !trial.is_finite() {
                return Err(PlantError::NonFiniteNewtonStep.into());
            }
            if trial <= (1.0 - 1e-4 * fraction) * norm || fraction < 1.0 / 1024.0 {
                norm = trial;
                break;
            }
            fraction *= 0.5;
        }
        let moved = ws.newton_step.iter().fold(0.0_f64, |m, v| m.max(v.abs())) * fraction;
        if moved <= NEWTON_TOLERANCE_MPS2 {
            // The forces at the converged state, for the record.
            for j in 0..n - 1 {
                ws.tension_n[j] = coupling(chain, ws, j).force_n;
            }
            return Ok(true);
        }
    }
    Ok(false)
}

fn coupling(chain: &VehicleChain, ws: &Workspace, j: usize) -> GearForce {
    let ext = chain.extension_m(&ws.x, j);
    chain.gear.force(ext, ws.v[j] - ws.v[j + 1])
}

/// The Newton system at the current stage state: `ws.residual` = F − m·k (the right-hand side
/// of J·Δk = −R), `ws.diag`/`ws.off` = J. Returns the residual's squared norm.
fn assemble(chain: &VehicleChain, loads: &Loads, a: f64, k: &[f64], ws: &mut Workspace) -> f64 {
    let n = chain.len();
    for (j, &kj) in k.iter().enumerate() {
        let m = chain.masses_kg[j];
        let res = chain.resistance(j, ws.v[j]);
        let shoe = loads.shoe_n.get(j).copied().unwrap_or(0.0);
        let brake = brake_force(shoe, loads.friction, ws.v[j]);
        let traction = if j == 0 {
            loads.locomotive_force_n
        } else {
            0.0
        };
        let external =
            traction + m * loads.extra_mps2 - res.force_n - brake.force_n - ws.grade_n[j];
        ws.residual[j] = external - m * kj;
        ws.diag[j] = m + a * (res.slope_n_s_per_m + brake.slope_n_s_per_m);
    }
    for j in 0..n - 1 {
        let g = coupling(chain, ws, j);
        ws.residual[j] -= g.force_n;
        ws.residual[j + 1] += g.force_n;
        let stiff = a * a * g.stiffness_n_per_m + a * g.damping_n_s_per_m;
        ws.diag[j] += stiff;
        ws.diag[j + 1] += stiff;
        ws.off[j] = -stiff;
    }
    ws.residual.iter().map(|r| r * r).sum()
}

/// Solves the symmetric tridiagonal J·Δ = r in place (`ws.residual` becomes Δ): the Thomas
/// algorithm, stable here because J is diagonally dominant (all slopes are ≥ 0).
fn solve_tridiagonal(ws: &mut Workspace) {
    let n = ws.diag.len();
    let (d, e, r, c) = (&ws.diag, &ws.off, &mut ws.residual, &mut ws.scratch);
    let mut pivot = d[0];
    r[0] /= pivot;
    for j in 1..n {
        c[j - 1] = e[j - 1] / pivot;
        pivot = d[j] - e[j - 1] * c[j - 1];
        r[j] = (r[j] - e[j - 1] * r[j - 1]) / pivot;
    }
    for j in (0..n - 1).rev() {
        r[j] -= c[j] * r[j + 1];
    }
}

/// Brake shoe forces per mass from the per-wagon shoe forces (in train order), into `out`.
pub fn shoe_per_mass(
    chain: &VehicleChain,
    wagon_shoe_n: impl Iterator<Item = f64>,
    out: &mut Vec<f64>,
) {
    out.clear();
    out.resize(chain.len(), 0.0);
    for (w, f) in wagon_shoe_n.enumerate() {
        out[chain.mass_of_wagon[w]] += f;
    }
}
