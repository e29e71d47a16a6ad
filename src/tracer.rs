//! Tracers: bulk, small and large grains with their velocities (7.1)-(7.2), bulk `(v, w)`,
//! small `(v, w - Λ(1-φ^s))`, large `(v, w + Λφ^s)`, the stream function of each species' flux
//! (whose level sets are its paths), and where on the midline each may start (figure 15).
//! `dx/dt = u(z)` (7.4) is [`crate::flow::bagnold`].
//!
//! A bulk tracer carries just the cell and never builds the wave.

use crate::flow::{Cell, Point, Sheet};
use crate::wave::{Region, Wave, WaveError};
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Species {
    Bulk,
    Small,
    Large,
}

impl Species {
    pub const ALL: [Species; 3] = [Species::Bulk, Species::Small, Species::Large];

    pub fn name(self) -> &'static str {
        match self {
            Species::Bulk => "bulk",
            Species::Small => "small",
            Species::Large => "large",
        }
    }

    /// Every species, for a block that names none.
    pub fn all() -> Vec<Species> {
        Species::ALL.to_vec()
    }

    /// Whether this species' paths depend on the wave: bulk grains follow the vortex alone.
    pub fn needs_wave(self) -> bool {
        self != Species::Bulk
    }
}

/// The wave tracers of `species` move through in `flow`: solved when any of them needs it
/// ([`Species::needs_wave`]), none otherwise.
pub fn wave_for(species: &[Species], flow: &crate::flow::Flow) -> Result<Option<Wave>, WaveError> {
    if species.iter().any(|s| s.needs_wave()) {
        Wave::solve(flow.lambda, flow.width, flow.small_fraction).map(Some)
    } else {
        Ok(None)
    }
}

impl std::str::FromStr for Species {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "bulk" => Ok(Species::Bulk),
            "small" => Ok(Species::Small),
            "large" => Ok(Species::Large),
            _ => Err(format!("{s:?} is not a species: use bulk, small or large")),
        }
    }
}

/// Where a tracer is, as far as its velocity formula is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Place {
    pub region: Region,
    pub sheet: Sheet,
}

impl Place {
    /// Does the velocity formula change between these places? Eye halves and pure regions
    /// share theirs across the midline.
    pub fn same_formula(self, other: Place) -> bool {
        self.region == other.region
            || matches!(
                (self.region, other.region),
                (Region::UpperEye, Region::LowerEye) | (Region::LowerEye, Region::UpperEye)
            )
    }
}

/// A tracer of one species and what it moves through.
#[derive(Debug, Clone, Copy)]
pub enum Tracer {
    /// Bulk tracers: the vortex alone.
    Bulk(Cell),
    /// Small or large tracers through the exact wave.
    Species(Species, Wave),
}

/// Why a start was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("y0 = {y0}: {species} tracers start on the midline where {rule}, i.e. {lo} < y0 < {hi}")]
pub struct StartError {
    pub y0: f64,
    pub species: &'static str,
    pub rule: &'static str,
    pub lo: f64,
    pub hi: f64,
}

impl Tracer {
    /// A tracer of `species`; bulk tracers, and any tracer without a wave, see the vortex alone.
    pub fn new(species: Species, wave: Option<Wave>, cell: Cell) -> Tracer {
        match (species, wave) {
            (Species::Bulk, _) | (_, None) => Tracer::Bulk(cell),
            (s, Some(w)) => Tracer::Species(s, w),
        }
    }

    pub fn cell(&self) -> Cell {
        match self {
            Tracer::Bulk(c) => *c,
            Tracer::Species(_, w) => w.cell,
        }
    }

    pub fn species(&self) -> Species {
        match self {
            Tracer::Bulk(_) => Species::Bulk,
            Tracer::Species(s, _) => *s,
        }
    }

    pub fn wave(&self) -> Option<&Wave> {
        match self {
            Tracer::Bulk(_) => None,
            Tracer::Species(_, w) => Some(w),
        }
    }

    /// The region and sheet of `(y, z)`; bulk tracers live in one region.
    #[inline]
    pub fn place(&self, y: f64, z: f64) -> Place {
        self.place_centred(y - 0.5 * self.cell().width, z - 0.5)
    }

    /// The place of a point in coordinates centred on the vortex, `η = y - W/2`, `ζ = z - 1/2`.
    #[inline]
    pub fn place_centred(&self, eta: f64, zeta: f64) -> Place {
        self.place_at(&self.cell().point_centred(eta, zeta))
    }

    /// The place of a point of a run.
    #[inline]
    pub fn place_at(&self, p: &Point) -> Place {
        let sheet = if p.zeta >= 0.0 {
            Sheet::Upper
        } else {
            Sheet::Lower
        };
        let region = match self {
            Tracer::Bulk(_) => Region::PureSmall,
            Tracer::Species(_, w) => w.region_at(p.y, p.flow.psi, sheet),
        };
        Place { region, sheet }
    }

    /// `(dη/dt, dζ/dt)` at a centred point, (7.1)-(7.2), with the concentration formula of
    /// `frozen` (continued past its region) or, for `None`, of the true region.
    #[inline]
    pub fn velocity_centred(&self, frozen: Option<Region>, eta: f64, zeta: f64) -> (f64, f64) {
        self.velocity_at(frozen, &self.cell().point_centred(eta, zeta))
    }

    /// `(dy/dt, dz/dt)` at a point of a run, (7.1)-(7.2), as [`Tracer::velocity_centred`].
    #[inline]
    pub fn velocity_at(&self, frozen: Option<Region>, p: &Point) -> (f64, f64) {
        let at = p.flow;
        match self {
            Tracer::Bulk(_) => (at.v, at.w),
            Tracer::Species(sp, wave) => {
                let y = p.y;
                let region = frozen.unwrap_or_else(|| self.place_at(p).region);
                let phi = wave.phi_in(region, y, at.psi);
                // Continuing a fan formula far past its region can leave [0, 1] or divide by 0
                // at a fan centre; the clamp keeps the continuation finite where a rejected
                // trial step might probe it, and changes nothing inside the region.
                let phi = if phi.is_finite() {
                    phi.clamp(0.0, 1.0)
                } else {
                    wave.phi(y, 0.5 + p.zeta)
                };
                // (7.2)
                match sp {
                    Species::Small => (at.v, at.w - wave.lambda * (1.0 - phi)),
                    _ => (at.v, at.w + wave.lambda * phi),
                }
            }
        }
    }

    /// The stream function of the tracer's species flux in `region` at `(ξ, ψ)`, continued
    /// smoothly beyond it: `ψ^c` with `∂ψ^c/∂z = c v`, `-∂ψ^c/∂y = c w_c` for the species'
    /// concentration `c` (`φ` small, `1 - φ` large) and vertical velocity `w_c` (7.2), zero on
    /// the cell's boundary. The species' paths are its level sets (NOTES §8), so a path keeps
    /// the value it starts with. For small grains it is `ψ` in the pure small region, so a path
    /// from there keeps its streamline `ψ_0`: solving (A7), the chord (6.33) with (A8)-(A9) and
    /// (A19) for `ψ_0` gives it in the upper fan, the eye and the lower fan; the pure large
    /// region carries no small grains and has 0. Large grains follow by the mapping (6.37)
    /// (appendix B). Within the wave `∂ψ^c/∂ψ = c` and `∂ψ^c/∂ξ = ±Λφ(1 - φ)`. Bulk tracers
    /// have `ψ` itself (A3).
    pub fn stream_in(&self, region: Region, xi: f64, psi: f64) -> f64 {
        let Tracer::Species(sp, w) = self else {
            return psi;
        };
        let l = w.lambda;
        let (pa, pc, e) = (w.psi_a, w.psi_c, w.phi_eye);
        // From A and C, along the midline.
        let (x, c) = (xi - w.xi_a, w.xi_c - xi);
        let small = *sp == Species::Small;
        match (region, small) {
            (Region::PureSmall, true) | (Region::PureLarge, false) => psi,
            (Region::PureSmall, false) | (Region::PureLarge, true) => 0.0,
            // (A7) solved for ψ_0.
            (Region::UpperFan, true) => pa + (psi - pa + l * x).powi(2) / (4.0 * l * x),
            // (A8)-(A9): ψ = ψ_A - Λ(1 - φ_eye)(ξ - ξ_A) + (ψ_0 - ψ_A)/φ_eye.
            (Region::UpperEye | Region::LowerEye, true) => pa + e * (psi - pa + l * (1.0 - e) * x),
            // (A19) solved for ψ_0.
            (Region::LowerFan, true) => -(pc - psi + l * c).powi(2) / (4.0 * l * c),
            // The same by (6.37): ξ ↦ -ξ, φ ↦ 1 - φ, A ↦ C, C ↦ A.
            (Region::LowerFan, false) => pc + (psi - pc + l * c).powi(2) / (4.0 * l * c),
            (Region::UpperEye | Region::LowerEye, false) => pc + (1.0 - e) * (psi - pc + l * e * c),
            (Region::UpperFan, false) => -(pa - psi + l * x).powi(2) / (4.0 * l * x),
        }
    }

    /// Whether the loop from `(y0, 1/2)` passes through the wave (§7, appendices A and B): a
    /// start in the eye always does; a small-grain start left of A does when its streamline
    /// (6.5) lies outside A's, `ψ_m(y0) > ψ_A`, and a large-grain start right of C when
    /// `ψ_m(y0) > ψ_C`. Bulk loops never do.
    pub fn loop_meets_wave(&self, y0: f64) -> bool {
        match self {
            Tracer::Bulk(_) => false,
            Tracer::Species(Species::Small, w) => y0 > w.xi_a || w.cell.psi_mid(y0) > w.psi_a,
            Tracer::Species(_, w) => y0 < w.xi_c || w.cell.psi_mid(y0) > w.psi_c,
        }
    }

    /// The open interval of starts `y0` on the midline (figure 15): bulk anywhere in the cell,
    /// small where `φ^s(y0, 1/2) > 0` (`0 < y0 < ξ_C`), large where `φ^s(y0, 1/2) < 1`
    /// (`ξ_A < y0 < W`).
    pub fn domain(&self) -> (f64, f64) {
        match self {
            Tracer::Species(Species::Small, w) => (0.0, w.xi_c),
            Tracer::Species(Species::Large, w) => (w.xi_a, w.width),
            _ => (0.0, self.cell().width),
        }
    }

    /// Refuses a start outside [`Tracer::domain`].
    pub fn check_start(&self, y0: f64) -> Result<(), StartError> {
        let species = self.species();
        let (lo, hi) = self.domain();
        if y0.is_finite() && y0 > lo && y0 < hi {
            return Ok(());
        }
        Err(StartError {
            y0,
            species: species.name(),
            rule: match species {
                Species::Bulk => "the cell is (0 < y < W)",
                Species::Small => "φ^s(y0, 1/2) > 0",
                Species::Large => "φ^s(y0, 1/2) < 1",
            },
            lo,
            hi,
        })
    }

    /// `n` evenly spaced starts across the open domain (cell-centred, so no start sits on an
    /// end). A start on a stagnation point (the vortex centre, for bulk grains and for grains of
    /// a pure region there: an odd count of bulk starts puts one on it) has no loop, so it is
    /// moved a quarter of the spacing right, which keeps it inside the domain and between its
    /// neighbours.
    pub fn even_starts(&self, n: usize) -> Vec<f64> {
        let (lo, hi) = self.domain();
        let spacing = (hi - lo) / n as f64;
        (0..n)
            .map(|k| lo + (hi - lo) * (k as f64 + 0.5) / n as f64)
            .map(|y0| {
                if self.at_rest(y0) {
                    y0 + 0.25 * spacing
                } else {
                    y0
                }
            })
            .collect()
    }

    /// Whether a grain at `(y0, 1/2)` is at rest: `v` vanishes on the midline (4.16), so the
    /// test is on `dz/dt` of (7.1)-(7.2), to the same `1e-12` the integrator's run uses.
    pub fn at_rest(&self, y0: f64) -> bool {
        let (_, vz) = self.velocity_centred(None, y0 - 0.5 * self.cell().width, 0.0);
        vz.abs() <= 1e-12 || !vz.is_finite()
    }
}
