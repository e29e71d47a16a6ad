//! The wave's geometry for figures and meshes: its points A-D, its boundaries as polylines of
//! physical points, and its regions as polygons with their concentration.

use super::{Boundary, Wave};
use crate::flow::Sheet;

impl Wave {
    /// The physical points A, B, C, D as `(y, z)`.
    pub fn points(&self) -> [(char, f64, f64); 4] {
        [
            ('A', self.xi_a, 0.5),
            ('B', self.xi_b, 1.0),
            ('C', self.xi_c, 0.5),
            ('D', self.xi_d, 0.0),
        ]
    }

    /// A boundary as a polyline of `n + 1` physical points `(y, z)`.
    pub fn boundary_curve(&self, b: Boundary, n: usize) -> Vec<(f64, f64)> {
        let (x0, x1) = self.boundary_span(b);
        self.curve(|xi| self.boundary_psi(b, xi), x0, x1, b.sheet(), n)
    }

    /// The curve `ψ = psi(ξ)` on a sheet from `ξ0` to `ξ1` as `n + 1` physical points `(y, z)`,
    /// clustered towards both ends, where the wave's curves meet the midline steeply.
    pub fn curve(
        &self,
        psi: impl Fn(f64) -> f64,
        xi0: f64,
        xi1: f64,
        sheet: Sheet,
        n: usize,
    ) -> Vec<(f64, f64)> {
        (0..=n)
            .map(|k| {
                let t = 0.5 - 0.5 * (std::f64::consts::PI * k as f64 / n as f64).cos();
                let xi = xi0 + (xi1 - xi0) * t;
                (xi, self.cell.z_of(xi, psi(xi).min(0.0), sheet))
            })
            .collect()
    }

    /// A boundary as a polyline of physical points, from its end nearer A or (`reversed`) from
    /// the other.
    fn boundary_polyline(&self, b: Boundary, reversed: bool) -> Vec<(f64, f64)> {
        let mut pts = self.boundary_curve(b, 96);
        if reversed {
            pts.reverse();
        }
        pts
    }

    /// The regions as polygons of physical points, each with its concentration: the pure phases,
    /// the eye, and each fan as `bands` bands between its straight characteristics (6.14), a
    /// band carrying the concentration at its middle.
    pub fn region_polygons(&self, bands: usize) -> Vec<(Vec<(f64, f64)>, f64)> {
        let w = self.width;
        let l = self.lambda;
        let (a, c) = (-self.psi_a, -self.psi_c);
        let mut out = Vec::new();
        let mut small = vec![(0.0, 0.0), (0.0, 1.0), (self.xi_b, 1.0)];
        small.extend(self.boundary_polyline(Boundary::LeadAb, true));
        small.extend(self.boundary_polyline(Boundary::ShockDa, false));
        small.push((self.xi_d, 0.0));
        out.push((small, 1.0));
        let mut large = vec![(w, 0.0), (w, 1.0), (self.xi_b, 1.0)];
        large.extend(self.boundary_polyline(Boundary::ShockBc, false));
        large.extend(self.boundary_polyline(Boundary::LeadCd, true));
        large.push((self.xi_d, 0.0));
        out.push((large, 0.0));
        let mut eye = self.boundary_polyline(Boundary::EyeUpper, false);
        eye.extend(self.boundary_polyline(Boundary::EyeLower, true));
        out.push((eye, self.phi_eye));
        // The characteristics from a fan centre `(ξ0, ψ0)` are `ψ = ψ0 + Λ(2φ - 1)(ξ - ξ0)`
        // (6.14) for both fans, and end on the fan's shock.
        let fan = |out: &mut Vec<(Vec<(f64, f64)>, f64)>,
                   (xi0, psi0): (f64, f64),
                   (lo, hi): (f64, f64),
                   end: &dyn Fn(f64) -> f64,
                   shock: Boundary,
                   sheet: Sheet| {
            let m = 24;
            let chr = |f: f64| {
                self.curve(
                    move |xi| psi0 + l * (2.0 * f - 1.0) * (xi - xi0),
                    xi0,
                    end(f),
                    sheet,
                    m,
                )
            };
            for k in 0..bands {
                let f0 = lo + (hi - lo) * k as f64 / bands as f64;
                let f1 = lo + (hi - lo) * (k + 1) as f64 / bands as f64;
                let mut poly = chr(f0);
                poly.extend(self.curve(
                    |xi| self.boundary_psi(shock, xi),
                    end(f0),
                    end(f1),
                    sheet,
                    m,
                ));
                poly.extend(chr(f1).into_iter().rev());
                out.push((poly, 0.5 * (f0 + f1)));
            }
        };
        // Upper fan (6.21): the characteristic of φ from A meets BC at ξ_A + a/(Λφ²).
        fan(
            &mut out,
            (self.xi_a, self.psi_a),
            (self.phi_eye, 1.0),
            &|f| self.xi_a + a / (l * f * f),
            Boundary::ShockBc,
            Sheet::Upper,
        );
        // Lower fan (6.27): the characteristic of φ from C meets DA at ξ_C - c/(Λ(1-φ)²).
        fan(
            &mut out,
            (self.xi_c, self.psi_c),
            (0.0, self.phi_eye),
            &|f| self.xi_c - c / (l * (1.0 - f) * (1.0 - f)),
            Boundary::ShockDa,
            Sheet::Lower,
        );
        out
    }
}
