//! The platoon's air-brake plan (docs/method.md §12): brake-pipe reductions by position along the line.
//! The leader plans it from its nominal run and broadcasts it; every train applies it when its
//! own head passes each position, so each meets the same grades with the same air brake, and the
//! electric brake trims (the air brake is a feed-forward channel, too slow and coarse to control).

use serde::Serialize;

/// Reductions from positions on, in increasing position; before the first: release.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct AirSchedule {
    /// (position from which it holds, m; reduction, Pa; 0 = release).
    pub changes: Vec<(f64, f64)>,
}

impl AirSchedule {
    /// The reduction in force at a head position.
    pub fn reduction_at(&self, position_m: f64) -> f64 {
        let k = self.changes.partition_point(|&(s, _)| s <= position_m);
        if k == 0 {
            0.0
        } else {
            self.changes[k - 1].1
        }
    }

    /// Where the next application after `position_m` starts (none: no more).
    pub fn next_application_after(&self, position_m: f64) -> Option<f64> {
        let k = self.changes.partition_point(|&(s, _)| s <= position_m);
        self.changes[k..].iter().find(|c| c.1 > 0.0).map(|c| c.0)
    }

    /// Appends a change, if it changes anything.
    pub fn push(&mut self, position_m: f64, reduction_pa: f64) {
        let current = self.changes.last().map_or(0.0, |c| c.1);
        if reduction_pa != current {
            self.changes.push((position_m, reduction_pa));
        }
    }

    /// The deepest reduction the schedule commands, Pa (0 if none).
    pub fn deepest_reduction_pa(&self) -> f64 {
        self.changes.iter().map(|c| c.1).fold(0.0, f64::max)
    }

    /// The applications: (from, to, reduction) for each stretch held applied.
    #[cfg(test)]
    pub fn applications(&self, end_m: f64) -> Vec<(f64, f64, f64)> {
        let mut out = Vec::new();
        for (k, &(s, r)) in self.changes.iter().enumerate() {
            if r > 0.0 {
                let to = self.changes.get(k + 1).map_or(end_m, |c| c.0);
                out.push((s, to, r));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reductions_hold_from_their_positions_on() {
        let mut s = AirSchedule::default();
        s.push(1000.0, 60e3);
        s.push(1500.0, 60e3);
        s.push(2000.0, 80e3);
        s.push(3000.0, 0.0);
        assert_eq!(s.changes.len(), 3);
        assert_eq!(s.reduction_at(999.0), 0.0);
        assert_eq!(s.reduction_at(1000.0), 60e3);
        assert_eq!(s.reduction_at(2500.0), 80e3);
        assert_eq!(s.reduction_at(3000.0), 0.0);
        assert_eq!(
            s.applications(5000.0),
            vec![(1000.0, 2000.0, 60e3), (2000.0, 3000.0, 80e3)]
        );
    }
}
