//! The paper's published values (`crates/cli/data/paper_reference.toml`), embedded in the
//! binary so that a report never depends on the working directory.

use anyhow::{bail, Context, Result};
use heavyhaul::experiments::tables::PaperReference;

/// The data file's text.
pub const PAPER_REFERENCE_TOML: &str = include_str!("../../data/paper_reference.toml");

/// Parses the embedded reference and checks that it has every cell the report prints.
pub fn paper_reference() -> Result<PaperReference> {
    let paper: PaperReference =
        toml::from_str(PAPER_REFERENCE_TOML).context("parsing data/paper_reference.toml")?;
    let missing = paper.missing_cells();
    if !missing.is_empty() {
        bail!("data/paper_reference.toml lacks: {}", missing.join(", "));
    }
    Ok(paper)
}

#[cfg(test)]
mod tests {
    use super::*;
    use heavyhaul::adhesion::RailCondition;
    use heavyhaul::control::ControllerKind;

    #[test]
    fn embedded_reference_parses_and_covers_every_cell() {
        let paper = paper_reference().unwrap();
        assert!(paper.missing_cells().is_empty());
        // Spot checks against the paper, one per table.
        assert_eq!(paper.adhesion(RailCondition::Wet).unwrap().eta_mps2, 0.0105);
        let t4 = paper.table4(RailCondition::Snow, 4, 1.5).unwrap();
        assert_eq!(t4.max_speed_ratio, 4.57);
        assert!(paper.table4(RailCondition::Snow, 4, 1.0).is_none());
        let t5 = paper
            .table5(RailCondition::Dry, ControllerKind::Pid, "adjacent")
            .unwrap();
        assert_eq!(t5.max_spacing_error_m, 1.0756);
        let t6 = paper
            .table6(ControllerKind::TubeMpc, "train group")
            .unwrap();
        assert_eq!(t6.mean, 2.7356);
        assert_eq!(
            paper.table7(RailCondition::Dry).unwrap().max_traction_kn,
            330.44
        );
    }

    #[test]
    fn an_incomplete_reference_names_what_is_missing() {
        let mut paper = paper_reference().unwrap();
        paper.table5.retain(|r| r.condition != RailCondition::Wet);
        paper.table6.clear();
        let missing = paper.missing_cells();
        assert!(
            missing.contains(&"table5 wet mpc adjacent".to_string()),
            "{missing:?}"
        );
        assert!(missing.contains(&"table6 tube-mpc single train".to_string()));
        assert_eq!(missing.len(), 6 + 4);
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let text = PAPER_REFERENCE_TOML.replacen("eta_mps2", "eta", 1);
        assert!(toml::from_str::<PaperReference>(&text).is_err());
    }
}
