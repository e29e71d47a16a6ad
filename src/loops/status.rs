//! What a finished loop has earned: `ok` only for a closed, finite loop that met the wave
//! exactly when its closed form does, whose start rounding alone cannot move past its
//! tolerance; and the loops flagged before any work.

use crate::integrate::{Method, Settings, Status};
use crate::number::shown;
use crate::reference::regions_crossed;
use crate::tracer::Tracer;
use crate::wave::Region;

/// How far a loop may come back from its start and still be `ok`: for an adaptive method, a
/// thousand times its tolerance on the loop's own size (the distance of the start from the
/// centre), which the sweeps of figure 15 stay a hundred times below; for rk4, which promises no
/// tolerance, the loop's size itself.
pub fn closure_bound(tracer: &Tracer, y0: f64, settings: &Settings) -> f64 {
    let size = (y0 - 0.5 * tracer.cell().width).abs();
    if settings.method.info().adaptive() {
        1e3 * (settings.rtol * size + settings.atol)
    } else {
        size
    }
}

/// The status a finished loop has earned: `ok` only for a positive finite period, a closure
/// within [`closure_bound`], and a path seen in the wave exactly when the closed form of its
/// start says it passes through it.
pub(super) fn earned(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
    status: Status,
    period: f64,
    y_end: f64,
    (met_wave, extent): (bool, f64),
) -> (Status, Option<String>) {
    if status == Status::NoReturn {
        let why = if tracer.at_rest(y0) {
            "the start is a stagnation point: the grain is at rest there".to_string()
        } else {
            format!("no loop closed by t_max = {}", shown(settings.t_max))
        };
        return (status, Some(why));
    }
    if status != Status::Ok {
        return (status, None);
    }
    if !(period.is_finite() && period > 0.0) {
        let why = format!("period {} is not a positive finite number", shown(period));
        return (Status::BadPeriod, Some(why));
    }
    // rk4 checks its end time only between its fixed steps' loops; a loop it closes past
    // `t_max` is one no adaptive run would have closed (seen: 25,749 for a period of about 15).
    if period > settings.t_max {
        let why = format!(
            "the loop closed at {}, past t_max = {}",
            shown(period),
            shown(settings.t_max)
        );
        return (Status::NoReturn, Some(why));
    }
    let closure = (y_end - y0).abs();
    let bound = closure_bound(tracer, y0, settings);
    if closure.is_nan() || closure > bound {
        let why = format!(
            "came back {} from its start, more than closure_bound {}",
            shown(closure),
            shown(bound)
        );
        return (Status::OpenLoop, Some(why));
    }
    if met_wave != tracer.loop_meets_wave(y0) {
        let why = if met_wave {
            "seen in the wave, but by the closed form of its start its loop stays outside it"
        } else {
            "never seen in the wave, but by the closed form of its start its loop passes through it"
        };
        return (Status::MissedWave, Some(why.into()));
    }
    if settings.method.info().adaptive() {
        let allowed = CONDITIONING_SHARE * settings.rtol;
        let rounding = conditioning(tracer, y0, extent, settings.method);
        if rounding > allowed {
            let why = format!(
                "rounding alone may put {} on its period, more than the {} allowed",
                shown(rounding),
                shown(allowed)
            );
            return (Status::IllConditioned, Some(why));
        }
    }
    (Status::Ok, None)
}

/// A region the closed form of the loop from `y0` passes through ([`regions_crossed`]) that a
/// region method's run (its pieces, `visited`) never entered, the eye's halves taken as one;
/// `None` for the plain methods, which keep no pieces.
///
/// Next to A or C the loops that pass through a fan part from those that do not: a run whose
/// error in `ψ` reaches past the start's own `ψ - ψ_A` may close a neighbouring loop of another
/// shape. Seen: small grains at `ξ_A + 1e-12` (30:70) at rtol 1e-6 came back 1.4e-8 left of A
/// with the upper fan skipped, 2e-6 of the period off, and their check, at a hundredth of the
/// tolerance, took the same way round, so their bar was 17 times too small. Only a region
/// missed is held against a run, not one visited besides: a closure error may carry a correct
/// loop's end across A or C into its neighbour without anything being skipped (holding its end
/// to its start's region refused such loops).
pub(super) fn skipped(tracer: &Tracer, y0: f64, visited: &[(Region, f64)]) -> Option<Region> {
    if visited.is_empty() {
        return None;
    }
    // The eye's halves share one formula (6.32), so a run's piece in the eye carries the half it
    // entered by, and may cross the midline within it.
    let same = |a: &Region, b: &Region| a == b || (a.is_eye() && b.is_eye());
    regions_crossed(tracer, y0)?
        .into_iter()
        .find(|r| !visited.iter().any(|(v, _)| same(v, r)))
}

/// Why a loop is `missed-wave` when its run never entered `region`, which its closed form passes
/// through ([`skipped`]); `checked` when its checks did no better.
pub(super) fn skipped_reason(region: Region, checked: bool) -> String {
    // The check takes the eye's halves as one ([`skipped`]), and so does the reason.
    let name = if region.is_eye() {
        "eye"
    } else {
        region.name()
    };
    format!(
        "never seen in the {name} region, which by the closed form of its start its loop passes \
         through{}: the run's error reaches across the fan centre next to its start",
        if checked { ", nor by its checks" } else { "" }
    )
}

/// How far past its tolerance a loop's relative error may be put by rounding before it is
/// flagged: the allowance is `10⁴ rtol`.
pub(super) const CONDITIONING_SHARE: f64 = 1e4;

/// Why a loop through the wave that starts next to a wall is not integrated, if it is not.
///
/// Such a loop runs along the edges of the fans at about its own distance `d` from them: small
/// grains by the left wall from the foot of the upper fan at the surface down to C and on to
/// the foot of the lower fan at the base (crossing the midline about `0.75 d` left of C), large
/// grains by the right wall the same way through A. Those edges lie in the cell's interior,
/// where no frame measures a distance from them: the tolerances act on coordinates of order 1.
/// A plain method's run, which steps blindly across the wave, keeps no region to project on,
/// so its period's error grows like `rtol W/d`. Measured (dop853-regions at rtol 1e-10 against
/// rtol 1e-13, before the region methods projected their crossings): 3e-4 of `rtol W/d` at
/// `1e-5` and `1e-6 W` for small grains at 30:70, the error made half in each fan; 2e-3 for
/// dopri5-regions, small grains `5.4e-8 W` from the wall at 90:10, Λ = 2 (found by
/// `tests/trust.rs`). With [`WALL_SHARE`] of it allowed, a plain method's loops within
/// `WALL_SHARE / CONDITIONING_SHARE = 1e-6 W` of their wall are flagged before any work.
///
/// A region method's run by a wall keeps its species' flux stream function at every crossing
/// it locates ([`crate::integrate::projection`]), so it comes back to its pure region on the
/// streamline it left, and its error stays at its tolerance (small grains at `1e-8 … 1e-12 W`,
/// Λ = 1.5, 30:70: within `0.1 rtol` at rtol 1e-10, against a 40-digit quadrature of the
/// closed-form path); it is never flagged. Its cost still grows like `1/d` (the step cap of a
/// fan segment is set where it enters, next to the far fan centre): 2.4 million right-hand
/// sides at `1e-12 W`.
pub(super) fn along_the_fans(tracer: &Tracer, y0: f64, settings: &Settings) -> Option<String> {
    let allowed = CONDITIONING_SHARE * settings.rtol;
    let width = tracer.cell().width;
    let wall = tracer.cell().wall_distance(y0);
    let flagged = settings.method.info().adaptive()
        && !settings.method.uses_regions()
        && tracer.wave().is_some()
        && tracer.loop_meets_wave(y0)
        && WALL_SHARE * settings.rtol * width / wall > allowed;
    flagged.then(|| {
        format!(
            "a loop through the wave starting {} from a wall runs along the fans' edges at \
             about that distance, where a plain method's tolerance acts on distances of order \
             1: it may put more than the {} allowed on its period (a region method computes it)",
            shown(wall),
            shown(allowed)
        )
    })
}

/// The share of `rtol W/d` seen to reach the period of a loop through the wave that starts
/// `d` from a wall (2e-3 at most, see [`along_the_fans`]), rounded up.
const WALL_SHARE: f64 = 1e-2;

/// The relative error that rounding alone may put on the period of a loop from `y0` reaching
/// `extent` across the cell, for a run by `method`. A loop that shrinks onto a fan centre
/// (figure 15) is computed from differences of positions and of `ψ` that lose digits in
/// proportion (the fan formulas (6.21), (6.27) divide by the distance to A or C): about
/// `1000 ulp(y)/extent`, measured against the exact reference (errors came out below it at
/// every tolerance of every method). Next to a wall the start loses nothing: the run measures
/// from the wall ([`crate::integrate`]'s frames), where the start is exact, and `sin(πy/W)` is
/// evaluated from the distance itself. But a loop through the wave from `d` off a wall runs
/// along the fans' edges at about that distance, in formulas of the cell's own coordinates:
/// - A plain method's run carries the rounding there back to its pure region: against a
///   40-digit quadrature of the closed-form path (`tests/tools/mp_small_loop.py`; small grains,
///   Λ = 0.05, 1:99) dop853-regions, before it projected its crossings, came out `1e-2 ε W/d` off
///   at `d = 1e-6, 1e-5, 1e-4 W` (2e-12 of the period at 1e-6 W, the same at rtol 1e-12 and
///   1e-13). `WALL_ROUNDING` times `ε W/d` is added.
/// - A region method's run by a wall from the species' own pure region comes back on the
///   streamline it left ([`crate::integrate::projection`]), and what rounding leaves is in the wave's own times, most where the
///   loop passes the far fan centre within `~d` of the midline (`|v| ~ √d`): against the same
///   references, at rtol 1e-12 and 1e-13 alike, `0.03-0.06 ε √(W/d)` of the period (Λ = 1.5,
///   30:70, `1e-8 … 1e-12 W`, small and large grains), `1.6` (Λ = 0.05, 1:99, `1e-6 W`) and
///   `6-110` (Λ = 100, 1:99, `1e-9 … 1e-3 W`, all of it in the lower fan). `WALL_SQRT_ROUNDING`
///   `max(1, Λ) ε √(W/d)` is added.
///
/// A loop that never meets the wave (every bulk loop) moves with the bulk (4.16)-(4.17) and
/// meets no fan formula: around the vortex centre, an elliptic point, its period depends on its
/// size only to second order, and its state is measured from the centre, where the start
/// converts exactly (Sterbenz); next to a wall it is measured from the wall. What rounding leaves
/// is an ulp. Flagged by the fan-centre rule, bulk loops `1e-6 … 1e-10` from the vortex centre
/// were `ill-conditioned`; computed, they came out within 8e-12 of the closed form, inside their
/// bars (`tests/loops.rs`).
pub fn conditioning(tracer: &Tracer, y0: f64, extent: f64, method: Method) -> f64 {
    if !tracer.loop_meets_wave(y0) {
        return f64::EPSILON;
    }
    let width = tracer.cell().width;
    let ulp = y0.abs().max(width) * f64::EPSILON;
    let wall = tracer.cell().wall_distance(y0).max(f64::MIN_POSITIVE);
    let along = if crate::integrate::projection::projects(tracer, method, y0) {
        let lambda = tracer.wave().map_or(1.0, |w| w.lambda);
        WALL_SQRT_ROUNDING * lambda.max(1.0) * f64::EPSILON * (width / wall).sqrt()
    } else {
        WALL_ROUNDING * f64::EPSILON * width / wall
    };
    1e3 * ulp / extent.max(f64::MIN_POSITIVE) + along
}

/// The share of `ε W/d` that rounding puts on a plain method's loop through the wave from `d`
/// off a wall (see [`conditioning`]): five times the `1e-2` measured.
const WALL_ROUNDING: f64 = 5e-2;

/// The share of `max(1, Λ) ε √(W/d)` that rounding puts on a region method's loop through the
/// wave from `d` off a wall (see [`conditioning`]): 2.5 times the most measured (1.6 at Λ =
/// 0.05, 1.1 at Λ = 100).
const WALL_SQRT_ROUNDING: f64 = 4.0;
