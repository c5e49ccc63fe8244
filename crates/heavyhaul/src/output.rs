//! Writing result files safely: write to a temporary file in the same folder, then rename, so that
//! a failed run never leaves a half-written file that looks complete.

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically (temporary file + rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all().ok();
    }
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

/// Writes a run's `timeseries.csv` and `metrics.json` into `dir` (each atomically).
pub fn write_run(
    dir: &Path,
    run: &crate::sim::RunResult,
    metrics: &crate::metrics::Metrics,
) -> crate::error::Result<()> {
    use crate::error::Error;
    std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
    let write = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        write_atomic(&path, bytes).map_err(Error::io(&path))
    };
    write("timeseries.csv", &crate::sim::record::write_csv(&run.rows)?)?;
    let json = serde_json::to_vec_pretty(metrics)?;
    let mut w = csv::Writer::from_writer(Vec::new());
    for e in &run.events {
        w.serialize(e)?;
    }
    if run.events.is_empty() {
        w.write_record(["time_s", "step", "train", "kind", "detail"])?;
    }
    let events = w.into_inner().map_err(|e| Error::io(dir)(e.into_error()))?;
    write("events.csv", &events)?;
    write("metrics.json", &json)?;
    Ok(())
}

/// A short terminal summary of one run's metrics.
pub fn summary_table(m: &crate::metrics::Metrics) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} on {} rail, rho = {}, seed {} (statistics over t >= {} s, {} samples per train)",
        m.controller, m.condition, m.rho, m.seed, m.window.start_s, m.window.samples_per_train
    );
    let _ = writeln!(
        s,
        "eta = {:.5} m/s^2; tube |s~| <= {:.4} m, |v~| <= {:.5} m/s; adhesion force limit {:.2} kN",
        m.eta_mps2, m.tube_bound_spacing_m, m.tube_bound_speed_mps, m.adhesion_force_limit_kn
    );
    let _ = writeln!(
        s,
        "{:<7} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>11} {:>10} {:>10}",
        "train",
        "max|dv|",
        "mean|dv|",
        "max|ds|",
        "mean|ds|",
        "s-tube%",
        "v-tube%",
        "min gap",
        "max trac",
        "max brake"
    );
    let _ = writeln!(
        s,
        "{:<7} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10} {:>11} {:>10} {:>10}",
        "", "m/s", "m/s", "m", "m", "", "", "m", "kN", "kN"
    );
    for f in &m.followers {
        let e = &f.leader_referenced;
        let _ = writeln!(
            s,
            "{:<7} {:>10.4} {:>10.4} {:>10.4} {:>10.4} {:>10.2} {:>10.2} {:>11.1} {:>10.2} {:>10.2}",
            f.train,
            e.max_speed_error_mps,
            e.mean_speed_error_mps,
            e.max_spacing_error_m,
            e.mean_spacing_error_m,
            100.0 * f.spacing_tube_violation_rate,
            100.0 * f.speed_tube_violation_rate,
            f.min_spacing_m,
            f.max_traction_kn,
            f.max_braking_kn
        );
    }
    for (name, e) in [
        ("leader-referenced", &m.leader_referenced),
        ("adjacent", &m.adjacent),
    ] {
        let _ = writeln!(
            s,
            "{name:<18} max|dv| {:.4} m/s, mean|dv| {:.4} m/s, max|ds| {:.4} m, mean|ds| {:.4} m",
            e.max_speed_error_mps,
            e.mean_speed_error_mps,
            e.max_spacing_error_m,
            e.mean_spacing_error_m
        );
    }
    let st = &m.solve_time_s;
    let _ = writeln!(
        s,
        "solve time per train: min {:.2e} s, mean {:.2e} s, max {:.2e} s; per group step mean {:.2e} s; {:.1} iterations on average",
        st.per_train.min, st.per_train.mean, st.per_train.max, st.per_group_step.mean, st.mean_iterations
    );
    let _ = writeln!(
        s,
        "safety violations {}, speed-limit violations {}, actuator violations {}, solver fallbacks {}, softened-constraint steps {}, artificial-reference steps {}, string-infeasible steps {}",
        m.safety_violations,
        m.speed_limit_violations,
        m.actuator_violations,
        m.solver_fallbacks,
        m.softened_constraint_steps,
        m.artificial_reference_steps,
        m.counters.string_infeasible_steps
    );
    s
}
