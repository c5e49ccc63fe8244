//! Builds follower i's cone program (38)–(39) for one step: the known terms D_i over the horizon
//! from the leader's plan and the track map at the predicted positions, the input set U(μ0, v)
//! (tightened by the tube for Tube-MPC, eq. 33), the safety-spacing and speed constraints ϕ1–ϕ3
//! of eq. (28) (tightened, eq. 34), softened by exact penalties, and the terminal set X_f.
//!
//! The input is written as a deviation from the *holding input* u_hold = d_2/δ (the input that
//! keeps Δv constant given the leader's plan and the gradients, eq. 9): ū = u_hold + v, and the
//! cost penalises ‖R·v‖. This is how the paper's own stability proof reads the cost — in (A24)
//! the terminal stage costs ‖R·K_f·z‖, i.e. the terminal input K_f·z + d_2/δ minus its d_2/δ part.
//! Taken literally, ‖R·ū‖ with R = 50 against ‖Q·x‖ with Q = 0.5 prices the traction needed to
//! climb a gradient a hundred times above a metre of spacing error: the optimiser then lets the
//! followers fall behind on every climb. In the deviation variable the program keeps exactly the
//! [`HorizonProblem`] form: x⁺ = A x + B v + (D + B·u_hold), bounds shifted by u_hold.

use crate::control::context::ControlContext;
use crate::control::design::rpi::terminal::admissible_count;
use crate::control::design::rpi::RpiDesign;
use crate::control::design::tube::Tube;
use crate::control::follower::artificial::centre_input;
use crate::control::follower::FollowerObservation;
use crate::control::leader::gap_plan::LeaderAt;
use crate::error::Result;
use crate::solver::algebra::{add_scaled, dot};
use crate::solver::{HorizonProblem, StateConstraint, Vec2};

/// The program and the per-stage data the controller needs again (fallbacks, terminal law).
pub struct HorizonBuild {
    /// The program in the deviation input v = ū − u_hold.
    pub problem: HorizonProblem,
    /// u_hold per stage m = 0 ..= n (d^c_2: the input that holds Δv).
    pub hold_input: Vec<f64>,
    /// Leading stages before the nominal's stage 0 (2 when x̄(0) is free, see
    /// [`crate::control::follower::rpi_program`]; 0 otherwise): nominal stage m is the program's stage m + prefix.
    pub prefix: usize,
}

impl HorizonBuild {
    /// The actual input ū at nominal stage m from the program's deviation v.
    pub fn input(&self, m: usize, v: f64) -> f64 {
        v + self.hold_input[m]
    }
}

/// Builds the program from the initial state `x0` (the nominal x̄ for Tube-MPC, the measured x
/// for standard MPC); `tube` is the controller's own tube (zero for standard MPC).
pub fn build(
    ctx: &ControlContext,
    obs: &FollowerObservation,
    x0: Vec2,
    tube: &Tube,
) -> Result<HorizonBuild> {
    build_with(ctx, obs, x0, tube, None)
}

/// Where the RPI program's terminal set is centred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TerminalCentre {
    /// On the formation (x̄_n = 0), Mayne et al.'s set.
    Formation,
    /// On the artificial reference starting at x_c ([`crate::control::follower::artificial`]), for when the
    /// formation's set cannot be met.
    Artificial(Vec2),
}

/// [`build`] for a controller with a polygonal tube `rpi` (docs/method.md §13): ϕ2 is tightened by the
/// support function of Z itself rather than its box, and the terminal set is the RPI design's
/// (Gilbert–Tan set of its Riccati K_f, weight P), centred as asked.
#[allow(clippy::needless_range_loop)]
pub fn build_with(
    ctx: &ControlContext,
    obs: &FollowerObservation,
    x0: Vec2,
    tube: &Tube,
    rpi: Option<(&RpiDesign, TerminalCentre)>,
) -> Result<HorizonBuild> {
    let (rpi, centre) = match rpi {
        Some((d, c)) => (Some(d), c),
        None => (None, TerminalCentre::Formation),
    };
    let sc = ctx.scenario;
    let d = ctx.design;
    let n = ctx.horizon();
    let pl = &sc.platoon;
    let i = obs.index;
    let lead = obs.leader;
    let k = (i - 1) as f64;
    let model = &d.model;

    let mut affine = Vec::with_capacity(n);
    let mut u_lo = Vec::with_capacity(n);
    let mut u_hi = Vec::with_capacity(n);
    let mut hold_input = Vec::with_capacity(n + 1);
    let mut soft = Vec::with_capacity(3 * n + 2);

    let (pred_s, pred_v) = obs.predecessor_tube;
    let reference: Vec<Vec2> = match obs.predecessor {
        Some(t) => t.states.clone(),
        None => vec![[0.0, 0.0]; n + 1],
    };

    for m in 0..=n {
        let v1 = lead.speed_mps[m];
        let s1 = lead.position_m[m];
        let a1 = if m < n { lead.accel_mps2[m] } else { 0.0 };
        let d_i = k * (pl.time_headway_s * v1 + pl.standstill_spacing_m + pl.train_length_m);
        let at = LeaderAt {
            time_s: (lead.step + m) as f64 * ctx.delta_s(),
            position_m: s1,
            speed_mps: v1,
            accel_mps2: a1,
        };
        let own = ctx.offset_terms(i, at);
        let ahead = ctx.offset_terms(i - 1, at);
        // Predicted head position and speed of this follower.
        let s_i = (s1 - d_i - own.offset_m - obs.state[0]).max(sc.track.start_m());
        let v_i = (v1 - obs.state[1] - own.rate_mps).max(0.0);
        // Its own known acceleration: the gradient and its air brake's predicted force.
        let air = obs.air_accel_mps2.get(m).copied().unwrap_or(0.0);
        let p_i = ctx.grade_accel(s_i.min(sc.track.end_m()))? + air;
        let mut dc = model.continuous_affine(i, pl.time_headway_s, a1, v1, p_i);
        dc[1] += model.offset_affine(&own);
        hold_input.push(dc[1]);
        let lim = ctx.nominal_limits(v_i).tightened(tube.input_margin_mps2);
        if m < n {
            let d_m = model.discrete_affine(dc);
            let hold = dc[1];
            affine.push(add_scaled(d_m, hold, model.b));
            let (lo, hi) = if lim.is_empty() {
                let mid = 0.5 * (lim.u_min + lim.u_max);
                (mid, mid)
            } else {
                (lim.u_min, lim.u_max)
            };
            u_lo.push(lo - hold);
            u_hi.push(hi - hold);
        }
        if m == 0 {
            continue;
        }
        // Safety-spacing constraints on x_m against the predecessor's estimate (28)/(34).
        let r = reference[m];
        let base = pl.time_headway_s * v1 + pl.standstill_spacing_m - pl.safety_margin_m;
        let u_min = ctx.nominal_limits(v_i).u_min.min(-1e-6);
        let v_lim = ctx.speed_limit(s_i);
        let c = v_lim / u_min; // negative
        let tight_s = tube.spacing_bound_m + pred_s;
        let tight_v = tube.speed_bound_mps + pred_v;
        // The planned opening between this follower and its predecessor, and its rate.
        let opened = own.offset_m - ahead.offset_m;
        let opening_rate = own.rate_mps - ahead.rate_mps;
        // ϕ1: (Δs_i − Δs_{i−1}) + base − tight ≥ 0.
        soft.push(StateConstraint {
            stage: m,
            g: [1.0, 0.0],
            h: r[0] - base - opened + tight_s,
        });
        // ϕ2: (Δs_i − Δs_{i−1}) − c(Δv_i − Δv_{i−1}) + base − tight ≥ 0 (Pontryagin difference of
        // both tubes through both coefficients).
        let known = r[0] - c * r[1] - base - opened + c * opening_rate;
        let h = match rpi {
            None => known + tight_s + c.abs() * tight_v,
            Some(d) => known + d.z().support([1.0, -c]) + pred_s + c.abs() * pred_v,
        };
        soft.push(StateConstraint {
            stage: m,
            g: [1.0, -c],
            h,
        });
        // ϕ3: Δv_i − v_1 + v_lim − tube ≥ 0.
        soft.push(StateConstraint {
            stage: m,
            g: [0.0, 1.0],
            h: v1 - v_lim - own.rate_mps + tube.speed_bound_mps,
        });
        if let (true, Some(rd)) = (m == n, rpi) {
            terminal_set(
                &mut soft,
                n,
                rd,
                centre,
                lim.u_min - dc[1],
                lim.u_max - dc[1],
            )?;
        } else if m == n {
            // Terminal set X_f: K_f x̄ + d_2/δ ∈ Ū.
            let kf = d.k_f;
            soft.push(StateConstraint {
                stage: n,
                g: kf,
                h: lim.u_min - dc[1],
            });
            soft.push(StateConstraint {
                stage: n,
                g: [-kf[0], -kf[1]],
                h: dc[1] - lim.u_max,
            });
        }
    }

    Ok(HorizonBuild {
        problem: HorizonProblem {
            horizon: n,
            a: model.a,
            b: model.b,
            x0,
            affine,
            q: d.q,
            f: d.f,
            p: rpi.map_or(d.p, |r| r.p),
            r: d.r,
            reference,
            u_lo,
            u_hi,
            hard: Vec::new(),
            soft,
            slack_weight: sc.control.slack_weight,
        },
        hold_input,
        prefix: 0,
    })
}

/// The Gilbert–Tan terminal set of the RPI design at stage n about its centre c with input v_c,
/// v_lo − v_c ≤ K_f A_f^j (x̄_n − c) ≤ v_hi − v_c for j ≤ t*; (v_lo, v_hi) are the terminal
/// stage's tightened deviation-input bounds, (c, v_c) = (0, 0) for the formation (softened like
/// the paper's X_f, with unit normals). When 0 ∉ (v_lo − v_c, v_hi − v_c) (the formation's
/// holding input outside the bounds) no set is invariant for the terminal law; the paper's X_f
/// (j = 0 alone) is posed instead.
fn terminal_set(
    soft: &mut Vec<StateConstraint>,
    n: usize,
    r: &RpiDesign,
    centre: TerminalCentre,
    v_lo: f64,
    v_hi: f64,
) -> Result<()> {
    let (centre, v_lo, v_hi) = match centre {
        TerminalCentre::Formation => ([0.0, 0.0], v_lo, v_hi),
        TerminalCentre::Artificial(x_c) => {
            let v_c = centre_input(r.k_f, x_c, v_lo, v_hi);
            (x_c, v_lo - v_c, v_hi - v_c)
        }
    };
    rows_about(soft, n, r, centre, v_lo, v_hi)
}

/// The rows of the terminal set about the state `centre`, with the bounds already taken about
/// its input.
fn rows_about(
    soft: &mut Vec<StateConstraint>,
    n: usize,
    r: &RpiDesign,
    centre: Vec2,
    v_lo: f64,
    v_hi: f64,
) -> Result<()> {
    let dirs = &r.terminal_directions;
    let count = if v_lo < 0.0 && v_hi > 0.0 {
        admissible_count(dirs, v_lo, v_hi)?
    } else {
        1
    };
    for &c in &dirs[..count] {
        // Unit normals: the slack is then a distance in the state plane. The raw c_j = K_f A_f^j
        // are short (|c_j| ≈ 0.005), and against them the penalty per unit slack fell below the
        // constraint's multiplier: the exact penalty was not exact and the solver bought a slack
        // of ~1e-5 m/s² where the hard program is feasible.
        let norm = c[0].hypot(c[1]);
        let unit = [c[0] / norm, c[1] / norm];
        let shift = dot(unit, centre);
        soft.push(StateConstraint {
            stage: n,
            g: unit,
            h: v_lo / norm + shift,
        });
        soft.push(StateConstraint {
            stage: n,
            g: [-unit[0], -unit[1]],
            h: -v_hi / norm - shift,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::design::model::PredictionModel;
    use crate::control::design::rpi::mismatch::PlantMismatch;
    use crate::scenario::{Discretisation, RpiTubeSettings};
    use crate::solver::algebra::{diag, mat_vec, sub};
    use crate::train::Davis;

    fn design() -> (PredictionModel, RpiDesign) {
        let v = 68.0 / 3.6;
        let model = PredictionModel::new(&Davis::default(), v, 0.5, Discretisation::Zoh);
        let mismatch = PlantMismatch::new(&Davis::default(), v, 80.0 / 3.6);
        let s = RpiTubeSettings::default();
        let q = diag([0.5, 0.5]);
        let d = RpiDesign::new(&model, 0.00622, &mismatch, &s, &q, 50.0, 40).unwrap();
        (model, d)
    }

    fn meets(rows: &[StateConstraint], x: Vec2, tol: f64) -> bool {
        rows.iter().all(|c| dot(c.g, x) >= c.h - tol)
    }

    /// About the formation the rows are the Gilbert–Tan set itself; about an artificial reference
    /// (the leader asking more than the bounds allow: hold above the traction) they hold the
    /// reference's start, and the terminal law about the moving reference keeps every state of
    /// the set in the set about the moved reference, with its input within the bounds.
    #[test]
    fn the_terminal_set_about_an_artificial_reference_is_invariant_in_its_frame() {
        let (model, d) = design();
        let (a, b, k_f) = (model.a, model.b, d.k_f);
        // Deviation bounds of a terminal stage whose holding input is 0.004 above the traction.
        let (lo, hi) = (-0.05, -0.004);
        let affine = [b[0] * 0.004, b[1] * 0.004];
        let x_c = [0.8, 0.05];
        let v_c = centre_input(k_f, x_c, lo, hi);
        let mut rows = Vec::new();
        terminal_set(&mut rows, 40, &d, TerminalCentre::Artificial(x_c), lo, hi).unwrap();
        assert!(
            rows.len() >= 4 && meets(&rows, x_c, -1e-9),
            "x_c strictly inside"
        );
        // Vertices of the set, by pairs of rows.
        let mut vertices = Vec::new();
        for (i, r1) in rows.iter().enumerate() {
            for r2 in &rows[i + 1..] {
                let det = r1.g[0] * r2.g[1] - r1.g[1] * r2.g[0];
                if det.abs() < 1e-12 {
                    continue;
                }
                let x = [
                    (r1.h * r2.g[1] - r2.h * r1.g[1]) / det,
                    (r1.g[0] * r2.h - r2.g[0] * r1.h) / det,
                ];
                if meets(&rows, x, 1e-9) {
                    vertices.push(x);
                }
            }
        }
        assert!(vertices.len() >= 4);
        for x0 in vertices {
            let (mut x, mut r) = (x0, x_c);
            for _ in 0..200 {
                let u = v_c + dot(k_f, sub(x, r));
                assert!(u >= lo - 1e-9 && u <= hi + 1e-9, "input {u}");
                let step = |s: Vec2, v: f64| {
                    let m = mat_vec(&a, s);
                    [m[0] + b[0] * v + affine[0], m[1] + b[1] * v + affine[1]]
                };
                (x, r) = (step(x, u), step(r, v_c));
                let mut moved = Vec::new();
                rows_about(&mut moved, 40, &d, r, lo - v_c, hi - v_c).unwrap();
                assert!(
                    meets(&moved, x, 1e-9),
                    "left the set about the moved reference"
                );
            }
        }
        // About the formation (centre 0) the rows carry no shift.
        let (mut at_zero, mut plain) = (Vec::new(), Vec::new());
        terminal_set(&mut at_zero, 40, &d, TerminalCentre::Formation, -0.03, 0.02).unwrap();
        let count = admissible_count(&d.terminal_directions, -0.03, 0.02).unwrap();
        for &c in &d.terminal_directions[..count] {
            let n = c[0].hypot(c[1]);
            plain.push((c[0] / n, c[1] / n, -0.03 / n));
            plain.push((-c[0] / n, -c[1] / n, -0.02 / n));
        }
        let got: Vec<_> = at_zero.iter().map(|c| (c.g[0], c.g[1], c.h)).collect();
        assert_eq!(got, plain);
    }
}
