//! x̄(1|k): the nominal successor the tube is measured against, x(k+1) − x̄(1|k) ∈ Z. It is the
//! chosen x̄(0) and ū(0) moved on by the model under everything that is known once the step is
//! over, so that what is left is the disturbance W_η ⊕ W_m the tube holds:
//! - the leader's motion: its mean acceleration and, on the spacing channel, how it varied within
//!   the step (its travel against v₁δ + ā₁δ²/2);
//! - the follower's gradient, integrated exactly along the staircase the head passed
//!   ([`ControlContext::grade_zoh`]): a mean misplaces, on the spacing channel, a change within the step;
//! - the curvature of the follower's resistance along the *nominal* speed v̄ᵢ(τ): the model takes
//!   r(vᵢ)/M ≈ r(v₁)/M + h·Δv, whose residual ψ(v̄ᵢ) − ψ(v₁), ψ(v) = r(v)/M + h·v, is known on
//!   the nominal (Simpson's rule, exact for the quadratic Davis curve along a linear speed); only
//!   ψ(vᵢ) − ψ(v̄ᵢ), which the error ṽ drives, is left to W_m ([`super::mismatch`]);
//! - the input the plant got beyond the ancillary law (the safety filter, the rate limit), which
//!   the nominal takes over: it is not a disturbance but a known override.

use crate::control::context::ControlContext;
use crate::control::follower::Realized;
use crate::solver::algebra::Vec2;

/// What the follower chose at step k.
#[derive(Debug, Clone, Copy)]
pub struct Chosen {
    pub x_bar: Vec2,
    pub u_nominal: f64,
    /// ū(0) + K·(x − x̄(0)): the command the ancillary law gave.
    pub u_law: f64,
    /// x(k) − x̄(0).
    pub error: Vec2,
    /// The follower's measured speed at step k, m/s.
    pub speed_mps: f64,
}

/// x̄(1|k) for follower `index` (1-based) after the step `r`.
pub fn realised_successor(ctx: &ControlContext, index: usize, c: &Chosen, r: &Realized) -> Vec2 {
    let m = &ctx.design.model;
    let (dt, h) = (m.delta_s, m.h);
    let u = c.u_nominal + (r.u_commanded_mps2 - c.u_law);
    let td = ctx.scenario.platoon.time_headway_s;
    let (a1, v1) = (r.leader_accel_mps2, r.leader_speed_mps);
    // Air brake as a constant term; the gradient on its own below.
    let mut dc = m.continuous_affine(index, td, a1, v1, -r.air_brake_accel_mps2);
    dc[1] += r.offset_affine_mps2;
    let mut d = m.discrete_affine(dc);
    let grade = ctx.grade_zoh(r.path_m, h, dt).unwrap_or_else(|_| {
        // Off the map (cannot happen on a run's track): the start value held.
        let p = r.grade_accel_mps2 + r.air_brake_accel_mps2;
        [m.gamma[0][1] * p, m.gamma[1][1] * p]
    });
    d = [d[0] - grade[0], d[1] - grade[1]];
    d[0] += r.leader_travel_m - v1 * dt - 0.5 * a1 * dt * dt;
    let linear = m.step(c.x_bar, u, d);
    let correction = curvature_term(ctx, c, r, linear[1]);
    [linear[0] + correction[0], linear[1] + correction[1]]
}

/// ∫₀^δ col₂(e^{A^c(δ−τ)})·(r(v̄ᵢ(τ))/M − r(v₁(k))/M − h·Δv̄(τ)) dτ by Simpson's rule, v̄ᵢ linear in τ from
/// v̄ᵢ(0) = vᵢ(k) + ṽ(k) to v̄ᵢ(0) + ā₁δ − (Δv̄(1) − Δv̄(0)).
fn curvature_term(ctx: &ControlContext, c: &Chosen, r: &Realized, dv_bar_next: f64) -> Vec2 {
    let m = &ctx.design.model;
    let (dt, h) = (m.delta_s, m.h);
    let psi = |v: f64| m.davis.deceleration(v.max(0.0)) + h * v;
    let start = c.speed_mps + c.error[1];
    let end = start + r.leader_accel_mps2 * dt - (dv_bar_next - c.x_bar[1]);
    // The model's r(v₁(k))/M + h·Δv̄ = r(v₁(k))/M + h·(v₁(τ) − v̄ᵢ(τ)), v₁(τ) = v₁(k) + ā₁τ.
    let (rho1, v1, a1) = (
        m.davis.deceleration(r.leader_speed_mps.max(0.0)),
        r.leader_speed_mps,
        r.leader_accel_mps2,
    );
    let mut out = [0.0, 0.0];
    for (tau, weight) in [(0.0, 1.0), (0.5 * dt, 4.0), (dt, 1.0)] {
        let v = start + (end - start) * tau / dt;
        let k = zoh_kernel(h, dt - tau);
        let f = (psi(v) - rho1 - h * (v1 + a1 * tau)) * weight * dt / 6.0;
        out = [out[0] + k[0] * f, out[1] + k[1] * f];
    }
    out
}

/// col₂(e^{A^c t}) = [(e^{ht} − 1)/h, e^{ht}].
fn zoh_kernel(h: f64, t: f64) -> Vec2 {
    let e = (h * t).exp();
    if (h * t).abs() < 1e-8 {
        [t + h * t * t / 2.0, e]
    } else {
        [(e - 1.0) / h, e]
    }
}
