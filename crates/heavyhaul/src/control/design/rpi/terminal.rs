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
/// do not suffice.
pub fn admissible_count(dirs: &[Vec2], lo: f64, hi: f64) -> Result<usize, Error> {
    for t in 1..dirs.len().saturating_sub(1) {
        if let Some((min, max)) = extremes_over_strips(&dirs[..=t], lo, hi, dirs[t + 1]) {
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

/// min and max of c·x over {x : lo ≤ d·x ≤ hi for every d in `dirs`} (a polygon), by its
/// vertices; `None` when it has none (unbounded: fewer than two independent directions).
pub fn extremes_over_strips(dirs: &[Vec2], lo: f64, hi: f64, c: Vec2) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64)> = None;
    let tol = 1e-9 * (hi - lo);
    for (i, &d1) in dirs.iter().enumerate() {
        for &d2 in &dirs[i + 1..] {
            let det = d1[0] * d2[1] - d1[1] * d2[0];
            if det.abs() < 1e-14 * (d1[0].hypot(d1[1]) * d2[0].hypot(d2[1])) {
                continue;
            }
            for (s1, s2) in [(lo, lo), (lo, hi), (hi, lo), (hi, hi)] {
                // d1·x = s1, d2·x = s2.
                let x = [
                    (s1 * d2[1] - s2 * d1[1]) / det,
                    (d1[0] * s2 - d2[0] * s1) / det,
                ];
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
    /// later input within the bound, and dropping its last constraint loses that.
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
