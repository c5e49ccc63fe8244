//! Constraint tightening by the tube (Pontryagin differences). A state constraint g·x ≥ h on
//! x = x̄ + e, e ∈ Z, holds for every e iff g·x̄ ≥ h + h_Z(−g) (= h + h_Z(g): Z is symmetric);
//! an input bound lo ≤ ū + K e ≤ hi iff ū ∈ [lo + h_Z(K), hi − h_Z(K)].

use super::zonotope::Zonotope;
use crate::solver::algebra::Vec2;

/// The right-hand side of g·x̄ ≥ h tightened by Z.
pub fn tightened_lower_bound(g: Vec2, h: f64, z: &Zonotope) -> f64 {
    h + z.support(g)
}

/// h_{KZ}: how far K·e, e ∈ Z, moves the input either way.
pub fn input_margin(k: Vec2, z: &Zonotope) -> f64 {
    z.support(k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::algebra::dot;

    fn tube() -> Zonotope {
        Zonotope::new(vec![[0.3, 0.05], [0.1, 0.2], [-0.05, 0.1]])
    }

    /// X ⊖ Z = {x : x + z ∈ X ∀ z ∈ Z} computed directly (on Z's vertices, X convex) equals the
    /// support-function tightening on a grid of points.
    #[test]
    fn state_tightening_is_the_pontryagin_difference() {
        let z = tube();
        let x_set: [(Vec2, f64); 4] = [
            ([1.0, 0.0], -2.0),
            ([-1.0, 0.4], -1.5),
            ([0.2, 1.0], -1.0),
            ([-0.3, -1.0], -1.2),
        ];
        let verts = z.vertices();
        let (mut inside, mut outside) = (0, 0);
        for i in -60..=60 {
            for j in -60..=60 {
                let x = [i as f64 * 0.05, j as f64 * 0.05];
                let direct = verts.iter().all(|v| {
                    x_set
                        .iter()
                        .all(|&(g, h)| dot(g, [x[0] + v[0], x[1] + v[1]]) >= h)
                });
                let margins: Vec<f64> = x_set
                    .iter()
                    .map(|&(g, h)| dot(g, x) - tightened_lower_bound(g, h, &z))
                    .collect();
                if margins.iter().any(|m| m.abs() < 1e-9) {
                    continue;
                }
                let tightened = margins.iter().all(|&m| m >= 0.0);
                assert_eq!(direct, tightened, "{x:?}");
                if tightened {
                    inside += 1;
                } else {
                    outside += 1;
                }
            }
        }
        assert!(inside > 100 && outside > 100, "{inside} {outside}");
    }

    /// U ⊖ KZ: the interval K·Z from the vertices.
    #[test]
    fn input_tightening_is_the_pontryagin_difference() {
        let z = tube();
        let k = [0.08, -0.6];
        let ks: Vec<f64> = z.vertices().iter().map(|&v| dot(k, v)).collect();
        let hi = ks.iter().copied().fold(f64::MIN, f64::max);
        let lo = ks.iter().copied().fold(f64::MAX, f64::min);
        let m = input_margin(k, &z);
        assert!((hi - m).abs() < 1e-14 && (lo + m).abs() < 1e-14);
    }
}
