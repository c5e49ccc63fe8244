//! The one 2×2 algebra of heavyhaul: the two-state model's vectors and matrices as plain arrays,
//! and the few operations the solver kernels and the controllers need.
//!
//! Plain arrays rather than nalgebra's `Vector2`/`Matrix2` because the fast backend's Riccati and
//! Newton sweeps run these operations millions of times per closed-loop run: as `#[inline(always)]`
//! array code they compile to a handful of multiply-adds, and each fixes its summation order
//! (written out below), so results are reproducible to the bit across refactors. Matrix
//! functions (inverses, factorisations) are nalgebra's: convert with [`to_matrix2`] /
//! [`from_matrix2`] and [`to_vector2`].

use nalgebra::{Matrix2, Vector2};

/// A 2-vector (the state of the two-state model, or a row of a 2×2 matrix).
pub type Vec2 = [f64; 2];
/// A 2×2 matrix, row-major: `m[row][col]`.
pub type Mat2 = [[f64; 2]; 2];
/// A symmetric 2×2 matrix packed as `[p00, p01, p11]` (kernel use only).
pub(crate) type Sym2 = [f64; 3];

/// `m v`, each row summed left to right.
#[inline(always)]
pub fn mat_vec(m: &Mat2, v: Vec2) -> Vec2 {
    [
        m[0][0] * v[0] + m[0][1] * v[1],
        m[1][0] * v[0] + m[1][1] * v[1],
    ]
}

/// `mᵀ v`, each column summed top to bottom.
#[inline(always)]
pub fn mat_t_vec(m: &Mat2, v: Vec2) -> Vec2 {
    [
        m[0][0] * v[0] + m[1][0] * v[1],
        m[0][1] * v[0] + m[1][1] * v[1],
    ]
}

/// `a · b`.
#[inline(always)]
pub fn dot(a: Vec2, b: Vec2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// `a − b`.
#[inline(always)]
pub fn sub(a: Vec2, b: Vec2) -> Vec2 {
    [a[0] - b[0], a[1] - b[1]]
}

/// `y + s k` (an Euler or Runge–Kutta stage).
#[inline(always)]
pub fn add_scaled(y: Vec2, s: f64, k: Vec2) -> Vec2 {
    [y[0] + s * k[0], y[1] + s * k[1]]
}

/// `‖v‖₂`. Not `hypot`: several times slower, and overflow needs |x| > 1e150.
#[inline(always)]
pub fn norm(v: Vec2) -> f64 {
    (v[0] * v[0] + v[1] * v[1]).sqrt()
}

/// `‖m v‖₂`.
#[inline(always)]
pub fn norm_mat_vec(m: &Mat2, v: Vec2) -> f64 {
    norm(mat_vec(m, v))
}

/// `a + b kᵀ` (the closed-loop matrix A + B·K of a state feedback u = K x).
#[inline(always)]
pub fn add_outer(a: &Mat2, b: Vec2, k: Vec2) -> Mat2 {
    [
        [a[0][0] + b[0] * k[0], a[0][1] + b[0] * k[1]],
        [a[1][0] + b[1] * k[0], a[1][1] + b[1] * k[1]],
    ]
}

/// The diagonal matrix `diag(d)`.
pub fn diag(d: Vec2) -> Mat2 {
    [[d[0], 0.0], [0.0, d[1]]]
}

/// `aᵀ p a`, each entry summed over (k, l) in row-major order of the products
/// `a[k][i]·p[k][l]·a[l][j]`.
pub fn congruence(a: &Mat2, p: &Mat2) -> Mat2 {
    let mut out = [[0.0; 2]; 2];
    for (i, row) in out.iter_mut().enumerate() {
        for (j, entry) in row.iter_mut().enumerate() {
            let mut s = 0.0;
            for k in 0..2 {
                for l in 0..2 {
                    s += a[k][i] * p[k][l] * a[l][j];
                }
            }
            *entry = s;
        }
    }
    out
}

/// Whether every entry is finite.
pub(crate) fn is_finite(m: &Mat2) -> bool {
    m.iter().flatten().all(|v| v.is_finite())
}

/// The nalgebra matrix of `m`.
pub fn to_matrix2(m: &Mat2) -> Matrix2<f64> {
    Matrix2::new(m[0][0], m[0][1], m[1][0], m[1][1])
}

/// The array of a nalgebra matrix.
pub fn from_matrix2(m: &Matrix2<f64>) -> Mat2 {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

/// The nalgebra vector of `v`.
pub fn to_vector2(v: Vec2) -> Vector2<f64> {
    Vector2::new(v[0], v[1])
}

/// `p v` for symmetric p.
#[inline(always)]
pub(crate) fn sym_vec(p: &Sym2, v: Vec2) -> Vec2 {
    [p[0] * v[0] + p[1] * v[1], p[1] * v[0] + p[2] * v[1]]
}

/// `h += Wᵀ S W` for symmetric S.
#[inline(always)]
pub(crate) fn add_congruence(h: &mut Sym2, w: &Mat2, s: &Sym2) {
    let sw00 = s[0] * w[0][0] + s[1] * w[1][0];
    let sw10 = s[1] * w[0][0] + s[2] * w[1][0];
    let sw01 = s[0] * w[0][1] + s[1] * w[1][1];
    let sw11 = s[1] * w[0][1] + s[2] * w[1][1];
    h[0] += w[0][0] * sw00 + w[1][0] * sw10;
    h[1] += w[0][0] * sw01 + w[1][0] * sw11;
    h[2] += w[0][1] * sw01 + w[1][1] * sw11;
}

/// `Aᵀ P A` for symmetric P.
pub(crate) fn sym_congruence(a: &Mat2, p: &Sym2) -> Sym2 {
    let mut h = [0.0; 3];
    add_congruence(&mut h, a, p);
    h
}

/// `h += w g gᵀ` for symmetric h.
#[inline(always)]
pub(crate) fn add_rank1(h: &mut Sym2, g: Vec2, w: f64) {
    h[0] += w * g[0] * g[0];
    h[1] += w * g[0] * g[1];
    h[2] += w * g[1] * g[1];
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn products_agree_with_nalgebra() {
        let (m, v) = ([[1.5, -2.0], [0.25, 3.0]], [0.7, -1.1]);
        let (mm, vv) = (to_matrix2(&m), to_vector2(v));
        let mv = mm * vv;
        assert_eq!(mat_vec(&m, v), [mv[0], mv[1]]);
        let mtv = mm.transpose() * vv;
        assert_eq!(mat_t_vec(&m, v), [mtv[0], mtv[1]]);
        assert_eq!(from_matrix2(&mm), m);
        let c = congruence(&m, &diag([2.0, 3.0]));
        let cc = mm.transpose() * to_matrix2(&diag([2.0, 3.0])) * mm;
        for i in 0..2 {
            for j in 0..2 {
                assert!((c[i][j] - cc[(i, j)]).abs() < 1e-12);
            }
        }
        let mut h = [0.0; 3];
        add_congruence(&mut h, &m, &[2.0, 0.0, 3.0]);
        for (got, want) in h.iter().zip([c[0][0], c[0][1], c[1][1]]) {
            assert!((got - want).abs() < 1e-12);
        }
    }
}
