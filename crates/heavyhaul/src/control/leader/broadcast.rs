//! The trajectories trains broadcast: the leader's plan and a follower's optimal nominal
//! trajectory, with the shift-and-extend rule (eqs. 36–37) that turns last step's message into
//! this step's estimate.

use crate::solver::algebra::{dot, mat_vec, Mat2, Vec2};
use serde::Serialize;

/// The leader's plan from `step`: positions and speeds for m = 0 ..= n, accelerations and
/// inputs for m = 0 .. n.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LeaderPlan {
    /// Control step k at which the plan was made.
    pub step: usize,
    /// Planned head positions, m, for m = 0 ..= n.
    pub position_m: Vec<f64>,
    /// Planned speeds, m/s, for m = 0 ..= n.
    pub speed_mps: Vec<f64>,
    /// Planned accelerations dv/dt (input plus resistance, gradient and air brake), m/s², for
    /// m = 0 .. n.
    pub accel_mps2: Vec<f64>,
    /// Planned control inputs u_1 (force per unit mass), m/s², for m = 0 .. n.
    pub input_mps2: Vec<f64>,
}

impl LeaderPlan {
    /// The plan as seen `steps_late` steps after it was made: shifted forward, and beyond its end
    /// extended at constant speed (Assumption 3, terminal steady cruise).
    pub fn shifted(&self, steps_late: usize, delta_s: f64) -> LeaderPlan {
        let n = self.accel_mps2.len();
        let mut p = LeaderPlan {
            step: self.step + steps_late,
            position_m: Vec::with_capacity(n + 1),
            speed_mps: Vec::with_capacity(n + 1),
            accel_mps2: Vec::with_capacity(n),
            input_mps2: Vec::with_capacity(n),
        };
        for m in 0..=n {
            let j = m + steps_late;
            if j <= n {
                p.position_m.push(self.position_m[j]);
                p.speed_mps.push(self.speed_mps[j]);
            } else {
                let v = self.speed_mps[n];
                p.position_m
                    .push(self.position_m[n] + v * delta_s * (j - n) as f64);
                p.speed_mps.push(v);
            }
            if m < n {
                let (a, u) = if j < n {
                    (self.accel_mps2[j], self.input_mps2[j])
                } else {
                    (0.0, self.input_mps2[n - 1])
                };
                p.accel_mps2.push(a);
                p.input_mps2.push(u);
            }
        }
        p
    }
}

/// A follower's optimal nominal trajectory x̄(0 ..= n | step), sent to its successor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NominalTrajectory {
    /// Control step k at which the trajectory was computed.
    pub step: usize,
    /// Nominal states x̄(m) = [Δs, Δv] (m, m/s), for m = 0 ..= n.
    pub states: Vec<Vec2>,
    /// Nominal inputs ū(m), m/s², for m = 0 .. n.
    pub inputs: Vec<f64>,
}

impl NominalTrajectory {
    /// Estimate at a later step (eq. 37): shifted by `steps_late`, the missing tail produced by
    /// the terminal controller, x̄(j + 1) = (A + B·K_f)·x̄(j).
    #[allow(clippy::needless_range_loop)]
    pub fn shifted(&self, steps_late: usize, a_f: &Mat2, k_f: Vec2) -> NominalTrajectory {
        let n = self.inputs.len();
        let mut states = Vec::with_capacity(n + 1);
        let mut inputs = Vec::with_capacity(n);
        let mut last = self.states[n];
        for m in 0..=n {
            let j = m + steps_late;
            let x = if j <= n {
                self.states[j]
            } else {
                last = mat_vec(a_f, last);
                last
            };
            states.push(x);
        }
        for m in 0..n {
            let j = m + steps_late;
            inputs.push(if j < n {
                self.inputs[j]
            } else {
                dot(k_f, states[m])
            });
        }
        NominalTrajectory {
            step: self.step + steps_late,
            states,
            inputs,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shifting_by_one_drops_the_head_and_extends_the_tail() {
        let t = NominalTrajectory {
            step: 3,
            states: vec![[0.0, 0.0], [1.0, 0.1], [2.0, 0.2]],
            inputs: vec![0.5, 0.6],
        };
        let a_f = [[1.0, 0.5], [0.0, 0.5]];
        let s = t.shifted(1, &a_f, [0.0, 0.1]);
        assert_eq!(s.step, 4);
        assert_eq!(s.states[0], [1.0, 0.1]);
        assert_eq!(s.states[1], [2.0, 0.2]);
        assert_eq!(s.states[2], [2.1, 0.1]);
        assert_eq!(s.inputs[0], 0.6);
        assert!((s.inputs[1] - 0.02).abs() < 1e-15);
        assert_eq!(t.shifted(0, &a_f, [0.0, 0.1]), t);
    }

    #[test]
    fn leader_plan_extends_at_constant_speed() {
        let p = LeaderPlan {
            step: 0,
            position_m: vec![0.0, 10.0, 20.5],
            speed_mps: vec![20.0, 20.5, 21.0],
            accel_mps2: vec![1.0, 1.0],
            input_mps2: vec![0.1, 0.2],
        };
        let s = p.shifted(2, 0.5);
        assert_eq!(s.position_m, vec![20.5, 31.0, 41.5]);
        assert_eq!(s.speed_mps, vec![21.0, 21.0, 21.0]);
        assert_eq!(s.accel_mps2, vec![0.0, 0.0]);
    }
}
