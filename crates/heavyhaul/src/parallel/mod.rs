//! The crate's parallel helpers, and which to use when:
//! - many independent jobs (a study's runs, a campaign's seeds): [`map_jobs`] in [`jobs`], a
//!   rayon map in a pool of the requested size, with a [`Progress`] a front end may pass, or
//!   [`map_range`] over a range of indices a chunk at a time (a campaign's runs, whose count
//!   comes from the user and must cost no memory of its own);
//! - the followers of one control step: `followers::FollowerPool`, chosen once per run:
//!   sequential, rayon inside a pool (a study's runs), or the `lockstep` helper threads in a
//!   single run, where waking rayon's sleeping workers costs more than a step's decisions.
//!
//! Every path returns its results in job or train order, so no output depends on the path or
//! the thread count. Work of a few equal, independent parts inside a step (the multi-mass
//! chains) needs none of these: a plain rayon iterator does.

pub(crate) mod followers;
pub mod jobs;
mod lockstep;

pub(crate) use jobs::{in_batch, told};
pub use jobs::{map_jobs, map_range, Progress, ProgressHandle};
