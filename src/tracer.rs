//! Tracer velocities (7.1)-(7.2) and (7.4): bulk `(v, w)`, small `(v, w - Λ(1-φ^s))`, large
//! `(v, w + Λφ^s)`, and `dx/dt = u(z)` when a path needs `x`.
//!
//! A bulk-only problem carries just the cell and never builds the wave.

use crate::flow::{Cell, Sheet, bagnold};
use crate::wave::{Boundary, Region, Wave};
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

/// What a tracer of one species moves through.
#[derive(Debug, Clone, Copy)]
pub enum Field {
    /// Bulk tracers: the vortex alone.
    Bulk(Cell),
    /// Small or large tracers through the exact wave.
    Species(Species, Wave),
}

/// Which event function locates a crossing; see [`Field::event`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventForm {
    Height,
    Stream,
}

/// Which end of a step a crossing is located from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    Before,
    After,
}

/// A boundary a tracer crosses where its velocity changes formula (or the loop ends).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Crossing {
    Midline,
    Wave(Boundary),
}

impl Field {
    pub fn new(species: Species, wave: Option<Wave>, cell: Cell) -> Field {
        match (species, wave) {
            (Species::Bulk, _) | (_, None) => Field::Bulk(cell),
            (s, Some(w)) => Field::Species(s, w),
        }
    }

    pub fn cell(&self) -> Cell {
        match self {
            Field::Bulk(c) => *c,
            Field::Species(_, w) => w.cell,
        }
    }

    pub fn species(&self) -> Species {
        match self {
            Field::Bulk(_) => Species::Bulk,
            Field::Species(s, _) => *s,
        }
    }

    pub fn wave(&self) -> Option<&Wave> {
        match self {
            Field::Bulk(_) => None,
            Field::Species(_, w) => Some(w),
        }
    }

    /// The region and sheet of `(y, z)`; bulk tracers live in one region.
    #[inline]
    pub fn place(&self, y: f64, z: f64) -> Place {
        self.place_centred(y - 0.5 * self.cell().width, z - 0.5)
    }

    /// `(dη/dt, dζ/dt)` in coordinates centred on the vortex, `η = y - W/2`, `ζ = z - 1/2`, with
    /// the formula of `frozen` (continued) or, for `None`, of the true region. Near the centre
    /// the velocity is then computed without cancellation (`s = cos(πη/W)`, `z(1-z) = 1/4 - ζ²`),
    /// and the integrators' tolerances act relative to a loop's own size.
    #[inline]
    pub fn velocity_centred(&self, frozen: Option<Region>, eta: f64, zeta: f64) -> (f64, f64) {
        let cell = self.cell();
        let k = std::f64::consts::PI / cell.width;
        let (sn, cs) = (k * eta).sin_cos();
        let (s, ds) = (cs, -k * sn);
        let q = 0.25 - zeta * zeta;
        // (4.16), (4.17)
        let v = 2.0 * zeta * s;
        let w = ds * q;
        match self {
            Field::Bulk(_) => (v, w),
            Field::Species(sp, wave) => {
                let y = 0.5 * cell.width + eta;
                let psi = -s * q;
                let region = frozen.unwrap_or_else(|| self.place_centred(eta, zeta).region);
                let phi = wave.phi_in(region, y, psi);
                // Continuing a fan formula far past its region can leave [0, 1] or divide by 0
                // at a fan centre; the clamp keeps the continuation finite where a rejected
                // trial step might probe it, and changes nothing inside the region.
                let phi = if phi.is_finite() {
                    phi.clamp(0.0, 1.0)
                } else {
                    wave.phi(y, 0.5 + zeta)
                };
                // (7.2)
                match sp {
                    Species::Small => (v, w - wave.lambda * (1.0 - phi)),
                    _ => (v, w + wave.lambda * phi),
                }
            }
        }
    }

    /// The place of a centred point.
    #[inline]
    pub fn place_centred(&self, eta: f64, zeta: f64) -> Place {
        let sheet = if zeta >= 0.0 {
            Sheet::Upper
        } else {
            Sheet::Lower
        };
        let region = match self {
            Field::Bulk(_) => Region::PureSmall,
            Field::Species(_, w) => {
                let y = 0.5 * w.width + eta;
                let k = std::f64::consts::PI / w.width;
                w.region_at(y, -(k * eta).cos() * (0.25 - zeta * zeta), sheet)
            }
        };
        Place { region, sheet }
    }

    /// [`Field::event`] at a centred point; the midline is exactly `ζ`.
    #[inline]
    pub fn event_centred(
        &self,
        c: Crossing,
        form: EventForm,
        eta: f64,
        zeta: f64,
    ) -> (f64, (f64, f64)) {
        match c {
            Crossing::Midline => (zeta, (0.0, 1.0)),
            _ => self.event(c, form, 0.5 * self.cell().width + eta, 0.5 + zeta),
        }
    }

    /// `(dy/dt, dz/dt)` at `(y, z)` with the true, discontinuous field.
    #[inline]
    pub fn velocity(&self, y: f64, z: f64) -> (f64, f64) {
        self.velocity_centred(None, y - 0.5 * self.cell().width, z - 0.5)
    }

    /// Downslope velocity (7.4).
    #[inline]
    pub fn downslope(&self, z: f64) -> f64 {
        bagnold(z)
    }

    /// The boundary between two places, when they are neighbours across exactly one curve.
    pub fn crossing(&self, from: Place, to: Place) -> Option<Crossing> {
        use Region::*;
        if from.sheet != to.sheet {
            let same = from.region == to.region
                || matches!(
                    (from.region, to.region),
                    (UpperEye, LowerEye) | (LowerEye, UpperEye)
                );
            return same.then_some(Crossing::Midline);
        }
        let pair = |a: Region, b: Region| {
            (from.region == a && to.region == b) || (from.region == b && to.region == a)
        };
        let b = match from.sheet {
            Sheet::Upper if pair(PureSmall, UpperFan) => Boundary::LeadAb,
            Sheet::Upper if pair(UpperFan, PureLarge) => Boundary::ShockBc,
            Sheet::Upper if pair(UpperFan, UpperEye) => Boundary::EyeUpper,
            Sheet::Lower if pair(LowerFan, PureLarge) => Boundary::LeadCd,
            Sheet::Lower if pair(LowerFan, PureSmall) => Boundary::ShockDa,
            Sheet::Lower if pair(LowerFan, LowerEye) => Boundary::EyeLower,
            _ => return None,
        };
        Some(Crossing::Wave(b))
    }

    /// The event function of a crossing and its gradient. The midline is `z - 1/2`. A wave
    /// boundary `b` has two forms, both zero exactly on it:
    /// - [`EventForm::Height`], `z - z_b(y)` with the height from §6.4 through (6.6): a good
    ///   independent variable, since paths cross the curves at a finite angle, but real only
    ///   where the curve's formula stays on its sheet;
    /// - [`EventForm::Stream`], `ψ - ψ_b(y)`: defined everywhere, but its rate along a path is
    ///   proportional to `v`, which vanishes at the midline.
    #[inline]
    pub fn event(&self, c: Crossing, form: EventForm, y: f64, z: f64) -> (f64, (f64, f64)) {
        match c {
            Crossing::Midline => (z - 0.5, (0.0, 1.0)),
            Crossing::Wave(b) => {
                let wave = self.wave().expect("wave boundaries need a wave");
                match form {
                    EventForm::Height => {
                        let (zb, dzb) = wave.boundary_height(b, y);
                        (z - zb, (-dzb, 1.0))
                    }
                    EventForm::Stream => {
                        let cell = self.cell();
                        let (py, pz) = cell.grad_psi(y, z);
                        (
                            cell.psi(y, z) - wave.boundary_psi(b, y),
                            (py - wave.boundary_slope(b, y), pz),
                        )
                    }
                }
            }
        }
    }

    /// How to locate crossing `c` on a step from `y_before` to `y_after`: from which end, and with
    /// which form of the event function. The height form is preferred wherever the curve's
    /// formula is real (`1 + 4ψ_b/S > 0`) at the starting end; it always is at the crossing
    /// itself. Starting before the crossing is preferred to starting after it. Only when neither
    /// end will do is the streamfunction form used. (A path that starts on the midline left of A
    /// has `v = 0` and AB's continued formula below the midline there: it is located backwards
    /// from the state after the crossing.)
    pub fn locate_plan(&self, c: Crossing, y_before: f64, y_after: f64) -> (End, EventForm) {
        match (c, self.wave()) {
            (Crossing::Wave(b), Some(wave)) => {
                let real = |y: f64| {
                    let s = self.cell().s(y);
                    s > 0.0 && s + 4.0 * wave.boundary_psi(b, y) > 0.0
                };
                if real(y_before) {
                    (End::Before, EventForm::Height)
                } else if real(y_after) {
                    (End::After, EventForm::Height)
                } else {
                    (End::Before, EventForm::Stream)
                }
            }
            _ => (End::Before, EventForm::Height),
        }
    }

    /// Does the velocity formula change across this boundary? Eye halves and pure regions share
    /// theirs across the midline.
    pub fn changes_formula(from: Place, to: Place) -> bool {
        let same = from.region == to.region
            || matches!(
                (from.region, to.region),
                (Region::UpperEye, Region::LowerEye) | (Region::LowerEye, Region::UpperEye)
            );
        !same
    }
}
