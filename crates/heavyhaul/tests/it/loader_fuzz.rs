//! Property tests: random (also absurd) scenario values and random CSV bytes given to the loaders
//! give `Ok` or a clean error, never a panic; a scenario that loads writes back to an equal one,
//! and passes or fails the consistency check cleanly.

use heavyhaul::scenario;
use heavyhaul::track::parse_track_csv;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

use crate::common::{paper_text, shipped};

fn scenario_path() -> PathBuf {
    shipped("paper.toml")
}

/// Keys of paper.toml (section, key) whose value the test replaces.
fn keys() -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut section = String::new();
    for line in paper_text().lines() {
        let l = line.trim();
        if l.starts_with('[') {
            section = l
                .trim_matches(|c| c == '[' || c == ']')
                .split(']')
                .next()
                .unwrap()
                .to_string();
        } else if let Some((k, _)) = l.split_once('=') {
            if !l.starts_with('#') {
                out.push((section.clone(), k.trim().to_string()));
            }
        }
    }
    out
}

fn toml_value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|x| if x.is_finite() {
            format!("{x:e}")
        } else {
            "nan".into()
        }),
        (-1e6f64..1e6).prop_map(|x| format!("{x}")),
        any::<i64>().prop_map(|x| x.to_string()),
        (-5i64..5).prop_map(|x| x.to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0.0".to_string()),
        "[a-z_]{0,8}".prop_map(|s| format!("\"{s}\"")),
        any::<bool>().prop_map(|b| b.to_string()),
        prop::collection::vec(-100f64..100.0, 0..4).prop_map(|v| format!(
            "[{}]",
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        )),
        Just("{ a = 1 }".to_string()),
    ]
}

/// Replaces the value of `key` in `section` of the text.
fn substitute(text: &str, section: &str, key: &str, value: &str) -> String {
    let mut cur = String::new();
    let mut out = String::new();
    for line in text.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            cur = l
                .trim_matches(|c| c == '[' || c == ']')
                .split(']')
                .next()
                .unwrap()
                .to_string();
        }
        match l.split_once('=') {
            Some((k, _)) if cur == section && k.trim() == key && !l.starts_with('#') => {
                out.push_str(&format!("{key} = {value}\n"))
            }
            _ => {
                out.push_str(line);
                out.push('\n');
            }
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: crate::common::fuzz_cases(300), failure_persistence: None, .. ProptestConfig::default() })]

    #[test]
    fn random_csv_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_track_csv(&bytes, Path::new("fuzz.csv"));
    }

    #[test]
    fn random_csv_like_text_never_panics(rows in prop::collection::vec(prop::collection::vec(prop_oneof![
        (-1e5f64..1e5).prop_map(|x| x.to_string()),
        Just("NaN".to_string()), Just("inf".to_string()), Just(String::new()), Just("x".to_string()), Just("\"".to_string()),
        any::<f64>().prop_map(|x| x.to_string()),
    ], 0..5), 0..12), header in prop::sample::select(vec![
        "position_m,gradient_permille", "position_m,gradient_permille,curve_radius_m,speed_limit_kmh",
        "gradient_permille,position_m", "position_m", "", "a,b,c",
    ])) {
        let mut text = String::from(header);
        text.push('\n');
        for r in rows {
            text.push_str(&r.join(","));
            text.push('\n');
        }
        if let Ok(p) = parse_track_csv(text.as_bytes(), Path::new("fuzz.csv")) {
            prop_assert!(p.length_m() > 0.0);
            prop_assert!(p.gradient_permille_at(p.start_m()).is_ok());
            prop_assert!(p.gradient_permille_at(p.end_m() + 1.0).is_err());
        }
    }

    #[test]
    fn random_scenario_values_never_panic(pick in 0usize..1000, value in toml_value()) {
        let keys = keys();
        let (section, key) = &keys[pick % keys.len()];
        let text = substitute(&paper_text(), section, key, &value);
        match scenario::parse(&text, &scenario_path()) {
            Ok(s) => {
                // Whatever loads writes back to an equal scenario.
                let again = scenario::parse(&s.to_toml(), &scenario_path());
                prop_assert_eq!(again.as_ref(), Ok(&s));
                if heavyhaul::control::design::check_report(&s).is_ok() {
                    // A few closed-loop steps must also end in Ok or a clean error.
                    for c in heavyhaul::control::ControllerKind::ALL {
                        let mut spec = heavyhaul::sim::RunSpec::new(&s, c, s.condition);
                        spec.steps = 3;
                        if let Ok(r) = heavyhaul::sim::run(&s, spec) {
                            prop_assert!(r.rows.iter().all(|x| x.u_applied_mps2.is_finite()));
                        }
                    }
                }
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains("paper.toml"), "message does not name the file: {msg}");
            }
        }
    }

    #[test]
    fn mutated_scenario_text_never_panics(pos in 0usize..5000, byte in any::<u8>()) {
        let mut text = paper_text().into_bytes();
        let p = pos % text.len();
        text[p] = byte;
        if let Ok(t) = String::from_utf8(text) {
            let _ = scenario::parse(&t, &scenario_path());
        }
    }
}

#[test]
fn the_key_list_covers_the_scenario() {
    assert!(keys().len() > 50, "{}", keys().len());
}
