//! The tube's defining properties, on the paper's model (ZOH, δ = 0.5 s) and the η of dry and
//! snowy rail.

use super::*;
use crate::control::design::rpi::mismatch::PlantMismatch;
use crate::scenario::Discretisation;
use crate::solver::algebra::diag;
use crate::train::Davis;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn model() -> PredictionModel {
    PredictionModel::new(&Davis::default(), 68.0 / 3.6, 0.5, Discretisation::Zoh)
}

fn mismatch() -> PlantMismatch {
    PlantMismatch::new(&Davis::default(), 68.0 / 3.6, 80.0 / 3.6)
}

fn design(eta: f64) -> RpiDesign {
    design_with(eta, mismatch())
}

fn design_with(eta: f64, mismatch: PlantMismatch) -> RpiDesign {
    let s = RpiTubeSettings::default();
    RpiDesign::new(&model(), eta, &mismatch, &s, &diag([0.5, 0.5]), 50.0, 40).unwrap()
}

const ETAS: [f64; 2] = [0.01882, 0.00622];

/// The paper's designs, and ones whose mismatch box is 300 times larger (W_m then about a fifth
/// of W_η's speed extent), so that a W_m left out of P would show.
fn designs() -> Vec<RpiDesign> {
    let big = PlantMismatch {
        lipschitz_per_s: 300.0 * mismatch().lipschitz_per_s,
        ..mismatch()
    };
    ETAS.iter()
        .flat_map(|&eta| [design(eta), design_with(eta, big)])
        .collect()
}

/// w = t·w_η + a·g₁ + b·g₂ ∈ W_η ⊕ W_m.
fn disturbance(d: &RpiDesign, t: f64, a: f64, b: f64) -> Vec2 {
    let (w, [g1, g2]) = (d.w_generator, d.w_mismatch);
    [
        t * w[0] + a * g1[0] + b * g2[0],
        t * w[1] + a * g1[1] + b * g2[1],
    ]
}

/// (A + BK)z + w ∈ Z for every vertex z of Z and every vertex (and the centre) of W_η ⊕ W_m.
#[test]
fn tube_is_invariant_on_its_vertices() {
    for d in designs() {
        let m = d.error_matrix(&model());
        let verts = d.z().vertices();
        assert_eq!(verts.len(), 2 * d.z().generators.len());
        let corners = [-1.0, 1.0];
        for v in &verts {
            let next = mat_vec(&m, *v);
            let mut ws = vec![[0.0, 0.0]];
            for t in corners {
                for a in corners {
                    for b in corners {
                        ws.push(disturbance(&d, t, a, b));
                    }
                }
            }
            for w in ws {
                let e = [next[0] + w[0], next[1] + w[1]];
                assert!(d.z().gauge(e) <= 1.0 + 1e-9, "{v:?} {w:?}");
            }
        }
    }
}

/// The same on random points of Z and random w ∈ W_η ⊕ W_m.
#[test]
fn tube_is_invariant_on_random_samples() {
    let mut rng = ChaCha8Rng::seed_from_u64(0x7B_E5E7);
    for d in designs() {
        let m = d.error_matrix(&model());
        for _ in 0..5000 {
            let x = d.z().generators.iter().fold([0.0, 0.0], |acc: Vec2, g| {
                let l: f64 = rng.random_range(-1.0..=1.0);
                [acc[0] + l * g[0], acc[1] + l * g[1]]
            });
            assert!(d.z().gauge(x) <= 1.0 + 1e-9);
            let mut l = || -> f64 { rng.random_range(-1.0..=1.0) };
            let w = disturbance(&d, l(), l(), l());
            let next = mat_vec(&m, x);
            let e = [next[0] + w[0], next[1] + w[1]];
            assert!(d.z().gauge(e) <= 1.0 + 1e-9, "{x:?} {w:?}");
        }
    }
}

/// W_m is the derived box for Z's own speed half-width: ε_max = L(1 + |h|δ)z_v/(1 − 2Lδ) with
/// z_v at most the one it was built for, and mapped by Γ's second column. The vertex count is
/// F_s ⊕ P's, 2(s + 2), whatever W_m.
#[test]
fn mismatch_box_is_the_derived_one() {
    let mdl = model();
    for d in designs() {
        let z_v = d.z().box_half_widths()[1];
        let l = mismatch().lipschitz_per_s;
        let l = if d.mismatch_rate_mps2 > 1e-4 {
            300.0 * l
        } else {
            l
        };
        let needed = l * (1.0 + mdl.h.abs() * mdl.delta_s) * z_v / (1.0 - 2.0 * l * mdl.delta_s);
        assert!(d.mismatch_rate_mps2 >= needed && d.mismatch_rate_mps2 <= 1.01 * needed);
        let [g1, g2] = d.w_mismatch;
        let e = d.mismatch_rate_mps2;
        assert_eq!(
            (g1, g2),
            ([mdl.gamma[0][1] * e, 0.0], [0.0, mdl.gamma[1][1] * e])
        );
        assert_eq!(d.z().vertices().len(), 2 * (d.set.terms + 2));
    }
    // The staircase part adds V(5h²/24 + hδ/3) and V·h/3, and the tube grows with it.
    let (v, h) = (2e-3, 0.1);
    let stair = mismatch().with_staircase(v, h);
    let [g1, g2] = stair.generators(&mdl.gamma, 0.0, 0.5);
    assert!((g1[0] - v * (5.0 * h * h / 24.0 + h * 0.5 / 3.0)).abs() < 1e-15);
    assert!((g2[1] - v * h / 3.0).abs() < 1e-15);
    let (plain, with) = (design(ETAS[1]), design_with(ETAS[1], stair));
    assert!(with.z().box_half_widths()[1] > plain.z().box_half_widths()[1]);
    // L = 2c₂'·max(v_r, v_max − v_r) of the paper's Davis curve.
    let c2 = Davis::default().c2 * crate::units::G / 1000.0;
    assert!((mismatch().lipschitz_per_s - 2.0 * c2 * 68.0 / 3.6).abs() < 1e-15);
}

/// F_∞ ⊆ Z ⊆ F_∞ ⊕ [−ε₁, ε₁]×[−ε₂, ε₂] in every direction (F_∞ of W_η ⊕ W_m by 4000 terms,
/// whose tail is below 1e-15 here), with ε as small as claimed.
#[test]
fn epsilon_is_as_claimed() {
    for eta in ETAS {
        let d = design(eta);
        let m = d.error_matrix(&model());
        let mut gens = Vec::new();
        for w in [d.w_generator, d.w_mismatch[0], d.w_mismatch[1]] {
            let mut g = w;
            for _ in 0..4000 {
                gens.push(g);
                g = mat_vec(&m, g);
            }
            assert!(g[0].hypot(g[1]) < 1e-15);
        }
        let f_inf = Zonotope::new(gens);
        let eps = d.set.epsilon;
        for k in 0..360 {
            let a = (k as f64).to_radians();
            let c = [a.cos(), a.sin()];
            let (hz, hf) = (d.z().support(c), f_inf.support(c));
            assert!(hf <= hz + 1e-12, "F_inf not inside Z at {k}°");
            assert!(hz <= hf + eps[0] * c[0].abs() + eps[1] * c[1].abs() + 1e-12);
        }
        // Z's box exceeds F_∞'s by the box excess claimed, which is within the fraction asked.
        let (zb, fb) = (d.z().box_half_widths(), f_inf.box_half_widths());
        let ex = d.set.box_excess;
        let frac = RpiTubeSettings::default().epsilon_fraction;
        for j in 0..2 {
            assert!(
                zb[j] - fb[j] <= ex[j] + 1e-15 && ex[j] <= frac * fb[j],
                "{ex:?} {fb:?}"
            );
        }
    }
}

/// The tube's box hull is what the successor and the metrics read, and K·Z leaves input room
/// on snow (the untightened snow set is about ±0.031 m/s² at cruise).
#[test]
fn tube_form_and_snow_margin() {
    let d = design(ETAS[1]);
    let b = d.z().box_half_widths();
    assert_eq!(
        (d.tube.spacing_bound_m, d.tube.speed_bound_mps),
        (b[0], b[1])
    );
    assert!(d.input_margin_mps2 < 0.02, "{}", d.input_margin_mps2);
    assert!(d.gain_moduli[0] < 1.0 && d.gain_moduli[1] < 1.0);
    // The full state is fed back.
    assert!(
        d.gain[0].abs() > 1e-4 && d.gain[1].abs() > 1e-3,
        "{:?}",
        d.gain
    );
}

/// The re-anchoring inputs reach every vertex of −Z: x̄(0) = x + [AB, B]·u.
#[test]
fn lift_reaches_the_whole_tube() {
    let d = design(ETAS[0]);
    let mdl = model();
    let ab = mat_vec(&mdl.a, mdl.b);
    for v in d.z().vertices() {
        let u = mat_vec(&d.lift_inverse, v);
        assert!(u[0].abs() <= d.lift_bounds[0] && u[1].abs() <= d.lift_bounds[1]);
        let back = [
            ab[0] * u[0] + mdl.b[0] * u[1],
            ab[1] * u[0] + mdl.b[1] * u[1],
        ];
        assert!((back[0] - v[0]).abs() < 1e-12 && (back[1] - v[1]).abs() < 1e-12);
    }
}

#[test]
fn unstable_gain_is_refused() {
    let s = RpiTubeSettings {
        gain: Some([0.0, -1.0]),
        ..RpiTubeSettings::default()
    };
    let e =
        RpiDesign::new(&model(), 0.01, &mismatch(), &s, &diag([0.5, 0.5]), 50.0, 40).unwrap_err();
    assert!(e.to_string().contains("rpi_tube.gain"), "{e}");
}

/// A zero bound η (a light train: the 30-wagon paper consist) is refused with a reason, not a
/// panic; the other controllers' design is unaffected (`ControlDesign::rpi` holds the error).
#[test]
fn a_zero_disturbance_bound_is_refused_with_a_reason() {
    let s = RpiTubeSettings::default();
    let e =
        RpiDesign::new(&model(), 0.0, &mismatch(), &s, &diag([0.5, 0.5]), 50.0, 40).unwrap_err();
    assert!(e.to_string().contains("η is 0"), "{e}");
}
