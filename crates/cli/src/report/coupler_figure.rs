//! `reproduce --plant multi-mass`: coupler forces along the first follower against time
//!, from one Tube-MPC run on the multi-mass plant, dry rail, ρ = 1: a line per
//! coupler at a few places along the train.

use super::figures::{FigureFile, Planned};
use anyhow::Result;
use heavyhaul::adhesion::RailCondition;
use heavyhaul::control::ControllerKind;
use heavyhaul::scenario::{PlantModel, Scenario};
use heavyhaul::sim::{ClosedLoop, RunSpec};
use heavyhaul_plot::{Figure, LineStyle, Panel, Series};
use std::path::Path;

/// Couplers drawn, by the consist vehicle ahead of them (1 = the locomotive).
const COUPLERS: [usize; 6] = [1, 10, 20, 30, 40, 54];

/// Runs the first follower's chain for `steps` (None: the scenario's) and writes the figure.
pub fn write(scenario: &Scenario, steps: Option<usize>, dir: &Path) -> Result<FigureFile> {
    let mut s = scenario.clone();
    s.plant.model = PlantModel::MultiMass;
    let mut spec = RunSpec::new(&s, ControllerKind::TubeMpc, RailCondition::Dry);
    spec.record_timing = false;
    if let Some(n) = steps {
        spec.steps = n;
    }
    let mut sim = ClosedLoop::new(&s, spec)?;
    let mut lines: Vec<Vec<(f64, f64)>> = vec![Vec::new(); COUPLERS.len()];
    let dt = s.control.sampling_time_s;
    while !sim.is_done() {
        let t = (sim.current_step() + 1) as f64 * dt;
        sim.step()?;
        let forces = sim.coupler_forces_n(1).unwrap_or(&[]);
        for (line, &k) in lines.iter_mut().zip(&COUPLERS) {
            if let Some(f) = forces.get(k - 1) {
                line.push((t, f / 1000.0));
            }
        }
    }
    let series = lines
        .into_iter()
        .zip(COUPLERS)
        .enumerate()
        .map(|(c, (points, k))| Series {
            name: format!("behind vehicle {k}"),
            points,
            color: Some(c),
            style: LineStyle::Solid,
            width: 1,
        })
        .collect();
    let panel = Panel {
        title: "Train 2 (first follower), Tube-MPC, dry, ρ = 1".into(),
        x_label: "time [s]".into(),
        y_label: "coupler force [kN] (tension +)".into(),
        series,
        bands: Vec::new(),
        x_range: None,
        y_range: None,
    };
    let figure = Figure {
        title: "Coupler forces along the train (multi-mass plant)".into(),
        panels: vec![panel],
        columns: 1,
        panel_size: (1100, 460),
    };
    let caption = "Coupler forces of the first follower at six places along the train, Tube-MPC, dry, ρ = 1, multi-mass plant.";
    Planned::new("coupler_forces", caption.into(), figure).write(dir)
}
