//! The adaptive design's phases of a step: every train's adhesion estimate from what
//! its locomotive observed, the estimates on the preview board, each follower's design from its
//! own estimate and the reports ahead, the leader planning on the poorest design in use; and
//! what is counted of it (steps per design, switches, softening after a switch, estimate error,
//! how early each train was on a design fit for a zone it entered).

use super::*;
use crate::adhesion::preview::{PreviewBoard, Report};
use crate::adhesion::{
    mu0_at, zone_at, AdhesionEstimator, EstimatorSettings, Observation, ProbeOutcome,
    ProbeSettings, RailCondition,
};
use crate::control::design::DesignSet;
use crate::control::follower::adaptive::AdaptiveFollower;
use crate::sim::adaptation::{TrainAdaptation, ZoneEntry};

/// How long a richer design must stay the target before a train switches up to it, s (an
/// assumption: a few times the reports' cell at cruise speed).
const SWITCH_UP_HOLD_S: f64 = 10.0;

/// The run's adaptation state.
pub(super) struct Adaptation {
    /// The designs to switch between; `None` with a fixed design.
    pub designs: Option<Arc<DesignSet>>,
    pub estimators: Vec<AdhesionEstimator>,
    pub board: PreviewBoard,
    /// The design each train plans with (the leader's: from its own estimate).
    pub current: Vec<RailCondition>,
    /// Step of each train's last switch.
    pub last_switch: Vec<Option<usize>>,
    /// The zone each train's locomotive was in at the last step (index into the zones).
    pub zone_of: Vec<Option<usize>>,
    /// Since which step each train's target has been a richer design than its current one.
    richer_since: Vec<Option<usize>>,
    /// The axle test, with the adaptive design and `[adaptation] probe`.
    probe: Option<ProbeSettings>,
    /// The preview cell each train last tested.
    probed_cell: Vec<Option<usize>>,
    pub stats: Vec<TrainAdaptation>,
}

impl Adaptation {
    /// Estimators on every train, starting from the design condition's μ0; the design set when
    /// the scenario asks for the adaptive design. The acceleration channel's tolerance adds the
    /// additive disturbance's bound `w_bound_mps2`, which the train cannot tell from a slip.
    pub fn new(
        sc: &Scenario,
        designs: Option<Arc<DesignSet>>,
        initial: RailCondition,
        trains: usize,
        w_bound_mps2: f64,
    ) -> Self {
        let ad = &sc.adhesion;
        let ceiling = ad
            .curves
            .iter()
            .map(|k| k.peak().1)
            .chain(ad.zones.iter().map(|z| z.mu0()))
            .fold(0.0, f64::max);
        let a = &sc.adaptation;
        let settings = EstimatorSettings {
            force_error_fraction: a.force_error_fraction,
            accel_tolerance_mps2: a.accel_tolerance_mps2 + w_bound_mps2,
            rise_hold_s: a.rise_hold_s,
            rise_rate_per_s: a.rise_rate_per_s,
            ceiling_mu: ceiling,
            adhesive_weight_n: sc.locomotive.adhesion_force_n(1.0),
            mass_kg: sc.train.mass_kg(),
        };
        let estimator = AdhesionEstimator::new(settings, ad.mu0(initial));
        let probe = (designs.is_some() && a.probe).then(|| probe_settings(sc));
        Adaptation {
            designs,
            estimators: vec![estimator; trains],
            board: PreviewBoard::new(sc.track.start_m(), sc.track.end_m()),
            current: vec![initial; trains],
            last_switch: vec![None; trains],
            zone_of: vec![None; trains],
            richer_since: vec![None; trains],
            probe,
            probed_cell: vec![None; trains],
            stats: (1..=trains).map(TrainAdaptation::new).collect(),
        }
    }

    /// The condition train `j` should plan on: from its estimate's lower edge and, for a
    /// follower with preview, the poorest report over the stretch its locomotive enters next.
    fn target(&self, sc: &Scenario, j: usize, position_m: f64) -> Option<RailCondition> {
        let designs = self.designs.as_ref()?;
        let est = &self.estimators[j];
        // With probing the rail classes are part of the evidence (see `adhesion::probe`).
        let lower = est.lower_edge();
        let mut mu = self.probe.as_ref().map_or(lower, |p| p.class_floor(lower));
        let a = &sc.adaptation;
        if a.preview && j > 0 {
            let ahead = self
                .board
                .poorest(position_m, position_m + a.preview_distance_m);
            mu = ahead.map_or(mu, |r| mu.min(r.mu));
        }
        Some(designs.condition_for(mu, sc.adhesion.actual_min_factor))
    }

    /// The leader plans on the poorest design in use (string feasibility must hold for every
    /// train's set); with a fixed design, on `fixed`.
    pub fn leader_design<'a>(&'a self, fixed: &'a ControlDesign) -> &'a ControlDesign {
        match (&self.designs, self.poorest()) {
            (Some(d), Some(c)) => d.get(c),
            _ => fixed,
        }
    }

    /// The design train `j` switches to at step `k`, if any: a poorer target at once, a richer
    /// one once it has held for [`SWITCH_UP_HOLD_S`] (so that the reports' edges passing
    /// through the preview window do not toggle the design).
    fn decide(
        &mut self,
        j: usize,
        k: usize,
        target: RailCondition,
        dt: f64,
    ) -> Option<RailCondition> {
        let designs = self.designs.as_ref()?;
        let current = self.current[j];
        if target == current {
            self.richer_since[j] = None;
            return None;
        }
        if designs.poorer(current, target) == target {
            self.richer_since[j] = None;
            return Some(target);
        }
        let since = *self.richer_since[j].get_or_insert(k);
        let held = (k - since) as f64 * dt >= SWITCH_UP_HOLD_S;
        held.then(|| {
            self.richer_since[j] = None;
            target
        })
    }

    /// Train `j`'s axle test, once per preview cell its locomotive `loco` enters at
    /// `speed_mps`, on rail of available adhesion `mu_actual`; `dt_s` is the step.
    pub fn probe(
        &mut self,
        (j, loco): (usize, &crate::adhesion::Locomotive),
        position_m: f64,
        (speed_mps, mu_actual): (f64, f64),
        dt_s: f64,
    ) -> Option<ProbeOutcome> {
        let settings = self.probe.as_ref()?;
        let cell = self.board.cell(position_m)?;
        if self.probed_cell[j] == Some(cell) {
            return None;
        }
        let test = settings.plan(loco.traction.force_at(speed_mps))?;
        self.probed_cell[j] = Some(cell);
        let outcome = settings.outcome(test, mu_actual);
        self.stats[j].probed(&outcome, dt_s);
        Some(outcome)
    }

    /// The poorest design any train plans with.
    fn poorest(&self) -> Option<RailCondition> {
        let designs = self.designs.as_ref()?;
        self.current
            .iter()
            .copied()
            .reduce(|a, b| designs.poorer(a, b))
    }
}

impl ClosedLoop {
    /// Before the leader plans: every train's design for this step; followers that change it
    /// restart on the new one.
    pub(super) fn select_designs(&mut self) {
        let world = self.world.clone();
        let ctx = world.ctx();
        let (k, time_s) = (self.step, self.time_s(self.step));
        for j in 0..self.trains {
            let st = self.slots[j].state;
            let target = self.adaptation.target(ctx.scenario, j, st.position_m);
            let dt = ctx.delta_s();
            if let Some(c) = target.and_then(|c| self.adaptation.decide(j, k, c, dt)) {
                let switched = match j {
                    0 => c != self.adaptation.current[0],
                    _ => self.followers[j - 1].select_design(&ctx, c),
                };
                if switched {
                    let stats = &mut self.adaptation.stats[j];
                    let designs = self.adaptation.designs.as_ref().expect("a target");
                    if stats
                        .pending
                        .is_some_and(|(_, need)| designs.poorer(c, need) == c)
                    {
                        stats.resolve_pending(time_s, st.position_m);
                    }
                    self.adaptation.current[j] = c;
                    self.adaptation.last_switch[j] = Some(k);
                    self.adaptation.stats[j].switched(c, time_s, st.position_m);
                    let detail = EventDetail::DesignSwitch { condition: c };
                    self.log(j + 1, EventKind::DesignSwitch, detail);
                }
            }
            let current = self.adaptation.current[j];
            self.adaptation.stats[j].steps_in_design[current as usize] += 1;
            if j > 0 && self.adaptation.designs.is_some() {
                let tube = self.followers[j - 1].tube();
                self.scratch.trains[j].tube = Some(tube);
            }
        }
        if self.adaptation.designs.is_some() {
            // What a follower assumes of its predecessor's errors: the widest tube in use.
            self.tube = self
                .followers
                .iter()
                .map(|f| f.tube())
                .max_by(|a, b| a.speed_bound_mps.total_cmp(&b.speed_bound_mps));
        }
    }

    /// After the plants moved: each train's observation, its estimate, its report, the counts.
    pub(super) fn estimate_adhesion(&mut self) -> Result<()> {
        let world = self.world.clone();
        let ctx = world.ctx();
        let dt = ctx.delta_s();
        let n_p = ctx.horizon();
        let (k, time_s) = (self.step, self.time_s(self.step));
        for j in 0..self.trains {
            let (st, next) = (self.slots[j].state, self.slots[j].next_state);
            let t = &self.scratch.trains[j];
            let obs = observation(&ctx, st, next, t, dt)?;
            let est = &mut self.adaptation.estimators[j];
            est.update(&obs);
            match t.probe {
                Some(ProbeOutcome::Carried { floor_mu }) => est.prove(floor_mu),
                Some(ProbeOutcome::Slipped { reading_mu, .. }) => est.read_limit(reading_mu),
                None => {}
            }
            self.adaptation.board.report(Report {
                position_m: st.position_m,
                mu: est.mu(),
                evidence: est.evidence(),
                train: j + 1,
                time_s,
            });
            let (mu_hat, slack) = (est.mu(), t.solve.map_or(0.0, |s| s.max_slack));
            let after_switch = self.adaptation.last_switch[j].is_some_and(|s| k - s < n_p);
            let stats = &mut self.adaptation.stats[j];
            stats.estimate(mu_hat, t.mu_actual);
            stats.softened_after_switch_steps += u64::from(after_switch && slack > 0.0);
            self.scratch.trains[j].mu_estimate = mu_hat;
            self.scratch.trains[j].design = Some(self.adaptation.current[j]);
            self.watch_zone(j, st.position_m, time_s);
        }
        Ok(())
    }

    /// Zone entries and exits of train `j`'s locomotive; and whether its design is richer than
    /// the rail under it needs (a step of exposure).
    fn watch_zone(&mut self, j: usize, position_m: f64, time_s: f64) {
        let ad = &self.world.scenario.adhesion;
        let now = zone_at(&ad.zones, position_m, time_s)
            .and_then(|z| ad.zones.iter().position(|y| std::ptr::eq(y, z)));
        let a = &mut self.adaptation;
        let current = a.current[j];
        let rail_mu0 = mu0_at(&ad.zones, position_m, time_s, ad.mu0(self.spec.condition));
        let richer = ad.mu0(current) > ad.mu0(rail_need(ad, rail_mu0));
        a.stats[j].steps_richer_than_rail += u64::from(richer);
        if now == a.zone_of[j] {
            return;
        }
        a.zone_of[j] = now;
        let stats = &mut a.stats[j];
        stats.zone_change_times_s.push(time_s);
        stats.pending = None;
        let Some(z) = now else { return };
        let Some(designs) = a.designs.as_ref() else {
            stats
                .entries
                .push(ZoneEntry::fixed(z + 1, time_s, position_m));
            return;
        };
        let zone = &ad.zones[z];
        let min_factor = ad.actual_min_factor;
        let need = designs.condition_for(min_factor * zone.mu0(), min_factor);
        let fit = designs.poorer(current, need) == current;
        // Reported: the board already held, for the zone's stretch, an estimate that needs it.
        let reported = a.board.poorest(zone.from_m, zone.to_m).is_some_and(|r| {
            let c = designs.condition_for(r.mu, min_factor);
            designs.poorer(c, need) == c
        });
        stats.entered(z + 1, need, fit, reported, time_s, position_m);
    }
}

/// The richest condition whose design holds on rail of peak `rail_mu0` (its μ0 at or below
/// it), else the poorest.
fn rail_need(ad: &crate::scenario::AdhesionSettings, rail_mu0: f64) -> RailCondition {
    let by_mu0 = |a: &RailCondition, b: &RailCondition| ad.mu0(*a).total_cmp(&ad.mu0(*b));
    RailCondition::ALL
        .into_iter()
        .filter(|&c| ad.mu0(c) <= rail_mu0 * (1.0 + 1e-12))
        .max_by(by_mu0)
        .or_else(|| RailCondition::ALL.into_iter().min_by(by_mu0))
        .expect("three conditions")
}

/// What train `j`'s locomotive observed over the step: commanded and applied force, the slip
/// signal (the command beyond the rail's limit) and the acceleration against the model.
fn observation(
    ctx: &ControlContext,
    st: TrainState,
    next: TrainState,
    t: &TrainStep,
    dt: f64,
) -> Result<Observation> {
    let mass = ctx.scenario.train.mass_kg();
    let v = st.speed_mps;
    let other = ctx.limits(1.0, v);
    let other_limit = if t.u_commanded >= 0.0 {
        other.u_max
    } else {
        -other.u_min
    };
    let rail_limit_n = ctx.scenario.locomotive.adhesion_force_n(t.mu_actual);
    let commanded_n = t.u_commanded * mass;
    // A probe's slip is read by its own axle: the locomotive's reading and the model both
    // take its lost force as known.
    let probe_loss_n = t.probe_loss_n();
    let model = t.u_commanded + ctx.passive_accel(st.position_m, v)?
        - (t.air_brake_n + probe_loss_n) / mass;
    Ok(Observation {
        commanded_n,
        applied_n: t.force_n + probe_loss_n,
        other_limit_n: other_limit * mass,
        slip: commanded_n.abs() > rail_limit_n && rail_limit_n < other_limit * mass,
        accel_residual_mps2: (next.speed_mps - v) / dt - model,
        dt_s: dt,
    })
}

/// The axle test of the scenario's rail classes and locomotive.
fn probe_settings(sc: &Scenario) -> ProbeSettings {
    let ad = &sc.adhesion;
    let mut classes: Vec<(RailCondition, f64)> = RailCondition::ALL
        .into_iter()
        .map(|c| (c, ad.mu0(c)))
        .collect();
    classes.sort_by(|a, b| b.1.total_cmp(&a.1));
    ProbeSettings {
        classes,
        min_factor: ad.actual_min_factor,
        force_error_fraction: sc.adaptation.force_error_fraction,
        axle_share: sc.adaptation.probe_axle_share,
        adhesive_weight_n: sc.locomotive.adhesion_force_n(1.0),
        slip_share_of_step: (sc.adaptation.probe_slip_reaction_s / sc.control.sampling_time_s)
            .min(1.0),
    }
}

/// The three designs when the scenario asks for the adaptive design (each with the air
/// brake's spread in η, as the fixed one).
pub(super) fn adaptive_designs(
    sc: &Scenario,
    nominal: Option<&NominalRun>,
) -> Result<Option<Arc<DesignSet>>> {
    if sc.adaptation.fixed_condition(sc.condition).is_some() {
        return Ok(None);
    }
    let set = DesignSet::new(|c| with_air_brake_spread(sc, ControlDesign::new(sc, c)?, nominal))?;
    Ok(Some(Arc::new(set)))
}

/// An adaptive follower of the spec's controller, starting on the run condition's design.
pub(super) fn adaptive_follower(
    spec: &RunSpec,
    ctx: &ControlContext,
    designs: &Arc<DesignSet>,
    options: FollowerOptions,
) -> Box<dyn FollowerController> {
    let f = AdaptiveFollower::new(
        spec.controller,
        ctx,
        designs.clone(),
        spec.condition,
        options,
    );
    Box::new(f)
}

/// The bound of the additive disturbance w a train sees (0 unless it is uniform), m/s².
pub(super) fn disturbance_bound(sc: &Scenario, eta_mps2: f64, rho: f64) -> f64 {
    match sc.disturbance.kind {
        crate::scenario::DisturbanceKind::Uniform => rho * eta_mps2,
        _ => 0.0,
    }
}
