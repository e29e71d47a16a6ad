//! The Eulerian side of the mixing measures: integrals of the exact field `φ^s` of §6.4 over
//! the cell, by region, and the species fluxes through the midline.
//!
//! Inside one column `ξ` every region is a band of heights whose ends are closed-form (the
//! inverse map (6.6) of its boundary curves), `φ` is constant or, in a fan, linear in `ψ`
//! ((6.21), (6.27)) and so quadratic in `u = z - 1/2` (6.5), and the Bagnold speed (7.4) is
//! `1 - r^{3/2}` with `r = 1 - z`. So every column integral is exact (polynomials and powers
//! `r^{k+5/2}`), and only the `ξ`-integral is numerical: tanh-sinh between A, B, D and C, where
//! the column integrals are smooth inside and have square-root ends.

use super::{RegionKey, Regional};
use crate::flow::{Cell, Sheet};
use crate::tracer::Species;
use crate::wave::{Boundary, Region, Wave};
use serde::Serialize;

/// The column integrals of one band: `[∫ dz, ∫ φ dz, ∫ φ² dz, ∫ u dz, ∫ φ u dz]`.
type Moments = [f64; 5];

const AREA: usize = 0;
const SMALL: usize = 1;
const SMALL2: usize = 2;
const SPEED: usize = 3;
const SMALL_SPEED: usize = 4;

/// `∫ P(u) du` and `∫ P(u) r^{3/2} du` (with `r = 1/2 - u`) over `[u1, u2]`, for `P` given by
/// its coefficients in powers of `u` (degree at most 4).
fn poly_moments(p: &[f64], u1: f64, u2: f64) -> (f64, f64) {
    let plain: f64 = p
        .iter()
        .enumerate()
        .map(|(k, c)| c * (u2.powi(k as i32 + 1) - u1.powi(k as i32 + 1)) / (k as f64 + 1.0))
        .sum();
    // u^k = (1/2 - r)^k = Σ_j C(k, j) (1/2)^{k-j} (-r)^j, and ∫ r^{j+3/2} dr = r^{j+5/2}/(j+5/2);
    // du = -dr, so the integral runs from r(u1) down to r(u2).
    let (r1, r2) = ((0.5 - u1).max(0.0), (0.5 - u2).max(0.0));
    let mut weighted = 0.0;
    for (k, c) in p.iter().enumerate() {
        let mut binom = 1.0;
        for j in 0..=k {
            if j > 0 {
                binom *= (k + 1 - j) as f64 / j as f64;
            }
            let coef = binom * 0.5f64.powi((k - j) as i32) * if j % 2 == 1 { -1.0 } else { 1.0 };
            let e = j as f64 + 2.5;
            weighted += c * coef * (r1.powf(e) - r2.powf(e)) / e;
        }
    }
    (plain, weighted)
}

/// The moments of a band `[u1, u2]` where `φ = p0 + p2 u²`.
fn band(p0: f64, p2: f64, u1: f64, u2: f64) -> Moments {
    if u2 <= u1 {
        return [0.0; 5];
    }
    let one = poly_moments(&[1.0], u1, u2);
    let phi = poly_moments(&[p0, 0.0, p2], u1, u2);
    let phi2 = poly_moments(&[p0 * p0, 0.0, 2.0 * p0 * p2, 0.0, p2 * p2], u1, u2);
    // (7.4): u = 1 - r^{3/2}.
    [one.0, phi.0, phi2.0, one.0 - one.1, phi.0 - phi.1]
}

/// The bands of column `ξ`, each with its region and sheet.
fn column(wave: &Wave, xi: f64) -> Vec<(Region, Sheet, Moments)> {
    let (upper, lower) = (Sheet::Upper, Sheet::Lower);
    if xi <= wave.xi_a || xi >= wave.xi_c {
        let (region, phi) = if xi <= wave.xi_a {
            (Region::PureSmall, 1.0)
        } else {
            (Region::PureLarge, 0.0)
        };
        return vec![
            (region, upper, band(phi, 0.0, 0.0, 0.5)),
            (region, lower, band(phi, 0.0, -0.5, 0.0)),
        ];
    }
    let cell = &wave.cell;
    let s = cell.s(xi);
    let u = |psi: f64, sheet: Sheet| cell.z_of(xi, psi, sheet) - 0.5;
    let chord = wave.boundary_psi(Boundary::EyeUpper, xi).min(0.0);
    let (top, top_region) = if xi < wave.xi_b {
        (wave.boundary_psi(Boundary::LeadAb, xi), Region::PureSmall)
    } else {
        (wave.boundary_psi(Boundary::ShockBc, xi), Region::PureLarge)
    };
    let (bottom, bottom_region) = if xi > wave.xi_d {
        (wave.boundary_psi(Boundary::LeadCd, xi), Region::PureLarge)
    } else {
        (wave.boundary_psi(Boundary::ShockDa, xi), Region::PureSmall)
    };
    let (eye_top, eye_bottom) = (u(chord, upper), u(chord, lower));
    let fan_top = u(top.clamp(chord, 0.0), upper);
    let fan_bottom = u(bottom.clamp(chord, 0.0), lower);
    let pure_phi = |r: Region| if r == Region::PureSmall { 1.0 } else { 0.0 };
    // (6.21): φ = 1/2 + (ψ - ψ_A)/(2Λ(ξ - ξ_A)) with ψ - ψ_A = s u² + (s_A - s)/4.
    let da = 2.0 * wave.lambda * (xi - wave.xi_a);
    let s_a = -4.0 * wave.psi_a;
    // (6.27): φ = 1/2 + (ψ_C - ψ)/(2Λ(ξ_C - ξ)) with ψ_C - ψ = (s - s_C)/4 - s u².
    let dc = 2.0 * wave.lambda * (wave.xi_c - xi);
    let s_c = -4.0 * wave.psi_c;
    vec![
        (
            top_region,
            upper,
            band(pure_phi(top_region), 0.0, fan_top, 0.5),
        ),
        (
            Region::UpperFan,
            upper,
            band(0.5 + 0.25 * (s_a - s) / da, s / da, eye_top, fan_top),
        ),
        (
            Region::UpperEye,
            upper,
            band(wave.phi_eye, 0.0, 0.0, eye_top),
        ),
        (
            Region::LowerEye,
            lower,
            band(wave.phi_eye, 0.0, eye_bottom, 0.0),
        ),
        (
            Region::LowerFan,
            lower,
            band(0.5 + 0.25 * (s - s_c) / dc, -s / dc, fan_bottom, eye_bottom),
        ),
        (
            bottom_region,
            lower,
            band(pure_phi(bottom_region), 0.0, -0.5, fan_bottom),
        ),
    ]
}

/// The integrals of the five moments over each region key (regions and halves).
#[derive(Debug, Clone, Copy, Default)]
struct CellMoments {
    by_key: [Moments; RegionKey::COUNT],
    /// The sum of the quadrature's error estimates over all integrals.
    error: f64,
}

fn add(into: &mut [Moments; RegionKey::COUNT], region: Region, sheet: Sheet, m: &Moments, w: f64) {
    for key in [RegionKey::of_region(region), RegionKey::of_sheet(sheet)] {
        for (a, b) in into[key as usize].iter_mut().zip(m) {
            *a += w * b;
        }
    }
}

/// `∫` over the cell of every moment by region, to about `tol` of the cell's area.
fn cell_moments(wave: &Wave, tol: f64) -> CellMoments {
    let mut out = CellMoments::default();
    // Pure columns outside [ξ_A, ξ_C] are the same at every ξ.
    for (from, to, at) in [
        (0.0, wave.xi_a, 0.5 * wave.xi_a),
        (wave.xi_c, wave.width, 0.5 * (wave.xi_c + wave.width)),
    ] {
        for (region, sheet, m) in column(wave, at) {
            add(&mut out.by_key, region, sheet, &m, to - from);
        }
    }
    let stretches = [
        (wave.xi_a, wave.xi_b),
        (wave.xi_b, wave.xi_d),
        (wave.xi_d, wave.xi_c),
    ];
    // One quadrature per region, moment and stretch, sharing each column's moments (the
    // quadratures of a stretch mostly ask for the same abscissae).
    for &(a, b) in &stretches {
        let memo: std::cell::RefCell<std::collections::HashMap<u64, [Moments; RegionKey::COUNT]>> =
            Default::default();
        let moments = |xi: f64| {
            if let Some(m) = memo.borrow().get(&xi.to_bits()) {
                return *m;
            }
            let mut acc = [[0.0; 5]; RegionKey::COUNT];
            for (region, sheet, m) in column(wave, xi) {
                add(&mut acc, region, sheet, &m, 1.0);
            }
            memo.borrow_mut().insert(xi.to_bits(), acc);
            acc
        };
        for key in RegionKey::ALL {
            for k in 0..5 {
                let f = |xi: f64| moments(xi)[key as usize][k];
                let o = quadrature::double_exponential::integrate(f, a, b, tol * wave.width);
                out.by_key[key as usize][k] += o.integral;
                out.error += o.error_estimate;
            }
        }
    }
    out
}

/// What a region holds: its area and its small and large mass (`∫ φ^s dA`, `∫ (1 - φ^s) dA`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RegionContent {
    pub area: f64,
    pub small_mass: f64,
    pub large_mass: f64,
}

/// The field's own measures of segregation (no paths involved).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FieldMeasures {
    /// Danckwerts' intensity of segregation `∫ (φ - f)² dA / (W f (1 - f))`: 1 when the species
    /// are wholly apart, 0 when mixed evenly; `f` is the cell mean of `φ^s`.
    pub intensity_of_segregation: f64,
    /// The share of the free surface `z = 1` covered by small grains, `∫ φ^s(y, 1) dy / W`.
    pub surface_small_fraction: f64,
    /// The same for the base `z = 0`.
    pub base_small_fraction: f64,
    /// The cell mean of `φ^s`, recomputed.
    pub mean_small_fraction: f64,
    pub regions: Regional<RegionContent>,
    /// The sum of the quadrature's error estimates, relative to the cell's area.
    pub error_estimate: f64,
}

/// The Eulerian side of one species: its area and speed over the cell and its mass by region.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpeciesField {
    /// `A_c = ∫ c dA`.
    pub area: f64,
    /// `∫ c u dA`.
    pub downslope_flux: f64,
    /// `ū_c = ∫ c u dA / A_c`.
    pub mean_downslope_speed: f64,
    /// `∫_R c dA` for every region and both halves.
    pub region_mass: Regional<f64>,
    /// The one-way flux through the midline, `Q_c = ½ ∫ c |w_c| dy` at `z = 1/2`.
    pub flux: f64,
    /// `τ_c = A_c / Q_c`, the mean time a grain takes to come round (Kac's lemma).
    pub mean_recirculation_time: f64,
}

/// Everything the field gives, for the field and each species.
pub struct Eulerian {
    pub field: FieldMeasures,
    /// `ū_s` and `ū_l`, whichever species were asked for.
    pub small_speed: f64,
    pub large_speed: f64,
    pub species: Vec<(Species, SpeciesField)>,
}

/// The field measures and each species' Eulerian side, to about `tol` relative.
pub fn eulerian(wave: &Wave, species: &[Species], tol: f64) -> Eulerian {
    let m = cell_moments(wave, tol);
    let get = |key: RegionKey, k: usize| m.by_key[key as usize][k];
    let regions = Regional::from_fn(|key| RegionContent {
        area: get(key, AREA),
        small_mass: get(key, SMALL),
        large_mass: get(key, AREA) - get(key, SMALL),
    });
    let total = |k: usize| get(RegionKey::Upper, k) + get(RegionKey::Lower, k);
    let width = wave.width;
    let f = total(SMALL) / width;
    let intensity = (total(SMALL2) / width - f * f) / (f * (1.0 - f));
    let edge = |z: f64| line_mean(wave, z);
    let field = FieldMeasures {
        intensity_of_segregation: intensity,
        surface_small_fraction: edge(1.0),
        base_small_fraction: edge(0.0),
        mean_small_fraction: f,
        regions,
        error_estimate: m.error / width,
    };
    let species = species
        .iter()
        .map(|&sp| {
            let (mass, speed): (Box<dyn Fn(RegionKey) -> f64>, f64) = match sp {
                Species::Bulk => (Box::new(|k| get(k, AREA)), total(SPEED)),
                Species::Small => (Box::new(|k| get(k, SMALL)), total(SMALL_SPEED)),
                Species::Large => (
                    Box::new(|k| get(k, AREA) - get(k, SMALL)),
                    total(SPEED) - total(SMALL_SPEED),
                ),
            };
            let area = mass(RegionKey::Upper) + mass(RegionKey::Lower);
            let flux = midline_flux(sp, Some(wave), &wave.cell);
            (
                sp,
                SpeciesField {
                    area,
                    downslope_flux: speed,
                    mean_downslope_speed: speed / area,
                    region_mass: Regional::from_fn(&mass),
                    flux,
                    mean_recirculation_time: area / flux,
                },
            )
        })
        .collect();
    let small_area = total(SMALL);
    Eulerian {
        field,
        small_speed: total(SMALL_SPEED) / small_area,
        large_speed: (total(SPEED) - total(SMALL_SPEED)) / (total(AREA) - small_area),
        species,
    }
}

/// The mean over `0 <= y <= W` of `φ^s` along the level `z`. The wave's boundaries meet the
/// free surface only at B (6.23) and the base only at D (6.29), so along either the region is
/// the same between the points 0, A, B, D, C, W, and each stretch counts with `φ^s` at its middle.
fn line_mean(wave: &Wave, z: f64) -> f64 {
    let mut cuts = [0.0, wave.xi_a, wave.xi_b, wave.xi_d, wave.xi_c, wave.width];
    cuts.sort_by(f64::total_cmp);
    let sum: f64 = cuts
        .windows(2)
        .map(|p| (p[1] - p[0]) * wave.phi(0.5 * (p[0] + p[1]), z))
        .sum();
    sum / wave.width
}

/// On the midline, a species' concentration and vertical velocity (7.2) at `y`:
/// `(c, w_c)` with `c = 1, φ^s, 1 - φ^s` and `w_c = w, w - Λ(1 - φ^s), w + Λφ^s`.
pub fn midline_state(species: Species, wave: Option<&Wave>, cell: &Cell, y: f64) -> (f64, f64) {
    let w = 0.25 * cell.ds(y);
    let Some(wave) = wave else {
        return (1.0, w);
    };
    let phi = if y <= wave.xi_a {
        1.0
    } else if y >= wave.xi_c {
        0.0
    } else {
        wave.phi_eye
    };
    match species {
        Species::Bulk => (1.0, w),
        Species::Small => (phi, w - wave.lambda * (1.0 - phi)),
        Species::Large => (1.0 - phi, w + wave.lambda * phi),
    }
}

/// The points of the midline where a species' flux `c w_c` changes formula or sign: the walls,
/// A and C, and the zero of `w_c` in each stretch (by (4.17) on the midline,
/// `w = (π/4W) cos(πy/W)`, so each zero is an `acos`).
pub fn midline_cuts(species: Species, wave: Option<&Wave>, cell: &Cell) -> Vec<f64> {
    let width = cell.width;
    let k = std::f64::consts::PI / width;
    // w_c = (k/4) cos(ky) + shift: zero where cos(ky) = -4 shift/k.
    let zero_of = |shift: f64, lo: f64, hi: f64| {
        let c = -4.0 * shift / k;
        let y = c.acos() / k;
        (c.abs() < 1.0 && y > lo && y < hi).then_some(y)
    };
    let mut cuts = vec![0.0, width];
    match wave {
        None => cuts.extend(zero_of(0.0, 0.0, width)),
        Some(w) => {
            let eye_shift = match species {
                Species::Bulk => 0.0,
                Species::Small => -w.lambda * (1.0 - w.phi_eye),
                Species::Large => w.lambda * w.phi_eye,
            };
            cuts.extend([w.xi_a, w.xi_c]);
            cuts.extend(zero_of(0.0, 0.0, w.xi_a));
            cuts.extend(zero_of(0.0, w.xi_c, width));
            cuts.extend(zero_of(eye_shift, w.xi_a, w.xi_c));
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts
}

/// `Q_c = ½ ∫_0^W c |w_c| dy` on the midline, in closed form: between the cuts of
/// [`midline_cuts`] `c` is constant and `∫ w_c dy = sin(πy/W)/4 + shift·y`.
pub fn midline_flux(species: Species, wave: Option<&Wave>, cell: &Cell) -> f64 {
    let cuts = midline_cuts(species, wave, cell);
    let mut total = 0.0;
    for p in cuts.windows(2) {
        let (a, b) = (p[0], p[1]);
        let mid = 0.5 * (a + b);
        let (c, w_mid) = midline_state(species, wave, cell, mid);
        let shift = w_mid - 0.25 * cell.ds(mid);
        let integral = 0.25 * (cell.s(b) - cell.s(a)) + shift * (b - a);
        total += c * integral.abs();
    }
    0.5 * total
}
