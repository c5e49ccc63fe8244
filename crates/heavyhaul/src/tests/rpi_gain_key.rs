//! `[rpi_tube] gain` is a key a file may give: it is read, range-checked and used by the design
//! in place of the LQR gain.

use heavyhaul::control::ControlDesign;
use heavyhaul::{RailCondition, Scenario};

fn paper_with(extra: &str) -> Result<Scenario, heavyhaul::error::InputErrors> {
    let repo = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let path = repo.join("scenarios/paper.toml");
    let text = std::fs::read_to_string(&path).expect("the shipped scenario");
    Scenario::from_toml_str(&format!("{text}\n[rpi_tube]\n{extra}\n"), &path)
}

#[test]
fn a_file_may_give_the_rpi_gain_and_the_design_uses_it() {
    let lqr = {
        let s = paper_with("").unwrap();
        ControlDesign::new(&s, RailCondition::Dry)
            .unwrap()
            .rpi()
            .unwrap()
            .gain
    };
    let given = [0.9 * lqr[0], 0.9 * lqr[1]];
    let s = paper_with(&format!("gain = [{:e}, {:e}]", given[0], given[1])).unwrap();
    assert_eq!(s.rpi_tube.gain, Some(given));
    let d = ControlDesign::new(&s, RailCondition::Dry).unwrap();
    assert_eq!(d.rpi().unwrap().gain, given);
    // Out of range: refused with the key named, not taken as unknown.
    let err = paper_with("gain = [5000.0, 0.5]").unwrap_err().to_string();
    assert!(err.contains("rpi_tube.gain"), "{err}");
    assert!(!err.contains("unknown"), "{err}");
}
