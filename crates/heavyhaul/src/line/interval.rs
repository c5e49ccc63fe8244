//! An interval of accelerations, m/s²: what one train can hold, or what a whole formation can
//! share.

/// The interval of accelerations every listed train can produce, and whether it is empty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelInterval {
    /// Lower end, m/s².
    pub lo: f64,
    /// Upper end, m/s².
    pub hi: f64,
}

impl AccelInterval {
    /// Whether no acceleration lies in it (lo > hi).
    pub fn is_empty(&self) -> bool {
        self.lo > self.hi
    }
}
