//! Exact reference loop periods from the closed-form projected paths of appendix A (small grains)
//! and appendix B (large grains); bulk loops are streamlines (A3). Each path is a chain of pieces
//! in streamfunction coordinates, and the time along a piece is `∫ dξ/|v|` with
//! `|v| = √(s² + 4ψ(ξ)s)`, `s = sin(πξ/W)`. Nothing here integrates an ODE.
//!
//! At a midline turning point `ξ_t` the integrand has an inverse-square-root end. With
//! `ξ = ξ_t + σd` and the piece's line `ψ = ψ_m(ξ_t) + m(ξ - ξ_t)`,
//! `s + 4ψ = σd Q(d)`, `Q(d) = (s(ξ_t + σd) - s(ξ_t))/(σd) + 4m`, where the difference quotient is
//! computed as a product of sines (no cancellation); `d = D u²` then makes the integrand smooth.

use crate::flow::{Cell, Sheet, bagnold};
use crate::integrate::Status;
use crate::tracer::{Species, StartError, Tracer};
use crate::wave::Wave;
use serde::Serialize;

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
    /// Fan meets the eye: (A8) or (B3); (A13)/(B5) put the exit at the same `(ξ, ψ)`.
    pub xi2: f64,
    pub psi2: f64,
    /// Eye path meets the midline: (A10) or its large-grain mirror.
    pub xi3: f64,
    /// Fan path meets the shock: (A20) or (B7), on `ψ = ψ_0`.
    pub xi5: f64,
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
        x: span.x,
    }
}

/// Time and downslope advance along a piece of path.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Span {
    time: f64,
    /// `∫ u dt` with the Bagnold profile (7.4), in the units of `x` of the README.
    x: f64,
    /// The quadrature's own estimate of the error in `time`.
    time_error: f64,
}

impl std::ops::Add for Span {
    type Output = Span;
    fn add(self, o: Span) -> Span {
        Span {
            time: self.time + o.time,
            x: self.x + o.x,
            time_error: self.time_error + o.time_error,
        }
    }
}

impl Span {
    /// This span less the stretch `o` it contains (whose error still counts).
    fn less(self, o: Span) -> Span {
        Span {
            time: self.time - o.time,
            x: self.x - o.x,
            time_error: self.time_error + o.time_error,
        }
    }
}

/// `∫ f` over `[a, b]` by tanh-sinh quadrature, with its error estimate.
fn quad(f: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let o = quadrature::double_exponential::integrate(f, a, b, 1e-15);
    (o.integral, o.error_estimate)
}

fn sheet_sign(sheet: Sheet) -> f64 {
    match sheet {
        Sheet::Upper => 1.0,
        Sheet::Lower => -1.0,
    }
}

/// The frame a path is traced in: the cell itself, or the cell turned half round the vortex
/// axis, `(y, z) ↦ (W - y, 1 - z)`, where the downslope speed at height `z'` is `u(1 - z')`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Frame {
    Cell,
    Turned,
}

impl Frame {
    fn u(self, z: f64) -> f64 {
        match self {
            Frame::Cell => bagnold(z),
            Frame::Turned => bagnold(1.0 - z),
        }
    }
}

/// Along the line of slope `m` through the midline point `ξ_t`, from `ξ_t` to `ξ_t + σD` on
/// `sheet`. There `z - 1/2 = ±(1/2)√((s + 4ψ)/s) = ±(u/2)√(DσQ/s)`.
#[allow(clippy::too_many_arguments)]
fn turning_span(
    cell: &Cell,
    frame: Frame,
    sheet: Sheet,
    xi_t: f64,
    m: f64,
    sigma: f64,
    d_total: f64,
) -> Span {
    if d_total <= 0.0 {
        return Span::default();
    }
    let pm = sheet_sign(sheet);
    let parts = |u: f64| {
        let d = d_total * u * u;
        let q = cell.s_quotient(xi_t, sigma * d) + 4.0 * m;
        let s = cell.s(xi_t + sigma * d);
        let dt = 2.0 * d_total.sqrt() / (s * sigma * q).sqrt();
        let z = 0.5 + pm * 0.5 * u * (d_total * sigma * q / s).sqrt();
        (dt, dt * frame.u(z))
    };
    let (time, time_error) = quad(|u| parts(u).0, 0.0, 1.0);
    let (x, _) = quad(|u| parts(u).1, 0.0, 1.0);
    Span {
        time,
        x,
        time_error,
    }
}

/// Along the line of slope `m` on `sheet` between two midline turning points `left < right`:
/// `d_left` onwards from `left` and `d_right` back from `right`, each with its square-root end
/// taken away.
fn turning_pair(
    cell: &Cell,
    frame: Frame,
    sheet: Sheet,
    m: f64,
    (left, d_left): (f64, f64),
    (right, d_right): (f64, f64),
) -> Span {
    turning_span(cell, frame, sheet, left, m, 1.0, d_left)
        + turning_span(cell, frame, sheet, right, m, -1.0, d_right)
}

/// Along the streamline through the midline point `left <= W/2` on `sheet`, from `left` to
/// `end`. Past the streamline's middle the time is taken from its right turning point
/// `W - left` instead, less the stretch beyond `end`, so that an end next to that turning point
/// (a loop that only grazes the wave) is integrated with its square-root end taken away.
fn pure_span(cell: &Cell, frame: Frame, sheet: Sheet, left: f64, end: f64) -> Span {
    let right = cell.width - left;
    let mid = 0.5 * (left + right);
    if end <= mid {
        return turning_span(cell, frame, sheet, left, 0.0, 1.0, end - left);
    }
    turning_pair(
        cell,
        frame,
        sheet,
        0.0,
        (left, mid - left),
        (right, right - mid),
    )
    .less(turning_span(
        cell,
        frame,
        sheet,
        right,
        0.0,
        -1.0,
        right - end,
    ))
}

/// Along `ψ = psi(ξ)` between `a` and `b` on `sheet`, a piece that stays clear of the midline.
fn regular_span(
    cell: &Cell,
    frame: Frame,
    sheet: Sheet,
    psi: impl Fn(f64) -> f64,
    a: f64,
    b: f64,
) -> Span {
    let (lo, hi) = if a < b { (a, b) } else { (b, a) };
    let pm = sheet_sign(sheet);
    let parts = |x: f64| {
        let s = cell.s(x);
        let p = psi(x);
        let dt = 1.0 / (s * (s + 4.0 * p)).sqrt();
        let z = 0.5 + pm * 0.5 * ((s + 4.0 * p) / s).max(0.0).sqrt();
        (dt, dt * frame.u(z))
    };
    let (time, time_error) = quad(|x| parts(x).0, lo, hi);
    let (x, _) = quad(|x| parts(x).1, lo, hi);
    Span {
        time,
        x,
        time_error,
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
}

impl ReferenceError {
    pub fn status(&self) -> Status {
        match self {
            ReferenceError::OutOfReach(..) => Status::OutOfReach,
            _ => Status::NoReturn,
        }
    }
}

fn bulk_loop(cell: &Cell, species: Species, y0: f64) -> ExactLoop {
    let w = cell.width;
    let half = (0.5 * w - y0).abs();
    let (left, right) = if y0 < 0.5 * w {
        (y0, w - y0)
    } else {
        (w - y0, y0)
    };
    let psi0 = cell.psi_mid(y0);
    // Each sheet's half of the streamline is two turning-point pieces meeting at the centre.
    let half_span =
        |sheet| turning_pair(cell, Frame::Cell, sheet, 0.0, (left, half), (right, half));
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

/// The bulk loop through `(y0, 1/2)`, the streamline `ψ = ψ_m(y0)` (A3), cut where it crosses
/// the boundaries of `wave`'s regions, each piece with the region it runs through. The crossings
/// are closed-form: a streamline is `ψ = ψ0` in `(ξ, ψ)`, the lead characteristics (6.22),
/// (6.28) and the eye chord (6.33) are straight lines, and the shocks (6.25), (6.31) read
/// `ψ = -(√(Λ|ξ - ξ_0|) - √(-ψ_0))²` about A and C. The time of a piece is the streamline's time
/// from its left turning point to each end, so the pieces add up to the period of
/// [`exact_loop`] to rounding.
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
                piece(
                    region_name(region),
                    sheet,
                    (xi_start, xi_end),
                    (psi0, psi0),
                    span,
                ),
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

fn region_name(r: crate::wave::Region) -> &'static str {
    use crate::wave::Region::*;
    match r {
        PureSmall => "pure-small",
        PureLarge => "pure-large",
        UpperFan => "upper-fan",
        LowerFan => "lower-fan",
        UpperEye => "upper-eye",
        LowerEye => "lower-eye",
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
        Species::Small => small_loop(wave, y0, Frame::Cell),
        Species::Large => large_loop(wave, y0),
    }?;
    // The quadrature of each piece's time must have converged to the last digits it can.
    let error: f64 = e.pieces.iter().map(|p| p.time_error).sum();
    if error.is_nan() || error > share * e.period {
        return Err(ReferenceError::OutOfReach(
            y0,
            "the quadrature of the time along the path did not converge",
        ));
    }
    Ok(e)
}

/// The largest quadrature error estimate accepted, relative to the period.
const QUADRATURE_SHARE: f64 = 1e-12;

/// The small-grain loop of appendix A through `(y0, 1/2)` of wave `w`, traced in `frame`.
fn small_loop(w: &Wave, y0: f64, frame: Frame) -> Result<ExactLoop, ReferenceError> {
    let cell = w.cell;
    let (l, e) = (w.lambda, w.phi_eye);
    let eye_slope = -l * (1.0 - e);
    // An eye start is a midline turning point of the eye path (A9)/(A12). Traced back on the
    // upper sheet (to smaller ξ), that straight line in (ξ, ψ) meets either the upper eye
    // boundary (6.33), at the ξ_2 of (A8), and the start is the second midline crossing of a loop
    // from a pure start whose ψ_0 (A8a) follows; or, first, the midline again, and the loop
    // never leaves the eye (in narrow cells).
    let pure = if y0 > w.xi_a {
        let xi2 = (cell.psi_mid(y0) - w.psi_a + (2.0 * e - 1.0) * l * w.xi_a + l * (1.0 - e) * y0)
            / (l * e);
        let lo = xi2.max(w.xi_a);
        let span = y0 - lo;
        if span.is_nan() || span <= 0.0 {
            return Err(ReferenceError::OutOfReach(
                y0,
                "the eye path (A9) through this start does not reach back into the eye",
            ));
        }
        // Above the midline to the left of the start, `line - ψ_m > 0`, until its next root.
        // Divided by the distance u from the start, with the sine difference quotient,
        // `(line - ψ_m)(y0 - u)/u = -(s(y0) - s(y0 - u))/(4u) - m` has no cancellation.
        let gap = |u: f64| -0.25 * cell.s_quotient(y0 - u, u) - eye_slope;
        if gap(0.0).is_nan() || gap(0.0) <= 0.0 {
            // The line leaves the start to the right: the start is the left turning point of
            // an eye path, which closes within the eye if the line meets the midline again
            // before it meets the eye boundary, `(line - ψ_m)(y0 + u)/u = m + q/4`.
            let right = |u: f64| eye_slope + 0.25 * cell.s_quotient(y0, u);
            let limit = if xi2 > y0 { xi2.min(w.xi_c) } else { w.xi_c } - y0;
            if right(0.0) > 0.0
                && let Some(u) = crate::roots::first_root(right, 0.0, limit, limit * 1e-12, 400)
                && u < limit
            {
                return Ok(eye_only_loop(w, y0, y0, y0 + u, eye_slope, frame));
            }
            return Err(ReferenceError::OutOfReach(
                y0,
                "the eye path (A9) through this start leaves the eye on the wrong side",
            ));
        }
        if let Some(u) = crate::roots::first_root(gap, 0.0, span, span * 1e-12, 400)
            && u < span
        {
            return Ok(eye_only_loop(w, y0, y0 - u, y0, eye_slope, frame));
        }
        let psi0 = w.psi_a + e * e * l * (xi2 - w.xi_a);
        cell.xi_mid_left(psi0)
    } else {
        y0
    };
    let psi0 = cell.psi_mid(pure);
    if psi0 <= w.psi_a {
        if y0 > w.xi_a {
            return Err(ReferenceError::OutOfReach(
                y0,
                "(A8) maps this eye start to a streamline inside the core",
            ));
        }
        // The core: the loop never meets the wave.
        let mut b = bulk_loop(&cell, Species::Small, pure);
        b.y0 = y0;
        return Ok(b);
    }
    if psi0 >= 0.0 || pure <= 0.0 {
        return Err(ReferenceError::NoLoop(y0));
    }
    // (A5)
    let xi1 = w.xi_a + (psi0 - w.psi_a) / l;
    // (A8)
    let xi2 = w.xi_a + (psi0 - w.psi_a) / (e * e * l);
    let psi2 = w.psi_a + (2.0 * e - 1.0) * (psi0 - w.psi_a) / (e * e);
    // (A9)/(A12)
    let eye = move |x: f64| psi2 + eye_slope * (x - xi2);
    // (A10): the first midline crossing of the eye path past ξ_2.
    let xi3 = crate::roots::first_root(
        |x| cell.psi_mid(x) - eye(x),
        xi2,
        w.xi_c,
        (w.xi_c - xi2) * 1e-12,
        400,
    )
    .ok_or(ReferenceError::OutOfReach(
        y0,
        "the eye path (A9) does not meet the midline before C",
    ))?;
    // (A20)
    let xi5 = w.xi_c - ((-psi0).sqrt() + (-w.psi_c).sqrt()).powi(2) / l;
    // The pieces hold only in this order along the wave's boundaries (figure 12b).
    let ordered = pure < w.xi_a
        && w.xi_a <= xi1
        && xi1 <= w.xi_b
        && xi1 <= xi2
        && xi2 <= xi3
        && xi3 <= w.xi_c
        && w.xi_a <= xi5
        && xi5 <= w.xi_d
        && xi5 <= xi2;
    if !ordered {
        return Err(ReferenceError::OutOfReach(
            y0,
            "the crossings (A5), (A8), (A10), (A20) do not follow one another along the wave",
        ));
    }
    // (A7), (A19)
    let upper_fan = move |x: f64| {
        w.psi_a - l * (x - w.xi_a) + 2.0 * (psi0 - w.psi_a).sqrt() * (l * (x - w.xi_a)).sqrt()
    };
    let lower_fan =
        move |x: f64| w.psi_c + l * (w.xi_c - x) - 2.0 * (-psi0).sqrt() * (l * (w.xi_c - x)).sqrt();
    let eye_span = |sheet| turning_span(&cell, frame, sheet, xi3, eye_slope, -1.0, xi3 - xi2);
    let pieces = vec![
        piece(
            "pure-small-upper",
            Sheet::Upper,
            (pure, xi1),
            (psi0, psi0),
            pure_span(&cell, frame, Sheet::Upper, pure, xi1),
        ),
        piece(
            "upper-fan",
            Sheet::Upper,
            (xi1, xi2),
            (upper_fan(xi1), upper_fan(xi2)),
            regular_span(&cell, frame, Sheet::Upper, upper_fan, xi1, xi2),
        ),
        piece(
            "upper-eye",
            Sheet::Upper,
            (xi2, xi3),
            (eye(xi2), eye(xi3)),
            eye_span(Sheet::Upper),
        ),
        piece(
            "lower-eye",
            Sheet::Lower,
            (xi3, xi2),
            (eye(xi3), eye(xi2)),
            eye_span(Sheet::Lower),
        ),
        piece(
            "lower-fan",
            Sheet::Lower,
            (xi2, xi5),
            (lower_fan(xi2), lower_fan(xi5)),
            regular_span(&cell, frame, Sheet::Lower, lower_fan, xi5, xi2),
        ),
        piece(
            "pure-small-lower",
            Sheet::Lower,
            (xi5, pure),
            (psi0, psi0),
            pure_span(&cell, frame, Sheet::Lower, pure, xi5),
        ),
    ];
    finish(
        Species::Small,
        y0,
        pure,
        Crossings {
            psi0,
            xi1,
            xi2,
            psi2,
            xi3,
            xi5,
        },
        pieces,
    )
}

/// A loop that never leaves the eye: the straight eye path (A9)/(A12) between its two midline
/// turning points `xi_l < xi_r` (one of them the start), the same line on both sheets.
fn eye_only_loop(w: &Wave, y0: f64, xi_l: f64, xi_r: f64, slope: f64, frame: Frame) -> ExactLoop {
    let cell = w.cell;
    let half = 0.5 * (xi_r - xi_l);
    let half_span = |sheet| turning_pair(&cell, frame, sheet, slope, (xi_l, half), (xi_r, half));
    let line = |x: f64| cell.psi_mid(y0) + slope * (x - y0);
    let pieces = vec![
        piece(
            "upper-eye",
            Sheet::Upper,
            (xi_l, xi_r),
            (line(xi_l), line(xi_r)),
            half_span(Sheet::Upper),
        ),
        piece(
            "lower-eye",
            Sheet::Lower,
            (xi_r, xi_l),
            (line(xi_r), line(xi_l)),
            half_span(Sheet::Lower),
        ),
    ];
    let period: f64 = pieces.iter().map(|p| p.time).sum();
    ExactLoop {
        species: Species::Small,
        y0,
        pure_start: y0,
        period,
        drift: pieces.iter().map(|p| p.x).sum::<f64>() / period,
        crossings: None,
        pieces,
    }
}

/// The large-grain loop of appendix B. Turning the cell half round its axis,
/// `(y, z) ↦ (W - y, 1 - z)`, keeps the vortex and `ψ` and maps the wave of small fraction `f`
/// onto the wave of fraction `1 - f` with `φ ↦ 1 - φ` (the mapping (6.37), shifted by `W`), and the
/// large-grain path equation (A2b) onto the small-grain one (A2c). So a large loop is a small
/// loop of the turned wave, traced back; only the downslope speed sees the turn, as `u(1 - z)`.
fn large_loop(w: &Wave, y0: f64) -> Result<ExactLoop, ReferenceError> {
    let width = w.width;
    let turned = w.half_turned();
    let t = small_loop(&turned, width - y0, Frame::Turned)?;
    let back = |xi: f64| width - xi;
    let swap = |sheet: Sheet| match sheet {
        Sheet::Upper => Sheet::Lower,
        Sheet::Lower => Sheet::Upper,
    };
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
            sheet: swap(p.sheet),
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
            ..c
        }),
        pieces,
        ..t
    })
}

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
