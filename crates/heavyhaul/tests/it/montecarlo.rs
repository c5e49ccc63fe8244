//! Monte Carlo at the design disturbance level: no speed-tube and no safety violation over many
//! seeds (the full 200-seed campaign is `heavyhaul montecarlo scenarios/paper.toml --runs 200
//! --rho 1`, documented in the README; the suite runs a shorter one).

use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::experiments::montecarlo::{run_campaign, CampaignConfig};
use heavyhaul::sim::Overrides;

use crate::common::paper;

#[test]
fn tube_mpc_campaign_at_rho_one_has_no_tube_or_safety_violation() {
    let s = paper();
    for cond in RailCondition::ALL {
        let cfg = CampaignConfig {
            runs: 24,
            overrides: Overrides {
                controller: Some(ControllerKind::TubeMpc),
                condition: Some(cond),
                rho: Some(1.0),
                steps: Some(500),
                ..Overrides::default()
            },
            jobs: None,
            progress: Default::default(),
            shard: None,
            record_timing: true,
            journal: None,
            resume: false,
        };
        let c = run_campaign(&s, &cfg).unwrap();
        assert_eq!(c.records.len(), 24);
        assert_eq!(c.speed_tube_violations, 0, "{cond}");
        assert_eq!(c.safety_violations, 0, "{cond}");
        assert_eq!(c.actuator_violations, 0, "{cond}");
        let ratio = c
            .distributions
            .iter()
            .find(|d| d.metric == "max_speed_tube_ratio")
            .unwrap()
            .distribution;
        assert!(ratio.max <= 1.0 && ratio.max > 0.5, "{cond}: {ratio:?}");
        let windowed = c
            .distributions
            .iter()
            .find(|d| d.metric == "max_windowed_spacing_tube_ratio")
            .unwrap()
            .distribution;
        assert!(windowed.max <= 1.0, "{cond}: {windowed:?}");
        // Different seeds give different runs.
        let errs: std::collections::BTreeSet<u64> = c
            .records
            .iter()
            .map(|r| {
                r.value("leader_referenced.max_speed_error_mps")
                    .unwrap()
                    .to_bits()
            })
            .collect();
        assert!(errs.len() > 20);
    }
}
