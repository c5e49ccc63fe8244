//! A reduced reproduction (one rail condition, a short stretch of the line) through the real
//! binary: the report holds every table and figure, every figure is a valid non-empty PNG, and
//! the tables' numbers are those of results.json; on a heavy-haul line (air brake, look-ahead,
//! gap planning) the report adds the line's figures and counters, and the paper's does not.

use serde_json::Value;
use std::path::{Path, PathBuf};

use crate::common::{heavyhaul, repo, stderr, tempdir};

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

/// The cells of the Markdown table whose header starts with `header_start`.
fn md_rows(md: &str, header_start: &str) -> Vec<Vec<String>> {
    let mut lines = md.lines().skip_while(|l| !l.starts_with(header_start));
    assert!(lines.next().is_some(), "table `{header_start}` missing");
    lines
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

fn f(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64().unwrap_or_else(|| panic!("{path:?} in {v}"))
}

/// The output of one reduced reproduction.
struct Reproduction {
    /// Kept so that the output directory lives as long as the checks.
    _dir: tempfile::TempDir,
    out: PathBuf,
    md: String,
    json: Value,
    /// What the command printed.
    stdout: String,
}

impl Reproduction {
    /// The metrics of the runs at ρ = 1, in the study's order (results.json).
    fn runs_at_rho_one(&self) -> Vec<&Value> {
        self.json["runs"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|m| m["rho"] == 1.0)
            .collect()
    }
}

/// Runs `heavyhaul reproduce` on `scenarios/<scenario>` on the dry rail for `steps` steps.
fn reproduce(scenario: &str, steps: usize) -> Reproduction {
    let dir = tempdir();
    let out = dir.path().join("results");
    let scenario = repo("scenarios").join(scenario);
    let o = heavyhaul([
        "reproduce",
        "--scenario",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--conditions",
        "dry",
        "--steps",
        &steps.to_string(),
        "--jobs",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let json: Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    Reproduction {
        _dir: dir,
        out,
        md,
        json,
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
    }
}

#[test]
fn reduced_reproduction_writes_a_complete_consistent_report() {
    let r = reproduce("paper.toml", 240);
    check_settings(&r);
    check_every_table_present(&r);
    check_every_figure(&r);
    check_markdown_tables_match_json(&r);
    check_csv_tables_match_json(&r);
    check_run_and_table6_counts(&r);
    check_no_line_section(&r);
    assert!(
        r.stdout.contains("(paper ") && !r.stdout.contains("a line study"),
        "{}",
        r.stdout
    );
}

/// The paper's trains have no air brake and its leader neither looks ahead nor plans gaps: its
/// report gains none of the line's figures or section.
fn check_no_line_section(r: &Reproduction) {
    assert!(
        !r.md.contains("On the line"),
        "paper report has the line section"
    );
    let figs = r.json["figures"].as_array().unwrap();
    assert!(figs
        .iter()
        .all(|f| !f["id"].as_str().unwrap().starts_with("line")));
    let names: Vec<_> = std::fs::read_dir(r.out.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with("line")), "{names:?}");
}

fn check_settings(r: &Reproduction) {
    let md = &r.md;
    // Settings at the top.
    for needle in [
        "## Settings",
        "software",
        "heavyhaul",
        "seed",
        "statistics window",
        "machine",
    ] {
        assert!(md.contains(needle), "report lacks {needle}");
    }
}

fn check_every_table_present(r: &Reproduction) {
    let (md, out) = (&r.md, &r.out);
    // Every table.
    for (section, csv) in [
        ("Table 4", "table4_tube_statistics.csv"),
        ("Table 5", "table5_tracking_errors.csv"),
        ("Table 6", "table6_solve_times.csv"),
        ("Table 7", "table7_forces.csv"),
    ] {
        assert!(md.contains(section), "report lacks {section}");
        let text = std::fs::read_to_string(out.join(csv)).unwrap();
        assert!(text.lines().count() >= 2, "{csv} is empty");
    }
}

fn check_every_figure(r: &Reproduction) {
    let (md, json) = (&r.md, &r.json);
    // Every figure: embedded, a valid PNG of the stated size, and an SVG.
    let figs = json["figures"].as_array().unwrap();
    let ids: Vec<&str> = figs.iter().map(|f| f["id"].as_str().unwrap()).collect();
    for want in [
        "fig03_adhesion_curves",
        "fig04_adhesion_limits",
        "fig05_gradient_profile",
        "fig06_tube_dry",
        "fig08b_rpi_tube",
        "fig09_speed_position_time",
        "fig10_controllers_dry",
    ] {
        assert!(ids.contains(&want), "figure {want} missing: {ids:?}");
    }
    for fig in figs {
        let png = Path::new(fig["png"].as_str().unwrap());
        let bytes = std::fs::read(png).unwrap();
        let (w, h) = png_size(&bytes);
        assert!(
            w >= 400 && h >= 300 && bytes.len() > 10_000,
            "{} too small: {w}×{h}, {} bytes",
            png.display(),
            bytes.len()
        );
        let svg = std::fs::read_to_string(fig["svg"].as_str().unwrap()).unwrap();
        assert!(
            svg.contains("<svg") && svg.contains("<text") && svg.contains("Fig. "),
            "{} lacks text",
            fig["svg"]
        );
        let rel = format!("figures/{}", png.file_name().unwrap().to_string_lossy());
        assert!(md.contains(&rel), "report does not embed {rel}");
    }
}

fn check_markdown_tables_match_json(r: &Reproduction) {
    let (md, json) = (&r.md, &r.json);
    // Table 5: every printed number is results.json's at 4 decimals.
    let t5 = json["tables"]["table5"].as_array().unwrap();
    let rows = md_rows(md, "| rail | controller | error |");
    assert_eq!(rows.len(), t5.len());
    for (row, j) in rows.iter().zip(t5) {
        let ours = &j["ours"];
        let paper = &j["paper"];
        let want = [
            f(ours, &["max_speed_error_mps"]),
            f(paper, &["max_speed_error_mps"]),
            f(ours, &["mean_speed_error_mps"]),
            f(paper, &["mean_speed_error_mps"]),
            f(ours, &["max_spacing_error_m"]),
            f(paper, &["max_spacing_error_m"]),
            f(ours, &["mean_spacing_error_m"]),
            f(paper, &["mean_spacing_error_m"]),
        ];
        // The paper has no RPI Tube-MPC: its paper cells are dashes.
        let rpi = j["controller"] == "rpi-tube-mpc";
        for (i, (cell, w)) in row[3..].iter().zip(want).enumerate() {
            let expected = if rpi && i % 2 == 1 {
                "–".to_string()
            } else {
                format!("{w:.4}")
            };
            assert_eq!(cell, &expected, "table 5 row {row:?}");
        }
    }
    // Table 4 and Table 7 likewise (2 decimals).
    let t4 = json["tables"]["table4"].as_array().unwrap();
    let rows = md_rows(md, "| rail | follower | ρ |");
    assert_eq!(rows.len(), t4.len());
    for (row, j) in rows.iter().zip(t4) {
        assert_eq!(
            row[3],
            format!("{:.2}", f(&j["ours"], &["spacing_violation_rate_pct"]))
        );
        assert_eq!(
            row[5],
            format!("{:.2}", f(&j["ours"], &["speed_violation_rate_pct"]))
        );
        assert_eq!(
            row[9],
            format!("{:.2}", f(&j["ours"], &["max_speed_ratio"]))
        );
    }
    let t7 = json["tables"]["table7"].as_array().unwrap();
    let rows = md_rows(md, "| rail | max traction [kN] |");
    assert_eq!(rows.len(), t7.len());
    for (row, j) in rows.iter().zip(t7) {
        assert_eq!(
            row[1],
            format!("{:.2}", f(&j["ours"], &["max_traction_kn"]))
        );
        assert_eq!(row[3], format!("{:.2}", f(&j["ours"], &["max_braking_kn"])));
        assert_eq!(row[7], format!("{:.2}", f(&j["ours"], &["min_spacing_m"])));
    }
}

fn check_csv_tables_match_json(r: &Reproduction) {
    let (out, json) = (&r.out, &r.json);
    let t5 = json["tables"]["table5"].as_array().unwrap();
    let t4 = json["tables"]["table4"].as_array().unwrap();
    // The CSV tables hold the same numbers in full (round-trip exact), units in the header.
    let csv = |name: &str| -> Vec<Vec<String>> {
        std::fs::read_to_string(out.join(name))
            .unwrap()
            .lines()
            .map(|l| l.split(',').map(str::to_string).collect())
            .collect()
    };
    let t5_csv = csv("table5_tracking_errors.csv");
    assert_eq!(
        t5_csv[0].join(","),
        "condition,controller,error_type,max_speed_error_mps,mean_speed_error_mps,\
         max_spacing_error_m,mean_spacing_error_m,paper_max_speed_error_mps,\
         paper_mean_speed_error_mps,paper_max_spacing_error_m,paper_mean_spacing_error_m"
    );
    assert_eq!(t5_csv.len(), t5.len() + 1);
    for (row, j) in t5_csv[1..].iter().zip(t5) {
        assert_eq!(row[0], j["condition"].as_str().unwrap());
        assert_eq!(row[2], j["error_type"].as_str().unwrap());
        let cell = |i: usize| row[i].parse::<f64>().unwrap();
        assert_eq!(cell(3), f(&j["ours"], &["max_speed_error_mps"]));
        assert_eq!(cell(6), f(&j["ours"], &["mean_spacing_error_m"]));
        assert_eq!(cell(7), f(&j["paper"], &["max_speed_error_mps"]));
    }
    // Table 4: the paper's columns are empty where the paper has no value (ρ = 1), and the
    // ρ column is printed as Rust prints it (`1`, `1.5`).
    let t4_csv = csv("table4_tube_statistics.csv");
    assert_eq!(t4_csv[0][..3].join(","), "condition,train,rho");
    assert_eq!(t4_csv.len(), t4.len() + 1);
    for (row, j) in t4_csv[1..].iter().zip(t4) {
        let rho = f(j, &["rho"]);
        assert_eq!(row[2], rho.to_string());
        assert_eq!(row[7].is_empty(), j["paper"].is_null(), "{row:?}");
        let rpi = row.last().is_some_and(|c| c == "rpi-tube-mpc");
        assert_eq!(row[7].is_empty(), rho != 1.5 || rpi, "{row:?}");
    }
}

fn check_run_and_table6_counts(r: &Reproduction) {
    let json = &r.json;
    // Table 6 has both levels of the three predictive controllers.
    assert_eq!(json["tables"]["table6"].as_array().unwrap().len(), 6);
    // One run per controller (the paper's three and the RPI Tube-MPC) and disturbance level.
    assert_eq!(json["runs"].as_array().unwrap().len(), 8);
}

/// 600 steps of the heavy-haul line on dry rail: the platoon reaches the first long descent and
/// the air brake cycles (the leader applies at km 14).
#[test]
fn the_report_of_a_heavy_haul_line_shows_the_line() {
    let r = reproduce("heavy-haul-line.toml", 600);
    let figs = r.json["figures"].as_array().unwrap();
    for id in [
        "line01_speed_dry",
        "line02_air_brake_dry",
        "line03_gaps_dry",
        "line04_feasibility_dry",
    ] {
        let fig = figs
            .iter()
            .find(|f| f["id"] == id)
            .unwrap_or_else(|| panic!("figure {id} missing"));
        let png = std::fs::read(fig["png"].as_str().unwrap()).unwrap();
        let (w, h) = png_size(&png);
        assert!(w >= 1000 && h >= 600 && png.len() > 10_000, "{id}: {w}×{h}");
        let svg = std::fs::read_to_string(fig["svg"].as_str().unwrap()).unwrap();
        assert!(svg.contains("<text"), "{id} svg lacks text");
        assert!(
            r.md.contains(&format!("figures/{id}.png")),
            "{id} not embedded"
        );
        assert!(fig["caption"].as_str().unwrap().contains("Look"), "{id}");
    }
    check_line_counters_match_json(&r);
    check_line_pairs_match_json(&r);
    check_line_stretches_match_the_feasibility_command(&r);
    check_trip_check_matches_the_feasibility_command(&r);
    // The summary measures the line's runs against their plan, not against the paper's line.
    assert!(
        r.stdout.contains("a line study") && !r.stdout.contains("(paper "),
        "{}",
        r.stdout
    );
    assert_eq!(r.stdout.matches("gap-plan deviation max").count(), 4);
}

/// The per-pair table: one row per follower of every run at ρ = 1, its cells the metrics'.
fn check_line_pairs_match_json(r: &Reproduction) {
    let runs = r.runs_at_rho_one();
    let rows = md_rows(&r.md, "| rail | controller | pair |");
    let followers: Vec<&Value> = runs
        .iter()
        .flat_map(|m| m["followers"].as_array().unwrap())
        .collect();
    assert_eq!(rows.len(), followers.len());
    // Four controllers, each with the line's three followers.
    assert_eq!(rows.len(), 4 * 3);
    for (row, fl) in rows.iter().zip(followers) {
        let train = f(fl, &["train"]);
        assert_eq!(row[2], format!("{}–{}", train, train - 1.0));
        let dev = fl;
        assert_eq!(
            row[3],
            format!("{:.1}", f(dev, &["max_gap_plan_deviation_m"]))
        );
        assert_eq!(
            row[4],
            format!("{:.2}", f(dev, &["mean_gap_plan_deviation_m"]))
        );
        assert_eq!(row[5], format!("{}", f(dev, &["formation_lost_steps"])));
    }
}

/// The report's trip check of the dry rail says what `heavyhaul feasibility` says.
fn check_trip_check_matches_the_feasibility_command(r: &Reproduction) {
    let map: Value =
        serde_json::from_slice(&std::fs::read(r.out.join("map").join("feasibility.json")).unwrap())
            .unwrap();
    let dry = map["trip"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["condition"] == "dry")
        .unwrap();
    let line =
        r.md.lines()
            .find(|l| l.starts_with("- **Dry** (μ "))
            .unwrap_or_else(|| panic!("no dry trip-check line in the report"));
    let feasible = dry["trip_feasible"].as_bool().unwrap();
    assert_eq!(line.contains("every climb is cleared"), feasible, "{line}");
    for s in dry["stops"].as_array().unwrap() {
        let km = format!("stops at km {:.1}", f(s, &["stop_km"]));
        assert!(line.contains(&km), "{km} not in {line}");
    }
}

/// Every cell of the line's counters table is the metrics' value of its run (ρ = 1, in order).
fn check_line_counters_match_json(r: &Reproduction) {
    let runs = r.runs_at_rho_one();
    let rows = md_rows(&r.md, "| rail | controller | safety violations |");
    assert_eq!(rows.len(), runs.len());
    assert_eq!(runs.len(), 4);
    let mut applications = 0.0;
    for (row, m) in rows.iter().zip(&runs) {
        assert_eq!(row[0], "Dry");
        let want = [
            f(m, &["safety_violations"]),
            f(m, &["speed_limit_violations"]),
            f(m, &["solver_fallbacks"]),
            f(m, &["counters", "safety_override_steps"]),
            f(m, &["counters", "opened_gap_steps"]),
            f(m, &["counters", "air_brake_applications"]),
            f(m, &["counters", "stalled_steps"]),
            f(m, &["counters", "limit_priority_steps"]),
        ];
        for (cell, w) in row[2..].iter().zip(want) {
            assert_eq!(cell, &format!("{w}"), "row {row:?}");
        }
        applications += want[5];
    }
    assert!(applications > 0.0, "no air-brake application in 600 steps");
    let met = runs
        .iter()
        .filter(|m| {
            [
                "safety_violations",
                "speed_limit_violations",
                "solver_fallbacks",
            ]
            .iter()
            .all(|k| m[*k] == 0)
        })
        .count();
    let verdict = format!("The targets hold in {met} of 4 runs.");
    assert!(r.md.contains(&verdict), "report lacks `{verdict}`");
}

/// The report's infeasible stretches of the dry rail are those `heavyhaul feasibility` finds,
/// both with the air brake counted.
fn check_line_stretches_match_the_feasibility_command(r: &Reproduction) {
    let map_dir = r.out.join("map");
    let o = heavyhaul([
        "feasibility",
        repo("scenarios/heavy-haul-line.toml").to_str().unwrap(),
        "--condition",
        "dry",
        "--out",
        map_dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let map: Value =
        serde_json::from_slice(&std::fs::read(map_dir.join("feasibility.json")).unwrap()).unwrap();
    assert_eq!(map["air_brake"], true);
    let line =
        r.md.lines()
            .find(|l| l.starts_with("- **Dry** (air brake at full service counted)"))
            .unwrap_or_else(|| panic!("no dry stretches line in the report"));
    let (nominal, tightened) = line.split_once("Tube-MPC-tightened").unwrap();
    for (text, list) in [
        (nominal, &map["nominal"]),
        (tightened, &map["tube_tightened"]),
    ] {
        let list = list.as_array().unwrap();
        if list.is_empty() {
            assert!(text.contains("none"), "{line}");
        }
        for s in list {
            let km = format!("km {:.1}–{:.1}", f(s, &["start_km"]), f(s, &["end_km"]));
            assert!(text.contains(&km), "{km} not in {line}");
        }
    }
}
