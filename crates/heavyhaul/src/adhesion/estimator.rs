//! One train's online estimate of its available adhesion μ′, from what the
//! locomotive observes each step:
//! - the commanded force against the applied one: held below the command and below the
//!   characteristic (and the input bound), the force is at the adhesion limit, so
//!   μ′ = |F_applied| / (M_μ·g) up to the reading's relative error ε;
//! - a wheel slip, raised when the commanded force exceeds the actual limit: the same reading;
//! - the applied force without a slip: μ′ ≥ |F_applied| / (M_μ·g), a proven floor;
//! - the measured acceleration against the model with the commanded force: a shortfall beyond
//!   the tolerance means less force reached the rail than commanded (a slip the anti-slip control
//!   did not report), so μ′ ≤ (|F_commanded| − M·shortfall) / (M_μ·g).
//!
//! Conservative: evidence of less adhesion lowers the estimate at once; without such evidence
//! for `rise_hold_s` it rises at `rise_rate_per_s` only (hysteresis). Its stated bound, the
//! uncertainty ε/(1 − ε)·μ̂, holds wherever the rail's limit binds (there the reading is the
//! limit); where it does not, nothing observable bounds μ′ from above, and the estimate stays
//! where the last evidence and the rate put it. The constants are assumptions (no public
//! source gives them for the SS4B's anti-slip control).

use serde::Serialize;

/// The estimator's constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorSettings {
    /// Relative error ε of the applied-force reading.
    pub force_error_fraction: f64,
    /// Acceleration residual the model's own error can explain, m/s².
    pub accel_tolerance_mps2: f64,
    /// Time without evidence of less adhesion before the estimate may rise, s (the hysteresis).
    pub rise_hold_s: f64,
    /// Rate at which the estimate rises after the hold, μ per s.
    pub rise_rate_per_s: f64,
    /// The estimate never rises above this (the best rail's μ0).
    pub ceiling_mu: f64,
    /// M_μ·g, N.
    pub adhesive_weight_n: f64,
    /// The train's mass M, kg.
    pub mass_kg: f64,
}

/// What the locomotive observed over one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Force the controller commanded, N; signed: positive traction, negative braking.
    pub commanded_n: f64,
    /// Force the locomotive actually applied at the rail, N; signed as `commanded_n`.
    pub applied_n: f64,
    /// The least of the characteristic and the input bound in the command's direction, N:
    /// a force held there says nothing of the adhesion.
    pub other_limit_n: f64,
    /// The anti-slip control's signal.
    pub slip: bool,
    /// Measured acceleration minus the model's with the commanded force, m/s².
    pub accel_residual_mps2: f64,
    /// Length of the step observed, s (the control period δ).
    pub dt_s: f64,
}

/// Why the estimate has its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Evidence {
    /// No observation has bounded it (the start, or a rise since the last one).
    Prior,
    /// A reading at the limit measured it, or an acceleration shortfall bounded it from above.
    Limit,
    /// The applied force proved at least this much.
    Floor,
    /// A probe's test force, carried by the rail, proved at least this much (net of the
    /// reading's error).
    Probe,
}

/// The running estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdhesionEstimator {
    settings: EstimatorSettings,
    mu: f64,
    evidence: Evidence,
    /// Time since the last evidence of less adhesion, s.
    quiet_s: f64,
    /// What the last probe proved (net of the reading's error), until a reading shows less.
    proven_mu: f64,
}

impl AdhesionEstimator {
    /// Starts at `initial_mu` (what the train is told of the rail before it starts).
    pub fn new(settings: EstimatorSettings, initial_mu: f64) -> Self {
        AdhesionEstimator {
            settings,
            mu: initial_mu.min(settings.ceiling_mu),
            evidence: Evidence::Prior,
            quiet_s: 0.0,
            proven_mu: 0.0,
        }
    }

    /// The estimate μ̂.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// The uncertainty ε/(1 − ε)·μ̂: a reading μ̂ = (1 + e)·μ′ with |e| ≤ ε is within it of μ′.
    pub fn uncertainty(&self) -> f64 {
        let e = self.settings.force_error_fraction;
        e / (1.0 - e) * self.mu
    }

    /// The least μ′ the train may plan on: the estimate less its uncertainty, or what the
    /// last probe proved if that is more (a proof is net of the reading's error already).
    pub fn lower_edge(&self) -> f64 {
        (self.mu - self.uncertainty()).max(self.proven_mu)
    }

    /// What backs the present estimate: a reading at the limit, a proven floor, or only the prior.
    pub fn evidence(&self) -> Evidence {
        self.evidence
    }

    /// Takes one step's observation.
    pub fn update(&mut self, o: &Observation) {
        let s = self.settings;
        let applied_mu = o.applied_n.abs() / s.adhesive_weight_n;
        let held = |limit: f64| o.applied_n.abs() < limit * (1.0 - 1e-9);
        if o.slip || (held(o.commanded_n.abs()) && held(o.other_limit_n)) {
            // A reading of the limit itself: taken as it is, whichever way it moves.
            self.read_limit(applied_mu);
            return;
        }
        let shortfall = -o.accel_residual_mps2 * o.commanded_n.signum() - s.accel_tolerance_mps2;
        if o.commanded_n != 0.0 && shortfall > 0.0 {
            let reached = (o.commanded_n.abs() - s.mass_kg * shortfall).max(0.0);
            self.lower_to(reached / s.adhesive_weight_n);
            return;
        }
        self.quiet_s += o.dt_s;
        if applied_mu > self.mu {
            // Proven by the force the rail just carried: no risk in taking it at once.
            self.mu = applied_mu.min(s.ceiling_mu);
            self.evidence = Evidence::Floor;
        } else if self.quiet_s >= s.rise_hold_s && self.mu < s.ceiling_mu {
            self.mu = (self.mu + s.rise_rate_per_s * o.dt_s).min(s.ceiling_mu);
            self.evidence = Evidence::Prior;
        }
    }

    /// A probe proved μ′ ≥ `floor_mu`: the estimate takes it unless other evidence shows more
    /// (a prior above it is not evidence, so the estimate drops to the proof).
    pub fn prove(&mut self, floor_mu: f64) {
        self.proven_mu = floor_mu.min(self.settings.ceiling_mu);
        let shown_more = self.evidence != Evidence::Prior && self.mu >= floor_mu;
        if !shown_more {
            self.mu = floor_mu.min(self.settings.ceiling_mu);
            self.evidence = Evidence::Probe;
        }
    }

    /// A reading at the limit, of the locomotive or of a probe's slipping axle: taken as it
    /// is, whichever way it moves; a proof above it no longer holds.
    pub fn read_limit(&mut self, mu: f64) {
        self.mu = mu.min(self.settings.ceiling_mu);
        self.evidence = Evidence::Limit;
        self.quiet_s = 0.0;
        self.drop_proof_above_mu();
    }

    /// A reading below the last proof shows the train has left the rail it proved.
    fn drop_proof_above_mu(&mut self) {
        if self.mu < self.proven_mu {
            self.proven_mu = 0.0;
        }
    }

    /// Evidence of at most `mu`: the estimate drops to it (never rises on it) and the hold starts.
    fn lower_to(&mut self, mu: f64) {
        self.mu = self.mu.min(mu);
        self.evidence = Evidence::Limit;
        self.quiet_s = 0.0;
        self.drop_proof_above_mu();
    }
}
