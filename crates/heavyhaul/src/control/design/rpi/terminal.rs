//! The terminal set: the maximal output admissible set (Gilbert and Tan 1991) of the terminal
//! law v = K_f x̄ for x̄⁺ = A_f x̄ (A_f = A + BK_f) and the tightened input bounds lo ≤ v ≤ hi
//! (lo < 0 < hi): O_∞ = {x : lo ≤ K_f A_f^j x ≤ hi, j = 0 ..= t*}, with t* the first t for which
//! the constraint of step t + 1 is implied by those up to t (then all later ones are, Gilbert–Tan
//! Thm 2.2). O_∞ depends on the bounds only through lo/hi, and they change with every step's
//! holding input, so t* is found per program (2-D linear programs by vertex enumeration, cheap
//! for the ~10 constraints it takes).

use crate::error::Error;
use crate::solver::algebra::{dot, mat_t_vec, Mat2, Vec2};

/// The output directions c_j = K_f A_f^j, j = 0 .. `count`.
pub fn output_directions(a_f: &Mat2, k_f: Vec2, count: usize) -> Vec<Vec2> {
    let mut dirs = Vec::with_capacity(count);
    let mut c = k_f;
    for _ in 0..count {
        dirs.push(c);
        c = mat_t_vec(a_f, c);
    }
    dirs
}

/// How many of `dirs` (t* + 1) define O_∞ for the bounds [lo, hi]; an error when all of them
/// do not suffice. The polygon of the first t + 1 strips is kept from one t to the next (its
/// vertices clipped by the new strip, plus those the new strip makes), so each t costs the new
/// strip's vertices, not all of them again: the same vertices, computed by the same arithmetic,
/// as [`extremes_over_strips`] on every prefix, which the tests check it against.
pub fn admissible_count(dirs: &[Vec2], lo: f64, hi: f64) -> Result<usize, Error> {
    let norms: Vec<f64> = dirs.iter().map(|d| d[0].hypot(d[1])).collect();
    let tol = 1e-9 * (hi - lo);
    let inside = |d: Vec2, x: Vec2| {
        let y = dot(d, x);
        y >= lo - tol && y <= hi + tol
    };
    let mut vertices: Vec<Vec2> = Vec::new();
    for t in 1..dirs.len().saturating_sub(1) {
        let new = dirs[t];
        vertices.retain(|&x| inside(new, x));
        for i in 0..t {
            for x in strip_corners(dirs[i], new, norms[i] * norms[t], lo, hi) {
                if dirs[..=t].iter().all(|&d| inside(d, x)) {
                    vertices.push(x);
                }
            }
        }
        let next = dirs[t + 1];
        let mut values = vertices.iter().map(|&x| dot(next, x));
        if let Some(first) = values.next() {
            let (min, max) = values.fold((first, first), |(a, b), v| (a.min(v), b.max(v)));
            let tol = 1e-12 * (hi - lo);
            if min >= lo - tol && max <= hi + tol {
                return Ok(t + 1);
            }
        }
    }
    Err(Error::Inconsistent(format!(
        "the terminal set (maximal output admissible set of K_f) needs more than {} constraints",
        dirs.len()
    )))
}

/// The four points where the boundaries of the strips lo ≤ d1·x ≤ hi and lo ≤ d2·x ≤ hi cross;
/// none when d1 and d2 are parallel (|det| below 1e-14 of `norms`, the product of their
/// lengths).
fn strip_corners(d1: Vec2, d2: Vec2, norms: f64, lo: f64, hi: f64) -> impl Iterator<Item = Vec2> {
    let det = d1[0] * d2[1] - d1[1] * d2[0];
    let count = if det.abs() < 1e-14 * norms { 0 } else { 4 };
    let pairs = [(lo, lo), (lo, hi), (hi, lo), (hi, hi)];
    pairs.into_iter().take(count).map(move |(s1, s2)| {
        // d1·x = s1, d2·x = s2.
        [
            (s1 * d2[1] - s2 * d1[1]) / det,
            (d1[0] * s2 - d2[0] * s1) / det,
        ]
    })
}

/// min and max of c·x over {x : lo ≤ d·x ≤ hi for every d in `dirs`} (a polygon), by its
/// vertices; `None` when it has none (unbounded: fewer than two independent directions).
pub fn extremes_over_strips(dirs: &[Vec2], lo: f64, hi: f64, c: Vec2) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64)> = None;
    let tol = 1e-9 * (hi - lo);
    for (i, &d1) in dirs.iter().enumerate() {
        for &d2 in &dirs[i + 1..] {
            let norms = d1[0].hypot(d1[1]) * d2[0].hypot(d2[1]);
            for x in strip_corners(d1, d2, norms, lo, hi) {
                if dirs.iter().all(|&d| {
                    let y = dot(d, x);
                    y >= lo - tol && y <= hi + tol
                }) {
                    let v = dot(c, x);
                    best = Some(best.map_or((v, v), |(a, b)| (a.min(v), b.max(v))));
                }
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::algebra::mat_vec;

    /// O_∞ is positively invariant: from each of its vertices the terminal law keeps every
    /// later input within the bounds; and with one constraint fewer it is not (t* is least).
    #[test]
    fn terminal_set_is_invariant_and_minimal() {
        let a_f = [[0.95, 0.4], [-0.1, 0.85]];
        let k_f = [0.3, 0.7];
        let all = output_directions(&a_f, k_f, 200);
        for (lo, hi) in [(-1.0, 1.0), (-0.2, 1.0), (-1.0, 0.05)] {
            let count = admissible_count(&all, lo, hi).unwrap();
            let dirs = &all[..count];
            let vertices = polygon_vertices(dirs, lo, hi);
            assert!(vertices.len() >= 3);
            for v in &vertices {
                let mut x = *v;
                for _ in 0..500 {
                    let y = dot(k_f, x);
                    assert!(y >= lo - 1e-9 && y <= hi + 1e-9, "{x:?}");
                    x = mat_vec(&a_f, x);
                }
            }
            if count > 2 {
                let (min, max) =
                    extremes_over_strips(&all[..count - 1], lo, hi, all[count - 1]).unwrap();
                assert!(min < lo - 1e-12 || max > hi + 1e-12);
            }
        }
    }

    /// t* + 1 found by enumerating every prefix's vertices afresh: the reference the
    /// incremental [`admissible_count`] must equal.
    fn admissible_count_afresh(dirs: &[Vec2], lo: f64, hi: f64) -> Option<usize> {
        (1..dirs.len().saturating_sub(1)).find_map(|t| {
            let (min, max) = extremes_over_strips(&dirs[..=t], lo, hi, dirs[t + 1])?;
            let tol = 1e-12 * (hi - lo);
            (min >= lo - tol && max <= hi + tol).then_some(t + 1)
        })
    }

    proptest::proptest! {
        /// On stable terminal dynamics of every kind (real and complex poles, fast and slow)
        /// and bounds of every asymmetry, the incremental count equals the count afresh.
        #[test]
        fn the_incremental_count_equals_the_count_afresh(
            a in proptest::array::uniform4(-1.0f64..1.0),
            k in proptest::array::uniform2(-1.0f64..1.0),
            lo in 0.01f64..2.0,
            hi in 0.01f64..2.0,
        ) {
            let a_f = [[0.5 + 0.45 * a[0], 0.5 * a[1]], [0.3 * a[2], 0.5 + 0.45 * a[3]]];
            let all = output_directions(&a_f, k, 120);
            let fast = admissible_count(&all, -lo, hi).ok();
            // A finite t* exists for every stable A_f: the case is not vacuous.
            let (tr, det) = (a_f[0][0] + a_f[1][1], a_f[0][0] * a_f[1][1] - a_f[0][1] * a_f[1][0]);
            let disc = tr * tr / 4.0 - det;
            let radius = if disc < 0.0 { det.sqrt() } else { tr.abs() / 2.0 + disc.sqrt() };
            if radius < 0.9 {
                proptest::prop_assert!(fast.is_some(), "{a_f:?}");
            }
            proptest::prop_assert_eq!(fast, admissible_count_afresh(&all, -lo, hi));
        }
    }

    fn polygon_vertices(dirs: &[Vec2], lo: f64, hi: f64) -> Vec<Vec2> {
        let mut out = Vec::new();
        for (i, &d1) in dirs.iter().enumerate() {
            for &d2 in &dirs[i + 1..] {
                let det = d1[0] * d2[1] - d1[1] * d2[0];
                for (s1, s2) in [(lo, lo), (lo, hi), (hi, lo), (hi, hi)] {
                    let x = [
                        (s1 * d2[1] - s2 * d1[1]) / det,
                        (d1[0] * s2 - d2[0] * s1) / det,
                    ];
                    let inside = dirs.iter().all(|&d| {
                        let y = dot(d, x);
                        y >= lo - 1e-9 && y <= hi + 1e-9
                    });
                    if det.abs() > 1e-12 && inside {
                        out.push(x);
                    }
                }
            }
        }
        out
    }
}
