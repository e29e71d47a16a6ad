//! Integration of tracer paths through `ode_solvers`, with what the crate lacks built on top of
//! it: event location (the Hénon trick, [`events`]) and region-aware restarts.
//!
//! *Plain* methods step blindly across the jumps and kinks of the field. *Region* methods freeze
//! the concentration formula of the region a tracer is in (continued smoothly past its edges),
//! detect after each accepted step that the true region has changed, locate the boundary exactly
//! and restart there with the next region's formula, so that no step ever straddles a jump or a
//! kink.
//!
//! The pieces: [`method`] (the method table), [`settings`], [`outcome`] (status and work),
//! [`stepper`] (one driver for fixed and adaptive schemes), [`events`], `sampler`, `trace`
//! (the run's state, stepped segment by segment), [`projection`] (a wall run kept on its
//! species' flux stream function), and here what a run hands back.

pub mod events;
mod fan_cap;
mod frame;
pub mod method;
pub mod outcome;
mod pass;
pub mod projection;
mod rhs;
mod sampler;
pub mod settings;
pub mod stepper;
mod trace;
mod watch;

pub use events::Crossing;
pub use method::{Info, Method, Scheme};
pub use outcome::{Stats, Status};
pub use settings::{Settings, SettingsError};

use crate::tracer::Tracer;
use crate::wave::Region;
pub use frame::{WALL_FRAME_REACH, power_of_two_at_most};
use ode_solvers::SVector;
pub use sampler::{Sampler, last_sample};
pub use trace::{trace, trace_sampled};

/// A state: `(η, ζ)` for the projected system, `(η, ζ, x)` when `x` is wanted, with the vortex
/// centre at the origin (`η = y - W/2`, `ζ = z - 1/2`), so that tolerances act relative to a
/// loop's own size and the midline is exactly `ζ = 0`; next to a wall, measured from the walls
/// instead (`frame`). Results are handed back in cell coordinates.
pub type State<const N: usize> = SVector<f64, N>;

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
    /// Whether the run was seen outside the pure regions (at a step end or a located crossing).
    pub met_wave: bool,
    /// How far across the cell the run reached, `max y - min y` over its step ends.
    pub extent: f64,
    /// For a region method, the time of each piece with the region whose formula it was frozen
    /// in (pieces end at located boundaries, so this is the time spent in each); empty for a
    /// plain method.
    pub residence: Vec<(Region, f64)>,
}

/// Where a piece of a run starts: from here to the next piece's start the run used one frozen
/// formula, with steps of at most `h_max`. The samples are made of these ([`Sampler`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece<const N: usize> {
    pub t: f64,
    pub state: State<N>,
    pub frozen: Option<Region>,
    pub h_max: f64,
    /// Where the piece's states are measured from.
    pub frame: frame::Frame,
}

/// A finished run together with what its samples are made of.
#[derive(Debug, Clone)]
pub struct Traced<const N: usize> {
    pub run: Run<N>,
    pieces: Vec<Piece<N>>,
    marks: Vec<State<N>>,
    /// The samples the run made in its own pass, when asked ([`trace::trace_sampled`]).
    samples: Option<sampler::Stored<N>>,
}

impl<const N: usize> Traced<N> {
    /// States at `t = j·every` up to the run's end (see [`trace`]), in cell coordinates: by
    /// cubic Hermite interpolation between steps, for figures and meshes, not for samples.
    pub fn marks(&self) -> Vec<State<N>> {
        self.marks.clone()
    }

    /// The run's samples at `t = k·dt`, made on demand ([`Sampler::until`]); none lie past the
    /// run's end, so a failed run has fewer.
    pub fn sampler<'a>(
        self,
        tracer: &'a Tracer,
        settings: &'a Settings,
        dt: f64,
    ) -> Sampler<'a, N> {
        match self.samples {
            Some(s) if s.dt == dt => Sampler::stored(tracer, settings, s, self.run.t),
            _ => Sampler::new(tracer, settings, dt, self.pieces, self.run.t),
        }
    }

    /// Whether the run made its samples every `dt` in its own pass, so that a [`Sampler`] of
    /// them integrates nothing.
    pub fn sampled_in_pass(&self, dt: f64) -> bool {
        self.samples.as_ref().is_some_and(|s| s.dt == dt)
    }
}

/// Runs one loop of `tracer` from `(y0, 1/2)` (and `x = 0` when `N = 3`). `M` must be `N + 1`.
pub fn run_loop<const N: usize, const M: usize>(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
) -> Run<N> {
    run::<N, M>(tracer, y0, settings, Goal::Loop, None)
}

/// [`run_loop`] with the state measured from its origin in units of `unit`, a power of two:
/// for a loop so small that `atol` (which acts on the state) would hold it to less than
/// `rtol` of its size, run again in units of its size.
pub fn run_loop_in<const N: usize, const M: usize>(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
    unit: f64,
) -> Run<N> {
    trace::traced::<N, M>(tracer, y0, settings, Goal::Loop, None, false, unit).run
}

/// Runs `tracer` from `(y0, 1/2)` (and `x = 0` when `N = 3`) to `goal`, sampling every `dt` when
/// asked. `M` must be `N + 1`.
pub fn run<const N: usize, const M: usize>(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
    goal: Goal,
    dt: Option<f64>,
) -> Run<N> {
    let traced = trace::traced::<N, M>(tracer, y0, settings, goal, None, dt.is_some(), 1.0);
    let Some(dt) = dt else {
        return traced.run;
    };
    let mut run = traced.run.clone();
    let mut sampler = traced.sampler(tracer, settings, dt);
    let mut samples = Vec::with_capacity(sampler.last_index() + 1);
    let filled = sampler.until(usize::MAX, &mut samples);
    run.stats += sampler.stats();
    if let Err(s) = filled
        && run.status == Status::Ok
    {
        run.status = s;
    }
    run.samples = samples;
    run
}
