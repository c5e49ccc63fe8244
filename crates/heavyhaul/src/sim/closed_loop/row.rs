//! One row of `timeseries.csv`: a train's step as recorded.

use super::*;

/// The monitor's findings for one row.
#[derive(Clone, Copy)]
pub(super) struct Checks {
    pub(super) speed_violation: bool,
    pub(super) actuator_violation: bool,
    pub(super) spacing_violation: bool,
    pub(super) has_tube: bool,
}

/// Train `j`'s row of step `k`, from its state at the step's start.
pub(super) fn row(
    ctx: &ControlContext,
    time_s: f64,
    k: usize,
    j: usize,
    st: TrainState,
    t: &TrainStep,
    c: Checks,
) -> Row {
    let tube = t.tube.unwrap_or(ctx.design.tube);
    let (x, x_bar, force) = (t.x, t.x_bar, t.force_n);
    Row {
        time_s,
        step: k,
        train: j + 1,
        position_m: st.position_m,
        speed_mps: st.speed_mps,
        delta_s_m: t.x_true[0],
        delta_v_mps: t.x_true[1],
        controller_delta_s_m: x[0],
        controller_delta_v_mps: x[1],
        nominal_delta_s_m: x_bar[0],
        nominal_delta_v_mps: x_bar[1],
        tube_error_s_m: x[0] - x_bar[0],
        tube_error_v_mps: x[1] - x_bar[1],
        tube_bound_s_m: if c.has_tube {
            tube.spacing_bound_m
        } else {
            0.0
        },
        tube_bound_v_mps: if c.has_tube {
            tube.speed_bound_mps
        } else {
            0.0
        },
        u_nominal_mps2: t.u_nominal,
        u_commanded_mps2: t.u_commanded,
        u_applied_mps2: t.u_applied,
        force_kn: force / 1000.0,
        traction_kn: force.max(0.0) / 1000.0,
        braking_kn: (-force).max(0.0) / 1000.0,
        mu_actual: t.mu_actual,
        adhesion_limit_kn: ctx.scenario.locomotive.adhesion_force_n(t.mu_actual) / 1000.0,
        disturbance_mps2: t.w_mps2 + t.w_mu_mps2,
        gap_m: t.gap_m,
        safety_spacing_m: t.safety_spacing_m,
        desired_spacing_m: t.desired_spacing_m,
        gap_opening_m: t.gap_opening_m,
        speed_limit_mps: ctx.speed_limit(st.position_m),
        solve_time_s: t.solve.map_or(0.0, |s| s.time_s),
        solve_iterations: t.solve.map_or(0, |s| s.iterations),
        solver_status: t.solve.map(|s| s.status),
        fallback: t.fallback,
        max_slack: t.solve.map_or(0.0, |s| s.max_slack),
        artificial_reference: t.solve.is_some_and(|s| s.reposed),
        message_age_steps: t.message_age,
        safe_mode: t.safe_mode,
        safety_violation: c.spacing_violation,
        speed_limit_violation: c.speed_violation,
        actuator_violation: c.actuator_violation,
        air_brake_kn: t.air_brake_n / 1000.0,
        brake_pipe_reduction_kpa: t.brake_pipe_reduction_pa / 1000.0,
        mu_estimate: t.mu_estimate,
        design: t.design,
        tube_gauge: t.tube_gauge,
        coupler_force_max_tension_kn: t.coupler.map(|c| c.max_tension_n / 1000.0),
        coupler_max_tension_index: t.coupler.map(|c| c.tension_index),
        coupler_force_max_compression_kn: t.coupler.map(|c| c.max_compression_n / 1000.0),
        coupler_max_compression_index: t.coupler.map(|c| c.compression_index),
    }
}
