//! A reduced reproduction (one rail condition, a short stretch of the line) through the real
//! binary: the report holds every table and figure, every figure is a valid non-empty PNG, and
//! the tables' numbers are those of results.json.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_heavyhaul");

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
}

/// Runs `heavyhaul reproduce` on the dry rail for 240 steps.
fn reproduce() -> Reproduction {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let o = Command::new(BIN)
        .args([
            "reproduce",
            "--scenario",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--conditions",
            "dry",
            "--steps",
            "240",
            "--jobs",
            "2",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let json: Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    Reproduction {
        _dir: dir,
        out,
        md,
        json,
    }
}

#[test]
fn reduced_reproduction_writes_a_complete_consistent_report() {
    let r = reproduce();
    check_settings(&r);
    check_every_table_present(&r);
    check_every_figure(&r);
    check_markdown_tables_match_json(&r);
    check_csv_tables_match_json(&r);
    check_run_and_table6_counts(&r);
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
        for (cell, w) in row[3..].iter().zip(want) {
            assert_eq!(cell, &format!("{w:.4}"), "table 5 row {row:?}");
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
        assert_eq!(row[7].is_empty(), rho != 1.5, "{row:?}");
    }
}

fn check_run_and_table6_counts(r: &Reproduction) {
    let json = &r.json;
    // Table 6 has both levels of both predictive controllers.
    assert_eq!(json["tables"]["table6"].as_array().unwrap().len(), 4);
    // One run per controller and disturbance level.
    assert_eq!(json["runs"].as_array().unwrap().len(), 6);
}
