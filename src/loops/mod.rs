//! Loop periods (figure 15): the time a tracer takes from the midline `z = 1/2` at `y0` back to
//! the midline in the same direction, integrated or exact, for sweeps of starts run in parallel.

use crate::flow::Flow;
use crate::integrate::{Method, Settings, Stats, Status, power_of_two_at_most, run_loop_in};
use crate::number::shown;
use crate::observe::Observer;
use crate::tracer::{Species, StartError, Tracer};
use crate::wave::{Wave, WaveError};
use crate::zone::{RegionKey, Regional};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

mod bars;
pub use bars::{
    CHECK_RTOL_FLOOR, CHECK_TOLERANCE_SHARE, ERROR_BAR_MULTIPLE, FAN_NEIGHBOURHOOD, LOOSE_RTOL,
    RK4_CHECK_RTOL, check_settings, measure_checked, sweep_checked,
};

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
    /// by dop853-regions at 1e-12) plus what rounding of the start alone may put on it; for the
    /// closed form the quadrature's own estimate. `None` where not checked.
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
        r.period = Some(e.period);
        // The quadrature's own estimate over the pieces, and the rounding of the period itself.
        r.period_error = Some(
            e.pieces.iter().map(|p| p.time_error).sum::<f64>()
                + bars::CHECK_ULPS * f64::EPSILON * e.period,
        );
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
/// rtol 1e-10; 2.7e-9 run again). Not where rounding alone would leave the loop `ill-conditioned` anyway ([`conditioning`]): there the
/// velocity, a difference of terms of order 1 next to a stagnation point, is too noisy for
/// the tolerance, and the second run stopped on `max-steps` after 2 million steps. The second
/// run gets at most a hundred times the first's steps; if it does not come back `ok`, the
/// first stands. Its work is counted with the first's.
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
    let reachable = conditioning(tracer, y0, extent) <= CONDITIONING_SHARE * settings.rtol;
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
/// least 100,000: a check at `atol` 1e-20 of a run of 80 steps took 17,000), within the
/// settings' own `max_steps`. At a hundredth of the tolerance a
/// Dormand-Prince pair needs 1.8-2.5 times the steps; next to a fan centre checks that never
/// converge ran to the full two million steps (15.8 million right-hand sides, 1.4 s, for large
/// grains 5e-15 beyond `ξ_C` at Λ = 100, 30:70, whose run took 68 steps).
fn rerun_budget(settings: &Settings, steps: u64) -> u64 {
    settings.max_steps.min(RERUN_STEPS * steps.max(1_000))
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

/// Measures one loop by `solver`.
pub fn measure_with(tracer: &Tracer, y0: f64, solver: &Solver, what: Measure) -> LoopResult {
    let settings = match solver {
        Solver::Exact { t_max } => return exact_until(tracer, y0, what, *t_max),
        Solver::Integrate(s) => s,
    };
    if let Some(why) = along_the_fans(tracer, y0, settings) {
        return LoopResult::new(tracer, y0, Status::IllConditioned, Stats::default())
            .because(Some(why));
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
    r
}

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
fn earned(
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
        let rounding = conditioning(tracer, y0, extent);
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

/// How far past its tolerance a loop's relative error may be put by rounding before it is
/// flagged: the allowance is `10⁴ rtol`.
const CONDITIONING_SHARE: f64 = 1e4;

/// Why a loop through the wave that starts next to a wall is not integrated, if it is not.
///
/// Such a loop runs along the edges of the fans at about its own distance `d` from them: small
/// grains by the left wall from the foot of the upper fan at the surface down to C and on to
/// the foot of the lower fan at the base (crossing the midline about `0.75 d` left of C), large
/// grains by the right wall the same way through A. Those edges lie in the cell's interior,
/// where no frame measures a distance from them: the tolerances act on coordinates of order 1,
/// so the period's error grows like `rtol W/d`. Measured (dop853-regions at rtol 1e-10 against
/// rtol 1e-13): 3e-4 of `rtol W/d` at `1e-5` and `1e-6 W` for small grains at 30:70, the
/// error made half in each fan; 2e-3 for dopri5-regions, small grains `5.4e-8 W` from the wall
/// at 90:10, Λ = 2 (found by `tests/trust.rs`). With [`WALL_SHARE`] of it allowed, the loops
/// within `WALL_SHARE / CONDITIONING_SHARE = 1e-6 W` of their wall are flagged before any work
/// (they cost up to 15 million right-hand sides at `1e-12 W`).
fn along_the_fans(tracer: &Tracer, y0: f64, settings: &Settings) -> Option<String> {
    let allowed = CONDITIONING_SHARE * settings.rtol;
    let width = tracer.cell().width;
    let wall = y0.min(width - y0);
    let flagged = settings.method.info().adaptive()
        && tracer.wave().is_some()
        && tracer.loop_meets_wave(y0)
        && WALL_SHARE * settings.rtol * width / wall > allowed;
    flagged.then(|| {
        format!(
            "a loop through the wave starting {} from a wall runs along the fans' edges at \
             about that distance, where its tolerance acts on distances of order 1: it may put \
             more than the {} allowed on its period",
            shown(wall),
            shown(allowed)
        )
    })
}

/// The largest unit a small loop is run again in ([`integrate_loop`]): loops under `1/32`
/// across (in units of the depth).
const SMALL_UNIT: f64 = 1.0 / 64.0;

/// The share of `rtol W/d` seen to reach the period of a loop through the wave that starts
/// `d` from a wall (2e-3 at most, see [`along_the_fans`]), rounded up.
const WALL_SHARE: f64 = 1e-2;

/// The relative error that rounding alone may put on the period of a loop from `y0` reaching
/// `extent` across the cell. A loop that shrinks onto a fan centre (figure 15) is computed from
/// differences of positions and of `ψ` that lose digits in proportion (the fan formulas (6.21),
/// (6.27) divide by the distance to A or C): about `1000 ulp(y)/extent`, measured against the
/// exact reference (errors came out below it at every tolerance of every method). Next to a
/// wall nothing is lost: the run measures from the wall ([`crate::integrate`]'s frames), where
/// the start is exact, and `sin(πy/W)` is evaluated from the distance itself.
pub fn conditioning(tracer: &Tracer, y0: f64, extent: f64) -> f64 {
    let width = tracer.cell().width;
    let ulp = y0.abs().max(width) * f64::EPSILON;
    1e3 * ulp / extent.max(f64::MIN_POSITIVE)
}

/// Measures every start in parallel; the results come back in the order of `starts`, and each
/// is computed alone, so the numbers do not depend on the thread count.
pub fn sweep(
    tracer: &Tracer,
    starts: &[f64],
    solver: &Solver,
    what: Measure,
    observer: &dyn Observer,
) -> Vec<LoopResult> {
    each_start(starts, observer, |y0| {
        measure_with(tracer, y0, solver, what)
    })
}

/// `measure` of every start in parallel, in the order of `starts`, each counted on `observer`.
pub(super) fn each_start(
    starts: &[f64],
    observer: &dyn Observer,
    measure: impl Fn(f64) -> LoopResult + Sync,
) -> Vec<LoopResult> {
    starts
        .par_iter()
        .map(|&y0| {
            let r = measure(y0);
            observer.advance(1);
            r
        })
        .collect()
}

/// Which starts a sweep takes for each species.
#[derive(Debug, Clone, PartialEq)]
pub enum Starts {
    /// This many, evenly spaced and cell-centred across each species' domain.
    Even(usize),
    /// These, for every species.
    Given(Vec<f64>),
}

impl Starts {
    pub fn for_tracer(&self, tracer: &Tracer) -> Vec<f64> {
        match self {
            Starts::Even(n) => tracer.even_starts(*n),
            Starts::Given(y) => y.clone(),
        }
    }
}

/// A figure-15 sweep: species, starts and how to measure.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    pub species: Vec<Species>,
    pub starts: Starts,
    pub solver: Solver,
    pub drift: bool,
    /// Top of the figure's period axis.
    pub period_axis_max: f64,
}

/// Everything a sweep produces.
#[derive(Debug, Clone, Serialize)]
pub struct LoopsData {
    pub lambda: f64,
    pub width: f64,
    pub small_fraction: f64,
    /// Present when a species other than bulk was asked for.
    pub wave: Option<Wave>,
    #[serde(rename = "settings")]
    pub solver: Solver,
    pub period_axis_max: f64,
    pub results: Vec<LoopResult>,
}

/// Why a sweep could not run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Wave(#[from] WaveError),
    #[error("loops.y0[{index}] = {}: {}", .start.y0, start_rule(.start))]
    Start { index: usize, start: StartError },
}

fn start_rule(e: &StartError) -> String {
    format!(
        "{} tracers start on the midline where {}, i.e. {} < y0 < {}",
        e.species, e.rule, e.lo, e.hi
    )
}

/// A sweep ready to run: the wave (when built) and each tracer with its checked starts.
pub type Prepared = (Option<Wave>, Vec<(Tracer, Vec<f64>)>);

impl Sweep {
    /// The tracers and their starts, every start checked against its domain. The wave is built
    /// only when a species other than bulk is asked for.
    pub fn prepare(&self, flow: &Flow) -> Result<Prepared, SweepError> {
        let wave = crate::tracer::wave_for(&self.species, flow)?;
        let mut jobs = Vec::new();
        for &sp in &self.species {
            let tracer = Tracer::new(sp, wave, flow.cell());
            let starts = self.starts.for_tracer(&tracer);
            for (index, &y0) in starts.iter().enumerate() {
                tracer
                    .check_start(y0)
                    .map_err(|start| SweepError::Start { index, start })?;
            }
            jobs.push((tracer, starts));
        }
        Ok((wave, jobs))
    }

    /// Runs the sweep. Starts outside a species' domain are refused before any work.
    pub fn run(&self, flow: &Flow, observer: &dyn Observer) -> Result<LoopsData, SweepError> {
        let (wave, jobs) = self.prepare(flow)?;
        let what = if self.drift {
            Measure::PeriodAndDrift
        } else {
            Measure::Period
        };
        observer.begin("loops", jobs.iter().map(|j| j.1.len() as u64).sum());
        let mut results = Vec::new();
        for (tracer, starts) in &jobs {
            results.extend(sweep_checked(tracer, starts, &self.solver, what, observer));
        }
        observer.end();
        Ok(LoopsData {
            lambda: flow.lambda,
            width: flow.width,
            small_fraction: flow.small_fraction,
            wave,
            solver: self.solver,
            period_axis_max: self.period_axis_max,
            results,
        })
    }
}
