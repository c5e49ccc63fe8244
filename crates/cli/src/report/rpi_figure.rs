//! Fig. 8b (not in the paper): the RPI Tube-MPC's one tube for both errors. Per rail, the
//! followers' one-step errors x(k) − x̄(1|k−1) in the (spacing, speed) plane against the
//! polygon Z they must stay in, at ρ = 1 and ρ = 1.5, and their gauge in Z against time.
//! Figs. 6–8 draw per-axis bands, which fit the paper's box tube but not a polygon.

use super::figures::{train_rows, Planned};
use heavyhaul::control::ControllerKind;
use heavyhaul::experiments::study::{Study, StudyRun};
use heavyhaul::sim::record::Row;
use heavyhaul::RailCondition;
use heavyhaul_plot::{Figure, Panel, Series};

/// The figure's file stem; `markdown` embeds it after Figs. 6–8.
pub const ID: &str = "fig08b_rpi_tube";

/// The one-step error (spacing m, speed m/s) a row records: the controller's state against the nominal the
/// follower reported, which for this controller is x̄(1|k−1).
pub fn one_step_error(r: &Row) -> (f64, f64) {
    (
        r.controller_delta_s_m - r.nominal_delta_s_m,
        r.controller_delta_v_mps - r.nominal_delta_v_mps,
    )
}

/// The figure, when the study ran `rpi-tube-mpc` at ρ = 1.
pub(super) fn planned(study: &Study) -> Option<Planned> {
    let mut plane = Vec::new();
    let mut gauge = Vec::new();
    for &c in RailCondition::ALL.iter() {
        let Some(run) = study.get(ControllerKind::RpiTubeMpc, c, 1.0) else {
            continue;
        };
        let high = study.get(ControllerKind::RpiTubeMpc, c, 1.5);
        plane.push(error_plane(run, high, c)?);
        gauge.push(gauge_panel(run, high, c));
    }
    if plane.is_empty() {
        return None;
    }
    let columns = plane.len();
    let caption = "RPI Tube-MPC: each follower's one-step error x(k) − x̄(1|k−1) (spacing, speed) at every step against the tube Z (the polygon; it must hold them at ρ = 1), and the gauge of that error in Z against time (≤ 1: inside Z). Z bounds the pair, not each error alone, so Figs. 6–8's per-axis bands do not apply to it.";
    let figure = Figure {
        title: "Fig. 8b — the RPI tube Z (full state)".into(),
        panels: plane.into_iter().chain(gauge).collect(),
        columns,
        panel_size: (520, 420),
    };
    Some(Planned::new(ID, caption.into(), figure))
}

/// Points of every follower at ρ = 1 (and 1.5), and Z's outline.
fn error_plane(run: &StudyRun, high: Option<&StudyRun>, c: RailCondition) -> Option<Panel> {
    let z = run.result.design.rpi.as_ref().ok()?.z();
    let mut outline: Vec<(f64, f64)> = z.vertices().iter().map(|v| (v[0], v[1])).collect();
    outline.push(*outline.first()?);
    let mut series = Vec::new();
    if let Some(h) = high {
        series.push(dots("ρ = 1.5, every follower", h, 3));
    }
    series.push(dots("ρ = 1, every follower", run, 0));
    series.push(Series::line("Z", outline).color(2));
    Some(Panel {
        title: format!("{} rail: one-step error and Z", c.label()),
        x_label: "spacing error [m]".into(),
        y_label: "speed error [m/s]".into(),
        series,
        bands: Vec::new(),
        x_range: None,
        y_range: None,
    })
}

/// A scatter as one-point runs (non-finite points break a line; a lone point is a dot).
fn dots(name: &str, run: &StudyRun, color: usize) -> Series {
    let mut points = Vec::new();
    for j in 1..run.result.trains {
        for r in train_rows(run, j) {
            points.push(one_step_error(r));
            points.push((f64::NAN, f64::NAN));
        }
    }
    thin(name, points, color)
}

/// The largest gauge over the followers at each step, ρ = 1 (and 1.5), with the bound 1.
fn gauge_panel(run: &StudyRun, high: Option<&StudyRun>, c: RailCondition) -> Panel {
    let mut series = vec![largest_gauge("ρ = 1", run, 0)];
    if let Some(h) = high {
        series.push(largest_gauge("ρ = 1.5", h, 3));
    }
    let end = run.result.rows.last().map_or(1.0, |r| r.time_s);
    let bound = vec![(0.0, 1.0), (end, 1.0)];
    series.push(
        Series::line("bound (the edge of Z)", bound)
            .color(2)
            .dashed(),
    );
    Panel {
        title: format!("{} rail: gauge in Z, largest follower", c.label()),
        x_label: "time [s]".into(),
        y_label: "‖x − x̄‖_Z".into(),
        series,
        bands: Vec::new(),
        x_range: None,
        y_range: None,
    }
}

fn largest_gauge(name: &str, run: &StudyRun, color: usize) -> Series {
    let n = run.result.trains;
    let points = run
        .result
        .rows
        .chunks(n)
        .map(|step| {
            let g = step[1..].iter().map(|r| r.tube_gauge).fold(0.0, f64::max);
            (step[0].time_s, g)
        })
        .collect();
    thin(name, points, color)
}

/// A solid 1 px line of a fixed colour.
fn thin(name: &str, points: Vec<(f64, f64)>, color: usize) -> Series {
    Series::line(name, points).color(color).width(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use heavyhaul::sim::{run, Overrides};

    /// The plotted points are the errors the controller measured: their gauge in Z is the
    /// row's `tube_gauge`, so the figure shows what the metrics count.
    #[test]
    fn the_plotted_error_has_the_recorded_gauge() {
        let s = heavyhaul::scenario::load("../../scenarios/paper.toml".as_ref()).unwrap();
        let spec = Overrides {
            controller: Some(ControllerKind::RpiTubeMpc),
            condition: Some(RailCondition::Wet),
            steps: Some(200),
            ..Overrides::default()
        }
        .run_spec(&s)
        .unwrap();
        let r = run(&s, spec).unwrap();
        let z = r.design.rpi.as_ref().unwrap().z();
        let mut checked = 0;
        for row in r.rows.iter().filter(|w| w.train > 1) {
            let (es, ev) = one_step_error(row);
            let g = z.gauge([es, ev]);
            assert!(
                (g - row.tube_gauge).abs() <= 1e-9 * g.max(1.0),
                "{g} {row:?}"
            );
            checked += usize::from(g > 1e-6);
        }
        assert!(checked > 100, "only {checked} non-zero errors");
    }
}
