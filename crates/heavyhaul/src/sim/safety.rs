//! The safety monitor, checked at every step of every run: spacing against the safety spacing of
//! eq. (25), speed against the line limit (24), and the applied force against the actual adhesion
//! and the characteristics. Violations are counted and reported, never hidden.

use crate::control::context::ControlContext;

/// Tolerances: a violation is a real excess, not rounding.
pub const SPEED_TOLERANCE_MPS: f64 = 1e-6;
pub const FORCE_TOLERANCE_N: f64 = 1e-3;
pub const INPUT_TOLERANCE_MPS2: f64 = 1e-9;

/// The gap between a follower's head and its predecessor's tail (head positions).
pub fn gap_m(ctx: &ControlContext, prev_m: f64, own_m: f64) -> f64 {
    prev_m - own_m - ctx.scenario.train.length_m()
}

/// Speed and actuator checks of one train.
pub fn check_train(
    ctx: &ControlContext,
    position_m: f64,
    speed_mps: f64,
    u_commanded: f64,
    applied_force_n: f64,
    mu_actual: f64,
) -> (bool, bool) {
    let speed_violation = speed_mps > ctx.speed_limit(position_m) + SPEED_TOLERANCE_MPS;
    let nominal = ctx.nominal_limits(speed_mps);
    let loco = &ctx.scenario.locomotive;
    let over_force = applied_force_n
        > loco.max_traction_n(mu_actual, speed_mps) + FORCE_TOLERANCE_N
        || -applied_force_n > loco.max_braking_n(mu_actual, speed_mps) + FORCE_TOLERANCE_N;
    let over_input = u_commanded > nominal.u_max + INPUT_TOLERANCE_MPS2
        || u_commanded < nominal.u_min - INPUT_TOLERANCE_MPS2;
    (speed_violation, over_force || over_input)
}
