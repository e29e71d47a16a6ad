//! Residence by region along one loop: the time (and the downslope advance `∫ u dt`) a loop
//! spends in each region of the wave and in each half of the cell, from the closed-form
//! pieces of appendices A and B (`reference`).

use super::Regional;
use crate::reference::{ExactLoop, ReferenceError};
use crate::tracer::{Species, Tracer};

/// Time and downslope advance by region along one loop, with the period and the error bar of
/// the loop's closed form (its quadrature's estimate and the rounding of its crossings).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct LoopResidence {
    pub period: f64,
    /// `∫ u dt` over the loop (7.4).
    pub advance: f64,
    pub time: Regional<f64>,
    pub time_error: f64,
}

/// The residence of the exact loop from `(y0, 1/2)`. For bulk tracers the wave's regions are
/// those of `wave` (the vortex does not see them, but a researcher asks how long the bulk
/// spends in each).
pub fn loop_residence(
    tracer: &Tracer,
    wave: Option<&crate::wave::Wave>,
    y0: f64,
    quadrature_share: f64,
) -> Result<LoopResidence, ReferenceError> {
    let species = tracer.species();
    let pieces = match (species, wave) {
        (Species::Bulk, Some(w)) => crate::reference::streamline_by_region(w, y0)?,
        _ => {
            let e: ExactLoop = crate::reference::exact_loop_within(tracer, y0, quadrature_share)?;
            e.pieces
                .iter()
                .map(|p| (crate::reference::piece_region(species, p), *p))
                .collect()
        }
    };
    let time = crate::reference::time_by_zone(pieces.iter().map(|(r, p)| (*r, p)));
    let period: f64 = pieces.iter().map(|(_, p)| p.time).sum();
    let advance: f64 = pieces.iter().map(|(_, p)| p.x).sum();
    // As the exact period's own bar.
    let time_error: f64 = pieces.iter().map(|(_, p)| p.time_bar()).sum();
    let each = pieces.iter().map(|(_, p)| p);
    if let Some(e) = crate::reference::unconverged(y0, each, period, quadrature_share) {
        return Err(e);
    }
    Ok(LoopResidence {
        period,
        advance,
        time,
        time_error,
    })
}
