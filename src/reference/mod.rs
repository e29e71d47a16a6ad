//! Exact reference loop periods from the closed-form projected paths of appendix A (small grains)
//! and appendix B (large grains); bulk loops are streamlines (A3). Each path is a chain of pieces
//! in streamfunction coordinates, and the time along a piece is `∫ dξ/|v|` with
//! `|v| = √(s² + 4ψ(ξ)s)`, `s = sin(πξ/W)`. Nothing here integrates an ODE.
//!
//! At a midline turning point `ξ_t` the integrand has an inverse-square-root end. With
//! `ξ = ξ_t + σd` and the piece's line `ψ = ψ_m(ξ_t) + m(ξ - ξ_t)`,
//! `s + 4ψ = σd Q(d)`, `Q(d) = (s(ξ_t + σd) - s(ξ_t))/(σd) + 4m`, where the difference quotient is
//! computed as a product of sines (no cancellation); `d = D u²` then makes the integrand smooth.

mod large;
mod small;
mod spans;
mod streamline;

pub use streamline::{
    BULK_PERIOD_ULPS, bulk_period, piece_region, streamline_by_region, time_by_zone,
};

use crate::flow::Sheet;
use crate::integrate::Status;
use crate::tracer::{Species, StartError, Tracer};
use crate::wave::Region;
use serde::Serialize;
use spans::{Frame, Span};
use streamline::bulk_loop;

/// One piece of a projected path: its formula `ψ(ξ)` between two crossing points, in path order.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Piece {
    pub name: &'static str,
    pub sheet: Sheet,
    pub xi_start: f64,
    pub xi_end: f64,
    /// `ψ` at each end, from this piece's own formula.
    pub psi_start: f64,
    pub psi_end: f64,
    pub time: f64,
    /// The quadrature's estimate of the error in `time`.
    pub time_error: f64,
    /// What rounding of the piece's ends (its crossings) and the quadrature rule's bias at a
    /// midline turning point may put on `time`: kept apart from `time_error`, which says whether
    /// the quadrature converged, and added to the exact period's error bar.
    pub rounding: f64,
    /// Downslope advance `∫ u dt` along the piece (7.4).
    pub x: f64,
}

/// The crossing points of appendix A (small) or B (large) for a loop through a pure start.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossings {
    /// Streamline value of the loop, `ψ_0 = ψ_m(y_0)` (A4).
    pub psi0: f64,
    /// Entry into the fan: (A5) or (B1).
    pub xi1: f64,
    /// Fan meets the eye: (A8) or (B3); (A13)/(B5) put the exit at the same `(ξ, ψ)` (but see `xi2_lower`).
    pub xi2: f64,
    pub psi2: f64,
    /// Eye path meets the midline: (A10) or its large-grain mirror.
    pub xi3: f64,
    /// Fan path meets the shock: (A20) or (B7), on `ψ = ψ_0`.
    pub xi5: f64,
    /// The second fan's path (A19) or (B6) meets the eye's chord: at `ξ_2` by (A13)/(B5), and
    /// within a few ulps of it on the wave's doubles, whose chord misses the far fan centre.
    pub xi2_lower: f64,
}

/// An exact loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExactLoop {
    pub species: Species,
    pub y0: f64,
    /// The pure start on the same loop as `y0` (itself unless `y0` is in the eye).
    pub pure_start: f64,
    pub period: f64,
    /// Mean downslope speed over the loop, `Δx/T`.
    pub drift: f64,
    /// Present when the loop passes through the wave.
    pub crossings: Option<Crossings>,
    pub pieces: Vec<Piece>,
}

impl Piece {
    /// The error bar of `time`: the quadrature's estimate and what rounding may put on it.
    pub fn time_bar(&self) -> f64 {
        self.time_error + self.rounding
    }

    /// [`Piece::time_bar`] with the rounding of its crossings at small Λ: a crossing is where
    /// two curves of `(ξ, ψ)` meet, `ξ = ξ_X + (ψ - ψ_X)/slope`, with slopes that differ by
    /// about Λ (the lead characteristics (6.22), (6.28) against a streamline), so it is rounded
    /// by `ε|ψ|/Λ` as well as the `ε|ξ|` that `rounding` counts, which is taken
    /// `1 + |ψ|/(Λ|ξ|)` times. Seen: small grains 1e-10 of the cell from A at Λ = 0.05, 90:10
    /// (A 1.5e-3 W from the wall), 2.7 times outside the bar counted from `ε|ξ|`.
    pub fn time_bar_at(&self, lambda: f64) -> f64 {
        let psi = self.psi_start.abs().max(self.psi_end.abs());
        let xi = self
            .xi_start
            .abs()
            .max(self.xi_end.abs())
            .max(f64::MIN_POSITIVE);
        self.time_error + self.rounding * (1.0 + psi / (lambda * xi))
    }
}

fn piece(
    name: &'static str,
    sheet: Sheet,
    (xi_start, xi_end): (f64, f64),
    (psi_start, psi_end): (f64, f64),
    span: Span,
) -> Piece {
    Piece {
        name,
        sheet,
        xi_start,
        xi_end,
        psi_start,
        psi_end,
        time: span.time,
        time_error: span.time_error,
        rounding: span.rounding,
        x: span.x,
    }
}

/// Why no exact loop could be given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReferenceError {
    #[error(transparent)]
    Start(#[from] StartError),
    /// A stagnation point, or a degenerate start on a point of the wave.
    #[error("y0 = {0}: no loop starts here")]
    NoLoop(f64),
    /// A start on a fan centre, A or C, where the loop degenerates (its period goes to zero or
    /// jumps there).
    #[error("y0 = {0}: a fan centre ({1}), where no loop has a period")]
    Singular(f64, &'static str),
    /// A start the closed-form paths of appendices A and B do not cover.
    #[error("y0 = {0}: outside the reach of the closed-form paths: {1}")]
    OutOfReach(f64, &'static str),
    /// A start whose quadrature's error estimate is over what is allowed: the share of its
    /// period, or a tenth of what rounding of its crossings puts on it when that is more.
    #[error(
        "y0 = {y0}: outside the reach of the closed-form paths: the quadrature of the time along \
         the path did not converge: its error estimate {estimate:e} is over both {share:e} of the \
         period it gives, {period}, and a tenth of the {rounding:e} that rounding of its \
         crossings may put on it (the largest part, {largest:e}, in its {piece} piece)"
    )]
    Unconverged {
        y0: f64,
        estimate: f64,
        share: f64,
        period: f64,
        rounding: f64,
        largest: f64,
        piece: &'static str,
    },
}

impl ReferenceError {
    pub fn status(&self) -> Status {
        match self {
            ReferenceError::OutOfReach(..) | ReferenceError::Unconverged { .. } => {
                Status::OutOfReach
            }
            _ => Status::NoReturn,
        }
    }
}

/// The exact loop through `(y0, 1/2)`.
pub fn exact_loop(tracer: &Tracer, y0: f64) -> Result<ExactLoop, ReferenceError> {
    exact_loop_within(tracer, y0, QUADRATURE_SHARE)
}

/// [`exact_loop`], accepting a quadrature error estimate up to `share` of the period (the
/// estimate stays in each piece's `time_error`, for a caller that carries it on).
pub fn exact_loop_within(
    tracer: &Tracer,
    y0: f64,
    share: f64,
) -> Result<ExactLoop, ReferenceError> {
    tracer.check_start(y0)?;
    let cell = tracer.cell();
    let species = tracer.species();
    let centre = (y0 - 0.5 * cell.width).abs() <= 1e-12 * cell.width;
    let Some(wave) = tracer.wave() else {
        if centre {
            return Err(ReferenceError::NoLoop(y0));
        }
        return Ok(bulk_loop(&cell, species, y0));
    };
    if y0 == wave.xi_a {
        return Err(ReferenceError::Singular(y0, "A"));
    }
    if y0 == wave.xi_c {
        return Err(ReferenceError::Singular(y0, "C"));
    }
    // The centre is a stagnation point where the tracer moves with the bulk there: everywhere
    // for bulk tracers, in a pure region for the others (in the eye it sinks or rises).
    if centre && tracer.place(y0, 0.5).region.is_pure() {
        return Err(ReferenceError::NoLoop(y0));
    }
    let e = match species {
        Species::Bulk => Ok(bulk_loop(&cell, species, y0)),
        Species::Small => small::small_loop(wave, y0, Frame::Cell),
        Species::Large => large::large_loop(wave, y0),
    }?;
    // The quadrature of each piece's time must have converged to the last digits it can.
    unconverged(y0, e.pieces.iter(), e.period, share).map_or(Ok(e), Err)
}

/// The regions the closed-form loop through `(y0, 1/2)` passes through (figure 12b), from its
/// shape alone, before any quadrature (a few root finds, against the exact loop's hundreds of
/// quadrature points): what a region method's run is held to. `None` for bulk tracers, which
/// carry no wave, and where the closed form gives no loop.
pub fn regions_crossed(tracer: &Tracer, y0: f64) -> Option<Vec<Region>> {
    let wave = tracer.wave()?;
    tracer.check_start(y0).ok()?;
    if y0 == wave.xi_a || y0 == wave.xi_c {
        return None;
    }
    // A large loop is a small loop of the half-turned cell ([`large`]), which swaps the sheets.
    let (shape, turned) = match tracer.species() {
        Species::Small => (small::small_shape(wave, y0).ok()?, false),
        Species::Large => (
            small::small_shape(&wave.half_turned(), wave.width - y0).ok()?,
            true,
        ),
        Species::Bulk => return None,
    };
    let regions = match shape {
        small::Shape::Core { .. } => vec![Region::PureSmall],
        small::Shape::EyeOnly { .. } => vec![Region::UpperEye, Region::LowerEye],
        small::Shape::Wave { crossings: c, .. } => {
            // Every piece of [`small`]'s chain that has a length.
            let mut r = vec![Region::PureSmall];
            if c.xi1 < c.xi2 {
                r.push(Region::UpperFan);
            }
            if c.xi2 < c.xi3 {
                r.extend([Region::UpperEye, Region::LowerEye]);
            }
            if c.xi5 < c.xi2_lower {
                r.push(Region::LowerFan);
            }
            r
        }
    };
    Some(if turned {
        regions.into_iter().map(Region::half_turned).collect()
    } else {
        regions
    })
}

/// Why a loop of `pieces` is out of reach when their quadratures' summed error estimate is
/// over `share` of `period` and over a tenth of what rounding of the crossings puts on the
/// pieces (or not a number), naming the piece that carries the most: the user sees how far the
/// estimate is from what is allowed, and where (next to a fan centre, the fan the path crawls
/// round). Below a tenth of the rounding the bar covers a quadrature ten times worse than its
/// estimate, and a finer quadrature would not narrow it: a loop 1.3e-7 across next to A (small
/// grains 6.3e-8 left of it at 50:50) carries 1.8e-11 of rounding, its quadrature estimated
/// 5.9e-14 against 1.8e-15 allowed by the share, and it was 6.3e-13 from a 40-digit reference.
pub fn unconverged<'a>(
    y0: f64,
    pieces: impl Iterator<Item = &'a Piece> + Clone,
    period: f64,
    share: f64,
) -> Option<ReferenceError> {
    let estimate: f64 = pieces.clone().map(|p| p.time_error).sum();
    let rounding: f64 = pieces.clone().map(|p| p.rounding).sum();
    if !(estimate.is_nan() || estimate > (share * period).max(0.1 * rounding)) {
        return None;
    }
    let worst = pieces.max_by(|a, b| a.time_error.total_cmp(&b.time_error))?;
    Some(ReferenceError::Unconverged {
        y0,
        estimate,
        share,
        period,
        rounding,
        largest: worst.time_error,
        piece: worst.name,
    })
}

/// The largest quadrature error estimate accepted, relative to the period.
pub const QUADRATURE_SHARE: f64 = 1e-12;

fn finish(
    species: Species,
    y0: f64,
    pure: f64,
    crossings: Crossings,
    pieces: Vec<Piece>,
) -> Result<ExactLoop, ReferenceError> {
    let period: f64 = pieces.iter().map(|p| p.time).sum();
    if !(period.is_finite() && period > 0.0) {
        return Err(ReferenceError::NoLoop(y0));
    }
    Ok(ExactLoop {
        species,
        y0,
        pure_start: pure,
        period,
        drift: pieces.iter().map(|p| p.x).sum::<f64>() / period,
        crossings: Some(crossings),
        pieces,
    })
}
