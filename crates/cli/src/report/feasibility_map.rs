//! The formation feasibility map  as both `heavyhaul feasibility` and the
//! report draw it: the air brake it counts on the braking side, and its two-panel figure.

use heavyhaul::line::{FeasibilityMap, InfeasibleStretch};
use heavyhaul_plot::{Band, Figure, Panel};
use std::path::Path;

/// Palette indices: one per train (cycled), the intersection, the infeasible shading.
const TRAIN_COLORS: [usize; 4] = [0, 2, 3, 5];
const COMMON_COLOR: usize = 6;
const INFEASIBLE_COLOR: usize = 1;

/// Two panels (nominal, Tube-MPC tightened): a band per train, the intersection where it is
/// not empty, and the infeasible stretches shaded over the whole height.
pub fn map_figure(map: &FeasibilityMap, path: &Path) -> Figure {
    let title = format!(
        "Formation feasibility: {} on {} rail at {:.0} km/h",
        path.display(),
        map.condition,
        map.speed_mps * 3.6
    );
    let nominal = |t: &heavyhaul::line::TrainSample| t.nominal;
    let tight = |t: &heavyhaul::line::TrainSample| t.tightened;
    Figure::new(title, 1)
        .with_panel_size(1100, 420)
        .with_panel(panel(
            map,
            "Nominal input sets U(μ0, v)",
            nominal,
            |m| m.nominal,
            &map.nominal_stretches,
        ))
        .with_panel(panel(
            map,
            &format!(
                "Tube-MPC tightened sets (margin {:.4} m/s²)",
                map.tube_margin_mps2
            ),
            tight,
            |m| m.tightened,
            &map.tightened_stretches,
        ))
}

type Interval = heavyhaul::line::AccelInterval;

fn panel(
    map: &FeasibilityMap,
    title: &str,
    own: impl Fn(&heavyhaul::line::TrainSample) -> Interval,
    common: impl Fn(&heavyhaul::line::MapSample) -> Interval,
    stretches: &[InfeasibleStretch],
) -> Panel {
    let xs: Vec<f64> = map.samples.iter().map(|m| m.position_m / 1000.0).collect();
    let n = map.samples.first().map_or(0, |m| m.trains.len());
    let mut p = Panel::new(
        title,
        "leader position [km]",
        "holdable acceleration [m/s²]",
    );
    let (mut y_lo, mut y_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let iv: Vec<Interval> = map.samples.iter().map(|m| own(&m.trains[i])).collect();
        let lo: Vec<f64> = iv.iter().map(|x| x.lo).collect();
        let hi: Vec<f64> = iv.iter().map(|x| x.hi).collect();
        y_lo = lo.iter().copied().fold(y_lo, f64::min);
        y_hi = hi.iter().copied().fold(y_hi, f64::max);
        let color = TRAIN_COLORS[i % TRAIN_COLORS.len()];
        p = p.with_band(Band::from_xy(format!("train {}", i + 1), &xs, &lo, &hi).color(color));
    }
    let (lo, hi): (Vec<f64>, Vec<f64>) = map
        .samples
        .iter()
        .map(|m| {
            let c = common(m);
            if c.is_empty() {
                (f64::NAN, f64::NAN)
            } else {
                (c.lo, c.hi)
            }
        })
        .unzip();
    p = p.with_band(Band::from_xy("intersection", &xs, &lo, &hi).color(COMMON_COLOR));
    for (k, st) in stretches.iter().enumerate() {
        let name = if k == 0 { "no common acceleration" } else { "" };
        let (a, b) = (st.stretch.start_m / 1000.0, st.stretch.end_m / 1000.0);
        let (a, b) = if b > a {
            (a, b)
        } else {
            (a - 0.5 * map.step_m / 1000.0, b + 0.5 * map.step_m / 1000.0)
        };
        p = p.with_band(
            Band::new(name, vec![(a, y_lo), (b, y_lo)], vec![(a, y_hi), (b, y_hi)])
                .color(INFEASIBLE_COLOR),
        );
    }
    if y_lo.is_finite() && y_hi > y_lo {
        let pad = 0.05 * (y_hi - y_lo);
        p = p.with_y_range(y_lo - pad, y_hi + pad);
    }
    p
}
