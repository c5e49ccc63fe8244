//! `[scenario]`: name, track file, seed, duration and the run's rail condition. Its SI form is
//! the top of [`Scenario`] itself, the track file resolved against the scenario file.

use crate::adhesion::RailCondition;
use crate::scenario::checker::{Checker, Sec};
use crate::scenario::load::resolve;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};

/// `[scenario]`. A file must give `track_file` and `duration_s`; in code they default to none
/// (the track is then handed over as a profile) and 1000 s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScenarioSection {
    /// Name of the scenario (default "unnamed"), shown in the report.
    pub name: String,
    /// Free text (default empty), kept and written back; the model does not read it.
    pub description: String,
    /// The track CSV, relative to the scenario file (required in a file).
    pub track_file: String,
    /// Seed of every random stream of a run, a whole number in [0, 2⁶³ − 1] (default 1):
    /// disturbances, message loss, solver failures, air-brake spread. `--seed` overrides it.
    pub seed: u64,
    /// Length of a run, s, in [1, 1e6] (required in a file; 1000 in code): duration_s/δ steps
    /// (`--steps` runs fewer). The leader and its preview must stay on the track for that long.
    pub duration_s: f64,
    /// The rail condition used when none is given on the command line (default `dry`): the
    /// rail outside any zone, and the fixed design's unless `adaptation.design_condition` is set.
    pub condition: RailCondition,
}

impl Default for ScenarioSection {
    fn default() -> Self {
        ScenarioSection {
            name: "unnamed".into(),
            description: String::new(),
            track_file: String::new(),
            seed: 1,
            duration_s: 1000.0,
            condition: RailCondition::Dry,
        }
    }
}

/// Whether the section names a track file (`track_given`: the track comes as a profile, so the
/// file may be empty).
pub(in crate::scenario) fn check<'a>(
    c: &mut Checker<'a>,
    sec: &Sec<'a>,
    s: &mut ScenarioSection,
    track_given: bool,
) -> bool {
    c.text(sec, "name");
    c.text(sec, "description");
    let seed_default = ScenarioSection::default().seed;
    c.whole(sec, "seed", &mut s.seed, seed_default, 0, u64::MAX >> 1);
    c.number_required(sec, "duration_s", &mut s.duration_s, (1.0, 1.0e6), "s");
    c.choice::<RailCondition>(sec, "condition");
    let what = "the path of a track CSV, relative to this file";
    let ok = (track_given && s.track_file.is_empty())
        || c.text_required(sec, "track_file", &s.track_file, what);
    c.finish(sec);
    ok
}

/// The section of `s`, its track file as configured while that still names `s`'s track.
pub(in crate::scenario) fn file_form(s: &Scenario) -> ScenarioSection {
    let hint = &s.config.scenario.track_file;
    let track_file = if resolve(&s.source, hint) == s.track_file {
        hint.clone()
    } else {
        s.track_file.display().to_string()
    };
    ScenarioSection {
        name: s.name.clone(),
        description: s.description.clone(),
        track_file,
        seed: s.seed,
        duration_s: s.duration_s,
        condition: s.condition,
    }
}
