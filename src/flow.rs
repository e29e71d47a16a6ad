//! The prescribed secondary vortex: velocity (4.16)-(4.17), Bagnold profile (7.4) and the
//! streamfunction (6.5)-(6.7) with its inverse map (6.6).
//!
//! One clockwise cell occupies `0 <= y <= width`, `0 <= z <= 1` (tildes dropped). Time is in
//! rotation units `1/Ω` (see the README, "Conventions").

use std::f64::consts::PI;

/// Which of the two streamfunction domains a point lies in (§6.1): above or below `z = 1/2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Sheet {
    Upper,
    Lower,
}

impl Sheet {
    pub fn of(z: f64) -> Sheet {
        if z >= 0.5 { Sheet::Upper } else { Sheet::Lower }
    }
}

/// The vortex cell geometry. Only the width enters the bulk flow; `Λ` belongs to the wave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub width: f64,
}

impl Cell {
    pub fn new(width: f64) -> Cell {
        Cell { width }
    }

    /// `sin(πy/W)`, the amplitude that every formula below shares.
    #[inline]
    pub fn s(&self, y: f64) -> f64 {
        (PI * y / self.width).sin()
    }

    /// `d/dy sin(πy/W)`.
    #[inline]
    pub fn ds(&self, y: f64) -> f64 {
        PI / self.width * (PI * y / self.width).cos()
    }

    /// Cross-slope velocity (4.16).
    #[inline]
    pub fn v(&self, y: f64, z: f64) -> f64 {
        self.s(y) * (2.0 * z - 1.0)
    }

    /// Normal velocity (4.17).
    #[inline]
    pub fn w(&self, y: f64, z: f64) -> f64 {
        self.ds(y) * z * (1.0 - z)
    }

    /// Streamfunction (6.5): `∂ψ/∂z = v`, `-∂ψ/∂y = w`, `ψ <= 0` in the cell.
    #[inline]
    pub fn psi(&self, y: f64, z: f64) -> f64 {
        self.s(y) * (z * z - z)
    }

    /// Gradient of (6.5), `(∂ψ/∂y, ∂ψ/∂z) = (-w, v)`.
    #[inline]
    pub fn grad_psi(&self, y: f64, z: f64) -> (f64, f64) {
        (-self.w(y, z), self.v(y, z))
    }

    /// Midline value (6.7), `ψ_m(ξ) = -sin(πξ/W)/4`.
    #[inline]
    pub fn psi_mid(&self, xi: f64) -> f64 {
        -0.25 * self.s(xi)
    }

    /// `dψ_m/dξ`.
    #[inline]
    pub fn dpsi_mid(&self, xi: f64) -> f64 {
        -0.25 * self.ds(xi)
    }

    /// Inverse map (6.6): the height of `(ξ, ψ)` on the given sheet. Values of `ψ` just below the
    /// midline value (round-off on a curve that touches it) map to the midline itself.
    pub fn z_of(&self, xi: f64, psi: f64, sheet: Sheet) -> f64 {
        let s = self.s(xi);
        if s <= 0.0 {
            // Side walls: the whole column is the streamline ψ = 0.
            return match sheet {
                Sheet::Upper => 1.0,
                Sheet::Lower => 0.0,
            };
        }
        let r = ((s + 4.0 * psi) / s).max(0.0).sqrt();
        match sheet {
            Sheet::Upper => 0.5 * (1.0 + r),
            Sheet::Lower => 0.5 * (1.0 - r),
        }
    }
}

/// Bagnold downslope velocity (7.4), `u = 1 - (1-z)^{3/2}`.
#[inline]
pub fn bagnold(z: f64) -> f64 {
    1.0 - (1.0 - z).max(0.0).powf(1.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamfunction_generates_the_velocity() {
        let c = Cell::new(1.85);
        let h = 1e-6;
        for &(y, z) in &[(0.3, 0.2), (1.1, 0.8), (1.7, 0.55)] {
            let dpdz = (c.psi(y, z + h) - c.psi(y, z - h)) / (2.0 * h);
            let dpdy = (c.psi(y + h, z) - c.psi(y - h, z)) / (2.0 * h);
            assert!((dpdz - c.v(y, z)).abs() < 1e-9);
            assert!((-dpdy - c.w(y, z)).abs() < 1e-9);
        }
    }

    #[test]
    fn inverse_map_round_trips_on_both_sheets() {
        let c = Cell::new(1.85);
        for &(y, z) in &[(0.3, 0.2), (1.1, 0.8), (1.7, 0.55), (0.9, 0.01)] {
            let p = c.psi(y, z);
            assert!((c.z_of(y, p, Sheet::of(z)) - z).abs() < 1e-12);
        }
        assert_eq!(c.z_of(0.7, c.psi_mid(0.7), Sheet::Upper), 0.5);
    }
}
