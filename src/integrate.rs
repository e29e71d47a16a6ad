//! Integration of tracer paths through `ode_solvers`, with what the crate lacks built on top of
//! it here, in one place: event location (the Hénon trick) and region-aware restarts.
//!
//! Every system handed to the crate is autonomous (time does not appear on the right-hand side),
//! because `Dop853` in ode_solvers 0.6.2 has wrong nodes `c12`, `c13` (upstream PR #42) that
//! only show on non-autonomous systems.
//!
//! *Plain* methods step blindly across the jumps and kinks of the field. *Region* methods freeze
//! the concentration formula of the region a tracer is in (continued smoothly past its edges),
//! detect after each accepted step that the true region has changed, locate the boundary exactly
//! by integrating from the last state before it with the boundary's event function as the
//! independent variable (Hénon 1982), and restart there with the next region's formula, so that
//! no step ever straddles a jump or a kink.

use crate::tracer::{Crossing, End, EventForm, Field, Place};
use crate::wave::Region;
use ode_solvers::dop_shared::{IntegrationError, OutputType, System};
use ode_solvers::{Dop853, Dopri5, Rk4, SVector};
use serde::{Deserialize, Serialize};

/// The integrator.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Classical RK4 with fixed step `h`, stepping blindly across the discontinuities.
    Rk4,
    /// Dormand-Prince 5(4), adaptive, stepping blindly.
    Dopri5,
    /// Dormand-Prince 8(5,3), adaptive, stepping blindly.
    Dop853,
    /// Dopri5, stopping and restarting at every boundary of the field.
    Dopri5Regions,
    /// Dop853, stopping and restarting at every boundary of the field.
    Dop853Regions,
    /// No integration: the closed-form paths of appendices A and B (see `reference`).
    Exact,
}

impl Method {
    /// Every method, the reference last.
    pub const ALL: [Method; 6] = [
        Method::Rk4,
        Method::Dopri5,
        Method::Dop853,
        Method::Dopri5Regions,
        Method::Dop853Regions,
        Method::Exact,
    ];

    /// The methods that integrate.
    pub const INTEGRATORS: [Method; 5] = [
        Method::Rk4,
        Method::Dopri5,
        Method::Dop853,
        Method::Dopri5Regions,
        Method::Dop853Regions,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Method::Rk4 => "rk4",
            Method::Dopri5 => "dopri5",
            Method::Dop853 => "dop853",
            Method::Dopri5Regions => "dopri5-regions",
            Method::Dop853Regions => "dop853-regions",
            Method::Exact => "exact",
        }
    }

    /// `Exact` integrates nothing where periods are asked for (`loops::measure` answers it from
    /// `reference`); a run that must integrate (a sampled path) treats it as `dop853-regions`.
    pub fn uses_regions(self) -> bool {
        matches!(
            self,
            Method::Dopri5Regions | Method::Dop853Regions | Method::Exact
        )
    }

    pub fn is_fixed_step(self) -> bool {
        self == Method::Rk4
    }

    fn kind(self) -> Kind {
        match self {
            Method::Rk4 => Kind::Rk4,
            Method::Dopri5 | Method::Dopri5Regions => Kind::Dopri5,
            Method::Dop853 | Method::Dop853Regions | Method::Exact => Kind::Dop853,
        }
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                format!(
                    "{s:?} is not a method: use one of {}",
                    Method::ALL.map(|m| m.name()).join(", ")
                )
            })
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Rk4,
    Dopri5,
    Dop853,
}

/// Integration settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Default `dop853-regions`.
    pub method: Method,
    /// Relative tolerance of the adaptive methods, in (0, 1). Default 1e-10.
    pub rtol: f64,
    /// Absolute tolerance of the adaptive methods, > 0. Default 1e-12.
    pub atol: f64,
    /// Fixed step of `rk4`, in (0, 1]. Default 1e-3.
    pub step: f64,
    /// Give up on a loop that has not closed by this time, > 0. Default 500.
    pub t_max: f64,
    /// Give up after this many steps in all, >= 1. Default 2,000,000.
    pub max_steps: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            method: Method::Dop853Regions,
            rtol: 1e-10,
            atol: 1e-12,
            step: 1e-3,
            t_max: 500.0,
            max_steps: 2_000_000,
        }
    }
}

/// A bad integration setting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field} = {value}: {allowed}")]
pub struct SettingsError {
    pub field: &'static str,
    pub value: f64,
    pub allowed: &'static str,
}

impl Settings {
    /// The defaults, overridden by whatever a scene gives.
    pub fn from_parts(
        method: Option<Method>,
        rtol: Option<f64>,
        atol: Option<f64>,
        step: Option<f64>,
        t_max: Option<f64>,
    ) -> Settings {
        let d = Settings::default();
        Settings {
            method: method.unwrap_or(d.method),
            rtol: rtol.unwrap_or(d.rtol),
            atol: atol.unwrap_or(d.atol),
            step: step.unwrap_or(d.step),
            t_max: t_max.unwrap_or(d.t_max),
            max_steps: d.max_steps,
        }
    }

    pub fn validate(&self) -> Result<(), SettingsError> {
        let check = |ok: bool, field, value, allowed| {
            if ok {
                Ok(())
            } else {
                Err(SettingsError {
                    field,
                    value,
                    allowed,
                })
            }
        };
        let r = self.rtol;
        check(
            r.is_finite() && r > 0.0 && r < 1.0,
            "rtol",
            r,
            "must lie in (0, 1)",
        )?;
        let a = self.atol;
        check(
            a.is_finite() && a > 0.0,
            "atol",
            a,
            "must be a finite number > 0",
        )?;
        let h = self.step;
        check(
            h.is_finite() && h > 0.0 && h <= 1.0,
            "step",
            h,
            "must lie in (0, 1]",
        )?;
        let t = self.t_max;
        check(
            t.is_finite() && t > 0.0,
            "t_max",
            t,
            "must be a finite number > 0",
        )?;
        check(
            self.max_steps >= 1,
            "max_steps",
            self.max_steps as f64,
            "must be at least 1",
        )?;
        Ok(())
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    Ok,
    /// The loop did not close by `t_max`.
    NoReturn,
    StepUnderflow,
    MaxSteps,
    Stiffness,
    /// Locating a crossing gave no finite state (the event function's rate vanished on the way).
    EventFailed,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NoReturn => "no-return",
            Status::StepUnderflow => "step-underflow",
            Status::MaxSteps => "max-steps",
            Status::Stiffness => "stiffness",
            Status::EventFailed => "event-failed",
        }
    }
}

/// Work done.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Stats {
    pub rhs_evals: u64,
    /// Accepted steps, including those of the event-location integrations.
    pub steps: u64,
    pub rejected: u64,
    /// Boundaries located and restarted at (region methods), plus the loop end.
    pub events: u64,
}

impl Stats {
    fn add(&mut self, s: ode_solvers::dop_shared::Stats) {
        self.rhs_evals += s.num_eval as u64;
        self.steps += s.accepted_steps as u64;
        self.rejected += s.rejected_steps as u64;
    }
}

/// A state: `(η, ζ)` for the projected system, `(η, ζ, x)` when `x` is wanted, with the vortex
/// centre at the origin (`η = y - W/2`, `ζ = z - 1/2`), so that tolerances act relative to a
/// loop's own size and the midline is exactly `ζ = 0`. Results are handed back in cell
/// coordinates.
pub type State<const N: usize> = SVector<f64, N>;

/// What stopped an integration segment.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stop {
    /// The midline crossed in the loop's own direction.
    LoopEnd,
    /// Into a region with another formula, across one known boundary.
    Boundary(Place, Crossing),
    /// Across more than one boundary in one step: retry with shorter steps.
    Ambiguous,
}

/// What a segment's observer keeps between accepted steps.
struct Watch<const N: usize> {
    place: Place,
    /// Sign of `z - 1/2` at the last state off the midline.
    side: f64,
    /// Sign of `dz/dt` at the start: the loop ends crossing the midline this way.
    direction: f64,
    prev_t: f64,
    prev: State<N>,
    last_t: f64,
    last: State<N>,
    stop: Option<Stop>,
}

/// The right-hand side `d(y, z[, x])/dt` of (7.1), (7.2), (7.4).
#[inline]
fn rhs<const N: usize>(field: &Field, frozen: Option<Region>, s: &State<N>, d: &mut State<N>) {
    let (vy, vz) = field.velocity_centred(frozen, s[0], s[1]);
    d[0] = vy;
    d[1] = vz;
    if N == 3 {
        d[2] = field.downslope(0.5 + s[1]);
    }
}

struct Segment<'a, const N: usize> {
    field: &'a Field,
    frozen: Option<Region>,
    regions: bool,
    watch: &'a mut Watch<N>,
}

impl<const N: usize> System<f64, State<N>> for Segment<'_, N> {
    fn system(&self, _t: f64, s: &State<N>, d: &mut State<N>) {
        rhs(self.field, self.frozen, s, d);
    }

    fn solout(&mut self, t: f64, s: &State<N>, _d: &State<N>) -> bool {
        let w = &mut *self.watch;
        w.prev_t = w.last_t;
        w.prev = w.last;
        w.last_t = t;
        w.last = *s;
        let off = s[1];
        let side = if off > 0.0 {
            1.0
        } else if off < 0.0 {
            -1.0
        } else {
            w.side
        };
        let ends = w.side == -w.direction && side == w.direction;
        if self.regions {
            let place = self.field.place_centred(s[0], s[1]);
            if Field::changes_formula(w.place, place) {
                w.stop = Some(if ends {
                    Stop::Ambiguous
                } else {
                    match self.field.crossing(w.place, place) {
                        Some(c) => Stop::Boundary(place, c),
                        None => Stop::Ambiguous,
                    }
                });
                return true;
            }
            w.place = place;
        }
        if ends {
            w.stop = Some(Stop::LoopEnd);
            return true;
        }
        w.side = side;
        false
    }
}

/// The Hénon system: `d(t, y, z[, x])/dg = (1, ẏ, ż[, ẋ]) / ġ` for an event function `g`.
struct Henon<'a, const M: usize> {
    field: &'a Field,
    frozen: Option<Region>,
    crossing: Crossing,
    form: EventForm,
}

impl<const M: usize> System<f64, SVector<f64, M>> for Henon<'_, M> {
    fn system(&self, _g: f64, s: &SVector<f64, M>, d: &mut SVector<f64, M>) {
        let (eta, zeta) = (s[1], s[2]);
        let (vy, vz) = self.field.velocity_centred(self.frozen, eta, zeta);
        let (_, (gy, gz)) = self
            .field
            .event_centred(self.crossing, self.form, eta, zeta);
        let gdot = gy * vy + gz * vz;
        d[0] = 1.0 / gdot;
        d[1] = vy / gdot;
        d[2] = vz / gdot;
        if M == 4 {
            d[3] = self.field.downslope(0.5 + zeta) / gdot;
        }
    }
}

fn status_of(e: &IntegrationError) -> Status {
    match e {
        IntegrationError::MaxNumStepReached { .. } => Status::MaxSteps,
        IntegrationError::StepSizeUnderflow { .. } => Status::StepUnderflow,
        IntegrationError::StiffnessDetected { .. } => Status::Stiffness,
    }
}

/// What one run of a crate integrator gives back: its statistics, its accepted outputs (when
/// asked for) and its last output.
struct Driven<const D: usize> {
    result: Result<ode_solvers::dop_shared::Stats, IntegrationError>,
    points: Vec<(f64, SVector<f64, D>)>,
    last: Option<(f64, SVector<f64, D>)>,
}

/// One adaptive run of the crate's Dopri5 or Dop853 from `x0` to `x1`, with the crate's own
/// default step controller for each.
#[allow(clippy::too_many_arguments)]
fn drive<const D: usize, F: System<f64, SVector<f64, D>>>(
    kind: Kind,
    f: F,
    x0: f64,
    x1: f64,
    y0: SVector<f64, D>,
    settings: &Settings,
    h: f64,
    h_max: f64,
    n_max: u32,
    keep: bool,
) -> Driven<D> {
    let (rtol, atol) = (settings.rtol, settings.atol);
    macro_rules! go {
        ($solver:ident, $beta:expr, $fmin:expr, $fmax:expr) => {{
            let mut s = $solver::from_param(
                f,
                x0,
                x1,
                0.0,
                y0,
                rtol,
                atol,
                0.9,
                $beta,
                $fmin,
                $fmax,
                h_max,
                h,
                n_max,
                1000,
                OutputType::Sparse,
            );
            let result = s.integrate();
            Driven {
                result,
                points: collect(s.x_out(), s.y_out(), keep),
                last: s.x_out().last().copied().zip(s.y_out().last().copied()),
            }
        }};
    }
    match kind {
        Kind::Dopri5 => go!(Dopri5, 0.04, 0.2, 10.0),
        Kind::Dop853 => go!(Dop853, 0.0, 0.333, 6.0),
        Kind::Rk4 => unreachable!("rk4 is fixed-step"),
    }
}

/// Result of locating one crossing.
struct Located<const N: usize> {
    t: f64,
    state: State<N>,
}

/// Integrates from the last state before the crossing, or back from the first after it (see
/// [`Field::locate_plan`]), to the zero of the crossing's event function, with `g` as the
/// independent variable, by the same method at the same tolerance (one step of the remaining
/// distance for rk4).
fn locate<const N: usize, const M: usize>(
    field: &Field,
    frozen: Option<Region>,
    crossing: Crossing,
    before: (f64, &State<N>),
    after: (f64, &State<N>),
    settings: &Settings,
    stats: &mut Stats,
) -> Result<Located<N>, Status> {
    debug_assert_eq!(M, N + 1);
    let half = 0.5 * field.cell().width;
    let (end, form) = field.locate_plan(crossing, half + before.1[0], half + after.1[0]);
    let (t0, s0) = match end {
        End::Before => before,
        End::After => after,
    };
    let (g0, _) = field.event_centred(crossing, form, s0[0], s0[1]);
    let mut ext = SVector::<f64, M>::zeros();
    ext[0] = t0;
    for i in 0..N {
        ext[i + 1] = s0[i];
    }
    let sys = Henon::<M> {
        field,
        frozen,
        crossing,
        form,
    };
    let end = if g0 == 0.0 {
        Some((0.0, ext))
    } else if settings.method.is_fixed_step() {
        let mut s = Rk4::new(sys, g0, ext, 0.0, -g0);
        let r = s.integrate().map_err(|e| status_of(&e))?;
        stats.add(r);
        s.x_out().last().copied().zip(s.y_out().last().copied())
    } else {
        let d = drive(
            settings.method.kind(),
            sys,
            g0,
            0.0,
            ext,
            settings,
            -g0,
            g0.abs(),
            10_000,
            false,
        );
        stats.add(d.result.map_err(|e| status_of(&e))?);
        d.last
    };
    let (_, e) = end.ok_or(Status::EventFailed)?;
    if !e.iter().all(|v| v.is_finite()) {
        return Err(Status::EventFailed);
    }
    let mut state = State::<N>::zeros();
    for i in 0..N {
        state[i] = e[i + 1];
    }
    Ok(Located { t: e[0], state })
}

/// Where a run stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Goal {
    /// At the next crossing of the midline in the start's own direction: one projected loop.
    Loop,
    /// At this time.
    Until(f64),
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run<const N: usize> {
    pub status: Status,
    /// Time at the end (the period of a loop when `status` is ok, else where the run gave up).
    pub t: f64,
    /// State at the end, in cell coordinates `(y, z[, x])`.
    pub state: State<N>,
    pub stats: Stats,
    /// States at `t = 0, dt, 2dt, ...` when sampling was asked for, in cell coordinates.
    pub samples: Vec<State<N>>,
}

/// One projected loop (see [`Goal::Loop`]).
pub type LoopRun<const N: usize> = Run<N>;

/// Runs one loop of `field` from `(y0, 1/2)` (and `x = 0` when `N = 3`). `M` must be `N + 1`.
pub fn run_loop<const N: usize, const M: usize>(
    field: &Field,
    y0: f64,
    settings: &Settings,
) -> LoopRun<N> {
    run::<N, M>(field, y0, settings, Goal::Loop, None)
}

/// The state at `t_k` from an accepted state `(t_i, s_i)` before it: one step of the same
/// method over the remaining time, with the same frozen formula. Its local error is of the
/// method's own order, so fixed-interval samples are as accurate as the steps themselves. This is
/// the continuous output the crate does not expose for Dop853.
#[allow(clippy::too_many_arguments)]
fn partial_step<const N: usize>(
    field: &Field,
    frozen: Option<Region>,
    settings: &Settings,
    t_i: f64,
    s_i: &State<N>,
    t_k: f64,
    stats: &mut Stats,
) -> Option<State<N>> {
    let h = t_k - t_i;
    if h <= 0.0 {
        return Some(*s_i);
    }
    struct Plain<'a> {
        field: &'a Field,
        frozen: Option<Region>,
    }
    impl<const N: usize> System<f64, State<N>> for Plain<'_> {
        fn system(&self, _t: f64, s: &State<N>, d: &mut State<N>) {
            rhs(self.field, self.frozen, s, d);
        }
    }
    let sys = Plain { field, frozen };
    let end = if settings.method.is_fixed_step() {
        let mut r = Rk4::new(sys, t_i, *s_i, t_k, h);
        stats.add(r.integrate().ok()?);
        r.y_out().last().copied()
    } else {
        let d = drive(
            settings.method.kind(),
            sys,
            t_i,
            t_k,
            *s_i,
            settings,
            h,
            h,
            1000,
            false,
        );
        stats.add(d.result.ok()?);
        d.last.map(|l| l.1)
    };
    end.filter(|e| e.iter().all(|v| v.is_finite()))
}

/// Fixed-interval sampling of a run, in centred coordinates.
struct Sampler<const N: usize> {
    dt: f64,
    /// Index of the next grid time `k·dt` to fill.
    next: usize,
    out: Vec<State<N>>,
}

impl<const N: usize> Sampler<N> {
    /// Fills every grid time in `(t_from, t_to]` from the accepted states `points` (time-ordered,
    /// starting at `t_from`, all valid up to `t_to`).
    fn fill(
        &mut self,
        field: &Field,
        frozen: Option<Region>,
        settings: &Settings,
        points: &[(f64, State<N>)],
        t_to: f64,
        stats: &mut Stats,
    ) -> bool {
        let mut i = 0;
        loop {
            let t_k = self.next as f64 * self.dt;
            if t_k > t_to * (1.0 + 1e-15) {
                return true;
            }
            while i + 1 < points.len() && points[i + 1].0 <= t_k {
                i += 1;
            }
            let (t_i, s_i) = points[i];
            let Some(s) = (if t_k == t_i {
                Some(s_i)
            } else {
                partial_step(field, frozen, settings, t_i, &s_i, t_k, stats)
            }) else {
                return false;
            };
            self.out.push(s);
            self.next += 1;
        }
    }
}

/// Runs `field` from `(y0, 1/2)` (and `x = 0` when `N = 3`) to `goal`, sampling every `dt` when
/// asked. `M` must be `N + 1`.
pub fn run<const N: usize, const M: usize>(
    field: &Field,
    y0: f64,
    settings: &Settings,
    goal: Goal,
    dt: Option<f64>,
) -> Run<N> {
    assert!(N == 2 || N == 3, "states are (y, z) or (y, z, x)");
    assert_eq!(M, N + 1, "the Hénon state adds time");
    let mut stats = Stats::default();
    let half = 0.5 * field.cell().width;
    let mut state = State::<N>::zeros();
    state[0] = y0 - half;
    let mut t = 0.0;
    let mut sampler = dt.map(|dt| Sampler::<N> {
        dt,
        next: 0,
        out: Vec::new(),
    });
    let to_cell = |s: State<N>| {
        let mut c = s;
        c[0] += half;
        c[1] += 0.5;
        c
    };
    let finish = |status, t, state: State<N>, stats, sampler: Option<Sampler<N>>| Run {
        status,
        t,
        state: to_cell(state),
        stats,
        samples: sampler
            .map(|s| s.out.into_iter().map(to_cell).collect())
            .unwrap_or_default(),
    };
    let (t_end, loops) = match goal {
        Goal::Loop => (settings.t_max, true),
        Goal::Until(te) => (te, false),
    };
    let (_, vz) = field.velocity_centred(None, state[0], 0.0);
    // A start at a stagnation point (the vortex centre for bulk and core tracers) never moves.
    if loops && (vz.abs() <= 1e-12 || !vz.is_finite()) {
        return finish(Status::NoReturn, t, state, stats, sampler);
    }
    let regions = settings.method.uses_regions() && field.wave().is_some();
    let mut watch = Watch {
        place: field.place_centred(state[0], 0.0),
        side: 0.0,
        // A run to a fixed time never ends on the midline.
        direction: if loops { vz.signum() } else { f64::NAN },
        prev_t: t,
        prev: state,
        last_t: t,
        last: state,
        stop: None,
    };
    let mut h = 0.0;
    // The loop's end is read off the sign of z - 1/2 at step ends, so no step may span two
    // midline crossings: cap steps at a fifth of the shortest bulk loop, 2√2 W at the centre
    // (half-loops of species tracers that meet the wave are cut shorter by their events).
    let h_limit = 0.2 * 2.0 * std::f64::consts::SQRT_2 * field.cell().width;
    let mut h_cap = h_limit;
    let mut retries = 0;
    loop {
        if t >= t_end {
            let status = if loops { Status::NoReturn } else { Status::Ok };
            return finish(status, t, state, stats, sampler);
        }
        if stats.steps >= settings.max_steps {
            return finish(Status::MaxSteps, t, state, stats, sampler);
        }
        let frozen = regions.then_some(watch.place.region);
        watch.prev_t = t;
        watch.prev = state;
        watch.last_t = t;
        watch.last = state;
        watch.stop = None;
        let budget = (settings.max_steps - stats.steps).min(u32::MAX as u64) as u32;
        let seg = Segment {
            field,
            frozen,
            regions,
            watch: &mut watch,
        };
        let keep = sampler.is_some();
        let (result, points) = if settings.method.is_fixed_step() {
            // rk4 in chunks of whole steps, so the crate never preallocates the whole run and
            // never steps past the end (it rounds the step count up); what is left at the end
            // is one shorter step.
            let h = settings.step;
            let whole = ((t_end - t) / h * (1.0 + 1e-12)).floor().min(4096.0);
            let (chunk, h) = if whole >= 1.0 {
                (whole * h, h)
            } else {
                (t_end - t, t_end - t)
            };
            let mut s = Rk4::new(seg, t, state, t + chunk, h);
            let r = s.integrate();
            (r, collect(s.x_out(), s.y_out(), keep))
        } else {
            let d = drive(
                settings.method.kind(),
                seg,
                t,
                t_end,
                state,
                settings,
                h,
                h_cap.min(t_end - t),
                budget.max(1),
                keep,
            );
            (d.result, d.points)
        };
        match result {
            Ok(s) => stats.add(s),
            Err(e) => return finish(status_of(&e), watch.last_t, watch.last, stats, sampler),
        }
        let last_step = watch.last_t - watch.prev_t;
        // Accepted states that are valid: all of them, or up to the last before a crossing.
        let valid = |upto_prev: bool| {
            if upto_prev {
                &points[..points.len().saturating_sub(1)]
            } else {
                &points[..]
            }
        };
        match watch.stop {
            None => {
                let (tt, ss) = (watch.last_t, watch.last);
                if !ss.iter().all(|v| v.is_finite()) {
                    return finish(Status::StepUnderflow, t, state, stats, sampler);
                }
                if let Some(sm) = sampler.as_mut()
                    && !sm.fill(field, frozen, settings, valid(false), tt, &mut stats)
                {
                    return finish(Status::StepUnderflow, t, state, stats, sampler);
                }
                t = tt;
                state = ss;
            }
            Some(Stop::LoopEnd) | Some(Stop::Boundary(..)) => {
                let (crossing, to) = match watch.stop {
                    Some(Stop::Boundary(to, c)) => (c, Some(to)),
                    _ => (Crossing::Midline, None),
                };
                stats.events += 1;
                let at = match locate::<N, M>(
                    field,
                    frozen,
                    crossing,
                    (watch.prev_t, &watch.prev),
                    (watch.last_t, &watch.last),
                    settings,
                    &mut stats,
                ) {
                    Ok(at) => at,
                    Err(s) => return finish(s, watch.prev_t, watch.prev, stats, sampler),
                };
                if let Some(sm) = sampler.as_mut()
                    && !sm.fill(field, frozen, settings, valid(true), at.t, &mut stats)
                {
                    return finish(Status::StepUnderflow, t, state, stats, sampler);
                }
                match to {
                    None => return finish(Status::Ok, at.t, at.state, stats, sampler),
                    Some(to) => {
                        t = at.t;
                        state = at.state;
                        watch.place = to;
                        h = last_step;
                        h_cap = h_limit;
                        retries = 0;
                    }
                }
            }
            Some(Stop::Ambiguous) => {
                // Two boundaries in one step (near a fan centre): go back and take shorter steps.
                retries += 1;
                if retries > 40 || last_step <= 1e-14 {
                    return finish(
                        Status::StepUnderflow,
                        watch.prev_t,
                        watch.prev,
                        stats,
                        sampler,
                    );
                }
                if let Some(sm) = sampler.as_mut()
                    && !sm.fill(
                        field,
                        frozen,
                        settings,
                        valid(true),
                        watch.prev_t,
                        &mut stats,
                    )
                {
                    return finish(Status::StepUnderflow, t, state, stats, sampler);
                }
                t = watch.prev_t;
                state = watch.prev;
                h_cap = (0.25 * last_step).min(h_limit);
                h = h_cap;
            }
        }
    }
}

/// The crate's accepted outputs as `(t, state)` pairs, when they are needed.
fn collect<const N: usize>(ts: &[f64], ys: &[State<N>], keep: bool) -> Vec<(f64, State<N>)> {
    if keep {
        ts.iter().copied().zip(ys.iter().copied()).collect()
    } else {
        Vec::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracer::Species;
    use crate::wave::Wave;

    /// ode_solvers 0.6.2's Dop853 evaluates its last two stages at the wrong time (`c12`, `c13`
    /// are 0 instead of 1), which is harmless only while no right-hand side reads its independent
    /// variable. This fails if one starts to.
    #[test]
    fn every_system_handed_to_the_crate_is_autonomous() {
        let w = Wave::solve(1.5, 1.85, 0.7).unwrap();
        for sp in Species::ALL {
            let field = Field::new(sp, Some(w), w.cell);
            let s = State::<3>::new(1.2, 0.63, 0.4);
            let mut watch = Watch {
                place: field.place(s[0], s[1]),
                side: 1.0,
                direction: 1.0,
                prev_t: 0.0,
                prev: s,
                last_t: 0.0,
                last: s,
                stop: None,
            };
            for frozen in [None, Some(Region::UpperFan)] {
                let seg = Segment {
                    field: &field,
                    frozen,
                    regions: true,
                    watch: &mut watch,
                };
                let mut d0 = State::<3>::zeros();
                seg.system(0.0, &s, &mut d0);
                for t in [1.0, -7.5, 1e6] {
                    let mut d = State::<3>::zeros();
                    seg.system(t, &s, &mut d);
                    assert_eq!(d, d0, "{sp:?} segment depends on t");
                }
            }
            for form in [EventForm::Height, EventForm::Stream] {
                let h = Henon::<4> {
                    field: &field,
                    frozen: Some(Region::UpperFan),
                    crossing: match sp {
                        Species::Bulk => Crossing::Midline,
                        _ => Crossing::Wave(crate::wave::Boundary::ShockBc),
                    },
                    form,
                };
                let e = SVector::<f64, 4>::new(3.0, 1.2, 0.63, 0.4);
                let mut d0 = SVector::<f64, 4>::zeros();
                h.system(0.0, &e, &mut d0);
                for g in [0.3, -0.2] {
                    let mut d = SVector::<f64, 4>::zeros();
                    h.system(g, &e, &mut d);
                    assert_eq!(d, d0, "{sp:?} Hénon system depends on g");
                }
            }
        }
    }
}
