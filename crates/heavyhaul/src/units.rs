//! Unit conversions at the boundary. Everything inside the crate is SI (m, s, kg, N, m/s, m/s²);
//! files carry the unit in the key or column name and are converted once, here.

/// Gravitational acceleration used throughout (the paper's value), m/s².
pub const G: f64 = 9.81;

/// km/h to m/s.
pub fn kmh_to_mps(v_kmh: f64) -> f64 {
    v_kmh / 3.6
}
/// m/s to km/h.
pub fn mps_to_kmh(v_mps: f64) -> f64 {
    v_mps * 3.6
}
/// Tonnes to kg.
pub fn tonnes_to_kg(m_t: f64) -> f64 {
    m_t * 1000.0
}
/// kN to N.
pub fn kn_to_n(f_kn: f64) -> f64 {
    f_kn * 1000.0
}
/// N to kN.
pub fn n_to_kn(f_n: f64) -> f64 {
    f_n / 1000.0
}
/// kW to W.
pub fn kw_to_w(p_kw: f64) -> f64 {
    p_kw * 1000.0
}
/// kPa to Pa.
pub fn kpa_to_pa(p_kpa: f64) -> f64 {
    p_kpa * 1000.0
}
/// Pa to kPa.
pub fn pa_to_kpa(p_pa: f64) -> f64 {
    p_pa / 1000.0
}

/// Force in N of a specific resistance in N/kN acting on a mass in kg.
pub fn specific_to_force(n_per_kn: f64, mass_kg: f64) -> f64 {
    n_per_kn * mass_kg * G / 1000.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        assert!((mps_to_kmh(kmh_to_mps(68.0)) - 68.0).abs() < 1e-12);
        assert_eq!(tonnes_to_kg(5584.0), 5_584_000.0);
        // 1 N/kN on 1000 kg is g newtons.
        assert!((specific_to_force(1.0, 1000.0) - G).abs() < 1e-12);
    }
}
