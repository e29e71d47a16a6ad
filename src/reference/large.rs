//! Large-grain loops of appendix B, as small-grain loops of the half-turned cell.

use super::small::small_loop;
use super::spans::Frame;
use super::{Crossings, ExactLoop, Piece, ReferenceError};
use crate::tracer::Species;
use crate::wave::Wave;

/// The large-grain loop of appendix B. Turning the cell half round its axis,
/// `(y, z) ↦ (W - y, 1 - z)`, keeps the vortex and `ψ` and maps the wave of small fraction `f`
/// onto the wave of fraction `1 - f` with `φ ↦ 1 - φ` (the mapping (6.37), shifted by `W`), and the
/// large-grain path equation (A2b) onto the small-grain one (A2c). So a large loop is a small
/// loop of the turned wave, traced back; only the downslope speed sees the turn, as `u(1 - z)`.
pub(super) fn large_loop(w: &Wave, y0: f64) -> Result<ExactLoop, ReferenceError> {
    let width = w.width;
    let turned = w.half_turned();
    let t = small_loop(&turned, width - y0, Frame::Turned)?;
    let back = |xi: f64| width - xi;
    let pieces = t
        .pieces
        .iter()
        .map(|p| Piece {
            name: match p.name {
                "pure-small-upper" => "pure-large-lower",
                "upper-fan" => "lower-fan",
                "upper-eye" => "lower-eye",
                "lower-eye" => "upper-eye",
                "lower-fan" => "upper-fan",
                "pure-small-lower" => "pure-large-upper",
                other => other,
            },
            sheet: p.sheet.other(),
            xi_start: back(p.xi_start),
            xi_end: back(p.xi_end),
            ..*p
        })
        .collect();
    Ok(ExactLoop {
        species: Species::Large,
        y0,
        pure_start: back(t.pure_start),
        crossings: t.crossings.map(|c| Crossings {
            xi1: back(c.xi1),
            xi2: back(c.xi2),
            xi3: back(c.xi3),
            xi5: back(c.xi5),
            xi2_lower: back(c.xi2_lower),
            ..c
        }),
        pieces,
        ..t
    })
}
