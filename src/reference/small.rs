//! Small-grain loops of appendix A, and loops that never leave the eye.

use super::spans::{Frame, pure_span, regular_span, turning_pair, turning_span};
use super::streamline::bulk_loop;
use super::{Crossings, ExactLoop, ReferenceError, finish, piece};
use crate::flow::Sheet;
use crate::tracer::Species;
use crate::wave::{Boundary, Wave};

/// The shape of the small-grain loop of appendix A through `(y0, 1/2)`: which formulas it
/// follows and where it crosses between them, before any quadrature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Shape {
    /// A streamline of the core through the pure start `pure`: the loop never meets the wave.
    Core { pure: f64 },
    /// The straight eye path (A9)/(A12) between its two midline turning points: the loop never
    /// leaves the eye.
    EyeOnly { xi_l: f64, xi_r: f64 },
    /// Through the wave, in the order of figure 12b.
    Wave { pure: f64, crossings: Crossings },
}

/// The small-grain loop of appendix A through `(y0, 1/2)` of wave `w`, traced in `frame`.
pub(super) fn small_loop(w: &Wave, y0: f64, frame: Frame) -> Result<ExactLoop, ReferenceError> {
    let eye_slope = -w.lambda * (1.0 - w.phi_eye);
    let (pure, crossings) = match small_shape(w, y0)? {
        Shape::Core { pure } => {
            let mut b = bulk_loop(&w.cell, Species::Small, pure);
            b.y0 = y0;
            return Ok(b);
        }
        Shape::EyeOnly { xi_l, xi_r } => {
            return Ok(eye_only_loop(w, y0, xi_l, xi_r, eye_slope, frame));
        }
        Shape::Wave { pure, crossings } => (pure, crossings),
    };
    wave_loop(w, y0, pure, crossings, frame)
}

/// The [`Shape`] of the small-grain loop through `(y0, 1/2)` of wave `w`.
pub(super) fn small_shape(w: &Wave, y0: f64) -> Result<Shape, ReferenceError> {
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
                return Ok(Shape::EyeOnly {
                    xi_l: y0,
                    xi_r: y0 + u,
                });
            }
            return Err(ReferenceError::OutOfReach(
                y0,
                "the eye path (A9) through this start leaves the eye on the wrong side",
            ));
        }
        if let Some(u) = crate::roots::first_root(gap, 0.0, span, span * 1e-12, 400)
            && u < span
        {
            return Ok(Shape::EyeOnly {
                xi_l: y0 - u,
                xi_r: y0,
            });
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
        return Ok(Shape::Core { pure });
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
    // (A13) puts the lower fan's meeting with the eye at ξ_2 too. But the chord (6.33) is drawn
    // from A, and on the wave's doubles it misses C by `δ_C` (about 1e-16): (A19) meets it at
    // the root of `2e u² - 2√(-ψ_0) u + δ_C = 0` in `u = √(Λ(ξ_C - ξ))` next to `√(-ψ_0)/e`,
    // 4e-16 from ξ_2 where a loop passes C within 2e-9 (small grains 1e-8 W off the wall, W = 3,
    // Λ = 20, 1:99). The path there is nearly vertical: taken from ξ_2, the lower fan climbed
    // back through the eye's tip, and the period came out 1.1e-8 long, against every
    // integrator and outside its bar.
    let dc = w.psi_c - w.boundary_psi(Boundary::EyeLower, w.xi_c);
    let discriminant = -psi0 - 2.0 * e * dc;
    if discriminant.is_nan() || discriminant < 0.0 {
        return Err(ReferenceError::OutOfReach(
            y0,
            "the lower fan's path (A19) does not meet the eye's chord (6.33) on the wave's doubles",
        ));
    }
    let u = ((-psi0).sqrt() + discriminant.sqrt()) / (2.0 * e);
    let xi2_lower = w.xi_c - u * u / l;
    // The pieces hold only in this order along the wave's boundaries (figure 12b).
    let ordered = pure < w.xi_a
        && w.xi_a <= xi1
        && xi1 <= w.xi_b
        && xi1 <= xi2
        && xi2 <= xi3
        && xi3 <= w.xi_c
        && w.xi_a <= xi5
        && xi5 <= w.xi_d
        && xi5 <= xi2_lower
        && xi2_lower <= xi3;
    if !ordered {
        return Err(ReferenceError::OutOfReach(
            y0,
            "the crossings (A5), (A8), (A10), (A20) do not follow one another along the wave",
        ));
    }
    Ok(Shape::Wave {
        pure,
        crossings: Crossings {
            psi0,
            xi1,
            xi2,
            psi2,
            xi3,
            xi5,
            xi2_lower,
        },
    })
}

/// The loop through the wave of [`Shape::Wave`], piece by piece (figure 12b).
fn wave_loop(
    w: &Wave,
    y0: f64,
    pure: f64,
    crossings: Crossings,
    frame: Frame,
) -> Result<ExactLoop, ReferenceError> {
    let cell = w.cell;
    let (l, e) = (w.lambda, w.phi_eye);
    let eye_slope = -l * (1.0 - e);
    let c = crossings;
    let (psi0, xi1, xi2, psi2, xi3, xi5, xi2_lower) =
        (c.psi0, c.xi1, c.xi2, c.psi2, c.xi3, c.xi5, c.xi2_lower);
    let eye = move |x: f64| psi2 + eye_slope * (x - xi2);
    // (A7), (A19)
    let upper_fan = move |x: f64| {
        w.psi_a - l * (x - w.xi_a) + 2.0 * (psi0 - w.psi_a).sqrt() * (l * (x - w.xi_a)).sqrt()
    };
    let lower_fan =
        move |x: f64| w.psi_c + l * (w.xi_c - x) - 2.0 * (-psi0).sqrt() * (l * (w.xi_c - x)).sqrt();
    let eye_span = |sheet| turning_span(&cell, frame, sheet, xi3, eye_slope, -1.0, xi3 - xi2);
    let mut lower = piece(
        "lower-fan",
        Sheet::Lower,
        (xi2_lower, xi5),
        (lower_fan(xi2_lower), lower_fan(xi5)),
        regular_span(&cell, frame, Sheet::Lower, lower_fan, xi5, xi2_lower),
    );
    // Where between ξ_2 and ξ_2_lower the path leaves the eye is the wave's doubles' to say,
    // not the closed form's: a region run projected across at the eye's exit lands between them
    // (at Λ = 0.05, 1:99, 1e-9 W off the wall, 1.5e-9 of time from ξ_2_lower's; at W = 3,
    // Λ = 20, 1:99, on it). The bar carries the stretch.
    if xi2_lower != xi2 {
        let gap = regular_span(&cell, frame, Sheet::Lower, lower_fan, xi2, xi2_lower);
        lower.rounding += gap.time.abs() + gap.time_error;
    }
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
        lower,
        piece(
            "pure-small-lower",
            Sheet::Lower,
            (xi5, pure),
            (psi0, psi0),
            pure_span(&cell, frame, Sheet::Lower, pure, xi5),
        ),
    ];
    finish(Species::Small, y0, pure, crossings, pieces)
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
