//! Active-set Newton: the fast path's exact method on the plain program.
//!
//! At the optimum of these programs most inputs sit exactly on the kink of `|R u|` (u = 0) or on
//! a bound, and only a few are free (on the closed-loop programs typically 1–6 of 40). The
//! interior-point method reaches such a point only in the limit μ → 0 and spends its last
//! iterations pinning the kinks. This method starts from a guessed structure (that of a warm
//! start, of the interior-point start, or of an iterate at a moderate gap): which inputs are
//! fixed (at 0, `lo` or `hi`), which are free and with which sign, and which
//! soft constraints are satisfied, violated or exactly tight. The objective is then smooth in the
//! free inputs (the tight constraints are linear equalities), and Newton's method minimises it.
//! At the result it checks the optimality conditions of the whole program:
//!
//! * a fixed input's one-sided derivatives admit no descent (for u = 0: `|∂φ/∂u| ≤ |R|`);
//! * a free input keeps its sign and bounds, and a soft constraint its side: a step that would
//!   cross them stops there and fixes the input, or makes the constraint tight (a primal
//!   active-set method);
//! * a tight soft constraint's multiplier lies in `[0, slack weight]`.
//!
//! A failed condition changes the guess (the soft constraint that fails most, or up to three of
//! the inputs that fail most, each more than two stages from the others) and the round repeats. A point that passes is the minimiser (the program is convex and these are its
//! subgradient conditions) to Newton accuracy, beyond what the interior-point method reaches at
//! its stopping gap. The fast path still does not take this method's word for it: it accepts the
//! point only through the certificate of the `certify` module. The method declines, and the
//! interior-point method carries on, when a norm
//! term comes near zero (a cone at its apex: not smooth; stage 1's norms when they are a
//! multiple of |u_0| are folded into its kink instead, `Data::kink0`), the reduced Hessian is singular (the
//! minimiser is not unique), or it has not settled within its budget. It is only used without
//! hard constraints.

use nalgebra::{Cholesky, DMatrix, DVector};

use super::data::Data;
use super::newton_lq::NewtonLq;
use crate::algebra::{dot, mat_t_vec, mat_vec, norm, Vec2};

/// Newton stops when the decrement `ΔᵀHΔ` is below this times `1 + φ`, after taking that last
/// step: in the quadratic regime the remaining error is then the square of that step's.
const NEWTON_TOL: f64 = 1e-12;
/// Below this decrement (times `1 + φ`) the full step is taken without a line search: the
/// predicted decrease is then too close to the rounding of φ for a sufficient-decrease test.
const FULL_STEP_TOL: f64 = 1e-10;
/// A derivative condition counts as violated beyond this times `1 + |R| + |∂φ/∂u|`.
const DUAL_TOL: f64 = 1e-10;
/// A norm term below this times the largest one along the plan counts as at its apex.
const APEX_TOL: f64 = 1e-7;
/// The reduced Hessian counts as singular when a Cholesky pivot falls below this times its
/// largest diagonal entry.
const PIVOT_TOL: f64 = 1e-12;
/// A tight constraint's residual `h − g·x` counts as zero below this times `1 + |h|`.
const TIGHT_TOL: f64 = 1e-11;
/// Inputs whose conditions a round's check changes (the worst violations first), at most this
/// many and each more than `CHANGE_SEPARATION` stages from the others: neighbouring inputs move
/// the plan almost alike, so freeing both usually sends one straight back to its kink (a wasted
/// Newton step). Measured by callgrind on the captured programs against two changes without a
/// separation: −2 / −12 / −4 % instructions without a warm start (dry / wet / snow).
const CHANGES_PER_ROUND: usize = 3;
const CHANGE_SEPARATION: usize = 2;
/// A backtracking step shrinks α by the minimiser of the cubic through φ and φ′ at 0 and at α
/// (both known: the trial's derivatives are computed with its merit), kept within these
/// fractions of α; halving when the cubic is not usable.
const BACKTRACK_MIN: f64 = 0.01;
const BACKTRACK_MAX: f64 = 0.5;

/// Per stage, the rank-one curvature `(t, ρ)` of each norm term: `t tᵀ/ρ` with `t = Wᵀĥ⊥`.
type Curvature = [(Vec2, f64); 2];

/// Where an input is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InputState {
    /// Fixed at 0 (the kink of |R u|; only with lo < 0 < hi).
    Zero,
    /// Fixed at its lower bound.
    Lower,
    /// Fixed at its upper bound.
    Upper,
    /// Free in (max(lo, 0), hi).
    Positive,
    /// Free in (lo, min(hi, 0)).
    Negative,
}

impl InputState {
    fn sign(self) -> f64 {
        match self {
            InputState::Positive => 1.0,
            InputState::Negative => -1.0,
            _ => 0.0,
        }
    }
    pub fn is_free(self) -> bool {
        matches!(self, InputState::Positive | InputState::Negative)
    }
    /// The state of a free input whose value is `u` (the sign; 0 counts as positive).
    fn free_with(u: f64) -> Self {
        if u < 0.0 {
            InputState::Negative
        } else {
            InputState::Positive
        }
    }
}

/// Which side of its soft constraint `g·x ≥ h` the plan is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SoftState {
    /// `g·x > h`: the slack is 0 and the constraint does not enter the objective.
    Satisfied,
    /// `g·x < h`: the slack `h − g·x` is priced linearly.
    Violated,
    /// `g·x = h`, held as an equality; its multiplier must lie in `[0, slack weight]`.
    Tight,
}

/// Why the method handed the program back to the interior-point method.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decline {
    /// A norm term is (nearly) zero: the objective is not smooth there.
    Apex,
    /// The reduced Hessian or the tight constraints are singular: no unique Newton step.
    Singular,
    /// More free inputs than the budget allows (the structure guessed from the iterate is then
    /// seldom right within the round budget).
    TooManyFree,
    /// No verified point within the round or Newton budget.
    Budget,
    /// A non-finite value appeared.
    NotFinite,
}

/// How much work one call may spend before it declines.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Guess-and-check rounds (each changes one input or constraint).
    pub rounds: u32,
    /// Newton steps over all rounds.
    pub newton: u32,
    /// Free inputs in any Newton step.
    pub free: usize,
}

/// Reusable buffers of the method (sized on first use, then reused; a Newton step allocates only
/// when tight soft constraints add their small Schur system).
#[derive(Debug, Default)]
pub struct ActiveSet {
    state: Vec<InputState>,
    soft: Vec<SoftState>,
    u: Vec<f64>,
    trial: Vec<f64>,
    /// States x_1 ..= x_n (index m − 1) at the current point.
    x: Vec<Vec2>,
    /// ∂φ/∂x_m of the model objective at the current point.
    grad_x: Vec<Vec2>,
    /// Per stage, the curvature of its two norm terms.
    curv: Vec<Curvature>,
    /// ∂φ/∂u_k of the model objective (adjoint recursion).
    du: Vec<f64>,
    free: Vec<usize>,
    tight: Vec<usize>,
    /// Per stage, the curvature `Q_m` of its norm terms (symmetric 2×2).
    stage_q: Vec<[f64; 3]>,
    /// The Newton system's Riccati factorisation and its last solve.
    lq: NewtonLq,
    /// The gradient over all inputs (0 on fixed ones) handed to the Riccati solve.
    grad_u: Vec<f64>,
    /// Multipliers of the tight constraints (in `tight` order) from the last Newton step.
    lambda: Vec<f64>,
    // Storage recycled through nalgebra's owned matrices (tight constraints only).
    rhs: Vec<f64>,
    cols: Vec<f64>,
    schur: Vec<f64>,
    step: Vec<f64>,
    /// Newton steps of the last call.
    pub newton_steps: u32,
    /// The merit at `u` if `x`, `grad_x`, `curv` and `du` are current for `u` and `soft` (a
    /// round that only frees an input keeps them: its point is unchanged).
    evaluated: Option<f64>,
    /// `du` carries the tight constraints' forces (see [`Self::check`]).
    du_with_forces: bool,
    /// The tight constraints' forces handed to the input gradient.
    forces: Vec<(usize, f64)>,
    /// The line search's trial point: its states, state gradient and curvatures.
    trial_x: Vec<Vec2>,
    trial_grad: Vec<Vec2>,
    trial_curv: Vec<Curvature>,
    /// The failing input conditions of the last check.
    candidates: Vec<Change>,
}

/// A Newton direction over the free inputs.
struct Step {
    /// ΔᵀHΔ.
    decrement: f64,
}

impl ActiveSet {
    /// Minimises the loaded plain program (no hard constraints, `lo < hi` everywhere) from the
    /// structure given by `inputs` and `soft` (one state per input and per kept soft constraint,
    /// in the data's order) and the values `u` of the free inputs. On success the minimiser's
    /// inputs are in [`Self::inputs`].
    pub fn solve(
        &mut self,
        d: &Data,
        u: &[f64],
        inputs: &[InputState],
        soft: &[SoftState],
        budget: Budget,
    ) -> Result<(), Decline> {
        debug_assert!(d.hard.is_empty());
        self.start(d, u, inputs, soft);
        self.newton_steps = 0;
        for _ in 0..budget.rounds {
            self.newton(d, budget)?;
            if self.check(d)? {
                return Ok(());
            }
        }
        Err(Decline::Budget)
    }

    /// The inputs of the last successful [`Self::solve`].
    pub fn inputs(&self) -> &[f64] {
        &self.u
    }

    /// Per soft constraint, its dual `θ·w` if the last solve held it tight, else None.
    pub fn tight_duals(&self, out: &mut Vec<Option<f64>>) {
        out.clear();
        out.resize(self.soft.len(), None);
        for (&j, &l) in self.tight.iter().zip(&self.lambda) {
            out[j] = Some(-l);
        }
    }

    fn start(&mut self, d: &Data, u: &[f64], inputs: &[InputState], soft: &[SoftState]) {
        let n = d.n;
        self.evaluated = None;
        self.du_with_forces = false;
        self.state.clear();
        self.u.clear();
        for k in 0..n {
            let (lo, hi) = (d.lo[k], d.hi[k]);
            let mut s = inputs[k];
            // A kink outside the open interval is the nearest bound.
            if s == InputState::Zero && !(lo < 0.0 && 0.0 < hi) {
                s = if lo >= 0.0 {
                    InputState::Lower
                } else {
                    InputState::Upper
                };
            }
            let v = match s {
                InputState::Zero => 0.0,
                InputState::Lower => lo,
                InputState::Upper => hi,
                free => clamp_region(free, u[k], lo, hi),
            };
            self.state.push(s);
            self.u.push(v);
        }
        self.soft.clear();
        self.soft.extend_from_slice(soft);
        self.trial.resize(n, 0.0);
        self.x.resize(n, [0.0; 2]);
        self.grad_x.resize(n, [0.0; 2]);
        self.curv.resize(n, [([0.0; 2], 0.0); 2]);
        self.trial_x.resize(n, [0.0; 2]);
        self.trial_grad.resize(n, [0.0; 2]);
        self.trial_curv.resize(n, [([0.0; 2], 0.0); 2]);
        self.du.resize(n, 0.0);
    }

    /// Soft residual `h − g·x` of constraint j at the states in `x`.
    fn soft_residual(d: &Data, x: &[Vec2], j: usize) -> f64 {
        let c = &d.soft[j];
        c.h - dot(c.g, x[c.stage - 1])
    }

    /// Rolls out `u` into `x` and returns the merit: the model objective (norms, |R|·|u|, the
    /// violated soft constraints priced by their residual) plus the slack weight times the
    /// tight constraints' |residual|. The line search's evaluation: no derivatives.
    fn merit(d: &Data, u: &[f64], soft: &[SoftState], x: &mut [Vec2]) -> f64 {
        Self::merit_impl::<false>(d, u, soft, x, &mut [], &mut [])
    }

    /// [`Self::merit`] (the same value to the bit) that also stores `∂φ/∂x_m` of the model in
    /// `grad` and the curvature data of the norm terms in `curv`, and returns NaN when a norm
    /// term is at its apex.
    fn merit_with_derivatives(
        d: &Data,
        u: &[f64],
        soft: &[SoftState],
        x: &mut [Vec2],
        grad: &mut [Vec2],
        curv: &mut [Curvature],
    ) -> f64 {
        Self::merit_impl::<true>(d, u, soft, x, grad, curv)
    }

    /// Both merits, monomorphised so that the line search's carries no derivative work; every
    /// per-stage array is sliced to its exact length first (bounds checks fold away).
    #[inline(always)]
    fn merit_impl<const DERIV: bool>(
        d: &Data,
        u: &[f64],
        soft: &[SoftState],
        x: &mut [Vec2],
        grad: &mut [Vec2],
        curv: &mut [Curvature],
    ) -> f64 {
        let n = d.n;
        let (u, x, e, wr) = (&u[..n], &mut x[..n], &d.e[..n], &d.wr[..n]);
        let (grad, curv) = if DERIV {
            (&mut grad[..n], &mut curv[..n])
        } else {
            (grad, curv)
        };
        let soft_at = &d.soft_at[..n + 2];
        let (a, b, r, w) = (&d.a, d.b, d.r, d.w);
        let mut xm = [0.0; 2];
        let mut phi = 0.0;
        let mut largest: f64 = 0.0;
        let mut smallest = f64::INFINITY;
        for k in 0..n {
            let m = k + 1;
            // x_{k+1} = A x_k + B u_k + e_k and (W_a x, W_b x − W_b r), as in
            // `Data::next_state` and `Data::norm_args`.
            let ax = if k == 0 { [0.0; 2] } else { mat_vec(a, xm) };
            xm = [ax[0] + b[0] * u[k] + e[k][0], ax[1] + b[1] * u[k] + e[k][1]];
            x[k] = xm;
            let mut g = [0.0; 2];
            // Stage 1's norms are kink0·|u_0| when folded (see `Data::kink0`): no curvature,
            // and their slope is in the input gradient through `Data::r_at`.
            let folded = k == 0 && d.kink0 > 0.0;
            phi += if folded { d.r_at(0) } else { r } * u[k].abs();
            if DERIV && folded {
                curv[0] = [([0.0; 2], 1.0); 2];
            }
            let (wa, wb) = d.soc_mats(m);
            let va = mat_vec(wa, xm);
            let wx = mat_vec(wb, xm);
            let vb = [wx[0] - wr[k][0], wx[1] - wr[k][1]];
            let both = [(wa, va), (wb, vb)];
            let terms = if folded { &both[..0] } else { &both[..] };
            for (t, &(w, v)) in terms.iter().enumerate() {
                let rho = norm(v);
                phi += rho;
                if DERIV {
                    largest = largest.max(rho);
                    smallest = smallest.min(rho);
                    // ρ = 0 makes ĥ non-finite, but then `smallest` is 0 and the merit
                    // returns NaN (an apex) below, so nothing reads it.
                    let inv = 1.0 / rho;
                    let h = [v[0] * inv, v[1] * inv];
                    let gt = mat_t_vec(w, h);
                    g[0] += gt[0];
                    g[1] += gt[1];
                    // I − ĥĥᵀ = ĥ⊥ĥ⊥ᵀ in two dimensions.
                    curv[k][t] = (mat_t_vec(w, [-h[1], h[0]]), rho);
                }
            }
            let (j0, j1) = (soft_at[m], soft_at[m + 1]);
            for (c, side) in d.soft[j0..j1].iter().zip(&soft[j0..j1]) {
                let res = c.h - dot(c.g, xm);
                match side {
                    SoftState::Satisfied => {}
                    SoftState::Violated => {
                        phi += w * res;
                        if DERIV {
                            g[0] -= w * c.g[0];
                            g[1] -= w * c.g[1];
                        }
                    }
                    SoftState::Tight => phi += w * res.abs(),
                }
            }
            if DERIV {
                grad[k] = g;
            }
        }
        if DERIV && smallest < APEX_TOL * largest.max(f64::MIN_POSITIVE) {
            return f64::NAN;
        }
        phi
    }

    /// The merit at the current point with gradients and curvatures; ∂φ/∂u by the adjoint.
    fn evaluate(&mut self, d: &Data) -> Result<f64, Decline> {
        if let Some(phi) = self.evaluated {
            if self.du_with_forces {
                self.input_gradient(d, &[]);
                self.du_with_forces = false;
            }
            return Ok(phi);
        }
        let phi = Self::merit_with_derivatives(
            d,
            &self.u,
            &self.soft,
            &mut self.x,
            &mut self.grad_x,
            &mut self.curv,
        );
        if phi.is_nan() {
            return Err(Decline::Apex);
        }
        if !phi.is_finite() {
            return Err(Decline::NotFinite);
        }
        self.input_gradient(d, &[]);
        self.evaluated = Some(phi);
        self.du_with_forces = false;
        Ok(phi)
    }

    /// ∂φ/∂u_k for every k by the adjoint recursion `λ_n = ∇_{x_n}`,
    /// `λ_m = ∇_{x_m} + Aᵀλ_{m+1}`, `∂φ/∂u_k = B·λ_{k+1}`; `extra` adds `coef·g` to the state
    /// gradient of a soft constraint's stage (`(j, coef)`).
    fn input_gradient(&mut self, d: &Data, extra: &[(usize, f64)]) {
        let mut lam = [0.0; 2];
        for k in (0..d.n).rev() {
            let at = if k + 1 < d.n {
                mat_t_vec(&d.a, lam)
            } else {
                [0.0; 2]
            };
            let mut g = self.grad_x[k];
            for &(j, coef) in extra {
                let c = &d.soft[j];
                if c.stage == k + 1 {
                    g[0] += coef * c.g[0];
                    g[1] += coef * c.g[1];
                }
            }
            lam = [g[0] + at[0], g[1] + at[1]];
            self.du[k] = dot(d.b, lam);
        }
    }

    /// Newton over the free inputs with the fixed inputs and the soft sides held. A step that
    /// would carry a free input out of its region, or a soft constraint across `g·x = h`, stops
    /// at the boundary and fixes the input there or makes the constraint tight.
    fn newton(&mut self, d: &Data, budget: Budget) -> Result<(), Decline> {
        loop {
            self.free.clear();
            self.free
                .extend((0..d.n).filter(|&k| self.state[k].is_free()));
            if self.free.len() > budget.free {
                return Err(Decline::TooManyFree);
            }
            let phi = self.evaluate(d)?;
            self.tight.clear();
            self.tight
                .extend((0..d.soft.len()).filter(|&j| self.soft[j] == SoftState::Tight));
            self.lambda.clear();
            self.lambda.resize(self.tight.len(), 0.0);
            if self.free.is_empty() {
                if self.tight.is_empty() {
                    return Ok(());
                }
                if self.untighten_unmet(d) {
                    self.evaluated = None;
                    continue;
                }
                // With nothing to move, a tight constraint's multiplier is undetermined.
                return Err(Decline::Singular);
            }
            if self.newton_steps >= budget.newton {
                return Err(Decline::Budget);
            }
            self.newton_steps += 1;
            let step = self.newton_step(d)?;
            let f = self.free.len();
            let tight_ok = self.tight.iter().all(|&j| {
                Self::soft_residual(d, &self.x, j).abs() <= TIGHT_TOL * (1.0 + d.soft[j].h.abs())
            });
            if step.decrement <= NEWTON_TOL * (1.0 + phi) && tight_ok {
                // At rounding level: take it (it cannot leave the region by more than rounding).
                for i in 0..f {
                    let k = self.free[i];
                    self.u[k] =
                        clamp_region(self.state[k], self.u[k] + self.step[i], d.lo[k], d.hi[k]);
                }
                self.evaluated = None;
                self.evaluate(d)?;
                return Ok(());
            }
            let (alpha_max, blocking) = self.step_bound(d);
            let full = alpha_max.clamp(0.0, 1.0);
            if let Blocking::Input(k, at) = blocking {
                if full == 0.0 && self.u[k] == at {
                    // Blocked where it stands (an input just freed from its kink that the joint
                    // step sends the other way): the point and its derivatives are unchanged.
                    self.state[k] = fixed_state_at(at, d.lo[k], d.hi[k]);
                    continue;
                }
            }
            let bound = StepBound {
                full,
                alpha_max,
                blocking,
            };
            let (alpha, with_derivatives, value) =
                self.line_search(d, phi, step.decrement, bound)?;
            self.take_step(d, alpha, bound, with_derivatives, value);
        }
    }

    /// In an all-fixed iterate, sends each tight guess that the fixed inputs do not meet
    /// (typically a constraint the interior-point start has half active, with every input at
    /// its kink) to the side its residual is on; the check then frees what it needs. True if
    /// any moved.
    fn untighten_unmet(&mut self, d: &Data) -> bool {
        let mut moved = false;
        for &j in &self.tight {
            let res = Self::soft_residual(d, &self.x, j);
            if res.abs() > TIGHT_TOL * (1.0 + d.soft[j].h.abs()) {
                self.soft[j] = if res > 0.0 {
                    SoftState::Violated
                } else {
                    SoftState::Satisfied
                };
                moved = true;
            }
        }
        moved
    }

    /// The longest step along `step` that keeps every free input in its region and every
    /// untight soft constraint on its side, and what blocks it there.
    fn step_bound(&self, d: &Data) -> (f64, Blocking) {
        let mut alpha_max = f64::INFINITY;
        let mut blocking = Blocking::None;
        for (i, &k) in self.free.iter().enumerate() {
            let (lo, hi) = region(self.state[k], d.lo[k], d.hi[k]);
            let (u, du) = (self.u[k], self.step[i]);
            let a = room(u, du, lo, hi);
            if a < alpha_max {
                alpha_max = a;
                blocking = Blocking::Input(k, if du > 0.0 { hi } else { lo });
            }
        }
        for j in 0..d.soft.len() {
            if self.soft[j] == SoftState::Tight {
                continue;
            }
            let res = Self::soft_residual(d, &self.x, j);
            let rate = -self.soft_rate(d, j);
            // res(α) = res + α·rate must keep its sign.
            let a = match self.soft[j] {
                SoftState::Violated if rate < 0.0 => -res.max(0.0) / rate,
                SoftState::Satisfied if rate > 0.0 => (-res).max(0.0) / rate,
                _ => f64::INFINITY,
            };
            if a < alpha_max {
                alpha_max = a;
                blocking = Blocking::Soft(j);
            }
        }
        (alpha_max, blocking)
    }

    /// The Armijo line search along `step` from φ = `phi` with Newton decrement `decrement`,
    /// started at the bounded step `bound`: the trial point in
    /// `trial*`, returned as (α, whether its derivatives were computed, its merit).
    fn line_search(
        &mut self,
        d: &Data,
        phi: f64,
        decrement: f64,
        bound: StepBound,
    ) -> Result<(f64, bool, f64), Decline> {
        let f = self.free.len();
        let StepBound {
            full,
            alpha_max,
            blocking,
        } = bound;
        let mut alpha = full;
        let tries = if decrement <= FULL_STEP_TOL * (1.0 + phi) {
            1
        } else {
            40
        };
        let mut accepted = false;
        // The trial point's derivatives are computed with its merit, so that an accepted
        // step needs no second pass (at an apex only the value is, and `evaluate` declines).
        let mut with_derivatives = false;
        let mut value = f64::NAN;
        for attempt in 0..tries {
            self.trial.copy_from_slice(&self.u);
            for i in 0..f {
                let k = self.free[i];
                self.trial[k] = clamp_region(
                    self.state[k],
                    self.u[k] + alpha * self.step[i],
                    d.lo[k],
                    d.hi[k],
                );
            }
            if let Blocking::Input(k, at) = blocking {
                if alpha >= full && alpha_max <= 1.0 {
                    // The blocking input lands on its end exactly (not a rounding away),
                    // so the point evaluated here is the one the step is fixed at.
                    self.trial[k] = at;
                }
            }
            value = Self::merit_with_derivatives(
                d,
                &self.trial,
                &self.soft,
                &mut self.trial_x,
                &mut self.trial_grad,
                &mut self.trial_curv,
            );
            with_derivatives = !value.is_nan();
            if !with_derivatives {
                value = Self::merit(d, &self.trial, &self.soft, &mut self.trial_x);
            }
            if !value.is_finite() {
                return Err(Decline::NotFinite);
            }
            if attempt > 0 && alpha > 0.0 && self.free.iter().all(|&k| self.trial[k] == self.u[k]) {
                // Backtracked below the rounding of u: accepting would repeat this same
                // step until the budget ran out.
                return Err(Decline::Budget);
            }
            if value <= phi - 1e-4 * alpha * decrement || alpha == 0.0 || tries == 1 {
                accepted = true;
                break;
            }
            if attempt + 1 < tries {
                alpha *= if with_derivatives && self.tight.is_empty() {
                    self.backtrack_fraction(d, phi, value, alpha)
                } else {
                    0.5
                };
            }
        }
        if !accepted {
            return Err(Decline::Budget);
        }
        Ok((alpha, with_derivatives, value))
    }

    /// Moves to the accepted trial point of [`Self::line_search`] (α = `alpha`, merit `value`),
    /// and fixes what blocked a full bounded step.
    fn take_step(
        &mut self,
        d: &Data,
        alpha: f64,
        StepBound {
            full,
            alpha_max,
            blocking,
        }: StepBound,
        with_derivatives: bool,
        value: f64,
    ) {
        std::mem::swap(&mut self.u, &mut self.trial);
        std::mem::swap(&mut self.x, &mut self.trial_x);
        self.evaluated = None;
        if with_derivatives {
            std::mem::swap(&mut self.grad_x, &mut self.trial_grad);
            std::mem::swap(&mut self.curv, &mut self.trial_curv);
            self.input_gradient(d, &[]);
            self.evaluated = Some(value);
            self.du_with_forces = false;
        }
        if alpha >= full && alpha_max <= 1.0 {
            match blocking {
                Blocking::Input(k, at) => {
                    if self.u[k] != at {
                        self.evaluated = None;
                    }
                    self.u[k] = at;
                    self.state[k] = fixed_state_at(at, d.lo[k], d.hi[k]);
                }
                Blocking::Soft(j) => {
                    self.soft[j] = SoftState::Tight;
                    self.evaluated = None;
                }
                Blocking::None => {}
            }
        }
    }

    /// The fraction of α the line search backtracks to, from φ at 0 and α and the directional
    /// derivatives there: `∇φ·Δ` at the current point (∂φ/∂u of the free inputs with the sign
    /// terms, in `grad_u`), and at the trial from its state gradient along the step's rollout
    /// `lq.dx`. Only without tight constraints: with them `newton_step` leaves the step in
    /// `grad_u` and the merit has their |residual| terms.
    fn backtrack_fraction(&self, d: &Data, phi: f64, value: f64, alpha: f64) -> f64 {
        let (d0, d1) = self.line_slopes(d);
        cubic_backtrack(phi, d0 * alpha, value, d1 * alpha)
    }

    /// The merit's slopes `∇φ·Δ` along the step at the current point and at the trial (see
    /// [`Self::backtrack_fraction`]; no tight constraints).
    fn line_slopes(&self, d: &Data) -> (f64, f64) {
        debug_assert!(self.tight.is_empty());
        let mut d0 = 0.0;
        let mut d1 = 0.0;
        for (&k, &dk) in self.free.iter().zip(&self.step) {
            d0 += self.grad_u[k] * dk;
            d1 += d.r_at(k) * self.state[k].sign() * dk;
        }
        for (g, dx) in self.trial_grad[..d.n].iter().zip(&self.lq.dx[..d.n]) {
            d1 += dot(*g, *dx);
        }
        (d0, d1)
    }

    /// `g·δx_stage` for soft constraint j along the last Newton step: the rate at which the step
    /// changes `g·x`.
    fn soft_rate(&self, d: &Data, j: usize) -> f64 {
        let c = &d.soft[j];
        dot(c.g, self.lq.dx[c.stage - 1])
    }

    /// Per stage, the curvature `Q_m = Σ t tᵀ/ρ` of its two norm terms.
    fn stage_curvatures(&mut self) {
        self.stage_q.clear();
        self.stage_q.extend(self.curv.iter().map(|terms| {
            let mut q = [0.0; 3];
            for &(t, rho) in terms {
                let inv = 1.0 / rho;
                q[0] += t[0] * t[0] * inv;
                q[1] += t[0] * t[1] * inv;
                q[2] += t[1] * t[1] * inv;
            }
            q
        }));
    }

    /// The Newton step over the free inputs with the tight constraints as equalities:
    /// `[H Cᵀ; C 0] [Δ; λ] = [−g; r]` by the Schur complement `C H⁻¹ Cᵀ`, every `H⁻¹` applied
    /// by the Riccati recursion of [`NewtonLq`] in O(n). Leaves Δ in `step` (free inputs, in
    /// `free` order), λ in `lambda` and the step's rollout in `lq.dx`.
    fn newton_step(&mut self, d: &Data) -> Result<Step, Decline> {
        let f = self.free.len();
        let t = self.tight.len();
        let n = d.n;
        self.stage_curvatures();
        if !self.lq.factor(d, &self.free, &self.stage_q, PIVOT_TOL) {
            return Err(Decline::Singular);
        }
        // g on the free inputs (0 elsewhere); w = H⁻¹g is minus the solve's step.
        self.grad_u.clear();
        self.grad_u.resize(n, 0.0);
        for &k in &self.free {
            self.grad_u[k] = self.du[k] + d.r_at(k) * self.state[k].sign();
        }
        self.lq.solve(d, &self.grad_u, None);
        let mut step = vec_take(&mut self.step, f);
        let mut decrement = 0.0;
        for (i, &k) in self.free.iter().enumerate() {
            step[i] = self.lq.du[k];
            decrement -= self.grad_u[k] * self.lq.du[k];
        }
        if t > 0 {
            // C_a = g_a·S_{m_a}. With w = −step: C_a w = −g_a·δx_{m_a}. Y = H⁻¹Cᵀ column by
            // column (a state gradient g_b at stage m_b), M = C Y, M λ = −r − C w,
            // Δ = −w − Yλ and ΔᵀHΔ = gᵀw + 2λᵀCw + λᵀMλ.
            let mut cw = DVector::zeros(t);
            for (a, &j) in self.tight.iter().enumerate() {
                let c = &d.soft[j];
                cw[a] = -dot(c.g, self.lq.dx[c.stage - 1]);
            }
            let zero = vec_take(&mut self.rhs, n);
            let mut y = DMatrix::from_vec(f, t, vec_take(&mut self.cols, f * t));
            let mut m = DMatrix::from_vec(t, t, vec_take(&mut self.schur, t * t));
            for (b, &jb) in self.tight.iter().enumerate() {
                let cb = &d.soft[jb];
                self.lq.solve(d, &zero, Some((cb.stage, cb.g)));
                for (i, &k) in self.free.iter().enumerate() {
                    y[(i, b)] = -self.lq.du[k];
                }
                for (a, &ja) in self.tight.iter().enumerate() {
                    let ca = &d.soft[ja];
                    m[(a, b)] = -dot(ca.g, self.lq.dx[ca.stage - 1]);
                }
            }
            // M is symmetric in exact arithmetic; the Cholesky factor reads one triangle.
            let mut lam = DVector::zeros(t);
            for a in 0..t {
                let r = Self::soft_residual(d, &self.x, self.tight[a]);
                lam[a] = -r - cw[a];
            }
            let mchol = Cholesky::new(m.clone()).ok_or(Decline::Singular)?;
            mchol.solve_mut(&mut lam);
            for i in 0..f {
                step[i] -= (0..t).map(|b| y[(i, b)] * lam[b]).sum::<f64>();
            }
            decrement += 2.0 * lam.dot(&cw) + lam.dot(&(&m * &lam));
            self.lambda.copy_from_slice(lam.as_slice());
            self.rhs = zero;
            self.cols = y.data.into();
            self.schur = m.data.into();
            // The rollout of the combined step (for the soft constraints' rates).
            self.grad_u.fill(0.0);
            for (i, &k) in self.free.iter().enumerate() {
                self.grad_u[k] = step[i];
            }
            self.lq.rollout(d, &self.grad_u);
        }
        self.step = step;
        if !decrement.is_finite() || self.step.iter().any(|v| !v.is_finite()) {
            return Err(Decline::NotFinite);
        }
        Ok(Step {
            decrement: decrement.max(0.0),
        })
    }

    /// Checks the optimality conditions at the Newton point (derivatives current); changes the
    /// guess where they fail most. True if they all hold.
    fn check(&mut self, d: &Data) -> Result<bool, Decline> {
        // Tight constraints: multiplier θ·w with θ = −λ/w ∈ [0, 1].
        let mut worst: Option<(usize, SoftState, f64)> = None;
        for (jj, &j) in self.tight.iter().enumerate() {
            let theta = -self.lambda[jj] / d.w;
            let tol = 1e-9;
            let cand = if theta < -tol {
                Some((SoftState::Satisfied, -theta))
            } else if theta > 1.0 + tol {
                Some((SoftState::Violated, theta - 1.0))
            } else {
                None
            };
            if let Some((s, by)) = cand {
                if worst.is_none_or(|w| by > w.2) {
                    worst = Some((j, s, by));
                }
            }
        }
        // Untight constraints must be on their assumed side (a guess from the start may not be,
        // and a step only stops at a crossing it makes).
        for j in 0..d.soft.len() {
            let res = Self::soft_residual(d, &self.x, j);
            let tol = TIGHT_TOL * (1.0 + d.soft[j].h.abs());
            let cand = match self.soft[j] {
                SoftState::Satisfied if res > tol => Some((SoftState::Tight, res)),
                SoftState::Violated if res < -tol => Some((SoftState::Tight, -res)),
                _ => None,
            };
            if let Some((s, by)) = cand {
                if worst.is_none_or(|w| by > w.2) {
                    worst = Some((j, s, by));
                }
            }
        }
        if let Some((j, s, _)) = worst {
            self.soft[j] = s;
            self.evaluated = None;
            return Ok(false);
        }
        // Input conditions with the tight constraints' forces folded into the gradient.
        if !self.tight.is_empty() {
            let mut forces = std::mem::take(&mut self.forces);
            forces.clear();
            forces.extend(self.tight.iter().zip(&self.lambda).map(|(&j, &l)| (j, l)));
            self.input_gradient(d, &forces);
            self.forces = forces;
            self.du_with_forces = true;
        }
        // Change the inputs that violate their conditions most (see `CHANGES_PER_ROUND`).
        // Freeing one input at the minimiser over the others gives a Newton direction of the
        // right sign (H⁻¹ is positive definite), so such a round always makes progress; freeing
        // several may send one the wrong way (the next step then fixes it again), but it cuts
        // the rounds where the guessed structure is off in many inputs.
        let mut candidates = std::mem::take(&mut self.candidates);
        candidates.clear();
        for k in 0..d.n {
            let r = d.r_at(k);
            let g = self.du[k];
            let tol = DUAL_TOL * (1.0 + r + g.abs());
            let (lo, hi) = (d.lo[k], d.hi[k]);
            // The rate of change of φ when u_k leaves its fixed point.
            let candidate = match self.state[k] {
                InputState::Zero => {
                    if g + r < -tol {
                        Some((InputState::Positive, -(g + r)))
                    } else if g - r > tol {
                        Some((InputState::Negative, g - r))
                    } else {
                        None
                    }
                }
                InputState::Lower => {
                    let up = if lo >= 0.0 { g + r } else { g - r };
                    (up < -tol).then_some((InputState::free_with(lo), -up))
                }
                InputState::Upper => {
                    let down = if hi > 0.0 { g + r } else { g - r };
                    let below = if hi > 0.0 {
                        InputState::Positive
                    } else {
                        InputState::Negative
                    };
                    (down > tol).then_some((below, down))
                }
                s @ (InputState::Positive | InputState::Negative) => {
                    if (g + r * s.sign()).abs() > 1e3 * tol {
                        // Newton stopped short of stationarity.
                        return Err(Decline::Budget);
                    }
                    None
                }
            };
            if let Some((state, by)) = candidate {
                candidates.push(Change {
                    input: k,
                    to: state,
                    by,
                });
            }
        }
        let picked = pick_changes(&candidates);
        self.candidates = candidates;
        if picked[0].is_none() {
            return Ok(true);
        }
        for c in picked.into_iter().flatten() {
            self.state[c.input] = c.to;
        }
        Ok(false)
    }
}

/// A fixed input whose condition fails: the state it goes to and by how much it fails.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Change {
    input: usize,
    to: InputState,
    by: f64,
}

/// The largest violations, greedily: each pick is the largest remaining one (the first of
/// equals) more than `CHANGE_SEPARATION` stages from every earlier pick.
fn pick_changes(candidates: &[Change]) -> [Option<Change>; CHANGES_PER_ROUND] {
    let mut picked = [None; CHANGES_PER_ROUND];
    for slot in 0..CHANGES_PER_ROUND {
        let mut best: Option<Change> = None;
        for c in candidates {
            let apart = picked[..slot]
                .iter()
                .flatten()
                .all(|p: &Change| p.input.abs_diff(c.input) > CHANGE_SEPARATION);
            if apart && best.is_none_or(|b| c.by > b.by) {
                best = Some(*c);
            }
        }
        match best {
            Some(b) => picked[slot] = Some(b),
            None => break,
        }
    }
    picked
}

/// The longest step along a Newton direction that stays admissible: `alpha_max`, `full` its
/// clamp to [0, 1], and what blocks it at `alpha_max`.
#[derive(Debug, Clone, Copy)]
struct StepBound {
    full: f64,
    alpha_max: f64,
    blocking: Blocking,
}

/// What stopped a Newton step short.
#[derive(Debug, Clone, Copy)]
enum Blocking {
    None,
    /// Input k reached the end `at` of its region.
    Input(usize, f64),
    /// Soft constraint j reached `g·x = h`.
    Soft(usize),
}

/// The minimiser t ∈ [`BACKTRACK_MIN`, `BACKTRACK_MAX`] of the cubic through `φ(0) = p0`,
/// `φ′(0) = g0`, `φ(1) = p1`, `φ′(1) = g1` (Nocedal & Wright, eq. 3.59, on [0, 1]);
/// `BACKTRACK_MAX` when the cubic has no usable minimiser.
fn cubic_backtrack(p0: f64, g0: f64, p1: f64, g1: f64) -> f64 {
    let e1 = g0 + g1 - 3.0 * (p1 - p0);
    let disc = e1 * e1 - g0 * g1;
    if disc < 0.0 {
        return BACKTRACK_MAX;
    }
    let e2 = disc.sqrt();
    let t = 1.0 - (g1 + e2 - e1) / (g1 - g0 + 2.0 * e2);
    if t.is_finite() {
        t.clamp(BACKTRACK_MIN, BACKTRACK_MAX)
    } else {
        BACKTRACK_MAX
    }
}

/// A vector of length `len` from a recycled buffer.
fn vec_take(buf: &mut Vec<f64>, len: usize) -> Vec<f64> {
    let mut v = std::mem::take(buf);
    v.clear();
    v.resize(len, 0.0);
    v
}

/// The interval a free input may move in.
fn region(state: InputState, lo: f64, hi: f64) -> (f64, f64) {
    match state {
        InputState::Positive => (lo.max(0.0), hi),
        InputState::Negative => (lo, hi.min(0.0)),
        _ => (lo, hi),
    }
}

fn clamp_region(state: InputState, v: f64, lo: f64, hi: f64) -> f64 {
    let (a, b) = region(state, lo, hi);
    v.clamp(a, b)
}

/// How far along `du` (in multiples of it) `u` may move and stay in `[lo, hi]`.
fn room(u: f64, du: f64, lo: f64, hi: f64) -> f64 {
    if du > 0.0 {
        (hi - u) / du
    } else if du < 0.0 {
        (lo - u) / du
    } else {
        f64::INFINITY
    }
}

/// The fixed state of an input that reached `at`, an end of its region.
fn fixed_state_at(at: f64, lo: f64, hi: f64) -> InputState {
    if at <= lo {
        InputState::Lower
    } else if at >= hi {
        InputState::Upper
    } else {
        InputState::Zero
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instances::typical;
    use crate::problem::HorizonProblem;
    use crate::{finish, Backend, FastSolver, HorizonSolver, SolveStatus, SolverSettings};

    fn load(p: &HorizonProblem) -> Data {
        let mut d = Data::default();
        d.load(p, &vec![true; p.hard.len()], &vec![true; p.soft.len()]);
        d
    }

    /// A random interior plan and a structure with each input free (with its sign) with
    /// probability `p_free`, else at its kink.
    fn random_structure(
        rng: &mut rand_chacha::ChaCha8Rng,
        d: &Data,
        p_free: f64,
    ) -> (Vec<f64>, Vec<InputState>) {
        use rand::RngExt;
        let u: Vec<f64> = (0..d.n)
            .map(|k| rng.random_range(d.lo[k]..d.hi[k]))
            .collect();
        let inputs = u
            .iter()
            .map(|&v| {
                if rng.random_bool(p_free) {
                    InputState::free_with(v)
                } else {
                    InputState::Zero
                }
            })
            .collect();
        (u, inputs)
    }

    /// Every input at 0 and the soft constraints on the side the zero plan puts them.
    fn zero_start(d: &Data) -> (Vec<f64>, Vec<InputState>, Vec<SoftState>) {
        let u = vec![0.0; d.n];
        let mut x = vec![[0.0; 2]; d.n];
        ActiveSet::merit(d, &u, &vec![SoftState::Satisfied; d.soft.len()], &mut x);
        let soft = (0..d.soft.len())
            .map(|j| {
                if ActiveSet::soft_residual(d, &x, j) > 0.0 {
                    SoftState::Violated
                } else {
                    SoftState::Satisfied
                }
            })
            .collect();
        (u, vec![InputState::Zero; d.n], soft)
    }

    #[test]
    fn from_a_cold_guess_it_finds_the_interior_point_optimum_or_declines() {
        let mut ipm = FastSolver::new(SolverSettings::for_backend(Backend::Fast));
        ipm.active_set_enabled = false;
        let big = Budget {
            rounds: 100,
            newton: 400,
            free: 40,
        };
        let mut found = 0;
        for seed in 0..20 {
            let p = typical(seed, 40);
            let reference = ipm.solve(&p, None);
            assert_eq!(reference.status, SolveStatus::Solved);
            let d = load(&p);
            let (u, inputs, soft) = zero_start(&d);
            let mut a = ActiveSet::default();
            if a.solve(&d, &u, &inputs, &soft, big).is_err() {
                continue;
            }
            found += 1;
            let mine = finish(&p, Some(a.inputs()), SolveStatus::Solved, 0, 1e-4);
            let rel = (mine.objective - reference.objective).abs() / reference.objective.max(1.0);
            assert!(
                rel < 1e-8,
                "seed {seed}: objective {} vs {}",
                mine.objective,
                reference.objective
            );
            assert!((mine.u[0] - reference.u[0]).abs() < 1e-6, "seed {seed}: u0");
        }
        println!("{found} of 20 cold starts settled on the optimum");
        assert!(found >= 5, "only {found} of 20 cold starts settled");
    }

    /// The dense Newton system `[H Cᵀ; C 0]` formed from the sensitivities `S_m = ∂x_m/∂u_F` and
    /// solved by nalgebra's Cholesky: the reference the Riccati solve is checked against.
    /// Returns (Δ, λ, ΔᵀHΔ).
    fn dense_newton_step(a: &ActiveSet, d: &Data) -> (Vec<f64>, Vec<f64>, f64) {
        let (n, f, t) = (d.n, a.free.len(), a.tight.len());
        let mut sens = vec![[0.0; 2]; n * f];
        for m in 1..=n {
            for (i, &k) in a.free.iter().enumerate() {
                if m == k + 1 {
                    sens[(m - 1) * f + i] = d.b;
                } else if m > k + 1 {
                    sens[(m - 1) * f + i] = mat_vec(&d.a, sens[(m - 2) * f + i]);
                }
            }
        }
        let mut h = DMatrix::<f64>::zeros(f, f);
        for m in 1..=n {
            for &(tv, rho) in &a.curv[m - 1] {
                let proj: Vec<f64> = (0..f).map(|i| dot(tv, sens[(m - 1) * f + i])).collect();
                for i in 0..f {
                    for j in 0..f {
                        h[(i, j)] += proj[i] * proj[j] / rho;
                    }
                }
            }
        }
        let mut kkt = DMatrix::<f64>::zeros(f + t, f + t);
        let mut rhs = DVector::<f64>::zeros(f + t);
        kkt.view_mut((0, 0), (f, f)).copy_from(&h);
        for (i, &k) in a.free.iter().enumerate() {
            rhs[i] = -(a.du[k] + d.r_at(k) * a.state[k].sign());
        }
        for (jj, &j) in a.tight.iter().enumerate() {
            let c = &d.soft[j];
            for i in 0..f {
                let v = dot(c.g, sens[(c.stage - 1) * f + i]);
                kkt[(f + jj, i)] = v;
                kkt[(i, f + jj)] = v;
            }
            rhs[f + jj] = ActiveSet::soft_residual(d, &a.x, j);
        }
        let sol = kkt.lu().solve(&rhs).expect("a regular dense Newton system");
        let step: Vec<f64> = sol.as_slice()[..f].to_vec();
        let hs = &h * DVector::from_column_slice(&step);
        let dec = step.iter().zip(hs.iter()).map(|(x, y)| x * y).sum();
        (step, sol.as_slice()[f..].to_vec(), dec)
    }

    #[test]
    fn riccati_newton_step_matches_the_dense_system() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x0DE5_5E5E);
        let (mut compared, mut with_tight) = (0, 0);
        for seed in 0..40 {
            let p = typical(seed, 40);
            let d = load(&p);
            let mut a = ActiveSet::default();
            // A random interior plan, each input free with probability 1/2 (never none).
            let (u, mut inputs) = random_structure(&mut rng, &d, 0.5);
            inputs[rng.random_range(0..d.n)] = InputState::free_with(u[0]);
            // Up to two tight soft constraints, at distinct stages after the first free input
            // (where the step can move them); the others satisfied.
            let frees: Vec<usize> = (0..d.n).filter(|&k| inputs[k].is_free()).collect();
            let first = frees[frees.len().min(4) - 1];
            let mut soft = vec![SoftState::Satisfied; d.soft.len()];
            let mut stages = Vec::new();
            for (j, c) in d.soft.iter().enumerate() {
                if seed % 3 != 0
                    && stages.len() < 2
                    && c.stage > first + 1
                    && !stages.contains(&c.stage)
                {
                    soft[j] = SoftState::Tight;
                    stages.push(c.stage);
                }
            }
            a.start(&d, &u, &inputs, &soft);
            a.free = (0..d.n).filter(|&k| a.state[k].is_free()).collect();
            a.tight = (0..d.soft.len())
                .filter(|&j| a.soft[j] == SoftState::Tight)
                .collect();
            a.lambda = vec![0.0; a.tight.len()];
            if a.evaluate(&d).is_err() {
                continue;
            }
            let (step, lambda, dec) = dense_newton_step(&a, &d);
            let got = a.newton_step(&d).expect("a regular Newton system");
            let scale = 1.0 + step.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for (i, (x, y)) in a.step.iter().zip(&step).enumerate() {
                assert!(
                    (x - y).abs() <= 1e-7 * scale,
                    "seed {seed}, input {i}: {x} vs {y}"
                );
            }
            for (x, y) in a.lambda.iter().zip(&lambda) {
                assert!(
                    (x - y).abs() <= 1e-7 * (1.0 + y.abs()),
                    "seed {seed}: λ {x} vs {y}"
                );
            }
            assert!(
                (got.decrement - dec).abs() <= 1e-7 * (1.0 + dec.abs()),
                "seed {seed}: decrement {} vs {dec}",
                got.decrement
            );
            // The rollout left for the soft constraints' rates is the step's.
            let mut full = vec![0.0; d.n];
            for (i, &k) in a.free.iter().enumerate() {
                full[k] = a.step[i];
            }
            let dx = a.lq.dx.clone();
            a.lq.rollout(&d, &full);
            for (x, y) in dx.iter().zip(&a.lq.dx) {
                assert!((x[0] - y[0]).abs() + (x[1] - y[1]).abs() <= 1e-9 * scale);
            }
            compared += 1;
            with_tight += usize::from(!a.tight.is_empty());
        }
        assert!(compared >= 30, "only {compared} of 40 instances compared");
        assert!(
            with_tight >= 10,
            "only {with_tight} instances with tight constraints"
        );
    }

    #[test]
    fn the_merit_with_derivatives_has_the_same_value_to_the_bit() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x3E21_7000);
        for seed in 0..20 {
            let d = load(&typical(seed, 40));
            let u: Vec<f64> = (0..d.n)
                .map(|k| rng.random_range(d.lo[k]..d.hi[k]))
                .collect();
            let soft: Vec<SoftState> = (0..d.soft.len())
                .map(|j| [SoftState::Satisfied, SoftState::Violated, SoftState::Tight][j % 3])
                .collect();
            let (mut xa, mut xb) = (vec![[0.0; 2]; d.n], vec![[0.0; 2]; d.n]);
            let (mut grad, mut curv) = (vec![[0.0; 2]; d.n], vec![[([0.0; 2], 0.0); 2]; d.n]);
            let a = ActiveSet::merit(&d, &u, &soft, &mut xa);
            let b = ActiveSet::merit_with_derivatives(&d, &u, &soft, &mut xb, &mut grad, &mut curv);
            assert_eq!(a.to_bits(), b.to_bits(), "seed {seed}: {a} vs {b}");
            assert_eq!(xa, xb);
            // The merit writes the state step out on its exact-length slices (measured: ~2 %
            // of a solve against calling `Data::next_state`); it must stay that step, to the
            // bit, or the certificate's rollout would disagree with it.
            let mut xm = [0.0; 2];
            for k in 0..d.n {
                xm = d.next_state(k, xm, u[k]);
                assert_eq!(xa[k], xm, "seed {seed}, stage {}", k + 1);
            }
        }
    }

    #[test]
    fn the_cubic_backtrack_finds_a_quadratic_minimiser_and_stays_in_its_bracket() {
        // φ(t) = (t − c)² through φ(0), φ′(0), φ(1), φ′(1): the cubic is φ itself.
        for c in [0.02, 0.1, 0.3, 0.45] {
            let t = cubic_backtrack(c * c, -2.0 * c, (1.0 - c) * (1.0 - c), 2.0 * (1.0 - c));
            assert!((t - c).abs() < 1e-12, "c = {c}: {t}");
        }
        // Minimisers outside the bracket are clamped to it.
        let (c, far) = (0.9, 1e-4);
        assert_eq!(
            cubic_backtrack(c * c, -2.0 * c, 0.01, 0.2),
            BACKTRACK_MAX,
            "near 1"
        );
        let t = cubic_backtrack(far * far, -2.0 * far, 1.0, 2.0);
        assert_eq!(t, BACKTRACK_MIN, "near 0");
        // No real minimiser (and a flat cubic): halve.
        assert_eq!(cubic_backtrack(0.0, 1.0, 0.0, 1.0), BACKTRACK_MAX);
        assert_eq!(cubic_backtrack(0.0, 0.0, 0.0, 0.0), BACKTRACK_MAX);
    }

    #[test]
    fn the_line_search_derivatives_match_finite_differences_of_the_merit() {
        use rand::SeedableRng;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0xBAC7_7AC4);
        let mut compared = 0;
        for seed in 0..30 {
            let d = load(&typical(seed, 40));
            let (u, inputs) = random_structure(&mut rng, &d, 0.3);
            let soft: Vec<SoftState> = (0..d.soft.len())
                .map(|j| [SoftState::Satisfied, SoftState::Violated][j % 2])
                .collect();
            let mut a = ActiveSet::default();
            a.start(&d, &u, &inputs, &soft);
            a.free = (0..d.n).filter(|&k| a.state[k].is_free()).collect();
            if a.free.is_empty() || a.evaluate(&d).is_err() {
                continue;
            }
            let phi = a.evaluated.unwrap();
            if a.newton_step(&d).is_err() {
                continue;
            }
            // A short trial along the step (inside every free input's region).
            let inside = a
                .free
                .iter()
                .zip(&a.step)
                .map(|(&k, &dk)| {
                    let (lo, hi) = region(a.state[k], d.lo[k], d.hi[k]);
                    room(a.u[k], dk, lo, hi)
                })
                .fold(1.0f64, f64::min);
            let alpha = 0.5 * inside;
            let along = |a: &ActiveSet, t: f64| -> Vec<f64> {
                let mut v = a.u.clone();
                for (&k, &dk) in a.free.iter().zip(&a.step) {
                    v[k] += t * dk;
                }
                v
            };
            let trial = along(&a, alpha);
            let mut x = vec![[0.0; 2]; d.n];
            let (mut grad, mut curv) = (a.trial_grad.clone(), a.trial_curv.clone());
            let value = ActiveSet::merit_with_derivatives(
                &d, &trial, &a.soft, &mut x, &mut grad, &mut curv,
            );
            if value.is_nan() {
                continue;
            }
            a.trial_grad = grad;
            // The slopes backtrack_fraction fits its cubic to, against central differences of
            // the merit along the step.
            let h = 1e-6 * alpha;
            let fd = |t: f64| {
                let (plus, minus) = (along(&a, t + h), along(&a, t - h));
                let mut xx = vec![[0.0; 2]; d.n];
                (ActiveSet::merit(&d, &plus, &a.soft, &mut xx)
                    - ActiveSet::merit(&d, &minus, &a.soft, &mut xx))
                    / (2.0 * h)
            };
            let (d0, d1) = a.line_slopes(&d);
            let (f0, f1) = (fd(h), fd(alpha));
            let scale = 1.0 + d0.abs();
            assert!(
                (d0 - f0).abs() < 1e-4 * scale,
                "seed {seed}: φ′(0) {d0} vs {f0}"
            );
            assert!(
                (d1 - f1).abs() < 1e-4 * scale,
                "seed {seed}: φ′(α) {d1} vs {f1}"
            );
            // The Newton direction descends, and the fraction is the one the search uses.
            assert!(d0 < 0.0, "seed {seed}: not a descent direction ({d0})");
            let t = a.backtrack_fraction(&d, phi, value, alpha);
            assert_eq!(t, cubic_backtrack(phi, d0 * alpha, value, d1 * alpha));
            compared += 1;
        }
        assert!(compared >= 15, "only {compared} of 30 directions compared");
    }

    #[test]
    fn changes_are_the_largest_violations_apart_from_each_other() {
        let c = |input: usize, by: f64| Change {
            input,
            to: InputState::Positive,
            by,
        };
        // 5 is the largest; 6 and 4 are its neighbours; then 9, then 0.
        let list = [
            c(0, 1.0),
            c(4, 7.0),
            c(5, 9.0),
            c(6, 8.0),
            c(9, 3.0),
            c(11, 2.5),
        ];
        let picked = pick_changes(&list);
        let got: Vec<usize> = picked.iter().flatten().map(|p| p.input).collect();
        assert_eq!(got, vec![5, 9, 0]);
        // Equal violations: the first stage wins; fewer candidates than slots leave slots empty.
        let picked = pick_changes(&[c(3, 1.0), c(2, 1.0)]);
        assert_eq!(picked[0].map(|p| p.input), Some(3));
        assert!(picked[1].is_none());
        assert!(pick_changes(&[]).iter().all(Option::is_none));
    }

    #[test]
    fn a_tight_guess_the_fixed_inputs_cannot_meet_is_moved_to_its_side() {
        let mut ipm = FastSolver::new(SolverSettings::for_backend(Backend::Fast));
        ipm.active_set_enabled = false;
        let big = Budget {
            rounds: 100,
            newton: 400,
            free: 40,
        };
        let (mut tried, mut found) = (0, 0);
        for seed in 0..30 {
            let p = typical(seed, 40);
            let d = load(&p);
            let (u, inputs, mut soft) = zero_start(&d);
            // Every input at its kink, and the soft constraint the zero plan misses most
            // guessed tight: nothing can be moved to meet it.
            let mut x = vec![[0.0; 2]; d.n];
            ActiveSet::merit(&d, &u, &soft, &mut x);
            let Some(j) = (0..d.soft.len()).max_by(|&a, &b| {
                let ra = ActiveSet::soft_residual(&d, &x, a).abs();
                ra.total_cmp(&ActiveSet::soft_residual(&d, &x, b).abs())
            }) else {
                continue;
            };
            if ActiveSet::soft_residual(&d, &x, j).abs() < 1e-6 {
                continue;
            }
            soft[j] = SoftState::Tight;
            tried += 1;
            let mut a = ActiveSet::default();
            match a.solve(&d, &u, &inputs, &soft, big) {
                Err(Decline::Singular) => panic!("seed {seed}: declined as singular"),
                Err(_) => continue,
                Ok(()) => {}
            }
            found += 1;
            let reference = ipm.solve(&p, None);
            let mine = finish(&p, Some(a.inputs()), SolveStatus::Solved, 0, 1e-4);
            let rel = (mine.objective - reference.objective).abs() / reference.objective.max(1.0);
            assert!(
                rel < 1e-8,
                "seed {seed}: {} vs {}",
                mine.objective,
                reference.objective
            );
        }
        assert!(
            tried >= 10,
            "only {tried} instances with a missed soft constraint"
        );
        assert!(found >= tried / 3, "only {found} of {tried} settled");
    }

    #[test]
    fn a_norm_at_its_apex_is_declined() {
        let mut p = typical(3, 40);
        p.x0 = [0.0; 2];
        p.affine.iter_mut().for_each(|d| *d = [0.0; 2]);
        p.reference.iter_mut().for_each(|r| *r = [0.0; 2]);
        let d = load(&p);
        let (u, inputs, soft) = zero_start(&d);
        let budget = Budget {
            rounds: 6,
            newton: 10,
            free: 6,
        };
        let got = ActiveSet::default().solve(&d, &u, &inputs, &soft, budget);
        assert_eq!(got, Err(Decline::Apex));
        // The fast path still solves it (by the interior-point method).
        let sol = FastSolver::new(SolverSettings::for_backend(Backend::Fast)).solve(&p, None);
        assert!(sol.status.is_usable());
    }

    /// A program whose stage 1 is `x_1 = B u_0` with r_1 = 0 (x_0 = 0, d_0 = 0: the leading
    /// stage of a lifted free initial state): its norms there are `kink0·|u_0|`, at their apex
    /// whenever u_0 = 0. They are folded into the kink of |u_0|: the merit is still the
    /// objective, and the method settles from the all-zero start instead of declining.
    #[test]
    fn stage_one_norms_through_the_origin_fold_into_the_kink_of_u0() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x0F01_D000);
        let big = Budget {
            rounds: 100,
            newton: 400,
            free: 40,
        };
        assert_eq!(load(&typical(0, 40)).kink0, 0.0);
        let (mut settled, mut apex) = (0, 0);
        for seed in 0..20 {
            let mut p = typical(seed, 40);
            p.x0 = [0.0; 2];
            p.affine[0] = [0.0; 2];
            p.reference[0] = [0.0; 2];
            p.reference[1] = [0.0; 2];
            let d = load(&p);
            let expect = norm(mat_vec(&p.q, p.b)) + norm(mat_vec(&p.f, p.b));
            assert_eq!(d.kink0, expect, "seed {seed}");
            for at_zero in [true, false] {
                let mut u: Vec<f64> = (0..d.n)
                    .map(|k| rng.random_range(d.lo[k]..d.hi[k]))
                    .collect();
                if at_zero {
                    u[0] = 0.0;
                }
                let mut x = vec![[0.0; 2]; d.n];
                ActiveSet::merit(&d, &u, &vec![SoftState::Satisfied; d.soft.len()], &mut x);
                let sides: Vec<SoftState> = (0..d.soft.len())
                    .map(|j| {
                        if ActiveSet::soft_residual(&d, &x, j) > 0.0 {
                            SoftState::Violated
                        } else {
                            SoftState::Satisfied
                        }
                    })
                    .collect();
                let phi = ActiveSet::merit(&d, &u, &sides, &mut x);
                let plan = finish(&p, Some(&u), SolveStatus::Solved, 0, 1e-4);
                let rel = (phi - plan.objective).abs() / plan.objective.max(1.0);
                assert!(
                    rel < 1e-12,
                    "seed {seed}: merit {phi} vs objective {}",
                    plan.objective
                );
            }
            let (u, inputs, soft) = zero_start(&d);
            match ActiveSet::default().solve(&d, &u, &inputs, &soft, big) {
                Err(Decline::Apex) => apex += 1,
                Err(_) => {}
                Ok(()) => settled += 1,
            }
        }
        println!("settled {settled}, apex {apex} of 20");
        assert!(settled >= 10, "only {settled} of 20 settled");
    }
}
