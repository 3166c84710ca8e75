//! International Standard Atmosphere (ISO 2533), troposphere and lower stratosphere (0-32 km).

const R_AIR: f64 = 287.052_87; // J/(kg K)
const G0: f64 = 9.806_65; // m/s^2

/// Earth radius of the geopotential conversion [m].
const R_EARTH: f64 = 6_356_766.0;

/// Air density [kg/m^3] at geometric altitude `z` [m], -2 km to 32 km.
///
/// At 20 km this gives 0.08891 kg/m^3, the value of the paper's Table 1 (0.0889).
pub fn density(z: f64) -> f64 {
    let h = R_EARTH * z / (R_EARTH + z); // geopotential altitude
    let (t, p) = if h <= 11_000.0 {
        let t = 288.15 - 0.0065 * h;
        (t, 101_325.0 * (t / 288.15).powf(G0 / (0.0065 * R_AIR)))
    } else if h <= 20_000.0 {
        let t = 216.65;
        (t, 22_632.06 * (-G0 * (h - 11_000.0) / (R_AIR * t)).exp())
    } else {
        let t = 216.65 + 0.001 * (h - 20_000.0);
        (t, 5_474.889 * (216.65 / t).powf(G0 / (0.001 * R_AIR)))
    };
    p / (R_AIR * t)
}

#[cfg(test)]
mod tests {
    #[test]
    fn standard_densities() {
        // ISA tables (geometric altitude): 1.2250 at sea level, 0.73643 at 5 km, 0.08891 at 20 km
        // (paper Table 1: 0.0889 at 20 km).
        assert!((super::density(0.0) - 1.2250).abs() < 2e-4);
        assert!((super::density(5_000.0) - 0.73643).abs() < 2e-4);
        assert!((super::density(20_000.0) - 0.08891).abs() < 2e-5);
    }
}
