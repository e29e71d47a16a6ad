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
    /// What rounding of the piece's ends may put on `time` (see [`end_rounding`]), and the
    /// quadrature rule's own bias at turning points ([`TURNING_BIAS`]).
    pub(super) rounding: f64,
}

/// What rounding of a piece's end at `xi` moves its time by, where the time changes by `rate`
/// per unit of `xi`: the crossings (A5)-(A20) are each a few operations on coordinates of order
/// `W`, good to about `2ε|ξ|`. Next to a wall, where `1/|v|` reaches `1e4`, that is what was
/// left of the exact loop's error once its quadrature resolved the walls (small grains 1e-6 W
/// from the wall, Λ = 0.05, 1:99: the eye and the fans 2-4e-12 of themselves low, with the
/// crossings `xi_2` and `xi_3` rounded by 0.7 and 0.9 ulp; against a 40-digit quadrature of the
/// same path, `tests/tools/mp_small_loop.py`).
/// An end where the piece touches the midline has no finite rate (`1/|v|` is singular there but
/// integrable, as at a turning point); there the piece's mean rate, `fallback`, stands in (seen:
/// NaN bars for Λ ≈ 7e8, W = 1e6, found by `tests/props.rs`).
pub(super) fn end_rounding(xi: f64, rate: f64, fallback: f64) -> f64 {
    let rate = if rate.is_finite() { rate } else { fallback };
    CROSSING_EPSILONS * f64::EPSILON * xi.abs() * rate.abs()
}

/// See [`end_rounding`].
const CROSSING_EPSILONS: f64 = 2.0;

/// A turning-point piece whose turning point lies closer to its wall than this share of the
/// piece's length, squared (`√(δ/D)` below it), is integrated in `τ` of `u = √(δ/D) sinh τ`
/// ([`turning_span`]).
const SINH_BELOW: f64 = 0.125;

/// The share of its time a turning-point piece ([`turning_span`]) may be off by beyond its
/// quadrature's estimate: against a 40-digit quadrature of the same path
/// (`tests/tools/mp_small_loop.py`) such pieces came out low by 3-7e-14 of themselves (Λ 1.5,
/// 30:70, `y0 = 0.6`; Λ 0.05, 1:99, `y0 = 0.01 W`, where the period was 1.1-1.3 times outside
/// its bar at three mixes), the same with the piece split in eight, while the integrand in
/// double precision is unbiased (2,000 points against mpmath): the rule's own. Three times the
/// largest seen.
const TURNING_BIAS: f64 = 2e-13;

impl std::ops::Add for Span {
    type Output = Span;
    fn add(self, o: Span) -> Span {
        Span {
            time: self.time + o.time,
            x: self.x + o.x,
            time_error: self.time_error + o.time_error,
            rounding: self.rounding + o.rounding,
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
            rounding: self.rounding + o.rounding,
        }
    }
}

/// `∫ f` over `[a, b]` by tanh-sinh quadrature, with its error estimate.
///
/// The crate's estimate is the square of a level's change once the changes square from level
/// to level, which holds for an integrand of order 1: for one of size `m` the change squares
/// as a share of `m`, and the right estimate is `change²/m`. So `f` is divided by the power of
/// two at most its mean size over five points of `[a, b]` (exactly, so the nodes' values keep
/// every bit) and the integral and estimate multiplied back. Unscaled, the estimate overstated
/// the error of pieces where the path is slow (`1/|v|` of `1e4` in a loop 1.3e-7 across next
/// to C, which was refused as unconverged, 2.4e-14 against 1.8e-15 allowed, though 1.5e-13 from
/// a 40-digit reference) and understated it where it is fast.
pub(super) fn quad(f: impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let m = [0.1, 0.3, 0.5, 0.7, 0.9]
        .iter()
        .map(|u| f(a + u * (b - a)).abs())
        .sum::<f64>()
        / 5.0;
    let scale = if m.is_finite() && m >= f64::MIN_POSITIVE {
        crate::integrate::power_of_two_at_most(m)
    } else {
        1.0
    };
    let o = quadrature::double_exponential::integrate(|x| f(x) / scale, a, b, 1e-15);
    (o.integral * scale, o.error_estimate * scale)
}

/// [`quad`] over `[a, b]` split geometrically towards an end where the integrand changes on a
/// scale far below the interval's length (`scale_a`, `scale_b`, as shares of it): next to a
/// wall, where `s` grows from the start's own distance to order 1, the time along a piece goes
/// like `∫ dξ/s`, and one tanh-sinh rule over the whole piece resolved it to only 3e-12 of
/// itself while estimating a third of that (small grains 1e-6 W from the wall, Λ = 0.05, 1:99,
/// against a 40-digit quadrature, `tests/tools/mp_small_loop.py`). Ends on a scale of an eighth
/// or more are left whole, so that loops away from the walls keep one rule.
pub(super) fn quad_split(
    f: impl Fn(f64) -> f64,
    (a, b): (f64, f64),
    (scale_a, scale_b): (f64, f64),
) -> (f64, f64) {
    let mut cuts = vec![a, b];
    let levels = |scale: f64| {
        if scale.is_nan() || scale >= 0.125 {
            0
        } else {
            // Halvings down to a quarter of the scale, at most to the last bits of the length.
            ((1.0 / scale.max(1e-16)).log2().ceil() as i32 + 2).min(52)
        }
    };
    let length = b - a;
    for j in 1..=levels(scale_a) {
        cuts.push(a + length * 2f64.powi(-j));
    }
    for j in 1..=levels(scale_b) {
        cuts.push(b - length * 2f64.powi(-j));
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts.windows(2)
        .map(|w| quad(&f, w[0], w[1]))
        .fold((0.0, 0.0), |(t, e), (ti, ei)| (t + ti, e + ei))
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
    turning_span_to(
        cell,
        frame,
        sheet,
        (xi_t, m, sigma, d_total),
        xi_t + sigma * d_total,
    )
}

/// [`turning_span`] whose far end is rounded as the cell coordinate `far` is: for a stretch
/// mirrored about `W/2` ([`pure_span`]), the rounded crossing is the unmirrored end.
fn turning_span_to(
    cell: &Cell,
    frame: Frame,
    sheet: Sheet,
    (xi_t, m, sigma, d_total): (f64, f64, f64, f64),
    far: f64,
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
    // With `d = D u²`, the integrand changes where `d` reaches the turning point's distance
    // from its wall, at `u = √(δ/D)`, and within `δ/(2D)` of `u = 1` for an end `δ` from one.
    // It also changes fast where `q` (the line's height above the midline's curve, per unit
    // of `d`) nearly vanishes at an end, as `1/√q`: where the line is nearly tangent to the
    // midline curve at its turning point (on the scale `√(|q₀|/Δq)` in `u`), or meets it again
    // just beyond its far end (`|q₁|/(2Δq)`). Seen: the eye's straight path at Λ = 0.3, 50:50,
    // small grains 1e-5 beyond A, whose far end lies where `q` is 9e-5 of its value at the
    // turning point; one rule over the piece left each eye half 5e-12 low with an estimate of
    // 1.3e-12, and the period 2.4 times outside its bar against a 40-digit reference; split
    // towards that end, the period is 1.1e-13 from it.
    let q0 = cell.s_quotient(xi_t, 0.0) + 4.0 * m;
    let q1 = cell.s_quotient(xi_t, sigma * d_total) + 4.0 * m;
    let span_q = q0.abs().max(q1.abs());
    let (tangent_a, tangent_b) = if span_q > 0.0 {
        ((q0.abs() / span_q).sqrt(), q1.abs() / (2.0 * span_q))
    } else {
        (1.0, 1.0)
    };
    let delta = cell.wall_distance(xi_t);
    let wall_scale = (delta / d_total).sqrt();
    let far_scale = (cell.wall_distance(xi_t + sigma * d_total) / (2.0 * d_total)).min(tangent_b);
    let away_from_wall = (xi_t <= 0.5 * cell.width) == (sigma > 0.0);
    let ((time, time_error), (x, _)) = if away_from_wall && wall_scale < SINH_BELOW.min(tangent_a) {
        // A turning point `δ` from its wall, the piece running away from it: there `s` grows
        // like `δ + d`, and with `d = D u²` the integrand goes like `1/√(δ/D + u²)`, whose
        // change at `u ~ √(δ/D)` a geometric split resolved only to `1e-11` of the piece
        // (small grains `1e-11 W` from the wall, 50:50; the crate's rule takes at most 350
        // nodes). With `u = √(δ/D) sinh τ` (`ξ - ξ_t = δ sinh²τ`) it is smooth in `τ`, about
        // `2/k` from the turning point out to where `s` is of order 1.
        let r = wall_scale;
        let tau_max = (1.0 / r).asinh();
        let at = |tau: f64| {
            let u = (r * tau.sinh()).min(1.0);
            let (dt, dx) = parts(u);
            let du = r * tau.cosh();
            (dt * du, dx * du)
        };
        // Near `u = 1`, `dτ = du/u`: a feature on the scale `far_scale` of `u` keeps its size.
        let tangent = if tangent_a < 1.0 {
            (tangent_a / r).asinh() / tau_max
        } else {
            1.0
        };
        let scales = (tangent, far_scale / tau_max);
        (
            quad_split(|t| at(t).0, (0.0, tau_max), scales),
            quad_split(|t| at(t).1, (0.0, tau_max), scales),
        )
    } else {
        let scales = (wall_scale.min(tangent_a), far_scale);
        (
            quad_split(|u| parts(u).0, (0.0, 1.0), scales),
            quad_split(|u| parts(u).1, (0.0, 1.0), scales),
        )
    };
    // The time goes like `√D` from the turning point, and like `1/|v|` (`dt/du / 2D` at
    // `u = 1`) at the far end.
    let mean = time / d_total;
    let rounding = end_rounding(xi_t, 0.5 * mean, mean)
        + end_rounding(far, parts(1.0).0 / (2.0 * d_total), mean)
        + TURNING_BIAS * time.abs();
    Span {
        time,
        x,
        time_error,
        rounding,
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
/// `end`. Past the streamline's middle the time is the whole half streamline less the stretch
/// beyond `end`, so that an end next to the right turning point (a loop that only grazes the
/// wave) is integrated with its square-root end taken away.
///
/// The streamline is symmetric about `W/2` (`ψ` of (6.5) depends on `y` through `sin(πy/W)`
/// alone), so the stretch from `end` to the right turning point `W - left` is taken as its
/// mirror from `left` to `W - end`, and the half streamline as twice its left half: the right
/// turning point, rounded to `ulp(W)`, is never formed. Formed, it held a loop's distance from
/// the right wall to only `ulp(W)/d` of itself, and with it the streamline's `ψ` and the `s`
/// of the integrand: small grains `1e-10 W` from the left wall (Λ = 1.5, 30:70) had pure
/// pieces whose quadrature estimates reached `6e-9` over noise of `1e-7` in the integrand, and
/// `--method exact` refused every such start closer than `1e-6 W`.
pub(super) fn pure_span(cell: &Cell, frame: Frame, sheet: Sheet, left: f64, end: f64) -> Span {
    let mid = 0.5 * cell.width;
    if end <= mid {
        return turning_span(cell, frame, sheet, left, 0.0, 1.0, end - left);
    }
    let half = turning_span(cell, frame, sheet, left, 0.0, 1.0, mid - left);
    // `W - end` is exact for `end >= W/2` (Sterbenz); its rounding is that of `end` itself. An
    // end at the right turning point as a caller forms it, `W - left` rounded, is that turning
    // point: the time next to a turning point goes like the square root of the distance, and
    // the rounding of `W - left` (9e-17 for `left = 0.1`) left a whole bulk streamline 6.9e-8
    // short (`tests/walls.rs`).
    let beyond = if end == cell.width - left {
        0.0
    } else {
        (cell.width - end) - left
    };
    (half + half).less(turning_span_to(
        cell,
        frame,
        sheet,
        (left, 0.0, 1.0, beyond),
        end,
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
    // Besides the walls, an end where the path nearly meets the midline (`s + 4ψ` small, as
    // where a loop from `d` off a wall passes C at about `d`) makes `1/|v|` grow there like
    // the inverse square root of the distance: on the scale `(g_mid/g_end)²` of the piece for
    // an integrand `g`. Seen: small grains `1e-7 W` from the left wall at 50:50, whose upper
    // fan ends 2e-7 from C, 1.9e-11 low with an estimate of 4.5e-12 over one rule.
    let g_mid = parts(0.5 * (lo + hi)).0;
    let near_midline = |x: f64| {
        let g = parts(x).0;
        if g.is_finite() && g > 0.0 && g_mid.is_finite() {
            (g_mid / g).powi(2).min(1.0)
        } else {
            0.0
        }
    };
    let scales = (
        (cell.wall_distance(lo) / (hi - lo)).min(near_midline(lo)),
        (cell.wall_distance(hi) / (hi - lo)).min(near_midline(hi)),
    );
    let (time, time_error) = quad_split(|x| parts(x).0, (lo, hi), scales);
    let (x, _) = quad_split(|x| parts(x).1, (lo, hi), scales);
    let mean = if hi > lo { time / (hi - lo) } else { 0.0 };
    let rounding = end_rounding(lo, parts(lo).0, mean) + end_rounding(hi, parts(hi).0, mean);
    Span {
        time,
        x,
        time_error,
        rounding,
    }
}
