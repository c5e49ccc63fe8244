//! The free initial nominal state of the RPI Tube-MPC program (Mayne et al. 2005): x̄(0) is a
//! decision variable with x(k) − x̄(0) ∈ Z. [`HorizonProblem`](crate::solver::HorizonProblem)
//! fixes its x_0, so the program is lifted by two leading "re-anchoring" stages from x_0 = 0:
//! x_1 = B·u_0, x_2 = A·x_1 + B·u_1 + x(k) = x(k) + [AB, B]·(u_0, u_1), and (A, B) controllable
//! makes x_2 = x̄(0) free in the plane; Z's facets become constraints on x_2, posed as exact-penalty
//! soft constraints like the others (x̄(0) = x(k) always satisfies them, so they are never
//! softened unless another constraint would be: hard ones would force the fast path into its
//! slower homogeneous embedding). The stage-wise form and both backends are kept. The price of the format: the two leading stages carry the
//! stage cost R·|u_0| + ‖Q·B·u_0‖ + ‖F·B·u_0‖ + R·|u_1|, a penalty on moving x̄(0) away from
//! x(k) (which Mayne et al. do not have). It leaves the tube's guarantee and recursive
//! feasibility as they are (any x̄(0) in x(k) ⊕ (−Z) is admissible, the shifted one included).

use crate::control::design::rpi::RpiDesign;
use crate::control::follower::program::HorizonBuild;
use crate::solver::algebra::{dot, mat_vec, sub};
use crate::solver::{HorizonProblem, HorizonSolution, StateConstraint, Vec2};

/// Leading stages of the lifted program.
pub const PREFIX: usize = 2;

/// The length of Z's facet normals in the program, against the unit normals of the terminal set
/// and the penalty per unit of slack shared by all: when the program cannot meet every
/// constraint (the leader asks more than the tightened traction), the terminal set and the
/// spacing rows give way before x(k) − x̄(0) ∈ Z, on which the tube's guarantee rests.
pub const ANCHOR_PRIORITY: f64 = 1e3;

/// Lifts a built program (x0 = the measured state `x`) so that x̄(0) is free within x ⊕ (−Z).
pub fn lift(mut b: HorizonBuild, x: Vec2, rpi: &RpiDesign) -> HorizonBuild {
    let p = &mut b.problem;
    p.horizon += PREFIX;
    p.x0 = [0.0, 0.0];
    p.affine.splice(0..0, [[0.0, 0.0], x]);
    p.reference.splice(0..0, [[0.0, 0.0], [0.0, 0.0]]);
    let lb = rpi.lift_bounds;
    p.u_lo.splice(0..0, [-lb[0], -lb[1]]);
    p.u_hi.splice(0..0, [lb[0], lb[1]]);
    for c in p.soft.iter_mut().chain(p.hard.iter_mut()) {
        c.stage += PREFIX;
    }
    // |n·(x − x̄0)| ≤ h_Z(n) for every facet normal n of Z, weighted by ANCHOR_PRIORITY.
    for (unit, h_unit) in rpi.z().facets() {
        let n = [ANCHOR_PRIORITY * unit[0], ANCHOR_PRIORITY * unit[1]];
        let h = ANCHOR_PRIORITY * h_unit;
        let nx = dot(n, x);
        p.soft.push(StateConstraint {
            stage: PREFIX,
            g: n,
            h: nx - h,
        });
        p.soft.push(StateConstraint {
            stage: PREFIX,
            g: [-n[0], -n[1]],
            h: -nx - h,
        });
    }
    b.prefix = PREFIX;
    b
}

/// Re-anchors a warm start shifted past the prefix (`s.x[PREFIX]` is then last step's x̄(1)):
/// the leading inputs become those that place x_2 = x̄(0) there from this step's x(k), the
/// candidate of Mayne et al.'s feasibility argument, when they are within their bounds. The
/// shifted plan kept the previous step's leading inputs, which steer from the previous x(k).
pub fn reanchor_warm_start(s: &mut HorizonSolution, p: &HorizonProblem) {
    if p.horizon <= PREFIX || s.u.len() != p.horizon || s.x.len() <= PREFIX {
        return;
    }
    let x = p.affine[PREFIX - 1];
    let e = sub(s.x[PREFIX], x);
    let ab = mat_vec(&p.a, p.b);
    let det = ab[0] * p.b[1] - p.b[0] * ab[1];
    if det.abs() < f64::EPSILON || !det.is_finite() {
        return;
    }
    // (u_0, u_1) = [AB, B]⁻¹ e.
    let u = [
        (p.b[1] * e[0] - p.b[0] * e[1]) / det,
        (ab[0] * e[1] - ab[1] * e[0]) / det,
    ];
    // Out of reach (x(k) far outside x̄(1) ⊕ Z, a stalled or overridden train): clamped inputs
    // would not place x̄(0) where the shifted states start, and that inconsistent start sent
    // the fast path into numerical errors (the reversed heavy-haul line, wet); keep the shift.
    if (0..PREFIX).any(|m| !(p.u_lo[m]..=p.u_hi[m]).contains(&u[m])) {
        return;
    }
    s.u[..PREFIX].copy_from_slice(&u);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::instances::typical;
    use crate::solver::SolveStatus;

    /// A typical program lifted as [`lift`] does (without Z's facets), from state `x`.
    fn lifted(x: Vec2, bound: f64) -> HorizonProblem {
        let mut p = typical(1, 40);
        p.horizon += PREFIX;
        p.x0 = [0.0, 0.0];
        p.affine.splice(0..0, [[0.0, 0.0], x]);
        p.reference.splice(0..0, [[0.0, 0.0], [0.0, 0.0]]);
        p.u_lo.splice(0..0, [-bound, -bound]);
        p.u_hi.splice(0..0, [bound, bound]);
        p
    }

    fn x2(p: &HorizonProblem, u: &[f64]) -> Vec2 {
        let x1 = [p.b[0] * u[0], p.b[1] * u[0]];
        let ax = mat_vec(&p.a, x1);
        let d = p.affine[1];
        [ax[0] + p.b[0] * u[1] + d[0], ax[1] + p.b[1] * u[1] + d[1]]
    }

    fn shifted(p: &HorizonProblem, target: Vec2) -> HorizonSolution {
        let mut x = vec![[0.0; 2]; p.horizon + 1];
        x[PREFIX] = target;
        HorizonSolution {
            status: SolveStatus::Solved,
            u: vec![0.01; p.horizon],
            x,
            slack: Vec::new(),
            objective: 0.0,
            iterations: 0,
        }
    }

    #[test]
    fn the_warm_start_is_reanchored_at_last_steps_successor() {
        let x = [0.3, -0.02];
        let p = lifted(x, 100.0);
        let target = [0.25, 0.01];
        let mut s = shifted(&p, target);
        reanchor_warm_start(&mut s, &p);
        let got = x2(&p, &s.u);
        assert!((got[0] - target[0]).abs() < 1e-12 && (got[1] - target[1]).abs() < 1e-12);
        // The nominal stages are left as shifted.
        assert!(s.u[PREFIX..].iter().all(|&u| u == 0.01));
        // Out of reach of the bounds: the shifted plan is left as it was.
        let p = lifted(x, 1e-3);
        let mut s = shifted(&p, [5.0, 1.0]);
        reanchor_warm_start(&mut s, &p);
        assert!(s.u.iter().all(|&u| u == 0.01));
    }
}
