//! The exact steady breaking size-segregation wave of §6.4: the small-particle concentration
//! `φ^s(y, z)` in one clockwise vortex cell.
//!
//! The construction works in streamfunction coordinates `(ξ, ψ) = (y, ψ)` (6.2) on two sheets
//! glued along the midline `ψ = ψ_m(ξ)` (6.7). Starting from a point A on the midline, B follows
//! from (6.23), C from (6.26), D from (6.29) and the eye from (6.32). The lower shock (6.31) closes
//! on A for every `ξ_A` (with `a = -ψ_A`, `c = -ψ_C`, `Δ = ξ_C - ξ_A`, (6.26) reads
//! `√c = √(ΛΔ) - √a`), so the wave is a one-parameter family; the mix picks `ξ_A` by requiring the
//! cell mean of `φ^s` to equal the small-particle fraction.

mod geometry;

use crate::flow::{Cell, Sheet};
use crate::roots::{bisect, first_root};
use serde::Serialize;

/// The regions of the wave (figure 12b). Pure regions span both sheets; fans and eye halves
/// belong to one sheet each.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Region {
    PureSmall,
    PureLarge,
    /// The fan centred at A (6.21), `φ ∈ [φ_eye, 1]`.
    UpperFan,
    /// The fan centred at C (6.27), `φ ∈ [0, φ_eye]`.
    LowerFan,
    /// The eye above the midline, between it and the chord (6.33).
    UpperEye,
    /// The eye below the midline, between it and the chord (6.34).
    LowerEye,
}

impl Region {
    /// Every region, the eye's halves apart.
    pub const ALL: [Region; 6] = [
        Region::PureSmall,
        Region::PureLarge,
        Region::UpperFan,
        Region::LowerFan,
        Region::UpperEye,
        Region::LowerEye,
    ];

    /// The pure phases, where `φ` is 0 or 1.
    pub fn is_pure(self) -> bool {
        matches!(self, Region::PureSmall | Region::PureLarge)
    }

    /// The eye's halves, which share one formula (6.32).
    pub fn is_eye(self) -> bool {
        matches!(self, Region::UpperEye | Region::LowerEye)
    }

    /// The region a point of this one lands in when the cell is turned half round its axis,
    /// `(y, z) ↦ (W - y, 1 - z)` ([`Wave::half_turned`]): the pure phases swap, and so do the
    /// sheets.
    pub fn half_turned(self) -> Region {
        match self {
            Region::PureSmall => Region::PureLarge,
            Region::PureLarge => Region::PureSmall,
            Region::UpperFan => Region::LowerFan,
            Region::LowerFan => Region::UpperFan,
            Region::UpperEye => Region::LowerEye,
            Region::LowerEye => Region::UpperEye,
        }
    }

    /// The region's name as the JSON and CSV files spell it.
    pub fn name(self) -> &'static str {
        match self {
            Region::PureSmall => "pure-small",
            Region::PureLarge => "pure-large",
            Region::UpperFan => "upper-fan",
            Region::LowerFan => "lower-fan",
            Region::UpperEye => "upper-eye",
            Region::LowerEye => "lower-eye",
        }
    }
}

/// The curves that bound the regions, each a function `ψ(ξ)` on one sheet over `[xi_start, xi_end]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Boundary {
    /// Lead characteristic of the upper fan, `φ = 1` (6.22).
    LeadAb,
    /// Upper shock (6.25).
    ShockBc,
    /// Upper boundary of the eye (6.33).
    EyeUpper,
    /// Lower boundary of the eye (6.34), equal in `(ξ, ψ)` to (6.33) by (6.36).
    EyeLower,
    /// Lead characteristic of the lower fan, `φ = 0` (6.28).
    LeadCd,
    /// Lower shock (6.31).
    ShockDa,
}

impl Boundary {
    pub const ALL: [Boundary; 6] = [
        Boundary::LeadAb,
        Boundary::ShockBc,
        Boundary::EyeUpper,
        Boundary::EyeLower,
        Boundary::LeadCd,
        Boundary::ShockDa,
    ];

    pub fn sheet(self) -> Sheet {
        match self {
            Boundary::LeadAb | Boundary::ShockBc | Boundary::EyeUpper => Sheet::Upper,
            Boundary::EyeLower | Boundary::LeadCd | Boundary::ShockDa => Sheet::Lower,
        }
    }
}

/// Why no wave could be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WaveError {
    #[error("{field} = {}: {allowed}", crate::number::shown(*.value))]
    Input {
        field: &'static str,
        value: f64,
        allowed: &'static str,
    },
    #[error(
        "no steady wave for lambda = {}, width = {}, small fraction = {}: {why}",
        crate::number::shown(*.lambda), crate::number::shown(*.width), crate::number::shown(*.fraction)
    )]
    NoWave {
        lambda: f64,
        width: f64,
        fraction: f64,
        why: String,
    },
}

/// The exact steady wave: the points A-D of figure 12(b) and the eye concentration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Wave {
    #[serde(skip)]
    pub cell: Cell,
    pub lambda: f64,
    pub width: f64,
    pub small_fraction: f64,
    pub xi_a: f64,
    pub psi_a: f64,
    pub xi_b: f64,
    pub xi_c: f64,
    pub psi_c: f64,
    pub xi_d: f64,
    pub phi_eye: f64,
}

fn check_input(lambda: f64, width: f64, fraction: f64) -> Result<(), WaveError> {
    if !(lambda.is_finite() && lambda > 0.0) {
        return Err(WaveError::Input {
            field: "lambda",
            value: lambda,
            allowed: "must be a finite number > 0",
        });
    }
    if !(width.is_finite() && width > 0.0) {
        return Err(WaveError::Input {
            field: "width",
            value: width,
            allowed: "must be a finite number > 0",
        });
    }
    if !(fraction.is_finite() && fraction > 0.0 && fraction < 1.0) {
        return Err(WaveError::Input {
            field: "small fraction",
            value: fraction,
            allowed: "must lie strictly between 0 and 1 (both species present)",
        });
    }
    Ok(())
}

impl Wave {
    /// Solves for the wave whose cell mean of `φ^s` equals `small_fraction`, to round-off.
    /// Where the family started from A cannot reach the fraction (B of (6.23) leaves the cell
    /// first), the wave is the half turn of the one for `1 - small_fraction` ((6.37) shifted by
    /// `W`), which holds the same physics with the species exchanged.
    pub fn solve(lambda: f64, width: f64, small_fraction: f64) -> Result<Wave, WaveError> {
        check_input(lambda, width, small_fraction)?;
        Wave::solve_from_a(lambda, width, small_fraction).or_else(|e| {
            Wave::solve_from_a(lambda, width, 1.0 - small_fraction)
                .map(|w| Wave {
                    small_fraction,
                    ..w.half_turned()
                })
                .map_err(|_| e)
        })
    }

    /// The cell turned half round the vortex axis, `(y, z) ↦ (W - y, 1 - z)`: it keeps the
    /// vortex and `ψ`, maps A, B, C, D onto C', D', A', B' and `φ` onto `1 - φ` (the mapping
    /// (6.37) shifted by `W`).
    pub fn half_turned(&self) -> Wave {
        let width = self.width;
        Wave {
            small_fraction: 1.0 - self.small_fraction,
            xi_a: width - self.xi_c,
            psi_a: self.psi_c,
            xi_b: width - self.xi_d,
            xi_c: width - self.xi_a,
            psi_c: self.psi_a,
            xi_d: width - self.xi_b,
            phi_eye: 1.0 - self.phi_eye,
            ..*self
        }
    }

    fn solve_from_a(lambda: f64, width: f64, small_fraction: f64) -> Result<Wave, WaveError> {
        let cell = Cell::new(width);
        let no_wave = |why: String| WaveError::NoWave {
            lambda,
            width,
            fraction: small_fraction,
            why,
        };
        // The family exists for ξ_A in (0, ξ_max): find where it stops (B reaching the side wall,
        // or a lead characteristic no longer entering its sheet).
        let valid = |xi_a: f64| Wave::from_xi_a(cell, lambda, xi_a, f64::NAN).is_ok();
        let n = 400;
        let lo = width * 1e-9;
        let mut last_ok = None;
        for k in 1..n {
            let x = width * k as f64 / n as f64;
            if valid(x) {
                last_ok = Some(x);
            } else {
                break;
            }
        }
        let Some(ok) = last_ok else {
            return Err(no_wave(
                "no start A gives a valid wave (point B of (6.23) leaves the cell, or a lead characteristic does not enter its sheet)"
                    .into(),
            ));
        };
        let hi = bisect(
            |x| if valid(x) { -1.0 } else { 1.0 },
            ok,
            (ok + width / n as f64).min(width),
        )
        .unwrap_or(ok);
        let hi = if valid(hi) { hi } else { ok };
        let mass = |xi_a: f64| {
            Wave::from_xi_a(cell, lambda, xi_a, small_fraction)
                .map(|w| w.mass() - small_fraction)
                .unwrap_or(f64::NAN)
        };
        let (m_lo, m_hi) = (mass(lo), mass(hi));
        if !(m_lo <= 0.0 && m_hi >= 0.0) {
            let beyond = Wave::from_xi_a(cell, lambda, hi + width / n as f64, small_fraction)
                .err()
                .map(|e| match e {
                    WaveError::NoWave { why, .. } => why,
                    other => other.to_string(),
                })
                .unwrap_or_else(|| "A reaches the side wall".into());
            // Six significant digits: the lower end may be as small as the fraction asked for.
            let six = |v: f64| crate::number::shown(format!("{v:.5e}").parse().unwrap_or(v));
            return Err(no_wave(format!(
                "the steady waves of this lambda and width hold small fractions in ({}, {}) \
                 only; past that, {beyond}",
                six(m_lo + small_fraction),
                six(m_hi + small_fraction)
            )));
        }
        let xi_a =
            bisect(mass, lo, hi).ok_or_else(|| no_wave("mass equation has no root".into()))?;
        Wave::from_xi_a(cell, lambda, xi_a, small_fraction)
    }

    /// The member of the one-parameter family that starts at `ξ_A`, whatever its mass.
    /// `small_fraction` is only recorded.
    pub fn from_xi_a(
        cell: Cell,
        lambda: f64,
        xi_a: f64,
        small_fraction: f64,
    ) -> Result<Wave, WaveError> {
        let width = cell.width;
        let no_wave = |why: String| WaveError::NoWave {
            lambda,
            width,
            fraction: small_fraction,
            why,
        };
        if !(xi_a > 0.0 && xi_a < width) {
            return Err(no_wave(format!("xi_a = {xi_a} is outside the cell")));
        }
        let psi_a = cell.psi_mid(xi_a);
        let a = -psi_a;
        // (6.23): the lead characteristic meets the surface at B.
        let xi_b = xi_a + a / lambda;
        if xi_b >= width {
            return Err(no_wave(format!(
                "point B of (6.23) at y = {xi_b} lies beyond the side wall y = {width}"
            )));
        }
        // The lead characteristic must rise into the upper sheet from A.
        if lambda <= cell.dpsi_mid(xi_a) {
            return Err(no_wave(
                "the lead characteristic AB (6.22) does not enter the upper sheet".into(),
            ));
        }
        // (6.26): C is the first point past B where the shock (6.25) reaches the midline.
        let shock_gap = |xi: f64| {
            let d = (lambda * (xi - xi_a)).max(0.0).sqrt() - a.sqrt();
            cell.psi_mid(xi) + d * d
        };
        let xi_c = first_root(shock_gap, xi_b, width, (width - xi_b) * 1e-9, 400)
            .ok_or_else(|| no_wave("the upper shock (6.25) never reaches the midline".into()))?;
        if xi_c >= width {
            return Err(no_wave("point C of (6.26) lies on the side wall".into()));
        }
        let psi_c = cell.psi_mid(xi_c);
        if lambda <= -cell.dpsi_mid(xi_c) {
            return Err(no_wave(
                "the lead characteristic CD (6.28) does not enter the lower sheet".into(),
            ));
        }
        // (6.29).
        let xi_d = xi_c + psi_c / lambda;
        // (6.32), in the form (A17) gives it with (6.26), `φ_eye = √a/(√a + √c)`, which keeps
        // the 50:50 value at 1/2 to round-off where the printed form loses digits to cancellation.
        let phi_eye = a.sqrt() / (a.sqrt() + (-psi_c).sqrt());
        Ok(Wave {
            cell,
            lambda,
            width,
            small_fraction,
            xi_a,
            psi_a,
            xi_b,
            xi_c,
            psi_c,
            xi_d,
            phi_eye,
        })
    }

    /// `ψ` of a boundary at `ξ` (its formula continued beyond its own span).
    pub fn boundary_psi(&self, b: Boundary, xi: f64) -> f64 {
        let l = self.lambda;
        match b {
            Boundary::LeadAb => self.psi_a + l * (xi - self.xi_a),
            Boundary::ShockBc => {
                let d = (l * (xi - self.xi_a)).max(0.0);
                self.psi_a - d + 2.0 * (-self.psi_a * d).sqrt()
            }
            Boundary::EyeUpper | Boundary::EyeLower => {
                self.psi_a + (2.0 * self.phi_eye - 1.0) * l * (xi - self.xi_a)
            }
            Boundary::LeadCd => self.psi_c + l * (self.xi_c - xi),
            Boundary::ShockDa => {
                let d = (l * (self.xi_c - xi)).max(0.0);
                self.psi_c - d + 2.0 * (-self.psi_c * d).sqrt()
            }
        }
    }

    /// `dψ/dξ` of a boundary at `ξ`.
    pub fn boundary_slope(&self, b: Boundary, xi: f64) -> f64 {
        let l = self.lambda;
        match b {
            Boundary::LeadAb => l,
            Boundary::ShockBc => -l + (-self.psi_a * l / (xi - self.xi_a)).sqrt(),
            Boundary::EyeUpper | Boundary::EyeLower => (2.0 * self.phi_eye - 1.0) * l,
            Boundary::LeadCd => -l,
            Boundary::ShockDa => l - (-self.psi_c * l / (self.xi_c - xi)).sqrt(),
        }
    }

    /// Height `z_b(y)` of a boundary on its sheet and its slope `dz_b/dy`, through the inverse
    /// map (6.6): with `r = √(1 + 4ψ_b/S)`, `z_b = (1 ± r)/2` and `z_b' = ±(ψ_b' S - ψ_b S')/(r S²)`.
    /// The slope is infinite where the boundary meets the midline (at A and C).
    pub fn boundary_height(&self, b: Boundary, y: f64) -> (f64, f64) {
        let (s, ds) = (self.cell.s(y), self.cell.ds(y));
        let (p, dp) = (self.boundary_psi(b, y), self.boundary_slope(b, y));
        let r = ((s + 4.0 * p) / s).max(0.0).sqrt();
        let dz = (dp * s - p * ds) / (r * s * s);
        match b.sheet() {
            Sheet::Upper => (0.5 * (1.0 + r), dz),
            Sheet::Lower => (0.5 * (1.0 - r), -dz),
        }
    }

    /// The `ξ` span of a boundary: from its end nearer A to the other.
    pub fn boundary_span(&self, b: Boundary) -> (f64, f64) {
        match b {
            Boundary::LeadAb => (self.xi_a, self.xi_b),
            Boundary::ShockBc => (self.xi_b, self.xi_c),
            Boundary::EyeUpper | Boundary::EyeLower => (self.xi_a, self.xi_c),
            Boundary::LeadCd => (self.xi_d, self.xi_c),
            Boundary::ShockDa => (self.xi_a, self.xi_d),
        }
    }

    /// The region holding `(y, z)`. Points exactly on a boundary go to the side nearer the eye.
    pub fn region(&self, y: f64, z: f64) -> Region {
        self.region_at(y, self.cell.psi(y, z), Sheet::of(z))
    }

    /// Whether `(ξ, ψ)` lies on the side of boundary `b` nearer the eye, or on it: the one test
    /// [`Wave::region_at`] places points by.
    pub fn eye_side(&self, b: Boundary, xi: f64, psi: f64) -> bool {
        psi <= self.boundary_psi(b, xi)
    }

    /// The region holding `(ξ, ψ)` on a sheet.
    pub fn region_at(&self, xi: f64, psi: f64, sheet: Sheet) -> Region {
        if xi <= self.xi_a {
            return Region::PureSmall;
        }
        if xi >= self.xi_c {
            return Region::PureLarge;
        }
        match sheet {
            Sheet::Upper => {
                if self.eye_side(Boundary::EyeUpper, xi, psi) {
                    Region::UpperEye
                } else if xi < self.xi_b {
                    if self.eye_side(Boundary::LeadAb, xi, psi) {
                        Region::UpperFan
                    } else {
                        Region::PureSmall
                    }
                } else if self.eye_side(Boundary::ShockBc, xi, psi) {
                    Region::UpperFan
                } else {
                    Region::PureLarge
                }
            }
            Sheet::Lower => {
                if self.eye_side(Boundary::EyeLower, xi, psi) {
                    Region::LowerEye
                } else if xi > self.xi_d {
                    if self.eye_side(Boundary::LeadCd, xi, psi) {
                        Region::LowerFan
                    } else {
                        Region::PureLarge
                    }
                } else if self.eye_side(Boundary::ShockDa, xi, psi) {
                    Region::LowerFan
                } else {
                    Region::PureSmall
                }
            }
        }
    }

    /// The concentration formula of `region` at `(ξ, ψ)`, continued smoothly beyond the region.
    #[inline]
    pub fn phi_in(&self, region: Region, xi: f64, psi: f64) -> f64 {
        match region {
            Region::PureSmall => 1.0,
            Region::PureLarge => 0.0,
            Region::UpperEye | Region::LowerEye => self.phi_eye,
            // (6.21)
            Region::UpperFan => 0.5 * (1.0 + (psi - self.psi_a) / (self.lambda * (xi - self.xi_a))),
            // (6.27)
            Region::LowerFan => 0.5 * (1.0 + (self.psi_c - psi) / (self.lambda * (self.xi_c - xi))),
        }
    }

    /// `φ^s(y, z)`.
    pub fn phi(&self, y: f64, z: f64) -> f64 {
        let psi = self.cell.psi(y, z);
        self.phi_in(self.region_at(y, psi, Sheet::of(z)), y, psi)
    }

    /// `∫_0^1 φ^s(ξ, z) dz`, exactly: within each region `φ` is constant or linear in `ψ`, and
    /// `ψ` is quadratic in `z` (6.5), so each piece is a polynomial in its end heights.
    pub fn column_mass(&self, xi: f64) -> f64 {
        if xi <= self.xi_a {
            return 1.0;
        }
        if xi >= self.xi_c {
            return 0.0;
        }
        let cell = &self.cell;
        let s = cell.s(xi);
        let chord = self.boundary_psi(Boundary::EyeUpper, xi).min(0.0);
        // With u = z - 1/2, ψ = s(u² - 1/4): each fan integrand is `α + β s u²`.
        let u = |psi: f64, sheet: Sheet| cell.z_of(xi, psi, sheet) - 0.5;
        let u_eye_top = u(chord, Sheet::Upper);
        let u_eye_bot = u(chord, Sheet::Lower);
        let (top_psi, top_pure) = if xi < self.xi_b {
            (self.boundary_psi(Boundary::LeadAb, xi), 1.0)
        } else {
            (self.boundary_psi(Boundary::ShockBc, xi), 0.0)
        };
        let (bot_psi, bot_pure) = if xi > self.xi_d {
            (self.boundary_psi(Boundary::LeadCd, xi), 0.0)
        } else {
            (self.boundary_psi(Boundary::ShockDa, xi), 1.0)
        };
        let u_fan_top = u(top_psi.clamp(chord, 0.0), Sheet::Upper);
        let u_fan_bot = u(bot_psi.clamp(chord, 0.0), Sheet::Lower);
        let cube = |u2: f64, u1: f64| (u2 * u2 * u2 - u1 * u1 * u1) / 3.0;
        // Upper fan (6.21): φ = 1/2 + (ψ - ψ_A)/(2Λδ), ψ - ψ_A = s u² + (s_A - s)/4.
        let da = 2.0 * self.lambda * (xi - self.xi_a);
        let s_a = -4.0 * self.psi_a;
        let upper_fan = (0.5 + 0.25 * (s_a - s) / da) * (u_fan_top - u_eye_top)
            + s / da * cube(u_fan_top, u_eye_top);
        // Lower fan (6.27): φ = 1/2 + (ψ_C - ψ)/(2Λδ), ψ_C - ψ = (s - s_C)/4 - s u².
        let dc = 2.0 * self.lambda * (self.xi_c - xi);
        let s_c = -4.0 * self.psi_c;
        let lower_fan = (0.5 + 0.25 * (s - s_c) / dc) * (u_eye_bot - u_fan_bot)
            - s / dc * cube(u_eye_bot, u_fan_bot);
        let eye = self.phi_eye * (u_eye_top - u_eye_bot);
        top_pure * (0.5 - u_fan_top) + upper_fan + eye + lower_fan + bot_pure * (u_fan_bot + 0.5)
    }

    /// The cell mean of `φ^s`: the `ξ`-integral of [`Wave::column_mass`], by tanh-sinh
    /// quadrature on each stretch between A, B, D and C, where the integrand is smooth inside and
    /// has at worst square-root ends.
    pub fn mass(&self) -> f64 {
        let f = |x: f64| self.column_mass(x);
        let pieces = [
            (self.xi_a, self.xi_b),
            (self.xi_b, self.xi_d),
            (self.xi_d, self.xi_c),
        ];
        let wave_part: f64 = pieces
            .iter()
            .map(|&(a, b)| quadrature::double_exponential::integrate(f, a, b, 1e-15).integral)
            .sum();
        (self.xi_a + wave_part) / self.width
    }
}
