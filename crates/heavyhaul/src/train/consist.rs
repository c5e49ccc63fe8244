//! The consist: locomotive first, then wagons, each a mass point of its own mass and length.

use crate::units::tonnes_to_kg;
use serde::Serialize;

/// One vehicle of a consist: a mass point of its own mass and length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Vehicle {
    /// Vehicle mass, kg.
    pub mass_kg: f64,
    /// Vehicle length, m; the train length is their sum.
    pub length_m: f64,
}

/// Vehicles front to back; the first is the (only) tractive locomotive.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Consist {
    /// The vehicles from the front; the first is the locomotive.
    pub vehicles: Vec<Vehicle>,
    /// Adhesive mass M_μ of the locomotive, kg (eq. 12).
    pub adhesive_mass_kg: f64,
}

impl Default for Consist {
    /// The `[consist]` defaults, docs/method.md §3.1: SS4B + 54 C80, 5584 t, M_μ = 184 t. The lengths sum
    /// to 686.2 m, not the 686.4 m of Table 2; geometry uses the consist's own length.
    fn default() -> Self {
        crate::scenario::ConsistConfig::default().consist()
    }
}

impl Consist {
    /// A locomotive followed by `wagons` identical wagons (masses in t, lengths in m).
    pub fn uniform(
        loco_mass_t: f64,
        loco_length_m: f64,
        adhesive_mass_t: f64,
        wagons: usize,
        wagon_mass_t: f64,
        wagon_length_m: f64,
    ) -> Self {
        let mut vehicles = vec![Vehicle {
            mass_kg: tonnes_to_kg(loco_mass_t),
            length_m: loco_length_m,
        }];
        vehicles.extend(std::iter::repeat_n(
            Vehicle {
                mass_kg: tonnes_to_kg(wagon_mass_t),
                length_m: wagon_length_m,
            },
            wagons,
        ));
        Consist {
            vehicles,
            adhesive_mass_kg: tonnes_to_kg(adhesive_mass_t),
        }
    }

    /// Sum of the vehicles' masses, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.vehicles.iter().map(|v| v.mass_kg).sum()
    }

    /// The vehicles behind the locomotive (the first vehicle).
    pub fn wagon_count(&self) -> usize {
        self.vehicles.len().saturating_sub(1)
    }

    /// Sum of the vehicles' lengths, m.
    pub fn total_length_m(&self) -> f64 {
        self.vehicles.iter().map(|v| v.length_m).sum()
    }

    /// Distance of each vehicle's centre behind the train head, m (non-decreasing).
    pub fn vehicle_centre_offsets_m(&self) -> Vec<f64> {
        let mut front = 0.0;
        self.vehicles
            .iter()
            .map(|v| {
                let c = front + 0.5 * v.length_m;
                front += v.length_m;
                c
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_matches_table_2() {
        let c = Consist::default();
        assert!((c.total_mass_kg() - 5584.0e3).abs() < 1e-6);
        // 32.8 + 54 × 12.1 = 686.2 m: docs/method.md §3.1 (and Table 2) say 686.4 m; the vehicles decide.
        assert!((c.total_length_m() - 686.2).abs() < 1e-9);
        assert_eq!(c.vehicles.len(), 55);
        let o = c.vehicle_centre_offsets_m();
        assert!((o[0] - 16.4).abs() < 1e-12);
        assert!((o[54] - (686.2 - 6.05)).abs() < 1e-9);
    }
}
