//! The prescribed secondary vortex: velocity (4.16)-(4.17), Bagnold profile (7.4) and the
//! streamfunction (6.5)-(6.7) with its inverse map (6.6).
//!
//! One clockwise cell occupies `0 <= y <= width`, `0 <= z <= 1` (tildes dropped). Time is in
//! rotation units `1/Ω` (see the README, "Conventions").

use std::f64::consts::PI;

/// The flow a scene describes: `Λ` (4.15), the cell width `W̃` (5.1) and the small-particle
/// volume fraction of the mix.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Flow {
    pub lambda: f64,
    pub width: f64,
    pub small_fraction: f64,
}

impl Flow {
    pub fn cell(&self) -> Cell {
        Cell::new(self.width)
    }
}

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

    /// The other half of the cell.
    pub fn other(self) -> Sheet {
        match self {
            Sheet::Upper => Sheet::Lower,
            Sheet::Lower => Sheet::Upper,
        }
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

    /// `sin(πy/W)`, the amplitude that every formula below shares. Past the middle it is taken
    /// from the distance to the far wall, `sin(π(W - y)/W)`, which is exact to its last bit
    /// (Sterbenz) where `πy/W` itself would round to `ulp(π)`: a start `d` from that wall keeps
    /// its `ψ` to an ulp instead of to `ε W/d`.
    #[inline]
    pub fn s(&self, y: f64) -> f64 {
        let w = self.width;
        let d = if y > 0.5 * w && y <= 2.0 * w {
            w - y
        } else {
            y
        };
        (PI * d / w).sin()
    }

    /// The distance from `y` to the nearer side wall (0 outside the cell).
    pub fn wall_distance(&self, y: f64) -> f64 {
        y.min(self.width - y).max(0.0)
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

/// The vortex at a point given in coordinates centred on it, `η = y - W/2`, `ζ = z - 1/2`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Centred {
    /// `sin(πy/W) = cos(πη/W)`.
    pub s: f64,
    /// Cross-slope velocity (4.16), `v = 2ζ s`.
    pub v: f64,
    /// Normal velocity (4.17), `w = s' (1/4 - ζ²)`.
    pub w: f64,
    /// Streamfunction (6.5), `ψ = -s (1/4 - ζ²)`.
    pub psi: f64,
}

/// A point of a run: where it is in the cell (`y`, and `η`, `ζ` from the centre, each to the
/// precision its own frame allows) and the vortex there, computed in the frame that keeps it
/// exact.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    pub y: f64,
    pub eta: f64,
    pub zeta: f64,
    pub flow: Centred,
}

impl Cell {
    /// A point given in coordinates centred on the vortex (see [`Cell::centred`]).
    #[inline]
    pub fn point_centred(&self, eta: f64, zeta: f64) -> Point {
        Point {
            y: 0.5 * self.width + eta,
            eta,
            zeta,
            flow: self.centred(eta, zeta),
        }
    }

    /// (4.16), (4.17) and (6.5) at a centred point. Near the centre they are computed without
    /// cancellation (`s = cos(πη/W)`, `z(1-z) = 1/4 - ζ²`), which is why integrators work in
    /// these coordinates: their tolerances then act relative to a loop's own size.
    #[inline]
    pub fn centred(&self, eta: f64, zeta: f64) -> Centred {
        let k = PI / self.width;
        let (sn, cs) = (k * eta).sin_cos();
        let (s, ds) = (cs, -k * sn);
        let q = 0.25 - zeta * zeta;
        Centred {
            s,
            v: 2.0 * zeta * s,
            w: ds * q,
            psi: -s * q,
        }
    }

    /// The root `ξ <= W/2` of `ψ_m(ξ) = ψ` (6.7): where the streamline `ψ` meets the midline on
    /// the upwelling side.
    #[inline]
    pub fn xi_mid_left(&self, psi: f64) -> f64 {
        self.width / PI * (-4.0 * psi).clamp(-1.0, 1.0).asin()
    }

    /// The angle of a centred point round the vortex centre, with `η` scaled by the axis ratio
    /// `2√2 W/π` of the small loops round the centre ((4.16)-(4.17) linearised), so that a
    /// tracer turns at nearly even speed. Every streamline of (6.5) is star-shaped about the
    /// centre (along a ray from it `ψ` rises monotonically to 0), so the angle falls
    /// monotonically along a clockwise path and locates a point on it.
    #[inline]
    pub fn turn_angle(&self, eta: f64, zeta: f64) -> f64 {
        zeta.atan2(eta * PI / (2.0 * std::f64::consts::SQRT_2 * self.width))
    }

    /// `(s(a + h) - s(a))/h` for `s = sin(πξ/W)`, written as a product of sines so that nothing
    /// cancels for small `h` (the turning-point substitution of `reference`).
    #[inline]
    pub fn s_quotient(&self, a: f64, h: f64) -> f64 {
        let k = PI / self.width;
        if h == 0.0 {
            return k * (k * a).cos();
        }
        2.0 * (k * (a + 0.5 * h)).cos() * (0.5 * k * h).sin() / h
    }
}

/// Whether `(y, z)` lies in the cell `0 <= y <= W`, `0 <= z <= 1`, within 1e-6 of its size
/// (rounding); `false` for NaN. A path outside it was stepped too coarsely.
pub fn in_cell(y: f64, z: f64, width: f64) -> bool {
    let slack = 1e-6;
    (-slack * width..=width * (1.0 + slack)).contains(&y) && (-slack..=1.0 + slack).contains(&z)
}

/// Bagnold downslope velocity (7.4), `u = 1 - (1-z)^{3/2}`.
#[inline]
pub fn bagnold(z: f64) -> f64 {
    // d·√d rather than powf(1.5): the same to an ulp, and a quarter of the cost of a 3-D step.
    let d = (1.0 - z).max(0.0);
    1.0 - d * d.sqrt()
}

/// `∫_{z1}^{z2} u dz` of the Bagnold profile (7.4), `(z2 - z1) - (2/5)((1-z1)^{5/2} - (1-z2)^{5/2})`.
pub fn bagnold_column(z1: f64, z2: f64) -> f64 {
    let r = |z: f64| (1.0 - z).max(0.0).powf(2.5);
    (z2 - z1) - 0.4 * (r(z1) - r(z2))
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
