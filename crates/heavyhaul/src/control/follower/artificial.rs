//! The artificial terminal reference (docs/method.md §13). Mayne et al.'s recursive feasibility assumes an
//! admissible reference. Where the leader asks a follower for more than its tightened inputs
//! allow (snow, a climb the leader does not share: `string_infeasible`), the formation has no
//! admissible steady state, no terminal set around it can be reached, and the program is met
//! only by softening it. The follower then poses it again with the terminal set about an
//! artificial reference: the trajectory r from the terminal state x_c the exact penalty reached,
//! continued by the admissible input v_c = sat(K_f·x_c), r⁺ = A·r + B·v_c + d_n. The set is the
//! Gilbert–Tan set of u = v_c + K_f·(x − r) with the bounds taken about v_c, invariant in r's
//! moving frame while the terminal stage's data hold (as the formation's is). The first
//! solution meets it, so the second program has a hard solution whenever the first softened
//! the terminal rows alone: by construction, since r is chosen afresh each such step, not by
//! Mayne et al.'s argument. MPC for tracking (Limon, Alvarado, Alamo and Camacho 2008,
//! Automatica 44:2382) makes r a decision variable with an offset cost, outside the stage-wise
//! form (ARCHITECTURE.md, *The RPI tube*, has what else was tried).

use crate::solver::algebra::{dot, Vec2};

/// Share of the terminal stage's input range kept free at either end of v_c, so that the
/// terminal set about it is not a sliver (assumption, no source).
pub const INPUT_RESERVE: f64 = 0.01;

/// v_c for the terminal state `x_c`: K_f·x_c within [lo, hi] less the reserve at both ends (an
/// empty or inverted range gives its middle).
pub fn centre_input(k_f: Vec2, x_c: Vec2, lo: f64, hi: f64) -> f64 {
    if hi <= lo {
        return 0.5 * (lo + hi);
    }
    let reserve = INPUT_RESERVE * (hi - lo);
    dot(k_f, x_c).clamp(lo + reserve, hi - reserve)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_input_is_the_terminal_law_within_the_bounds() {
        let k_f = [-0.2, -0.6];
        // Inside: the terminal law itself.
        assert!((centre_input(k_f, [0.1, 0.05], -1.0, 1.0) + 0.05).abs() < 1e-15);
        // Beyond the upper bound: 1 % of the range below it, so 0 stays inside the set's bounds.
        let v = centre_input(k_f, [-10.0, 0.0], -0.03, 0.01);
        assert!((v - (0.01 - 0.0004)).abs() < 1e-15, "{v}");
        // An inverted range gives its middle.
        assert!((centre_input(k_f, [0.0, 0.0], 0.2, 0.1) - 0.15).abs() < 1e-15);
    }
}
