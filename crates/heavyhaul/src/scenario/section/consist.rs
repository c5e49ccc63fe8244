//! `[consist]`: a locomotive and identical wagons (docs/method.md §3.1). The file gives masses in t; the
//! SI form is a [`Consist`], each vehicle in kg.

use crate::scenario::checker::{Checker, Sec};
use crate::scenario::spelling::tonnes;
use crate::train::{Consist, Vehicle};
use crate::units::tonnes_to_kg;
use serde::{Deserialize, Serialize};

/// `[consist]`: a locomotive and identical wagons (docs/method.md §3.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConsistConfig {
    /// Locomotive mass, t (default 184, the SS4B): part of the train mass M.
    pub locomotive_mass_t: f64,
    /// Locomotive length, m (default 32.8): part of the train length; the wagons' positions
    /// behind the head (per-vehicle gradient force, eq. 3; air-brake delays) start after it.
    pub locomotive_length_m: f64,
    /// Adhesive mass M_μ, t, at most the locomotive's (absent: the locomotive's whole mass):
    /// the rail carries at most μ·M_μ·g (eq. 12).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adhesive_mass_t: Option<f64>,
    /// Number of wagons behind the locomotive, 0 to 500 (default 54); each has an air brake
    /// when `[air_brake]` is enabled.
    pub wagon_count: usize,
    /// Mass of each wagon, t (default 100, a loaded C80): M = locomotive + count·wagon.
    pub wagon_mass_t: f64,
    /// Length of each wagon, m (default 12.1): with the defaults the train is 686.2 m long.
    pub wagon_length_m: f64,
}

impl Default for ConsistConfig {
    /// SS4B (184 t, 32.8 m) + 54 C80 (100 t, 12.1 m): 5584 t, 686.2 m (Table 2 says 686.4 m;
    /// the vehicles decide).
    fn default() -> Self {
        ConsistConfig {
            locomotive_mass_t: 184.0,
            locomotive_length_m: 32.8,
            adhesive_mass_t: None,
            wagon_count: 54,
            wagon_mass_t: 100.0,
            wagon_length_m: 12.1,
        }
    }
}

impl ConsistConfig {
    /// M_μ in t: the given one or the locomotive's mass.
    pub fn adhesive_mass_t(&self) -> f64 {
        self.adhesive_mass_t.unwrap_or(self.locomotive_mass_t)
    }

    /// The consist in SI: the locomotive, then `wagon_count` identical wagons (kg, m), and M_μ.
    pub fn consist(&self) -> Consist {
        Consist::uniform(
            self.locomotive_mass_t,
            self.locomotive_length_m,
            self.adhesive_mass_t(),
            self.wagon_count,
            self.wagon_mass_t,
            self.wagon_length_m,
        )
    }

    /// The defaults with every optional key given: the schema's `[consist]`.
    pub(in crate::scenario) fn every_key() -> Self {
        let d = ConsistConfig::default();
        ConsistConfig {
            adhesive_mass_t: Some(d.locomotive_mass_t),
            ..d
        }
    }
}

/// Ranges; the adhesive mass cannot exceed the locomotive's.
pub(in crate::scenario) fn check<'a>(c: &mut Checker<'a>, sec: &Sec<'a>, s: &mut ConsistConfig) {
    let d = ConsistConfig::default();
    let (x, dx) = (&mut s.locomotive_mass_t, d.locomotive_mass_t);
    c.number(sec, "locomotive_mass_t", x, dx, (1.0, 1000.0), "t");
    let (x, dx) = (&mut s.locomotive_length_m, d.locomotive_length_m);
    c.number(sec, "locomotive_length_m", x, dx, (1.0, 100.0), "m");
    let loco = s.locomotive_mass_t;
    let mut adhesive = s.adhesive_mass_t.unwrap_or(loco);
    c.number(
        sec,
        "adhesive_mass_t",
        &mut adhesive,
        loco,
        (1.0, 1000.0),
        "t",
    );
    s.adhesive_mass_t = s.adhesive_mass_t.map(|_| adhesive);
    let (n, dn) = (&mut s.wagon_count, d.wagon_count);
    c.whole(sec, "wagon_count", n, dn, 0, 500);
    let (x, dx) = (&mut s.wagon_mass_t, d.wagon_mass_t);
    c.number(sec, "wagon_mass_t", x, dx, (1.0, 200.0), "t");
    let (x, dx) = (&mut s.wagon_length_m, d.wagon_length_m);
    c.number(sec, "wagon_length_m", x, dx, (1.0, 50.0), "m");
    c.finish(sec);
    if adhesive > loco {
        let message = format!("cannot exceed the locomotive mass ({loco} t)");
        c.error(sec, "adhesive_mass_t", adhesive, message);
    }
}

/// The file describes a locomotive and identical wagons: a consist changed in SI is written as
/// its first vehicle and its first wagon repeated (an empty one as configured).
pub(in crate::scenario) fn file_form(hint: &ConsistConfig, si: &Consist) -> ConsistConfig {
    let Some(&loco) = si.vehicles.first() else {
        return hint.clone();
    };
    if hint.consist() == *si {
        return hint.clone();
    }
    let wagon = si.vehicles.get(1).copied().unwrap_or(Vehicle {
        mass_kg: tonnes_to_kg(hint.wagon_mass_t),
        length_m: hint.wagon_length_m,
    });
    let locomotive_mass_t = tonnes(hint.locomotive_mass_t, loco.mass_kg);
    let adhesive_mass_t = tonnes(hint.adhesive_mass_t(), si.adhesive_mass_kg);
    ConsistConfig {
        locomotive_mass_t,
        locomotive_length_m: loco.length_m,
        adhesive_mass_t: (adhesive_mass_t != locomotive_mass_t).then_some(adhesive_mass_t),
        wagon_count: si.wagon_count(),
        wagon_mass_t: tonnes(hint.wagon_mass_t, wagon.mass_kg),
        wagon_length_m: wagon.length_m,
    }
}
