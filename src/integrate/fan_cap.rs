//! How long a step a tracer frozen in a fan may take: the fans' formulas (6.21)/(6.27) are
//! singular at their centres A and C, so steps there are capped by the time the tracer needs to
//! reach the centre ([`fan_cap`]), as [`super::trace`] runs it.

use super::State;
use super::frame::Frame;
use super::method::Scheme;
use crate::tracer::Tracer;
use crate::wave::Region;

/// The time a tracer frozen in a fan needs, at its present speed, to reach the fan's centre (A
/// for (6.21), C for (6.27)); infinite outside the fans. There the continued fan formula is
/// singular; a step whose stages reach past it sees a formula that flips and is clamped, which
/// the embedded error estimate of dop853 was seen to pass with errors 10⁴ times its tolerance
/// (loops that start or pass within 1e-7 of A or C). Steps in a fan are capped by it
/// ([`fan_cap`]).
pub(super) fn to_fan_centre<const N: usize>(
    tracer: &Tracer,
    frozen: Option<Region>,
    frame: &Frame,
    state: &State<N>,
) -> f64 {
    let (Some(w), Some(region)) = (tracer.wave(), frozen) else {
        return f64::INFINITY;
    };
    let centre = match region {
        Region::UpperFan => w.xi_a,
        Region::LowerFan => w.xi_c,
        _ => return f64::INFINITY,
    };
    let p = frame.point(&tracer.cell(), state[0], state[1]);
    let (vy, vz) = tracer.velocity_at(frozen, &p);
    let distance = (p.eta - (centre - 0.5 * w.width)).hypot(p.zeta);
    let speed = vy.hypot(vz);
    if speed > 0.0 {
        distance / speed
    } else {
        f64::INFINITY
    }
}

/// The longest step of a drive in a fan, and how long the drive may last before the cap is
/// taken again: `entry` is [`FAN_ENTRY_CAP`] of the time to the centre where the piece began,
/// `to_centre` that time from where the drive starts ([`to_fan_centre`]).
///
/// The entry's cap holds the piece's steps as long as the tracer has not drawn away from the
/// centre. A loop from `d` off a wall passes the far fan centre within about `d`, and held
/// there for the whole fan, it cost `1/d`: 27,000 steps for small grains `1e-10` off the
/// wall (30:70), 1.2 million for large grains at `1e-10 W`, Λ = 100. Once a share of the time
/// to the centre ([`fan_share`]) is the longer, that caps the steps instead, taken again every
/// two of them, so that it grows as the tracer leaves. rk4 keeps the entry's cap.
pub(super) fn fan_cap(entry: f64, to_centre: f64, scheme: Scheme) -> (f64, f64) {
    let Some(share) = fan_share(scheme) else {
        return (entry, f64::INFINITY);
    };
    let now = share * to_centre;
    if !entry.is_finite() {
        (f64::INFINITY, f64::INFINITY)
    } else if now.is_finite() && now >= entry {
        (now, 2.0 * now)
    } else {
        // Taken again every eight steps, to see when the tracer has drawn away (or, at rest
        // now, whether it moves again).
        (entry, 8.0 * entry)
    }
}

/// The share of the time to the fan's centre that a piece's steps may take where it began
/// (see [`fan_cap`]).
pub(super) const FAN_ENTRY_CAP: f64 = 0.5;

/// The share of the time to the fan's centre that a step may take once the tracer has drawn
/// away from where its piece began (see [`fan_cap`]): for Dop853 a tenth; Dopri5 and rk4 keep
/// the entry's cap for the whole piece. Neither scheme's error estimate is trusted to see where
/// the formula's derivatives grow like `1/distance`, and how far each may be trusted was
/// measured, not derived:
/// - Dop853 at half of it: small grains `1e-8` inside `ξ_C` (30:70) came out 1.6e-5 off in 188
///   steps, and large grains `1e-8` beyond `ξ_A` `ok` and 2.7e-5 off. A fifth still failed the
///   approach starts of `tests/trust.rs`; a tenth passed them (and the accuracy study's), and a
///   twentieth and a fiftieth gave the same periods in more steps.
/// - Dopri5 at a tenth: twelve of the accuracy study's approach starts next to A and C (rtol
///   1e-10 … 1e-7) came out `ok` and 2e-5 … 0.1 of the period off, where the entry's cap had
///   them `max-steps` or right; at a twentieth, three; at a fiftieth none in one run and one
///   in a run that differed from it only in rounding (2.5e-3 off, large grains `1e-11` beyond
///   `ξ_A` at 50:50, rtol 1e-7). (Before, the entry's cap was also taken again at every drive:
///   after a retried crossing, and every 256 samples of a run sampled in its pass.)
fn fan_share(scheme: Scheme) -> Option<f64> {
    match scheme {
        Scheme::Dop853 => Some(0.1),
        Scheme::Dopri5 | Scheme::Rk4 => None,
    }
}
