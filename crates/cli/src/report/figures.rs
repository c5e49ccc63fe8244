//! The paper's figures from a study: adhesion curves (Fig. 3), adhesion limits against the
//! locomotive characteristics (Fig. 4), the gradient profile (Fig. 5), actual and nominal
//! trajectories with the error tube (Figs. 6–8), speed–position–time of the group (Fig. 9) and the
//! three controllers' adjacent-train errors (Figs. 10–12).

use anyhow::Result;
use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::experiments::study::{Study, StudyRun};
use heavyhaul::scenario::Scenario;
use heavyhaul::sim::record::Row;
use heavyhaul::units::{kmh_to_mps, mps_to_kmh};
use heavyhaul_plot::{render, Band, Figure, LineStyle, Panel, Series};
use std::path::{Path, PathBuf};

/// A written figure: its number in the paper, caption and files.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FigureFile {
    pub id: String,
    pub caption: String,
    pub png: PathBuf,
    pub svg: PathBuf,
}

fn line(name: impl Into<String>, points: Vec<(f64, f64)>, color: usize) -> Series {
    Series {
        name: name.into(),
        points,
        color: Some(color),
        style: LineStyle::Solid,
        width: 2,
    }
}

fn styled(mut s: Series, style: LineStyle, width: u32) -> Series {
    s.style = style;
    s.width = width;
    s
}

fn panel(title: impl Into<String>, x: &str, y: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        series,
        bands: Vec::new(),
        x_range: None,
        y_range: None,
    }
}

/// Rows of train `j` (0-based) of a run.
pub(super) fn train_rows(run: &StudyRun, j: usize) -> impl Iterator<Item = &Row> {
    let n = run.result.trains;
    run.result.rows.iter().skip(j).step_by(n)
}

/// A symmetric y-range that fits the steady-state part (t ≥ `from_s`) of the series with room to
/// spare, so that the initial transient does not flatten the interesting part; the transient is
/// clipped at the panel's edge.
fn steady_range(series: &[Series], bands: &[Band], from_s: f64) -> Option<(f64, f64)> {
    let mut m: f64 = 0.0;
    for s in series {
        for &(x, y) in &s.points {
            if x >= from_s && y.is_finite() {
                m = m.max(y.abs());
            }
        }
    }
    for b in bands {
        for &(x, y) in b.lower.iter().chain(&b.upper) {
            if x >= from_s && y.is_finite() {
                m = m.max(y.abs());
            }
        }
    }
    (m > 0.0).then(|| (-1.3 * m, 1.3 * m))
}

fn series_of(run: &StudyRun, j: usize, f: impl Fn(&Row) -> (f64, f64)) -> Vec<(f64, f64)> {
    train_rows(run, j).map(f).collect()
}

/// A figure to draw, with the id (its file stem) and caption it is listed under.
pub(super) struct Planned {
    id: String,
    caption: String,
    figure: Figure,
}

impl Planned {
    pub(super) fn new(id: impl Into<String>, caption: String, figure: Figure) -> Self {
        Self {
            id: id.into(),
            caption,
            figure,
        }
    }

    /// Renders `<dir>/<id>.png` and `.svg`.
    pub(super) fn write(self, dir: &Path) -> Result<FigureFile> {
        let (png, svg) = render(&self.figure, &dir.join(&self.id))?;
        Ok(FigureFile {
            id: self.id,
            caption: self.caption,
            png,
            svg,
        })
    }
}

/// Draws every figure the study has data for into `dir`, in the paper's order.
pub fn write_all(study: &Study, scenario: &Scenario, dir: &Path) -> Result<Vec<FigureFile>> {
    std::fs::create_dir_all(dir)?;
    let mut planned = vec![
        adhesion_curves(scenario),
        adhesion_limits(scenario),
        gradient_profile(study, scenario),
    ];
    planned.extend(tube_figures(study, scenario));
    planned.extend(super::rpi_figure::planned(study));
    planned.extend(group_figure(study));
    planned.extend(controller_figures(study, scenario));
    planned.into_iter().map(|p| p.write(dir)).collect()
}

/// Fig. 3: the adhesion curves with their peaks.
fn adhesion_curves(scenario: &Scenario) -> Planned {
    let curves: Vec<Series> = RailCondition::ALL
        .iter()
        .enumerate()
        .map(|(k, &c)| {
            let curve = scenario.adhesion.curve(c);
            line(
                c.label(),
                (0..=400)
                    .map(|i| i as f64 * 0.01)
                    .map(|v| (v, curve.mu(v)))
                    .collect(),
                k,
            )
        })
        .collect();
    let mut peaks = Vec::new();
    for (k, &c) in RailCondition::ALL.iter().enumerate() {
        let (vs, mu) = scenario.adhesion.curve(c).peak();
        peaks.push(styled(
            line(
                format!("peak {}: {:.3} at {:.2} m/s", c.name(), mu, vs),
                vec![(vs, 0.0), (vs, mu)],
                k,
            ),
            LineStyle::Dotted,
            1,
        ));
    }
    let mut p = panel(
        "Adhesion coefficient against creep speed (eq. 11, Table 3)",
        "creep speed v_s [m/s]",
        "adhesion coefficient μ [-]",
        curves,
    );
    p.series.extend(peaks);
    Planned::new(
        "fig03_adhesion_curves",
        "Adhesion characteristic curves under the three rail conditions (Fig. 3).".into(),
        Figure {
            title: "Fig. 3 — adhesion curves".into(),
            panels: vec![p],
            columns: 1,
            panel_size: (900, 560),
        },
    )
}

/// Fig. 4: adhesion limits against the locomotive characteristics.
fn adhesion_limits(scenario: &Scenario) -> Planned {
    let loco = &scenario.locomotive;
    let speeds: Vec<f64> = (0..=800).map(|i| i as f64 * 0.1).collect();
    let mut tr = vec![line(
        "traction characteristic",
        speeds
            .iter()
            .map(|&v| (v, loco.traction.force_at(kmh_to_mps(v)) / 1e3))
            .collect(),
        6,
    )];
    let mut br = vec![line(
        "braking characteristic",
        speeds
            .iter()
            .map(|&v| (v, loco.braking.force_at(kmh_to_mps(v)) / 1e3))
            .collect(),
        6,
    )];
    for (k, &c) in RailCondition::ALL.iter().enumerate() {
        let f = loco.adhesion_force_n(scenario.adhesion.mu0(c)) / 1e3;
        tr.push(styled(
            line(
                format!("adhesion limit, {} ({f:.1} kN)", c.name()),
                vec![(0.0, f), (80.0, f)],
                k,
            ),
            LineStyle::Dashed,
            2,
        ));
        br.push(styled(
            line(
                format!("adhesion limit, {} ({f:.1} kN)", c.name()),
                vec![(0.0, f), (80.0, f)],
                k,
            ),
            LineStyle::Dashed,
            2,
        ));
    }
    Planned::new(
        "fig04_adhesion_limits",
        "Maximum adhesion forces under the three rail conditions (dashed) against the SS4B traction and braking characteristics (solid) (Fig. 4).".into(),
        Figure {
            title: "Fig. 4 — adhesion limits and locomotive characteristics".into(),
            panels: vec![
                panel("Traction", "speed [km/h]", "force [kN]", tr),
                panel("Electric braking", "speed [km/h]", "force [kN]", br),
            ],
            columns: 2,
            panel_size: (760, 520),
        },
    )
}

/// Fig. 5: the gradient profile, with the stretch the runs covered.
fn gradient_profile(study: &Study, scenario: &Scenario) -> Planned {
    let steps = scenario.track.gradient_steps();
    // ±4.6 ‰ holds the paper's profile; steeper lines get room for their grades.
    let half_range = steps.iter().map(|s| 1.1 * s.1.abs()).fold(4.6, f64::max);
    let mut g = Vec::with_capacity(steps.len() * 2 + 1);
    for w in steps.windows(2) {
        g.push((w[0].0 / 1e3, w[0].1));
        g.push((w[1].0 / 1e3, w[0].1));
    }
    if let Some(last) = steps.last() {
        g.push((last.0 / 1e3, last.1));
        g.push((scenario.track.end_m() / 1e3, last.1));
    }
    let mut p = panel(
        "Gradient profile (positive uphill)",
        "position [km]",
        "gradient [‰]",
        vec![line("gradient", g, 0)],
    );
    if let Some(run) = study.runs.first() {
        // Near the bottom edge: −4.4 ‰ on the paper's ±4.6 ‰ (exactly, as before).
        let bar_y = -4.4 * half_range / 4.6;
        let n = run.result.trains;
        let first = &run.result.rows[n - 1];
        let last = &run.result.rows[run.result.rows.len() - n];
        p.series.push(styled(
            line(
                "stretch covered by the platoon",
                vec![
                    (first.position_m / 1e3, bar_y),
                    (last.position_m / 1e3, bar_y),
                ],
                3,
            ),
            LineStyle::Solid,
            4,
        ));
    }
    p = with_zones(p, scenario, half_range);
    p.y_range = Some((-half_range, half_range));
    Planned::new(
        "fig05_gradient_profile",
        format!(
            "Track gradient data: the synthetic profile `{}` (Fig. 5).",
            scenario.track_file.display()
        ),
        Figure {
            title: "Fig. 5 — track gradient".into(),
            panels: vec![p],
            columns: 1,
            panel_size: (1200, 450),
        },
    )
}

/// The rail-condition zones shaded over the panel's height, one band each (none:
/// the figure as before).
fn with_zones(mut p: Panel, scenario: &Scenario, half_range: f64) -> Panel {
    let end = scenario.track.end_m();
    for (k, z) in scenario.adhesion.zones.iter().enumerate() {
        let (a, b) = (z.from_m / 1e3, z.to_m.min(end) / 1e3);
        let window = match (z.from_s, z.to_s) {
            (None, None) => String::new(),
            (t0, t1) => format!(
                " ({}–{} s)",
                t0.unwrap_or(0.0),
                t1.map_or("end".into(), |t| t.to_string())
            ),
        };
        let name = format!("zone {}: {}{window}", k + 1, z.label());
        let (lo, hi) = (-half_range, half_range);
        let band = Band::new(name, vec![(a, lo), (b, lo)], vec![(a, hi), (b, hi)]);
        p = p.with_band(band.color(4 + k % 3));
    }
    p
}

/// Figs. 6–8: actual against nominal with the tube, Tube-MPC, ρ = 1 (and the actual at ρ = 1.5).
fn tube_figures(study: &Study, scenario: &Scenario) -> Vec<Planned> {
    let mut planned = Vec::new();
    for (num, &c) in [6, 7, 8].iter().zip(RailCondition::ALL.iter()) {
        let Some(run) = study.get(ControllerKind::TubeMpc, c, 1.0) else {
            continue;
        };
        let hi = study.get(ControllerKind::TubeMpc, c, 1.5);
        let t = run.result.design.tube;
        let mut panels = Vec::new();
        for j in 1..run.result.trains {
            for (is_s, unit, bound) in [
                (true, "Δs [m]", t.spacing_bound_m),
                (false, "Δv [m/s]", t.speed_bound_mps),
            ] {
                let pick = move |r: &Row| {
                    if is_s {
                        (r.controller_delta_s_m, r.nominal_delta_s_m)
                    } else {
                        (r.controller_delta_v_mps, r.nominal_delta_v_mps)
                    }
                };
                let actual = series_of(run, j, |r| (r.time_s, pick(r).0));
                let nominal = series_of(run, j, |r| (r.time_s, pick(r).1));
                let mut p = panel(
                    format!(
                        "Train {} — {} error",
                        j + 1,
                        if is_s { "spacing" } else { "speed" }
                    ),
                    "time [s]",
                    unit,
                    vec![
                        line("actual, ρ = 1", actual, 0),
                        styled(
                            line("nominal, ρ = 1", nominal.clone(), 2),
                            LineStyle::Dashed,
                            2,
                        ),
                    ],
                );
                if let Some(h) = hi {
                    p.series.push(styled(
                        line(
                            "actual, ρ = 1.5",
                            series_of(h, j, |r| (r.time_s, pick(r).0)),
                            3,
                        ),
                        LineStyle::Solid,
                        1,
                    ));
                }
                p.bands.push(Band {
                    name: format!("tube: nominal ± {bound:.4}"),
                    lower: nominal.iter().map(|&(x, y)| (x, y - bound)).collect(),
                    upper: nominal.iter().map(|&(x, y)| (x, y + bound)).collect(),
                    color: Some(2),
                });
                p.y_range =
                    steady_range(&p.series, &p.bands, scenario.metrics.steady_state_start_s);
                panels.push(p);
            }
        }
        planned.push(Planned::new(
            format!("fig{num:02}_tube_{}", c.name()),
            format!("Actual and nominal trajectories relative to the error tube, {} rail, Tube-MPC (Fig. {num}); the vertical scale fits t ≥ {} s, the initial offsets (5 m, −0.5 m/s) are clipped.", c.label().to_lowercase(), scenario.metrics.steady_state_start_s),
            Figure { title: format!("Fig. {num} — error tube, {} rail", c.label().to_lowercase()), panels, columns: 2, panel_size: (760, 330) },
        ));
    }

    planned
}

/// Fig. 9: speed–position–time of the group, ρ = 1, Tube-MPC.
fn group_figure(study: &Study) -> Option<Planned> {
    let mut panels = Vec::new();
    for &c in &study.config.conditions {
        let Some(run) = study.get(ControllerKind::TubeMpc, c, 1.0) else {
            continue;
        };
        let by_pos: Vec<Series> = (0..run.result.trains)
            .map(|j| {
                line(
                    format!("train {}", j + 1),
                    series_of(run, j, |r| (r.position_m / 1e3, mps_to_kmh(r.speed_mps))),
                    j,
                )
            })
            .collect();
        let by_time: Vec<Series> = (0..run.result.trains)
            .map(|j| {
                line(
                    format!("train {}", j + 1),
                    series_of(run, j, |r| (r.time_s, mps_to_kmh(r.speed_mps))),
                    j,
                )
            })
            .collect();
        panels.push(panel(
            format!("{} — speed along the line", c.label()),
            "position [km]",
            "speed [km/h]",
            by_pos,
        ));
        panels.push(panel(
            format!("{} — speed over time", c.label()),
            "time [s]",
            "speed [km/h]",
            by_time,
        ));
    }
    (!panels.is_empty()).then(|| {
        Planned::new(
            "fig09_speed_position_time",
            "Speed–position–time trajectories of the group, Tube-MPC, ρ = 1 (Fig. 9).".into(),
            Figure {
                title: "Fig. 9 — speed, position and time of the group".into(),
                panels,
                columns: 2,
                panel_size: (760, 360),
            },
        )
    })
}

/// Figs. 10–12: adjacent-train errors of the three controllers.
fn controller_figures(study: &Study, scenario: &Scenario) -> Vec<Planned> {
    let mut planned = Vec::new();
    for (num, &c) in [10, 11, 12].iter().zip(RailCondition::ALL.iter()) {
        let mut panels = Vec::new();
        for &k in &[
            ControllerKind::Pid,
            ControllerKind::Mpc,
            ControllerKind::TubeMpc,
        ] {
            let Some(run) = study.get(k, c, 1.0) else {
                continue;
            };
            let n = run.result.trains;
            let rows = &run.result.rows;
            let adj = |j: usize, speed: bool| -> Vec<(f64, f64)> {
                rows.chunks(n)
                    .map(|step| {
                        let (r, p) = (&step[j], &step[j - 1]);
                        let (pv, ps) = if j == 1 {
                            (0.0, 0.0)
                        } else {
                            (p.delta_v_mps, p.delta_s_m)
                        };
                        (
                            r.time_s,
                            if speed {
                                r.delta_v_mps - pv
                            } else {
                                r.delta_s_m - ps
                            },
                        )
                    })
                    .collect()
            };
            for speed in [true, false] {
                let series = (1..n)
                    .map(|j| line(format!("trains {}–{}", j, j + 1), adj(j, speed), j - 1))
                    .collect();
                let mut p = panel(
                    format!(
                        "{} — adjacent {} error",
                        k.label(),
                        if speed { "speed" } else { "spacing" }
                    ),
                    "time [s]",
                    if speed {
                        "Δv_i − Δv_{i−1} [m/s]"
                    } else {
                        "Δs_i − Δs_{i−1} [m]"
                    },
                    series,
                );
                p.y_range = steady_range(&p.series, &[], scenario.metrics.steady_state_start_s);
                panels.push(p);
            }
        }
        if panels.is_empty() {
            continue;
        }
        planned.push(Planned::new(
            format!("fig{num:02}_controllers_{}", c.name()),
            format!("Speed and spacing errors between train units under PID, MPC and Tube-MPC, {} rail, ρ = 1 (Fig. {num}); the vertical scale fits t ≥ {} s, the initial offsets are clipped.", c.label().to_lowercase(), scenario.metrics.steady_state_start_s),
            Figure { title: format!("Fig. {num} — controllers compared, {} rail", c.label().to_lowercase()), panels, columns: 2, panel_size: (760, 330) },
        ));
    }
    planned
}
