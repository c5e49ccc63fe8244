//! Controllers: offline design ([`design`]: model, tube, terminal ingredients), the per-step
//! cone programs, and the three follower controllers behind one interface.

pub mod dare;
pub mod design;
pub mod model;
pub mod tube;
