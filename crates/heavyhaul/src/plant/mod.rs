//! The simulated "real" train (docs/method.md §3.5): the train-level nonlinear model (4),
//! M·dv/dt = F − r(v) − F_g(s), ds/dt = v, with the full quadratic resistance and the per-vehicle
//! gradient force, integrated by classical RK4 sub-steps under a zero-order-hold force.
//!
//! With an air brake ([`Plant::advance_with_air_brake`]) the wagons' retarding force
//! F_air = Σ_j K_j·φ(v) enters the derivative: the shoe-force sum Σ_j K_j is held over each
//! sub-step at its value at the sub-step's midpoint (the brake state itself is advanced exactly,
//! in two halves), φ(v) follows the speed inside the RK4 stages. F_air opposes motion while
//! v > 0; at standstill it holds the train against whatever would move it forward, up to F_air.
//! Without an air brake the arithmetic is the plain model's, unchanged.

pub mod multi_mass;

use crate::brake::{AirBrake, ShoeFriction};
use crate::error::{PlantError, Result};
use crate::solver::algebra::{add_scaled, Vec2};
use crate::track::TrackProfile;
use crate::train::Train;
use serde::Serialize;

/// Position of the train head and its speed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrainState {
    pub position_m: f64,
    pub speed_mps: f64,
}

/// One classical RK4 step of a two-state ODE y' = f(y).
pub fn rk4_step<F>(f: &mut F, y: Vec2, h: f64) -> Result<Vec2>
where
    F: FnMut(Vec2) -> Result<Vec2>,
{
    let k1 = f(y)?;
    let k2 = f(add_scaled(y, 0.5 * h, k1))?;
    let k3 = f(add_scaled(y, 0.5 * h, k2))?;
    let k4 = f(add_scaled(y, h, k3))?;
    Ok([
        y[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        y[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
    ])
}

/// A plant step's sub-steps: their count and length for `period_s` cut into steps of at most
/// `substep_s`, after checking the step's input (`plant` names the plant in the error).
pub(crate) fn substeps(
    plant: &'static str,
    (force_n, extra_mps2): (f64, f64),
    period_s: f64,
    substep_s: f64,
) -> Result<(usize, f64)> {
    if !(force_n.is_finite() && extra_mps2.is_finite() && period_s > 0.0) {
        return Err(PlantError::NonFiniteInput {
            plant,
            force_n,
            extra_mps2,
            period_s,
        }
        .into());
    }
    let n = (period_s / substep_s).ceil().max(1.0) as usize;
    Ok((n, period_s / n as f64))
}

/// The plant of one train on a track.
#[derive(Debug, Clone)]
pub struct Plant<'a> {
    pub train: &'a Train,
    pub track: &'a TrackProfile,
    /// RK4 sub-step, s (≤ 0.1 s, docs/method.md §3.5).
    pub substep_s: f64,
    /// The precomputed exact gradient force; the per-vehicle sum when absent.
    pub grade_map: Option<&'a crate::train::grade_map::GradeForceMap>,
}

impl Plant<'_> {
    /// d/dt [s, v] under a traction (+) or braking (−) force `force_n` plus an extra acceleration
    /// `extra_mps2` (the equivalent disturbance w of eq. 6).
    pub fn derivative(&self, y: Vec2, force_n: f64, extra_mps2: f64) -> Result<Vec2> {
        let m = self.train.mass_kg();
        let v = y[1].max(0.0);
        let resist = self.train.running_resistance_n(v);
        let grade = match self.grade_map {
            Some(m) => m.force_n(y[0])?,
            None => self.train.grade_force_n(self.track, y[0])?,
        };
        Ok([v, (force_n - resist - grade) / m + extra_mps2])
    }

    /// [`Plant::derivative`] with the air brake's shoe-force sum `shoe_n` (N) and friction.
    fn braked_derivative(
        &self,
        y: Vec2,
        force_n: f64,
        extra_mps2: f64,
        (shoe_n, friction): (f64, ShoeFriction),
    ) -> Result<Vec2> {
        let [ds, free] = self.derivative(y, force_n, extra_mps2)?;
        let air_mps2 = shoe_n * friction.at(ds) / self.train.mass_kg();
        let accel = if ds > 0.0 {
            free - air_mps2
        } else if free > 0.0 {
            (free - air_mps2).max(0.0)
        } else {
            free
        };
        Ok([ds, accel])
    }

    /// Advances by `period_s` with the force held constant (zero-order hold), in equal sub-steps
    /// no longer than `substep_s`. A train that would roll backwards is held at standstill: the
    /// model has no reverse running, and the Davis c0 term is static friction at v = 0.
    pub fn advance(
        &self,
        state: TrainState,
        force_n: f64,
        extra_mps2: f64,
        period_s: f64,
    ) -> Result<TrainState> {
        self.advance_inner(state, force_n, extra_mps2, period_s, None)
    }

    /// [`Plant::advance`] with the wagons' air brake, which is advanced by `period_s` too.
    pub fn advance_with_air_brake(
        &self,
        state: TrainState,
        force_n: f64,
        extra_mps2: f64,
        period_s: f64,
        brake: &mut AirBrake,
    ) -> Result<TrainState> {
        self.advance_inner(state, force_n, extra_mps2, period_s, Some(brake))
    }

    fn advance_inner(
        &self,
        state: TrainState,
        force_n: f64,
        extra_mps2: f64,
        period_s: f64,
        mut brake: Option<&mut AirBrake>,
    ) -> Result<TrainState> {
        let (n, h) = substeps("plant", (force_n, extra_mps2), period_s, self.substep_s)?;
        let mut y = [state.position_m, state.speed_mps];
        for _ in 0..n {
            y = match brake.as_deref_mut() {
                None => {
                    let mut f = |y: Vec2| self.derivative(y, force_n, extra_mps2);
                    rk4_step(&mut f, y, h)?
                }
                Some(b) => {
                    b.advance(0.5 * h);
                    let held = (b.shoe_force_n(), b.settings().friction);
                    b.advance(0.5 * h);
                    let mut f = |y: Vec2| self.braked_derivative(y, force_n, extra_mps2, held);
                    rk4_step(&mut f, y, h)?
                }
            };
            if y[1] < 0.0 {
                y[1] = 0.0;
            }
        }
        Ok(TrainState {
            position_m: y[0],
            speed_mps: y[1],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::track::Segment;
    use crate::train::{Consist, Davis};
    use crate::units::G;

    fn grade_track(g: f64) -> TrackProfile {
        TrackProfile::new(
            &[Segment {
                start_m: 0.0,
                gradient_permille: g,
                curve_radius_m: None,
                speed_limit_kmh: 80.0,
            }],
            200_000.0,
        )
        .unwrap()
    }

    #[test]
    fn constant_force_without_resistance_is_exact() {
        let train = Train::new(
            Consist::default(),
            Davis {
                c0: 0.0,
                c1: 0.0,
                c2: 0.0,
            },
        );
        let track = grade_track(0.0);
        let plant = Plant {
            train: &train,
            track: &track,
            substep_s: 0.1,
            grade_map: None,
        };
        let f = 300.0e3;
        let a = f / train.mass_kg();
        let mut s = TrainState {
            position_m: 1000.0,
            speed_mps: 15.0,
        };
        for _ in 0..100 {
            s = plant.advance(s, f, 0.0, 0.5).unwrap();
        }
        let t = 50.0;
        assert!((s.speed_mps - (15.0 + a * t)).abs() < 1e-10);
        assert!((s.position_m - (1000.0 + 15.0 * t + 0.5 * a * t * t)).abs() < 1e-8);
    }

    /// Coasting on a constant grade with quadratic resistance: v' = −α((v + β/2)² + ω²), whose
    /// solution is v + β/2 = ω·tan(θ0 − αωt), s = −βt/2 + ln(cos(θ0 − αωt)/cos θ0)/α.
    fn coasting_exact(d: &Davis, grade: f64, v0: f64, t: f64) -> (f64, f64) {
        let alpha = d.c2 * G / 1000.0;
        let beta = d.c1 / d.c2;
        let gamma = (d.c0 + grade) / d.c2;
        let omega = (gamma - beta * beta / 4.0).sqrt();
        let th0 = ((v0 + beta / 2.0) / omega).atan();
        let th = th0 - alpha * omega * t;
        let v = omega * th.tan() - beta / 2.0;
        let s = -beta * t / 2.0 + (th.cos() / th0.cos()).ln() / alpha;
        (s, v)
    }

    #[test]
    fn coasting_matches_analytic_solution_with_fourth_order_convergence() {
        let davis = Davis::default();
        let train = Train::new(Consist::default(), davis);
        let grade = 5.0;
        let track = grade_track(grade);
        let (v0, t_end) = (30.0, 240.0);
        let (s_ex, v_ex) = coasting_exact(&davis, grade, v0, t_end);
        assert!(v_ex > 5.0, "stays moving: {v_ex}");
        let mut errors = Vec::new();
        for h in [8.0, 4.0, 2.0] {
            let plant = Plant {
                train: &train,
                track: &track,
                substep_s: h,
                grade_map: None,
            };
            let mut st = TrainState {
                position_m: 1000.0,
                speed_mps: v0,
            };
            let steps = (t_end / 8.0) as usize;
            for _ in 0..steps {
                st = plant.advance(st, 0.0, 0.0, 8.0).unwrap();
            }
            let err = (st.speed_mps - v_ex).abs() + (st.position_m - 1000.0 - s_ex).abs() / 100.0;
            errors.push(err);
        }
        let fine = Plant {
            train: &train,
            track: &track,
            substep_s: 0.1,
            grade_map: None,
        };
        let mut st = TrainState {
            position_m: 1000.0,
            speed_mps: v0,
        };
        for _ in 0..(t_end / 0.5) as usize {
            st = fine.advance(st, 0.0, 0.0, 0.5).unwrap();
        }
        assert!(
            (st.speed_mps - v_ex).abs() < 1e-9,
            "{} vs {v_ex}",
            st.speed_mps
        );
        assert!((st.position_m - 1000.0 - s_ex).abs() < 1e-6);
        for w in errors.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                ratio > 12.0 && ratio < 20.0,
                "order-4 ratio expected ≈ 16, got {ratio} ({errors:?})"
            );
        }
    }

    #[test]
    fn off_track_and_non_finite_inputs_are_errors() {
        let train = Train::new(Consist::default(), Davis::default());
        let track = grade_track(0.0);
        let plant = Plant {
            train: &train,
            track: &track,
            substep_s: 0.1,
            grade_map: None,
        };
        let s = TrainState {
            position_m: 199_999.0,
            speed_mps: 20.0,
        };
        assert!(plant.advance(s, 0.0, 0.0, 0.5).is_err());
        let s = TrainState {
            position_m: 1000.0,
            speed_mps: 20.0,
        };
        assert!(plant.advance(s, f64::NAN, 0.0, 0.5).is_err());
    }

    fn full_service_brake(train: &Train) -> AirBrake {
        let settings = crate::brake::AirBrakeSettings {
            enabled: true,
            ..Default::default()
        };
        let mut b = AirBrake::new(&settings, &train.consist);
        b.command(0.0, settings.full_service_reduction_pa).unwrap();
        // Long enough for every cylinder to reach its target.
        b.advance(200.0);
        b
    }

    /// Coasting on +2 ‰ at 60 km/h under steady full service: the deceleration is grade +
    /// running resistance + 54 wagons × 160 kN × φ(60 km/h), by hand.
    #[test]
    fn full_service_on_a_grade_decelerates_as_the_hand_calculation_says() {
        let train = Train::new(Consist::default(), Davis::default());
        let track = grade_track(2.0);
        let plant = Plant {
            train: &train,
            track: &track,
            substep_s: 0.1,
            grade_map: None,
        };
        let mut brake = full_service_brake(&train);
        let v0 = 60.0 / 3.6;
        let grade = 2.0 * G / 1000.0;
        let resistance = |v: f64| (0.9163 + 0.01721 * v + 0.001614 * v * v) * G / 1000.0;
        let phi = |v: f64| 0.322 * (3.6 * v + 150.0) / (7.2 * v + 150.0);
        let air = |v: f64| 54.0 * 160.0e3 * phi(v) / 5_584_000.0;
        let by_hand = |v: f64| grade + resistance(v) + air(v);
        assert!((by_hand(v0) - 0.4234).abs() < 1e-3, "{}", by_hand(v0));
        let s0 = TrainState {
            position_m: 5000.0,
            speed_mps: v0,
        };
        // Over a short step the mean deceleration is the one at the mid-step speed.
        let dt = 0.1;
        let v_mid = v0 - 0.5 * dt * by_hand(v0);
        let s1 = plant
            .advance_with_air_brake(s0, 0.0, 0.0, dt, &mut brake)
            .unwrap();
        let decel = (v0 - s1.speed_mps) / dt;
        let expect = by_hand(v_mid);
        assert!(
            (decel - expect).abs() < 1e-6 * expect,
            "{decel} vs {expect}"
        );
        assert!((brake.time_s() - 200.1).abs() < 1e-9);
        // Without the brake the same step decelerates by grade + resistance only.
        let plain = plant.advance(s0, 0.0, 0.0, dt).unwrap();
        let decel = (v0 - plain.speed_mps) / dt;
        let expect = grade + resistance(v0 - 0.5 * dt * (grade + resistance(v0)));
        assert!(
            (decel - expect).abs() < 1e-6 * expect,
            "{decel} vs {expect}"
        );
    }

    #[test]
    fn at_standstill_the_air_brake_holds_the_train_on_a_descent() {
        let train = Train::new(Consist::default(), Davis::default());
        let track = grade_track(-6.0);
        let plant = Plant {
            train: &train,
            track: &track,
            substep_s: 0.1,
            grade_map: None,
        };
        let at_rest = TrainState {
            position_m: 5000.0,
            speed_mps: 0.0,
        };
        let mut brake = full_service_brake(&train);
        let held = plant
            .advance_with_air_brake(at_rest, 0.0, 0.0, 5.0, &mut brake)
            .unwrap();
        assert_eq!(held, at_rest);
        // Released, the same train rolls away.
        let free = plant.advance(at_rest, 0.0, 0.0, 5.0).unwrap();
        assert!(free.speed_mps > 0.1, "{free:?}");
    }
}
