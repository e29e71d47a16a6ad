//! Loop periods (figure 15): the time a tracer takes from the midline `z = 1/2` at `y0` back to
//! the midline in the same direction, integrated or exact, for sweeps of starts run in parallel.

use crate::integrate::{Method, Settings, Stats, Status, power_of_two_at_most, run_loop_in};
use crate::number::shown;
use crate::observe::Observer;
use crate::tracer::{Species, Tracer};
use crate::zone::{RegionKey, Regional};
use serde::{Deserialize, Serialize};

mod bars;
mod status;
mod sweep;
pub use bars::{
    CHECK_RTOL_FLOOR, CHECK_TOLERANCE_SHARE, ERROR_BAR_MULTIPLE, FAN_NEIGHBOURHOOD, LOOSE_RTOL,
    RK4_CHECK_RTOL, START_UNMEASURED, check_settings, exact_bar, measure_checked, sweep_checked,
};
use status::{CONDITIONING_SHARE, along_the_fans, earned, skipped, skipped_reason};
pub use status::{closure_bound, conditioning};
use sweep::each_start;
pub use sweep::{LoopsData, Prepared, Starts, Sweep, SweepError, sweep};

/// How a period is measured: by an integrator, or from the closed-form paths (`reference`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub enum LoopMethod {
    Integrator(Method),
    Exact,
}

impl Default for LoopMethod {
    fn default() -> Self {
        LoopMethod::Integrator(Method::default())
    }
}

impl LoopMethod {
    /// The name of the default method, as the command line takes it.
    pub fn default_name() -> String {
        LoopMethod::default().into()
    }
}

impl std::str::FromStr for LoopMethod {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s == "exact" {
            return Ok(LoopMethod::Exact);
        }
        s.parse().map(LoopMethod::Integrator).map_err(|_| {
            format!(
                "{s:?} is not a method: use one of {}, exact",
                Method::ALL.map(|m| m.name()).join(", ")
            )
        })
    }
}

impl TryFrom<String> for LoopMethod {
    type Error = String;
    fn try_from(s: String) -> Result<Self, String> {
        s.parse()
    }
}

impl From<LoopMethod> for String {
    fn from(m: LoopMethod) -> String {
        match m {
            LoopMethod::Integrator(m) => m.name().into(),
            LoopMethod::Exact => "exact".into(),
        }
    }
}

/// The measurement: an integration with these settings, or the exact reference. Serialised as
/// the settings, or as `"exact"`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver {
    Integrate(Settings),
    /// The closed form, with the loops that take longer than `t_max` given up on as the
    /// integrators give them up (`no-return`).
    Exact {
        t_max: f64,
    },
}

impl Serialize for Solver {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Solver::Integrate(settings) => settings.serialize(s),
            Solver::Exact { .. } => s.serialize_str("exact"),
        }
    }
}

/// What a loop measures besides its period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Measure {
    /// The projected system (7.1)-(7.2) alone.
    Period,
    /// Also `x` (7.4), for the mean downslope speed `Δx/T`.
    PeriodAndDrift,
}

/// One measured loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopResult {
    pub species: Species,
    pub y0: f64,
    /// `None` unless `status` is ok (or `uncertain`, where it comes with its too wide bar).
    pub period: Option<f64>,
    /// An estimate of the absolute error of `period` (see [`measure_checked`]): for an
    /// integrator twice the change from a check run at a hundredth of the tolerance (for rk4,
    /// by dop853-regions at 1e-12) plus what rounding of the start alone may put on it, and for
    /// a bulk loop's period its distance from the closed form; for the closed form the
    /// quadrature's own estimate. `None` where not checked.
    pub period_error: Option<f64>,
    /// `|y_return - y0|`; `None` unless `status` is ok.
    pub closure_error: Option<f64>,
    /// Mean downslope speed over the loop, `Δx/T` (in the `x` units of the README); measured
    /// only when asked for, since it needs the 3-D system.
    pub drift: Option<f64>,
    /// The error bar of `drift`, as `period_error`'s (integrators only).
    pub drift_error: Option<f64>,
    /// Work of the primary run (the check run's is `check_rhs_evals`, so that the cost of a
    /// method stays comparable with and without its check).
    pub rhs_evals: u64,
    pub steps: u64,
    pub rejected: u64,
    pub events: u64,
    /// Right-hand sides the check run took (0 without one).
    pub check_rhs_evals: u64,
    pub status: Status,
    /// Why the status is not `ok`, for a person: what was measured against what was allowed
    /// where the check knows it (`None` when `ok`).
    pub reason: Option<String>,
    /// The time the loop spends in each region of the wave and each half of the cell, where
    /// the method can tell: the exact loops in full (bulk loops, which carry no wave, by half
    /// only), the region methods by region (their pieces end at located boundaries), the plain
    /// methods not at all. `None` unless `status` is ok.
    pub time_in: Regional<Option<f64>>,
}

impl LoopResult {
    fn new(tracer: &Tracer, y0: f64, status: Status, stats: Stats) -> LoopResult {
        LoopResult {
            species: tracer.species(),
            y0,
            period: None,
            period_error: None,
            closure_error: None,
            drift: None,
            drift_error: None,
            rhs_evals: stats.rhs_evals,
            steps: stats.steps,
            rejected: stats.rejected,
            events: stats.events,
            check_rhs_evals: 0,
            status,
            reason: status.reason().map(String::from),
            time_in: Regional::default(),
        }
    }

    /// `missed-wave`, without its period: its run never entered `region`, which its closed
    /// form passes through (nor did its checks, if `checked`).
    fn missed(self, region: crate::wave::Region, checked: bool) -> LoopResult {
        LoopResult {
            period: None,
            period_error: None,
            closure_error: None,
            drift: None,
            drift_error: None,
            status: Status::MissedWave,
            reason: Some(skipped_reason(region, checked)),
            time_in: Regional::default(),
            ..self
        }
    }

    /// With `reason` in place of the status' own.
    fn because(mut self, reason: Option<String>) -> LoopResult {
        if reason.is_some() {
            self.reason = reason;
        }
        self
    }
}

/// Integrates one loop of the projected system (the 3-D one for [`Measure::PeriodAndDrift`]).
pub fn measure(tracer: &Tracer, y0: f64, settings: &Settings) -> LoopResult {
    measure_with(tracer, y0, &Solver::Integrate(*settings), Measure::Period)
}

/// The exact loop (`reference`), as a result: no work, closure exact by (A20) and (B7).
pub fn exact(tracer: &Tracer, y0: f64, what: Measure) -> LoopResult {
    let e = crate::reference::exact_loop(tracer, y0);
    let status = e
        .as_ref()
        .map(|_| Status::Ok)
        .unwrap_or_else(|e| e.status());
    let reason = e.as_ref().err().map(|e| e.to_string());
    let mut r = LoopResult::new(tracer, y0, status, Stats::default()).because(reason);
    if let Ok(e) = e {
        let bar = match bars::exact_bar(tracer, y0, &e, crate::reference::QUADRATURE_SHARE, None) {
            Ok(b) => b,
            Err(why) => {
                return LoopResult::new(tracer, y0, Status::OutOfReach, Stats::default())
                    .because(Some(why));
            }
        };
        if !bar.is_finite() {
            let why = format!("its error bar {} is not a finite number", shown(bar));
            return LoopResult::new(tracer, y0, Status::OutOfReach, Stats::default())
                .because(Some(why));
        }
        r.period = Some(e.period);
        r.period_error = Some(bar);
        r.closure_error = Some(0.0);
        r.drift = (what == Measure::PeriodAndDrift).then_some(e.drift);
        let species = tracer.species();
        let by_region = species != Species::Bulk;
        let time = crate::reference::time_by_zone(
            e.pieces
                .iter()
                .map(|p| (crate::reference::piece_region(species, p), p)),
        );
        r.time_in = Regional::from_fn(|k| {
            (by_region || matches!(k, RegionKey::Upper | RegionKey::Lower)).then(|| time.get(k))
        });
    }
    r
}

/// [`exact`], with a loop longer than `t_max` reported as `no-return`, as an integrator
/// stopped at `t_max` would report it.
pub fn exact_until(tracer: &Tracer, y0: f64, what: Measure, t_max: f64) -> LoopResult {
    let r = exact(tracer, y0, what);
    match r.period {
        Some(t) if t > t_max => LoopResult::new(tracer, y0, Status::NoReturn, Stats::default())
            .because(Some(format!(
                "the exact loop takes {}, longer than t_max = {}",
                shown(t),
                shown(t_max)
            ))),
        _ => r,
    }
}

/// One integrated loop, of the projected system or (for the drift) the 3-D one: what
/// [`measure_with`] and the checks of [`measure_checked`] read off it.
struct Loop {
    /// The cell length of one unit of the run's state about its origin ([`integrate_loop`]).
    unit: f64,
    status: Status,
    t: f64,
    y_end: f64,
    stats: Stats,
    /// `Δx` over the loop, with the 3-D system.
    dx: Option<f64>,
    met_wave: bool,
    extent: f64,
    residence: Vec<(crate::wave::Region, f64)>,
}

/// One loop by an integrator.
///
/// A loop so small that `atol` held it to less than its `rtol` (`atol > rtol · extent`) is run
/// again with its state in units of a power of two at most its extent, where `atol` acts
/// relative to the loop's own size as `rtol` does: next to a fan centre such loops were off by
/// `atol / extent` (large grains 6e-8 beyond `ỹ_C` at 50:50, a loop `1.3e-7` across: 1.4e-5 at
/// rtol 1e-10; 2.7e-9 run again). Not where rounding alone would leave the loop
/// `ill-conditioned` anyway ([`conditioning`]): there the velocity, a difference of terms of
/// order 1 next to a stagnation point, is too noisy for the tolerance, and the second run
/// stopped on `max-steps` after 2 million steps. The second run gets at most
/// [`rerun_budget`] steps; if it does not come back `ok`, the first stands. Its work is counted
/// with the first's.
fn integrate_loop(tracer: &Tracer, y0: f64, settings: &Settings, what: Measure) -> Loop {
    let run = |settings: &Settings, unit: f64| match what {
        Measure::PeriodAndDrift => Loop::of(run_loop_in::<3, 4>(tracer, y0, settings, unit), unit),
        Measure::Period => Loop::of(run_loop_in::<2, 3>(tracer, y0, settings, unit), unit),
    };
    let first = run(settings, 1.0);
    let extent = first.extent;
    let unit = power_of_two_at_most(extent);
    // A loop of order 1 gains nothing from a unit of its own order (an `atol` set far above
    // `rtol` made every loop "small" and doubled the work of all of them).
    let small = extent > 0.0 && settings.atol > settings.rtol * extent && unit <= SMALL_UNIT;
    let reachable =
        conditioning(tracer, y0, extent, settings.method) <= CONDITIONING_SHARE * settings.rtol;
    if first.status != Status::Ok || !settings.method.info().adaptive() || !small || !reachable {
        return first;
    }
    let budget = Settings {
        max_steps: rerun_budget(settings, first.stats.steps),
        ..*settings
    };
    let mut second = run(&budget, unit);
    second.stats += first.stats;
    if second.status != Status::Ok {
        let mut first = first;
        first.stats = second.stats;
        return first;
    }
    second
}

/// The most steps a second run of a loop may take, a small loop's ([`integrate_loop`]) or a
/// check ([`measure_checked`]), after a first that took `steps`: a hundred times as many (at
/// least a million: a check at `atol` 1e-20 of a run of 80 steps took 17,000, and by the walls
/// at Λ = 100, 1:99 (`1.85e-9`) a run of 8,602 steps at rtol 1e-12 has a check at 1e-14 of
/// 804,000, most of them in the upper fan), within the settings' own `max_steps`. At a
/// hundredth of the tolerance a Dormand-Prince pair needs 1.8-2.5 times the steps; next to a
/// fan centre checks that never converge ran to the full two million steps (15.8 million
/// right-hand sides, 1.4 s, for large grains 5e-15 beyond `ξ_C` at Λ = 100, 30:70, whose run
/// took 68 steps).
fn rerun_budget(settings: &Settings, steps: u64) -> u64 {
    settings.max_steps.min(RERUN_STEPS * steps.max(10_000))
}

/// See [`rerun_budget`].
const RERUN_STEPS: u64 = 100;

impl Loop {
    /// What a loop's run leaves to measure; `Δx` when it ran the 3-D system.
    fn of<const N: usize>(r: crate::integrate::Run<N>, unit: f64) -> Loop {
        Loop {
            unit,
            status: r.status,
            t: r.t,
            y_end: r.state[0],
            stats: r.stats,
            dx: (N == 3).then(|| r.state[2]),
            met_wave: r.met_wave,
            extent: r.extent,
            residence: r.residence,
        }
    }
}

/// Measures one loop by `solver`. A region method's loop that never entered a region its
/// closed form passes through is `missed-wave` (`status::skipped`).
pub fn measure_with(tracer: &Tracer, y0: f64, solver: &Solver, what: Measure) -> LoopResult {
    let settings = match solver {
        Solver::Exact { t_max } => return exact_until(tracer, y0, what, *t_max),
        Solver::Integrate(s) => s,
    };
    match integrated(tracer, y0, settings, what) {
        (r, Some(region)) => r.missed(region, false),
        (r, None) => r,
    }
}

/// One loop by an integrator, and the region its closed form passes through that an `ok` run
/// never entered, if any (left to the caller: [`measure_checked`] asks its checks first).
fn integrated(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
    what: Measure,
) -> (LoopResult, Option<crate::wave::Region>) {
    if let Some(why) = along_the_fans(tracer, y0, settings) {
        let r = LoopResult::new(tracer, y0, Status::IllConditioned, Stats::default());
        return (r.because(Some(why)), None);
    }
    let Loop {
        status,
        t,
        y_end,
        stats,
        dx,
        met_wave,
        extent,
        residence,
        ..
    } = integrate_loop(tracer, y0, settings, what);
    let seen = (met_wave, extent);
    let (status, reason) = earned(tracer, y0, settings, status, t, y_end, seen);
    let skipped = (status == Status::Ok)
        .then(|| skipped(tracer, y0, &residence))
        .flatten();
    let mut r = LoopResult::new(tracer, y0, status, stats).because(reason);
    if status == Status::Ok {
        r.period = Some(t);
        r.drift = dx.map(|dx| dx / t);
        r.closure_error = Some((y_end - y0).abs());
        if !residence.is_empty() {
            let mut time = Regional::<f64>::default();
            for (region, dt) in residence {
                *time.get_mut(RegionKey::of_region(region)) += dt;
            }
            r.time_in = Regional::from_fn(|k| {
                (!matches!(k, RegionKey::Upper | RegionKey::Lower)).then(|| time.get(k))
            });
        }
    }
    (r, skipped)
}

/// The largest unit a small loop is run again in ([`integrate_loop`]): loops under `1/32`
/// across (in units of the depth).
const SMALL_UNIT: f64 = 1.0 / 64.0;
