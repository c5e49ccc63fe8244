//! The ancillary gain K = [k_s, k_v] of u = ū + K(x − x̄): a discrete LQR on the prediction
//! model (A, B) with the `[rpi_tube]` weights, or the scenario's explicit gain.

use crate::control::design::dare::{eigen_moduli, lqr_gain, solve_dare};
use crate::error::Error;
use crate::scenario::RpiTubeSettings;
use crate::solver::algebra::{add_outer, diag, Mat2, Vec2};

/// K and the moduli of the eigenvalues of A + BK, refusing a gain that is not Schur stable.
pub fn ancillary_gain(a: &Mat2, b: Vec2, s: &RpiTubeSettings) -> Result<(Vec2, Vec2), Error> {
    let k = match s.gain {
        Some(k) => k,
        None => {
            let q = diag([s.q_spacing, s.q_speed]);
            let p = solve_dare(a, b, &q, s.r_input)?;
            lqr_gain(a, b, s.r_input, &p)
        }
    };
    let moduli = eigen_moduli(&add_outer(a, b, k));
    if !(moduli[0] < 1.0 && moduli[1] < 1.0) {
        return Err(Error::Inconsistent(format!(
            "rpi_tube.gain = [{:.4}, {:.4}] does not stabilise the error dynamics: |eig(A + BK)| = {:.4}, {:.4} (must be < 1); \
             remove rpi_tube.gain to use the LQR gain of rpi_tube.q_spacing / q_speed / r_input",
            k[0], k[1], moduli[0], moduli[1]
        )));
    }
    Ok((k, moduli))
}
