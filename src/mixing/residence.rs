//! Residence by region along one loop: the time (and the downslope advance `∫ u dt`) a loop
//! spends in each region of the wave and in each half of the cell, from the closed-form
//! pieces of appendices A and B (`reference`).

use super::Regional;
use crate::reference::{ExactLoop, ReferenceError};
use crate::tracer::{Species, Tracer};

/// Time and downslope advance by region along one loop, with the period and the error bar of
/// the loop's closed form (as [`crate::loops::exact_bar`] gives it for a species loop: its
/// quadrature's estimate, the rounding of its crossings and next to a fan centre of its start;
/// a bulk loop's pieces' own bars).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct LoopResidence {
    pub period: f64,
    /// `∫ u dt` over the loop (7.4).
    pub advance: f64,
    pub time: Regional<f64>,
    pub time_error: f64,
}

/// What a species loop's bar does where the rounding of its start, next to a fan centre,
/// cannot be measured ([`crate::loops::exact_bar`] measures it from the loops a few ulps either
/// side, which a start a few ulps from A or C does not have).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartBar {
    /// The loop has no residence (`OutOfReach`): a single loop's bar is a promise.
    Required,
    /// The period itself stands in for it: a node of an integral over starts (`kac`), whose
    /// rule puts nodes within ulps of the cuts at A and C with weights that leave such a bar
    /// negligible, where dropping the node would leave its flux unresolved.
    OrPeriod,
}

/// The residence of the exact loop from `(y0, 1/2)`. For bulk tracers the wave's regions are
/// those of `wave` (the vortex does not see them, but a researcher asks how long the bulk
/// spends in each).
pub fn loop_residence(
    tracer: &Tracer,
    wave: Option<&crate::wave::Wave>,
    y0: f64,
    quadrature_share: f64,
    start_bar: StartBar,
) -> Result<LoopResidence, ReferenceError> {
    let species = tracer.species();
    let (pieces, exact) = match (species, wave) {
        (Species::Bulk, Some(w)) => (crate::reference::streamline_by_region(w, y0)?, None),
        _ => {
            let e: ExactLoop = crate::reference::exact_loop_within(tracer, y0, quadrature_share)?;
            let pieces = e
                .pieces
                .iter()
                .map(|p| (crate::reference::piece_region(species, p), *p))
                .collect();
            (pieces, Some(e))
        }
    };
    let time = crate::reference::time_by_zone(pieces.iter().map(|(r, p)| (*r, p)));
    let period: f64 = pieces.iter().map(|(_, p)| p.time).sum();
    let advance: f64 = pieces.iter().map(|(_, p)| p.x).sum();
    let each = pieces.iter().map(|(_, p)| p);
    if let Some(e) = crate::reference::unconverged(y0, each, period, quadrature_share) {
        return Err(e);
    }
    // The exact period's own bar, so that `period ± time_error` here is `stripes period
    // --method exact`'s: the pieces' bars alone left out the start's rounding next to a fan
    // centre and the crossings' at small Λ, which `tests/reference.rs` holds against a
    // 40-digit quadrature.
    let time_error = match &exact {
        Some(e) => {
            let stand_in = (start_bar == StartBar::OrPeriod).then_some(period.abs());
            crate::loops::exact_bar(tracer, y0, e, quadrature_share, stand_in)
                .map_err(|_| ReferenceError::OutOfReach(y0, crate::loops::START_UNMEASURED))?
        }
        None => pieces.iter().map(|(_, p)| p.time_bar()).sum(),
    };
    Ok(LoopResidence {
        period,
        advance,
        time,
        time_error,
    })
}
