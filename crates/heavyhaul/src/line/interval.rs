//! An interval of accelerations, m/s²: what one train can hold, or what a whole formation can
//! share.

/// The interval of accelerations every listed train can produce, and whether it is empty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccelInterval {
    pub lo: f64,
    pub hi: f64,
}

impl AccelInterval {
    pub fn is_empty(&self) -> bool {
        self.lo > self.hi
    }
}
