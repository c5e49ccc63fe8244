//! Adhesion preview through the platoon: every train broadcasts its estimate tagged
//! with its locomotive's position; the board keeps, per 50 m cell of line, what was reported
//! there. A follower reads the cells its locomotive is about to enter, which only trains ahead
//! have reported. A cell's value falls with any lower report, and rises only with a report
//! backed by an observation (a reading at the limit, or a force the rail carried): an estimate
//! that merely drifted up without evidence never clears a poorer report.

use super::estimator::Evidence;

/// Cell length of the board, m (an assumption: a few train lengths' resolution is ample for
/// zones of kilometres).
pub const CELL_M: f64 = 50.0;

/// One report: μ̂ at a position, and what backs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Report {
    /// Position of the reporting locomotive (its train's head) when it reported, m.
    pub position_m: f64,
    /// The reported estimate μ̂ of the available adhesion, dimensionless.
    pub mu: f64,
    /// What backs the estimate; only a report with evidence may raise a cell's value.
    pub evidence: Evidence,
    /// The reporting train (1 = leader).
    pub train: usize,
    /// Simulation time of the report, s.
    pub time_s: f64,
}

/// The reports along the line.
#[derive(Debug, Clone, Default)]
pub struct PreviewBoard {
    start_m: f64,
    cells: Vec<Option<Report>>,
}

impl PreviewBoard {
    /// A board for the line `[start_m, end_m]`.
    pub fn new(start_m: f64, end_m: f64) -> Self {
        let n = ((end_m - start_m) / CELL_M).ceil().max(1.0) as usize + 1;
        PreviewBoard {
            start_m,
            cells: vec![None; n],
        }
    }

    /// The cell of `position_m` (off the line: none).
    pub fn cell(&self, position_m: f64) -> Option<usize> {
        let k = ((position_m - self.start_m) / CELL_M).floor();
        (k >= 0.0 && (k as usize) < self.cells.len()).then_some(k as usize)
    }

    /// Takes a report (off the line: ignored).
    pub fn report(&mut self, r: Report) {
        let Some(k) = self.cell(r.position_m) else {
            return;
        };
        let cell = &mut self.cells[k];
        let replaces = match cell {
            None => true,
            Some(old) => r.mu < old.mu || r.evidence != Evidence::Prior,
        };
        if replaces {
            *cell = Some(r);
        }
    }

    /// The poorest report of the cells from `from_m` to `to_m` (both included), if any.
    pub fn poorest(&self, from_m: f64, to_m: f64) -> Option<Report> {
        let last = self.cells.len().saturating_sub(1);
        let a = self.cell(from_m.max(self.start_m))?;
        let b = self.cell(to_m).unwrap_or(last).max(a);
        self.cells[a..=b]
            .iter()
            .flatten()
            .copied()
            .min_by(|x, y| x.mu.total_cmp(&y.mu))
    }
}
