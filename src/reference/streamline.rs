//! Bulk loops: the streamlines (A3), whole or cut at the boundaries of the wave's regions.

use super::spans::{Frame, Span, pure_span, turning_span};
use super::{ExactLoop, Piece, ReferenceError, piece};
use crate::flow::{Cell, Sheet};
use crate::tracer::Species;
use crate::wave::Wave;

pub(super) fn bulk_loop(cell: &Cell, species: Species, y0: f64) -> ExactLoop {
    let w = cell.width;
    let half = (0.5 * w - y0).abs();
    let (left, right) = if y0 < 0.5 * w {
        (y0, w - y0)
    } else {
        (w - y0, y0)
    };
    let psi0 = cell.psi_mid(y0);
    // Each sheet's half of the streamline is two turning-point pieces meeting at the centre,
    // mirror images about `W/2` ([`pure_span`]), so the left one is taken twice. The time on
    // each sheet is half the closed-form period (the streamline is symmetric about the
    // midline); the quadrature gives the downslope advance.
    let half_span = |sheet| {
        let quarter = turning_span(cell, Frame::Cell, sheet, left, 0.0, 1.0, half);
        let span = quarter + quarter;
        let period = bulk_period(cell, y0);
        Span {
            time: 0.5 * period,
            time_error: BULK_PERIOD_ULPS * f64::EPSILON * period,
            // The closed form has no crossings to round.
            rounding: 0.0,
            ..span
        }
    };
    let pieces = vec![
        piece(
            "streamline-upper",
            Sheet::Upper,
            (left, right),
            (psi0, psi0),
            half_span(Sheet::Upper),
        ),
        piece(
            "streamline-lower",
            Sheet::Lower,
            (right, left),
            (psi0, psi0),
            half_span(Sheet::Lower),
        ),
    ];
    ExactLoop {
        species,
        y0,
        pure_start: y0,
        period: pieces.iter().map(|p| p.time).sum(),
        drift: pieces.iter().map(|p| p.x).sum::<f64>() / pieces.iter().map(|p| p.time).sum::<f64>(),
        crossings: None,
        pieces,
    }
}

/// Rounding ulps of [`bulk_period`]: a few operations and an AGM that converges
/// quadratically, each correct to an ulp (against 40-digit arithmetic it was within 4).
pub const BULK_PERIOD_ULPS: f64 = 16.0;

/// The period of the bulk streamline through `(y0, 1/2)` (A3), in closed form. Along
/// `ψ = -s0/4` (`s0 = sin(πy0/W)`), `|v| = √(s² - s0 s)`, and with `S = sin(πξ/W)` the period
/// `2∫dξ/|v|` is `(4W/π)∫_{s0}^{1} dS/√((1-S)(1+S)S(S-s0))`, a complete elliptic integral:
/// `T = 8W/(π√(1+s0)) K(m)`, `m = (1-s0)/(1+s0)` (Gradshteyn and Ryzhik 3.147.4), and
/// `K(m) = π/(2 AGM(1, √(1-m)))`. `1 - m = 2s0/(1+s0)` is formed without cancellation, so the
/// period keeps its digits next to the walls, where it grows like `(4W/π) ln(8/s0)` and a
/// quadrature of the log-singular integrand does not (it was seen 1.4e-6 off 1e-12 from the
/// wall). At the centre it is `2√2 W`.
pub fn bulk_period(cell: &Cell, y0: f64) -> f64 {
    let s0 = cell.s(y0);
    let (mut a, mut b) = (1.0_f64, (2.0 * s0 / (1.0 + s0)).sqrt());
    // Quadratic convergence from `b >= 1e-160` takes under 12 rounds; the cap only guards
    // against rounding that never settles.
    for _ in 0..64 {
        if (a - b).abs() <= 2.0 * f64::EPSILON * a {
            break;
        }
        (a, b) = (0.5 * (a + b), (a * b).sqrt());
    }
    let agm = 0.5 * (a + b);
    4.0 * cell.width / ((1.0 + s0).sqrt() * agm)
}

/// The bulk loop through `(y0, 1/2)`, the streamline `ψ = ψ_m(y0)` (A3), cut where it crosses
/// the boundaries of `wave`'s regions, each piece with the region it runs through. The crossings
/// are closed-form: a streamline is `ψ = ψ0` in `(ξ, ψ)`, the lead characteristics (6.22),
/// (6.28) and the eye chord (6.33) are straight lines, and the shocks (6.25), (6.31) read
/// `ψ = -(√(Λ|ξ - ξ_0|) - √(-ψ_0))²` about A and C. The time of a piece is the streamline's time
/// from its left turning point to each end, so the pieces add up to the period of
/// [`super::exact_loop`] to rounding.
pub fn streamline_by_region(
    wave: &Wave,
    y0: f64,
) -> Result<Vec<(Option<crate::wave::Region>, Piece)>, ReferenceError> {
    let cell = wave.cell;
    let w = cell.width;
    if !(y0 > 0.0 && y0 < w) || (y0 - 0.5 * w).abs() <= 1e-12 * w {
        return Err(ReferenceError::NoLoop(y0));
    }
    let (left, right) = if y0 < 0.5 * w {
        (y0, w - y0)
    } else {
        (w - y0, y0)
    };
    let psi0 = cell.psi_mid(y0);
    let l = wave.lambda;
    let (a, c) = (-wave.psi_a, -wave.psi_c);
    let root = |x: f64| (-psi0).max(0.0).sqrt() + x.sqrt();
    let chord_slope = (2.0 * wave.phi_eye - 1.0) * l;
    let mut out = Vec::new();
    for sheet in [Sheet::Upper, Sheet::Lower] {
        let mut cuts = vec![left, right, wave.xi_a, wave.xi_c];
        if chord_slope != 0.0 {
            cuts.push(wave.xi_a + (psi0 - wave.psi_a) / chord_slope);
        }
        match sheet {
            Sheet::Upper => cuts.extend([
                // (6.22) and (6.25).
                wave.xi_a + (psi0 - wave.psi_a) / l,
                wave.xi_a + root(a).powi(2) / l,
            ]),
            Sheet::Lower => cuts.extend([
                // (6.28) and (6.31).
                wave.xi_c - (psi0 - wave.psi_c) / l,
                wave.xi_c - root(c).powi(2) / l,
            ]),
        }
        cuts.retain(|x| x.is_finite() && *x >= left && *x <= right);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let mut pieces: Vec<(Option<crate::wave::Region>, Piece)> = Vec::new();
        let from_left: Vec<Span> = cuts
            .iter()
            .map(|&x| pure_span(&cell, Frame::Cell, sheet, left, x))
            .collect();
        for (k, p) in cuts.windows(2).enumerate() {
            let (x1, x2) = (p[0], p[1]);
            let region = wave.region_at(0.5 * (x1 + x2), psi0, sheet);
            let span = from_left[k + 1].less(from_left[k]);
            let (xi_start, xi_end) = match sheet {
                Sheet::Upper => (x1, x2),
                Sheet::Lower => (x2, x1),
            };
            pieces.push((
                Some(region),
                piece(region.name(), sheet, (xi_start, xi_end), (psi0, psi0), span),
            ));
        }
        if sheet == Sheet::Lower {
            pieces.reverse();
        }
        out.extend(pieces);
    }
    Ok(out)
}

/// The region a piece of an exact loop runs through. Small and large loops are built from
/// pieces of one region each; a streamline piece belongs to the species' own pure phase (a
/// core loop that never meets the wave), and for bulk loops the streamline is split at the
/// wave's boundaries first ([`streamline_by_region`]).
pub fn piece_region(species: Species, piece: &Piece) -> Option<crate::wave::Region> {
    use crate::wave::Region;
    Some(match piece.name {
        "pure-small-upper" | "pure-small-lower" => Region::PureSmall,
        "pure-large-upper" | "pure-large-lower" => Region::PureLarge,
        "upper-fan" => Region::UpperFan,
        "lower-fan" => Region::LowerFan,
        "upper-eye" => Region::UpperEye,
        "lower-eye" => Region::LowerEye,
        "streamline-upper" | "streamline-lower" => match species {
            Species::Small => Region::PureSmall,
            Species::Large => Region::PureLarge,
            Species::Bulk => return None,
        },
        _ => return None,
    })
}

/// The time of `pieces` in each region (where known) and each half of the cell.
pub fn time_by_zone<'a>(
    pieces: impl IntoIterator<Item = (Option<crate::wave::Region>, &'a Piece)>,
) -> crate::zone::Regional<f64> {
    use crate::zone::{RegionKey, Regional};
    let mut time = Regional::<f64>::default();
    for (region, p) in pieces {
        if let Some(r) = region {
            *time.get_mut(RegionKey::of_region(r)) += p.time;
        }
        *time.get_mut(RegionKey::of_sheet(p.sheet)) += p.time;
    }
    time
}
