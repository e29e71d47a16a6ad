//! The time and downslope advance along pieces of closed-form path: tanh-sinh quadrature of
//! `∫ dξ/|v|` (and `∫ u dξ/|v|`), with the inverse-square-root ends at midline turning points
//! taken away by the substitution of the module's introduction.

use crate::flow::{Cell, Sheet, bagnold};

/// Time and downslope advance along a piece of path.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct Span {
    pub(super) time: f64,
    /// `∫ u dt` with the Bagnold profile (7.4), in the units of `x` of the README.
    pub(super) x: f64,
    /// The quadrature's own estimate of the error in `time`.
    pub(super) time_error: f64,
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
    pub(super) fn less(self, o: Span) -> Span {
        Span {
            time: self.time - o.time,
            x: self.x - o.x,
            time_error: self.time_error + o.time_error,
        }
    }
}

/// `∫ f` over `[a, b]` by tanh-sinh quadrature, with its error estimate.
pub(super) fn quad(f: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let o = quadrature::double_exponential::integrate(f, a, b, 1e-15);
    (o.integral, o.error_estimate)
}

pub(super) fn sheet_sign(sheet: Sheet) -> f64 {
    match sheet {
        Sheet::Upper => 1.0,
        Sheet::Lower => -1.0,
    }
}

/// The frame a path is traced in: the cell itself, or the cell turned half round the vortex
/// axis, `(y, z) ↦ (W - y, 1 - z)`, where the downslope speed at height `z'` is `u(1 - z')`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Frame {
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
pub(super) fn turning_span(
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
pub(super) fn turning_pair(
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
pub(super) fn pure_span(cell: &Cell, frame: Frame, sheet: Sheet, left: f64, end: f64) -> Span {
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
pub(super) fn regular_span(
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
