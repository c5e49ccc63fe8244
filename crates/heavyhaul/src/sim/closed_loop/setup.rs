//! What a run sets up before its first step: the look-ahead profile, the leader's nominal run
//! (motion and air schedule), the design with the air brake's spread, the gap plan, and the
//! trains' initial states.

use super::*;

/// The gap openings of the run, when the scenario plans gaps (docs/method.md §12).
pub(super) fn plan_gaps(
    scenario: &Scenario,
    design: &ControlDesign,
    grade_map: &GradeForceMap,
    nominal: Option<&NominalRun>,
) -> Result<Option<GapPlan>> {
    let ls = &scenario.leader;
    let Some(nominal) = nominal.filter(|_| ls.gap_planning) else {
        return Ok(None);
    };
    let ctx = ControlContext::new(scenario, design).with_grade_map(grade_map);
    let planner = GapPlanner {
        margin_m: ls.gap_margin_m,
        opening_accel_mps2: ls.gap_opening_accel_mps2,
        reference: ls.gap_reference,
    };
    let plan = planner.plan(&ctx, &nominal.motion)?;
    check_room(&ctx.with_gap_plan(Some(&plan)))?;
    Ok(Some(plan))
}

/// The gaps planned at the start must leave the last train on the track.
pub(super) fn check_room(ctx: &ControlContext) -> Result<()> {
    let sc = ctx.scenario;
    let first_head = sc.track.start_m() + sc.train.length_m();
    let last = initial_states(ctx)
        .last()
        .map_or(first_head, |s| s.position_m);
    if last < first_head {
        return Err(Error::Other(format!(
            "the gaps planned at the start put the last train's head at {last:.0} m, before {first_head:.0} m where the track has room for it; set [platoon] leader_start_m to at least {:.0} m",
            sc.platoon.leader_start_m + first_head - last
        )));
    }
    Ok(())
}

/// No train may start above the line limit where it stands (a run would count that as a
/// violation no controller could avoid).
pub(super) fn check_start_speeds(ctx: &ControlContext, states: &[TrainState]) -> Result<()> {
    for (j, st) in states.iter().enumerate() {
        let limit = ctx.speed_limit(st.position_m);
        if st.speed_mps > limit + safety::SPEED_TOLERANCE_MPS {
            return Err(Error::Other(format!(
                "train {} starts at km {:.2} at {:.1} km/h, above the line limit of {:.1} km/h there; lower [platoon] initial_speed_kmh or move [platoon] leader_start_m",
                j + 1,
                st.position_m / 1000.0,
                st.speed_mps * 3.6,
                limit * 3.6
            )));
        }
    }
    Ok(())
}

/// The leader's nominal run, when gap planning or the air brake needs it (docs/method.md §12).
pub(super) fn nominal_leader_run(
    scenario: &Scenario,
    design: &ControlDesign,
    grade_map: &GradeForceMap,
    envelope: &Option<SpeedEnvelope>,
    steps: usize,
) -> Result<Option<NominalRun>> {
    if !(scenario.leader.gap_planning || scenario.air_brake.enabled) {
        return Ok(None);
    }
    let ctx = ControlContext::new(scenario, design).with_grade_map(grade_map);
    let leader = initial_states(&ctx)[0];
    nominal_run(&ctx, envelope.as_ref(), leader, steps).map(Some)
}

/// The design with the air brake's force spread added to η (docs/method.md §12): ± the spread of the
/// deepest application the schedule makes, at standstill (where the shoe friction is highest).
pub(super) fn with_air_brake_spread(
    scenario: &Scenario,
    design: ControlDesign,
    nominal: Option<&NominalRun>,
) -> Result<ControlDesign> {
    let ab = &scenario.air_brake;
    let deepest = nominal.map_or(0.0, |n| n.schedule.deepest_reduction_pa());
    if !ab.enabled || deepest == 0.0 || ab.pressure_spread_fraction == 0.0 {
        return Ok(design);
    }
    let wagons = scenario.train.consist.wagon_count();
    let decel = ab.steady_decel_mps2(deepest, 0.0, wagons, scenario.train.mass_kg());
    design.with_extra_disturbance(scenario, ab.pressure_spread_fraction * decel)
}

/// The formation's look-ahead profile, when the scenario's leader looks ahead (docs/method.md §12).
/// With `offsets` (heads behind the leader's), the profile of those trains only: `[0.0]` gives
/// one train's own braking curve.
pub(super) fn look_ahead_envelope(
    scenario: &Scenario,
    design: &ControlDesign,
    grade_map: &GradeForceMap,
    offsets: Option<&[f64]>,
) -> Result<Option<SpeedEnvelope>> {
    if !scenario.leader.look_ahead {
        return Ok(None);
    }
    let ctx = ControlContext::new(scenario, design).with_grade_map(grade_map);
    let ab = &scenario.air_brake;
    let (wagons, mass) = (
        scenario.train.consist.wagon_count(),
        scenario.train.mass_kg(),
    );
    let share = scenario.leader.air_brake_share;
    // The air brake's planned share of full service (zero when the trains have none).
    let air = |v: f64| share * ab.full_service_decel_mps2(v, wagons, mass);
    let braking = PlannedBraking {
        mu: design.mu0 * scenario.adhesion.actual_min_factor,
        electric_share: scenario.leader.electric_brake_share,
        air_decel_mps2: &air,
    };
    let formation = formation_offsets(&ctx);
    let offsets = offsets.unwrap_or(&formation);
    formation_envelope(&ctx, &braking, offsets).map(Some)
}

/// The least speed that clears the climbs ahead at full traction on the worst adhesion of the
/// design range (with the look-ahead; see [`momentum_envelope`]).
pub(super) fn momentum_floor(
    scenario: &Scenario,
    design: &ControlDesign,
    grade_map: &GradeForceMap,
) -> Result<Option<SpeedEnvelope>> {
    if !scenario.leader.look_ahead {
        return Ok(None);
    }
    let ctx = ControlContext::new(scenario, design).with_grade_map(grade_map);
    let mu = design.mu0 * scenario.adhesion.actual_min_factor;
    momentum_envelope(&ctx, mu).map(Some)
}

/// Initial states: Δv_i = v_1 − v_i, Δs_i = s_1 − s_i − d_i.
pub(super) fn initial_states(ctx: &ControlContext) -> Vec<TrainState> {
    let pl = &ctx.scenario.platoon;
    let v1 = pl.initial_speed_mps;
    (0..pl.trains)
        .map(|j| {
            if j == 0 {
                TrainState {
                    position_m: pl.leader_start_m,
                    speed_mps: v1,
                }
            } else {
                let at = LeaderAt {
                    time_s: 0.0,
                    position_m: pl.leader_start_m,
                    speed_mps: v1,
                    accel_mps2: 0.0,
                };
                let opened = ctx.offset_terms(j + 1, at);
                TrainState {
                    position_m: pl.leader_start_m
                        - j as f64 * ctx.desired_gap(v1)
                        - opened.offset_m
                        - pl.initial_spacing_error_m,
                    speed_mps: v1 - opened.rate_mps - pl.initial_speed_error_mps,
                }
            }
        })
        .collect()
}
