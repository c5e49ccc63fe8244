//! Runs of consecutive grid samples that share a property, as closed position intervals: the
//! stretches that the feasibility map and the line check name as `km A.B–C.D`.

use serde::Serialize;

/// A stretch of the line from the first to the last flagged sample, m (head positions).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stretch {
    /// Position of the first flagged sample, m.
    pub start_m: f64,
    /// Position of the last flagged sample, m (included).
    pub end_m: f64,
}

impl Stretch {
    /// `km A.B–C.D`, to 100 m.
    pub fn km(&self) -> String {
        format!("km {:.1}–{:.1}", self.start_m / 1000.0, self.end_m / 1000.0)
    }
}

/// Index ranges `[first, last]` of the runs of `true` in `flags`.
pub fn runs(flags: &[bool]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut open: Option<usize> = None;
    for (k, &f) in flags.iter().enumerate() {
        match (f, open) {
            (true, None) => open = Some(k),
            (false, Some(a)) => {
                out.push((a, k - 1));
                open = None;
            }
            _ => {}
        }
    }
    if let Some(a) = open {
        out.push((a, flags.len() - 1));
    }
    out
}

/// The positions `start + k·step` (k ≥ 0) inside `[from, to]`: a grid anchored at the track's
/// start, so that maps of one line with one step share their samples.
pub fn grid(track_start_m: f64, step_m: f64, from_m: f64, to_m: f64) -> Vec<f64> {
    let first = ((from_m - track_start_m) / step_m).ceil().max(0.0) as usize;
    (first..)
        .map(|k| track_start_m + k as f64 * step_m)
        .skip_while(|&s| s < from_m)
        .take_while(|&s| s <= to_m)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_are_maximal_and_closed() {
        let f = [false, true, true, false, true, false, false, true];
        assert_eq!(runs(&f), vec![(1, 2), (4, 4), (7, 7)]);
        assert!(runs(&[false, false]).is_empty());
        assert_eq!(runs(&[true, true]), vec![(0, 1)]);
    }

    #[test]
    fn grid_is_anchored_and_inside() {
        let g = grid(100.0, 50.0, 1020.0, 1200.0);
        assert_eq!(g, vec![1050.0, 1100.0, 1150.0, 1200.0]);
        assert!(grid(0.0, 50.0, 10.0, 5.0).is_empty());
        let s = Stretch {
            start_m: 10_087.0,
            end_m: 11_649.0,
        };
        assert_eq!(s.km(), "km 10.1–11.6");
    }
}
