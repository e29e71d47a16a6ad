//! Error bars: every integrated loop checked by a second run (a bulk loop by its closed form),
//! the closed form's own bar, the period's `period_error` and the `uncertain` status of a loop
//! whose bar is too wide (see the README, "Error bars").

use super::{
    Loop, LoopResult, Measure, Observer, Solver, Tracer, conditioning, each_start, integrate_loop,
    integrated, measure_with, rerun_budget, status,
};
use crate::integrate::{Settings, Status, projection};
use crate::number::shown;

/// An `ok` loop's error bar may be at most this multiple of `rtol` of its period (as the
/// approach study allows); a wider bar makes it `uncertain`.
pub const ERROR_BAR_MULTIPLE: f64 = 1e4;
/// The check run's tolerances, as a share of the run's.
pub const CHECK_TOLERANCE_SHARE: f64 = 1e-2;
/// rk4's check: dop853-regions at this tolerance. rk4 steps blindly across the wave's jumps
/// and its error there depends on where its steps fall, so a run at a quarter of the step
/// left bars up to 1,800 times too small (the accuracy study, small and large grains).
pub const RK4_CHECK_RTOL: f64 = 1e-12;
/// At or above this `rtol` the sibling scheme checks every loop (see [`measure_checked`]).
pub const LOOSE_RTOL: f64 = 1e-6;
/// Rounding ulps added to every bar: what summing a period's pieces may leave.
pub(super) const CHECK_ULPS: f64 = 100.0;
/// Starts this close to a fan centre (A, C or their mirrors), as a share of W, are checked by
/// the sibling scheme too (see [`measure_checked`]).
pub const FAN_NEIGHBOURHOOD: f64 = 1e-3;

/// How far from the start, in its ulps, the sibling check next to a fan centre starts.
pub const FAN_START_ULPS: f64 = 16.0;

/// The other Dormand-Prince pair, with the same handling of the field's boundaries: its error
/// next to a fan centre does not share the run's.
fn sibling(m: crate::integrate::Method) -> Option<crate::integrate::Method> {
    use crate::integrate::Method::*;
    match m {
        Dop853 => Some(Dopri5),
        Dopri5 => Some(Dop853),
        Dop853Regions => Some(Dopri5Regions),
        Dopri5Regions => Some(Dop853Regions),
        Rk4 => None,
    }
}

/// Whether `y0` lies within [`FAN_NEIGHBOURHOOD`]` W` of a fan centre or its mirror.
pub(super) fn next_to_fan_centre(tracer: &Tracer, y0: f64) -> bool {
    let Some(w) = tracer.wave() else {
        return false;
    };
    let width = tracer.cell().width;
    [w.xi_a, w.xi_c, width - w.xi_a, width - w.xi_c]
        .iter()
        .any(|c| (y0 - c).abs() < FAN_NEIGHBOURHOOD * width)
}

/// The settings of a run's check: a hundredth of its tolerances; for rk4, dop853-regions at
/// [`RK4_CHECK_RTOL`].
pub fn check_settings(s: &Settings) -> Settings {
    if s.method.is_fixed_step() {
        return Settings {
            method: crate::integrate::Method::Dop853Regions,
            rtol: RK4_CHECK_RTOL,
            atol: RK4_CHECK_RTOL * 1e-2,
            ..*s
        };
    }
    Settings {
        rtol: (s.rtol * CHECK_TOLERANCE_SHARE).max(CHECK_RTOL_FLOOR),
        atol: s.atol * CHECK_TOLERANCE_SHARE,
        ..*s
    }
}

/// The tightest check: below it dop853 stops on max-steps (a run at 1e-13 checked at 1e-15).
pub const CHECK_RTOL_FLOOR: f64 = 1e-14;

/// [`measure_with`], with the period's error bar.
///
/// A bulk loop's period is checked by its closed form (`bulk_checked`). Any other integrated
/// loop is run again at a hundredth of its tolerances (rk4 by dop853-regions at
/// [`RK4_CHECK_RTOL`]) and its bar is twice the change, plus what rounding of the start may put
/// on it ([`conditioning`]) and the check's own `rtol` of the period. Where the method keeps
/// its tolerance proportionally the check's own error is a hundredth of the run's, so the
/// change is the run's error within 1 %; twice it leaves room for a method that converges
/// unevenly across the wave's shocks (the plain methods, seen up to 4.7 times beyond a single
/// change). An `ok` loop whose bar exceeds [`ERROR_BAR_MULTIPLE`] `× rtol` of its period, or
/// whose check did not close, is `uncertain`, and keeps its period and bar; a check may take at
/// most a hundred times the run's steps (`rerun_budget`). The closed form carries its own
/// bar (`exact_bar`, as [`super::exact`] gives it).
pub fn measure_checked(tracer: &Tracer, y0: f64, solver: &Solver, what: Measure) -> LoopResult {
    let Solver::Integrate(settings) = solver else {
        return measure_with(tracer, y0, solver, what);
    };
    let (mut r, skipped) = integrated(tracer, y0, settings, what);
    let Some(period) = r.period else {
        return r;
    };
    if tracer.species() == crate::tracer::Species::Bulk && what == Measure::Period {
        return bulk_checked(tracer, y0, settings, r, period);
    }
    let check = Settings {
        max_steps: rerun_budget(settings, r.steps),
        ..check_settings(settings)
    };
    let mut checks = vec![check];
    // Next to a fan centre the run's error was seen to stall as its tolerance falls (the
    // continued fan formula (6.21)/(6.27) inside a step), and a check by the same scheme
    // stalls with it; the sibling scheme's error there is its own. At loose tolerances, where
    // a run is cheap, the check's own error need not be a hundredth of the run's (seen: a
    // bar 10 times too small at rtol 1e-4, Λ = 0.05): the sibling checks those too.
    let loose = settings.method.info().adaptive() && settings.rtol >= LOOSE_RTOL;
    let fan = next_to_fan_centre(tracer, y0);
    if (fan || loose)
        && let Some(m) = sibling(settings.method)
    {
        checks.push(Settings { method: m, ..check });
    }
    // Next to a fan centre the period hangs on the start's last bits: the fan formulas
    // (6.21)/(6.27) divide by the distance to A or C. Seen: an ulp of `sin(πy/W)` moved the
    // closed-form period 1e-9 right of A (30:70) by 8e-12 of itself, four times the checks'
    // change. The sibling check starts [`FAN_START_ULPS`] ulps away, so that its change
    // carries what rounding of the start does. Not for a run kept on its species' flux stream
    // function by a wall ([`projection::projects`]): its start's distance from the wall is
    // held exactly by the walls' frames, and what rounding leaves on its loop is the
    // conditioning term below (measured, `loops::conditioning`); 16 ulps of `y0` there are
    // `16 ulp(W)/d` of that distance, another loop. Seen at Λ = 0.05, 1:99, where C lies
    // `3.2e-5` from the right wall: large grains from `1e-10` to `1e-12 W` (at rtol 1e-12 from
    // `1e-8 W`) all `uncertain`, with bars growing like `1/d` to 2.3e-4 of the period; from the
    // start itself their bars are a thousandth as wide, and cover the closed form's periods.
    let moved = fan && !projection::projects(tracer, settings.method, y0);
    let starts: Vec<f64> = checks
        .iter()
        .enumerate()
        .map(|(i, _)| {
            if moved && i > 0 {
                y0 + FAN_START_ULPS * y0.abs() * f64::EPSILON
            } else {
                y0
            }
        })
        .collect();
    let mut bar: Option<f64> = None;
    let mut drift_bar: f64 = 0.0;
    let mut failed = Vec::new();
    // A run that skipped a region of its closed form ([`status::skipped`]) may have closed a
    // neighbouring loop of another shape; its bar holds only if a check took the right way
    // round (then the change carries the difference of the two loops). Asked only of a run
    // that skipped one, so that the others' checks cost no second look at the closed form.
    // Seen: small grains `1e-11` right of A (30:70) at rtol 1e-8, the upper fan skipped,
    // 1.3e-5 of the period off and inside a bar its check made; at rtol 1e-6 the check skipped
    // it too and the bar was 61 times too small.
    let mut confirmed = false;
    for (c, &from) in checks.iter().zip(&starts) {
        let Loop {
            status,
            t,
            stats,
            dx,
            extent,
            unit,
            residence,
            ..
        } = integrate_loop(tracer, from, c, what);
        r.check_rhs_evals += stats.rhs_evals;
        confirmed |= skipped.is_some()
            && status == Status::Ok
            && status::skipped(tracer, from, &residence).is_none();
        // A check that did not finish leaves the loop without a bar: the other check alone
        // was seen to give bars 8 times too small where one failed (next to A at rtol 1e-4),
        // and a fallback a few times tighter than the run did the same.
        if !(status == Status::Ok && t.is_finite() && t > 0.0) {
            let cap = if status == Status::MaxSteps {
                format!(" after {} steps", c.max_steps)
            } else {
                String::new()
            };
            failed.push(format!(
                "{} at rtol {} ended {}{cap}",
                c.method.info().name,
                shown(c.rtol),
                status.name()
            ));
            break;
        }
        // Rounding of the start, and the run's absolute tolerance against the loop's size:
        // a loop smaller than `atol` (in the units its state is measured in, which the check
        // picks as the run does: both tolerances are a hundredth of the run's) is not held to
        // its tolerance by either run. And the check's own relative tolerance: the change is
        // the run's error only while the check's error is the smaller, and nothing measures
        // the check's below what its tolerance allows. Seen: small grains at 0.05 W, Λ = 0.05,
        // rtol 1e-8 with atol 1e-12, 6.9e-11 off where the check was 6.2e-11 off the same way
        // (the runs' errors do not fall between rtol 1e-8 and 1e-10 there), a bar 3 times too
        // small.
        let rounding = (conditioning(tracer, y0, extent, settings.method)
            + settings.atol * unit / extent.max(f64::MIN_POSITIVE)
            + c.rtol
            + CHECK_ULPS * f64::EPSILON)
            * period;
        bar = Some(bar.unwrap_or(0.0).max(2.0 * (period - t).abs() + rounding));
        if let (Some(u), Some(dx)) = (r.drift, dx) {
            drift_bar = drift_bar.max(2.0 * (u - dx / t).abs() + rounding / period * u.abs());
        }
    }
    if let Some(region) = skipped
        && !confirmed
    {
        return r.missed(region, true);
    }
    let (Some(bar), true) = (bar, failed.is_empty()) else {
        r.status = Status::Uncertain;
        r.reason = Some(format!(
            "its check did not finish ({}): no error bar",
            failed.join("; ")
        ));
        return r;
    };
    r.period_error = Some(bar);
    if r.drift.is_some() {
        r.drift_error = Some(drift_bar);
    }
    earn(settings, r, bar, period)
}

/// A bulk loop's error bar, from its closed-form period (the AGM of
/// [`crate::reference::bulk_period`], to [`crate::reference::BULK_PERIOD_ULPS`]) instead of a
/// check run: the change is then the run's error itself, and costs no integration (the check
/// runs were 1.6 times the runs' right-hand sides on the figure-15 sweep's bulk loops). The
/// bar adds what rounding of the start may put on the period ([`conditioning`]), the closed
/// form's own ulps and [`CHECK_ULPS`]; the drift has no closed form, so a run measuring it is
/// checked by a second run as every other loop.
fn bulk_checked(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
    mut r: LoopResult,
    period: f64,
) -> LoopResult {
    let exact = crate::reference::bulk_period(&tracer.cell(), y0);
    let bar = (period - exact).abs()
        + (conditioning(tracer, y0, f64::INFINITY, settings.method)
            + (crate::reference::BULK_PERIOD_ULPS + CHECK_ULPS) * f64::EPSILON)
            * exact.abs();
    r.period_error = Some(bar);
    earn(settings, r, bar, period)
}

/// The `uncertain` status of an adaptive method's loop whose bar exceeds
/// [`ERROR_BAR_MULTIPLE`] `× rtol` of its period (or is not a number).
fn earn(settings: &Settings, mut r: LoopResult, bar: f64, period: f64) -> LoopResult {
    let adaptive = settings.method.info().adaptive();
    if adaptive && (bar.is_nan() || bar > ERROR_BAR_MULTIPLE * settings.rtol * period) {
        r.status = Status::Uncertain;
        r.reason = Some(format!(
            "its error bar {} ({} of the period) is wider than {} × rtol",
            shown(bar),
            shown(bar / period),
            shown(ERROR_BAR_MULTIPLE)
        ));
    }
    r
}

/// The closed form's error bar for the loop `e` from `y0`: the quadrature's own estimate over
/// the pieces, what rounding of their crossings may put on them, the rounding of the period
/// itself, and next to a fan centre what the rounding of the start does (`start_rounding`,
/// from neighbouring loops accepted at the quadrature `share` that `e` was, as
/// [`crate::reference::exact_loop_within`] takes it). Where that cannot be measured,
/// `unmeasured` stands in for it, or without one the bar is `Err` with the reason
/// ([`START_UNMEASURED`]). The mixing analysis's residence of loops carries the same bar.
pub fn exact_bar(
    tracer: &Tracer,
    y0: f64,
    e: &crate::reference::ExactLoop,
    share: f64,
    unmeasured: Option<f64>,
) -> Result<f64, String> {
    let start = if next_to_fan_centre(tracer, y0) {
        match (start_rounding(tracer, y0, e.period, share), unmeasured) {
            (Ok(b), _) => b,
            (Err(_), Some(b)) => b,
            (Err(why), None) => return Err(why),
        }
    } else {
        0.0
    };
    // Bulk loops meet no wave, and their pieces have no crossings to round.
    let lambda = tracer.wave().map_or(f64::INFINITY, |w| w.lambda);
    Ok(e.pieces.iter().map(|p| p.time_bar_at(lambda)).sum::<f64>()
        + CHECK_ULPS * f64::EPSILON * e.period
        + start)
}

/// How far the closed-form period from `y0` may be moved by the rounding of its start: the
/// loop is the streamline `ψ_m(y0) = -sin(πy0/W)/4` (6.7), which double arithmetic holds only to
/// a few ulps, and next to a fan centre the period hangs on the start's last bits (its loop
/// through the fans changes on the scale of the distance to A or C). Measured as the change of
/// the period over [`START_ULPS`] ulps of `y0` (inwards, or outwards where inwards is out of
/// reach), per ulp, times the ulps of `y0` that `4ε|ψ_m|` amounts to (at least 2, at most 64).
/// Seen (an adversarial round against `tests/tools/mp_small_loop.py`): small grains `1e-11`
/// from A at Λ = 0.05, 90:10, 1.06e-10 off with a bar of 1.07e-11, and 24 more such starts at
/// Λ = 0.05 and 0.3 up to 5.6 times outside; one ulp of `y0` moved such a period by up to 8
/// times its bar.
fn start_rounding(tracer: &Tracer, y0: f64, period: f64, share: f64) -> Result<f64, String> {
    let cell = tracer.cell();
    let step = START_ULPS * y0.abs().max(f64::MIN_POSITIVE) * f64::EPSILON;
    let (lo, hi) = tracer.domain();
    let inwards = if y0 - lo < hi - y0 { step } else { -step };
    let other = [y0 + inwards, y0 - inwards]
        .into_iter()
        .filter(|&y| y > lo && y < hi)
        .find_map(|y| {
            crate::reference::exact_loop_within(tracer, y, share)
                .ok()
                .map(|e| e.period)
        })
        .ok_or_else(|| START_UNMEASURED.to_string())?;
    let per_ulp = (other - period).abs() / START_ULPS;
    let psi = cell.psi_mid(y0).abs();
    let slope = cell.dpsi_mid(y0).abs() * y0.abs() * f64::EPSILON;
    let ulps = if slope > 0.0 {
        (4.0 * f64::EPSILON * psi / slope).clamp(2.0, 64.0)
    } else {
        64.0
    };
    Ok(per_ulp * ulps)
}

/// The ulps of `y0` over which [`start_rounding`] measures the period's change: enough that the
/// change is the period's slope and not the two loops' own rounding.
const START_ULPS: f64 = 16.0;

/// Why the rounding of a start cannot be measured (`START_ULPS` is the 16).
pub const START_UNMEASURED: &str = "the rounding of the start cannot be measured: the closed \
     form does not reach the starts 16 ulps either side of it";

/// [`super::sweep`] with every loop's error bar ([`measure_checked`]).
pub fn sweep_checked(
    tracer: &Tracer,
    starts: &[f64],
    solver: &Solver,
    what: Measure,
    observer: &dyn Observer,
) -> Vec<LoopResult> {
    each_start(starts, observer, |y0| {
        measure_checked(tracer, y0, solver, what)
    })
}
