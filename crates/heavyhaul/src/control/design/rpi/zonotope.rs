//! A centred zonotope in the plane, Z = ⊕_i [−g_i, g_i]: the exact form of every set the
//! full-state tube needs (W, the partial sums F_s, the tube Z, K·Z). In 2-D its facets are
//! normal to its generators, so support function, H-representation, gauge and vertices are
//! all closed-form and cheap.

use crate::solver::algebra::{dot, mat_vec, Mat2, Vec2};

/// A centred zonotope ⊕_i [−g_i, g_i] in the plane of the error state (spacing m, speed m/s).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Zonotope {
    /// Generators g_i (zero generators are dropped).
    pub generators: Vec<Vec2>,
}

impl Zonotope {
    /// The zonotope of these generators; zero generators are dropped.
    pub fn new(generators: Vec<Vec2>) -> Self {
        let generators = generators
            .into_iter()
            .filter(|g| g[0] != 0.0 || g[1] != 0.0)
            .collect();
        Zonotope { generators }
    }

    /// h_Z(c) = max_{z ∈ Z} c·z = Σ_i |c·g_i|.
    pub fn support(&self, c: Vec2) -> f64 {
        self.generators.iter().map(|&g| dot(c, g).abs()).sum()
    }

    /// The image M·Z.
    pub fn image(&self, m: &Mat2) -> Zonotope {
        Zonotope::new(self.generators.iter().map(|&g| mat_vec(m, g)).collect())
    }

    /// The Minkowski sum Z ⊕ Y.
    pub fn sum(&self, other: &Zonotope) -> Zonotope {
        let mut g = self.generators.clone();
        g.extend_from_slice(&other.generators);
        Zonotope::new(g)
    }

    /// H-representation: unit normals n_j with offsets h_Z(n_j); Z = {x : |n_j·x| ≤ h_Z(n_j)}
    /// (Z is symmetric, so each normal stands for a pair of facets). Needs a full-dimensional Z.
    pub fn facets(&self) -> Vec<(Vec2, f64)> {
        self.generators
            .iter()
            .map(|g| {
                let len = g[0].hypot(g[1]);
                let n = [-g[1] / len, g[0] / len];
                (n, self.support(n))
            })
            .collect()
    }

    /// The gauge (Minkowski functional) ‖x‖_Z = min{λ ≥ 0 : x ∈ λZ}: x ∈ Z iff it is ≤ 1.
    pub fn gauge(&self, x: Vec2) -> f64 {
        self.facets()
            .iter()
            .map(|&(n, h)| dot(n, x).abs() / h.max(1e-300))
            .fold(0.0, f64::max)
    }

    /// The vertices, counter-clockwise (2·#generators of them when no two are parallel).
    pub fn vertices(&self) -> Vec<Vec2> {
        // Generators turned into the upper half-plane and sorted by angle.
        let mut g: Vec<Vec2> = self
            .generators
            .iter()
            .map(|&g| {
                if g[1] < 0.0 || (g[1] == 0.0 && g[0] < 0.0) {
                    [-g[0], -g[1]]
                } else {
                    g
                }
            })
            .collect();
        g.sort_by(|a, b| a[1].atan2(a[0]).total_cmp(&b[1].atan2(b[0])));
        let start = g
            .iter()
            .fold([0.0, 0.0], |s: Vec2, x| [s[0] + x[0], s[1] + x[1]]);
        let mut v = [start[0], start[1]];
        let mut out = Vec::with_capacity(2 * g.len());
        for sign in [-2.0, 2.0] {
            for x in &g {
                out.push(v);
                v = [v[0] + sign * x[0], v[1] + sign * x[1]];
            }
        }
        out
    }

    /// The box hull half-widths (h_Z(e_1), h_Z(e_2)).
    pub fn box_half_widths(&self) -> Vec2 {
        [self.support([1.0, 0.0]), self.support([0.0, 1.0])]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square() -> Zonotope {
        Zonotope::new(vec![[1.0, 0.0], [0.0, 2.0]])
    }

    #[test]
    fn box_support_vertices_and_gauge() {
        let z = square();
        assert_eq!(z.support([1.0, 1.0]), 3.0);
        assert_eq!(z.box_half_widths(), [1.0, 2.0]);
        let mut v = z.vertices();
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(v, vec![[-1.0, -2.0], [-1.0, 2.0], [1.0, -2.0], [1.0, 2.0]]);
        assert!((z.gauge([0.5, 0.5]) - 0.5).abs() < 1e-15);
        assert!((z.gauge([0.0, -3.0]) - 1.5).abs() < 1e-15);
    }

    /// Every vertex has gauge 1 and the support function is attained at a vertex.
    #[test]
    fn hexagon_vertices_lie_on_the_boundary() {
        let z = Zonotope::new(vec![[1.0, 0.0], [0.3, 0.7], [-0.2, 0.5]]);
        let v = z.vertices();
        assert_eq!(v.len(), 6);
        for p in &v {
            assert!((z.gauge(*p) - 1.0).abs() < 1e-12, "{p:?}");
        }
        for c in [[1.0, 0.2], [-0.4, 1.0], [0.0, -1.0]] {
            let best = v.iter().map(|&p| dot(c, p)).fold(f64::MIN, f64::max);
            assert!((best - z.support(c)).abs() < 1e-12);
        }
        // Counter-clockwise: positive signed area.
        let area: f64 = (0..v.len())
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum();
        assert!(area > 0.0);
    }
}
