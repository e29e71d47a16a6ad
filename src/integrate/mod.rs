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
//! [`stepper`] (one driver for fixed and adaptive schemes), [`events`], [`sampler`], and here the
//! run itself.

pub mod events;
pub mod method;
pub mod outcome;
mod rhs;
mod sampler;
pub mod settings;
pub mod stepper;

pub use events::Crossing;
pub use method::{Info, Method, Scheme};
pub use outcome::{Stats, Status};
pub use settings::{Settings, SettingsError};

use crate::tracer::{Place, Tracer};
use crate::wave::Region;
use events::locate;
use ode_solvers::SVector;
use ode_solvers::dop_shared::System;
use rhs::Rhs;
use sampler::Marks;
pub use sampler::{Sampler, last_sample};
use stepper::{Span, drive};

/// A state: `(η, ζ)` for the projected system, `(η, ζ, x)` when `x` is wanted, with the vortex
/// centre at the origin (`η = y - W/2`, `ζ = z - 1/2`), so that tolerances act relative to a
/// loop's own size and the midline is exactly `ζ = 0`. Results are handed back in cell
/// coordinates.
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
}

/// Where a piece of a run starts: from here to the next piece's start the run used one frozen
/// formula, with steps of at most `h_max`. The samples are made of these ([`Sampler`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Piece<const N: usize> {
    pub t: f64,
    pub state: State<N>,
    pub frozen: Option<Region>,
    pub h_max: f64,
}

/// A finished run together with what its samples are made of.
#[derive(Debug, Clone)]
pub struct Traced<const N: usize> {
    pub run: Run<N>,
    frame: (f64, f64),
    pieces: Vec<Piece<N>>,
    marks: Vec<State<N>>,
}

impl<const N: usize> Traced<N> {
    /// States at `t = j·every` up to the run's end (see [`trace`]), in cell coordinates: by
    /// cubic Hermite interpolation between steps, for figures and meshes, not for samples.
    pub fn marks(&self) -> Vec<State<N>> {
        let (at, _) = self.frame;
        self.marks
            .iter()
            .map(|s| {
                let mut c = *s;
                c[0] += at;
                c[1] += 0.5;
                c
            })
            .collect()
    }

    /// The run's samples at `t = k·dt`, made on demand ([`Sampler::until`]); none lie past the
    /// run's end, so a failed run has fewer.
    pub fn sampler<'a>(
        self,
        tracer: &'a Tracer,
        settings: &'a Settings,
        dt: f64,
    ) -> Sampler<'a, N> {
        Sampler::new(tracer, settings, dt, self.frame, self.pieces, self.run.t)
    }
}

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
    /// Where the tracer leaves its own pure region, when it is in one ([`events::pure_exit`]).
    exit: Option<events::Exit>,
    /// Whether any step end or event so far lay outside the pure regions.
    met_wave: bool,
    /// The least and greatest `η - origin` at the step ends so far.
    span: (f64, f64),
    /// States at fixed intervals, when asked for ([`Traced::marks`]).
    marks: Option<Marks<N>>,
}

impl<const N: usize> Watch<N> {
    /// What the run has seen of the field so far: whether it met the wave, and its span.
    fn seen(&self) -> (bool, (f64, f64)) {
        (self.met_wave, self.span)
    }
}

/// One stretch of a run with one frozen formula, watched after every accepted step.
struct Segment<'a, const N: usize> {
    rhs: Rhs<'a>,
    regions: bool,
    watch: &'a mut Watch<N>,
}

impl<const N: usize> System<f64, State<N>> for Segment<'_, N> {
    fn system(&self, _t: f64, s: &State<N>, d: &mut State<N>) {
        self.rhs.eval(s, d);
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
        let origin = self.rhs.origin;
        let place = self.rhs.tracer.place_centred(origin + s[0], s[1]);
        w.met_wave |= !place.region.is_pure();
        w.span = (w.span.0.min(s[0]), w.span.1.max(s[0]));
        if self.regions {
            if !w.place.same_formula(place) {
                w.stop = Some(if ends {
                    Stop::Ambiguous
                } else {
                    match events::crossing(w.place, place) {
                        Some(c) => Stop::Boundary(place, c),
                        None => Stop::Ambiguous,
                    }
                });
                return true;
            }
            if let Some(exit) = w.exit {
                let cell = self.rhs.tracer.cell();
                let from = cell.turn_angle(origin + w.prev[0], w.prev[1]);
                let to = cell.turn_angle(origin + s[0], s[1]);
                if exit.passed(from, to) {
                    // Through a sliver of the wave and out again within one step.
                    w.stop = Some(if ends {
                        Stop::Ambiguous
                    } else {
                        Stop::Boundary(exit.to, exit.crossing)
                    });
                    return true;
                }
            }
            w.place = place;
        }
        if ends {
            w.stop = Some(Stop::LoopEnd);
            return true;
        }
        w.side = side;
        if let Some(m) = w.marks.as_mut() {
            let mut f = State::<N>::zeros();
            self.rhs.eval(s, &mut f);
            let f0 = m.f_last;
            m.between((w.prev_t, &w.prev, &f0), (t, s, &f));
            m.f_last = f;
        }
        false
    }
}

/// Where a run's state is measured from: the cell `y` of the origin and its `η`. The vortex
/// centre, unless the start lies within a tenth of its distance from the centre of a fan (A or
/// C), where loops shrink to nothing (figure 15): then that fan centre, so that the tolerances,
/// which act relative to the state, act relative to the loop's own size there too.
fn origin(tracer: &Tracer, y0: f64) -> (f64, f64) {
    let half = 0.5 * tracer.cell().width;
    let near = |c: f64| (y0 - c).abs() < 0.1 * (y0 - half).abs();
    match tracer.wave() {
        Some(w) if near(w.xi_a) => (w.xi_a, w.xi_a - half),
        Some(w) if near(w.xi_c) => (w.xi_c, w.xi_c - half),
        _ => (half, 0.0),
    }
}

/// The longest step a segment frozen in a fan may take: half the time the tracer needs, at its
/// present speed, to reach the fan's centre (A for (6.21), C for (6.27)). There the continued
/// fan formula is singular; a step whose stages reach past it sees a formula that flips and is
/// clamped, which the embedded error estimate of dop853 was seen to pass with errors 10⁴ times
/// its tolerance (loops that start or pass within 1e-7 of A or C).
fn fan_cap<const N: usize>(
    tracer: &Tracer,
    frozen: Option<Region>,
    origin: f64,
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
    let eta = origin + state[0];
    let (vy, vz) = tracer.velocity_centred(frozen, eta, state[1]);
    let distance = (eta - (centre - 0.5 * w.width)).hypot(state[1]);
    let speed = vy.hypot(vz);
    if speed > 0.0 {
        0.5 * distance / speed
    } else {
        f64::INFINITY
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

/// Runs `tracer` from `(y0, 1/2)` (and `x = 0` when `N = 3`) to `goal`, sampling every `dt` when
/// asked. `M` must be `N + 1`.
pub fn run<const N: usize, const M: usize>(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
    goal: Goal,
    dt: Option<f64>,
) -> Run<N> {
    let traced = trace::<N, M>(tracer, y0, settings, goal, None);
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

/// Runs `tracer` from `(y0, 1/2)` (and `x = 0` when `N = 3`) to `goal`, keeping what its samples
/// can be made of later, and the states at every multiple of `marks` when asked
/// ([`Traced::marks`]). `M` must be `N + 1`.
pub fn trace<const N: usize, const M: usize>(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
    goal: Goal,
    marks: Option<f64>,
) -> Traced<N> {
    assert!(N == 2 || N == 3, "states are (y, z) or (y, z, x)");
    assert_eq!(M, N + 1, "the Hénon state adds time");
    let mut stats = Stats::default();
    let (at, origin) = self::origin(tracer, y0);
    let mut state = State::<N>::zeros();
    state[0] = y0 - at;
    let mut t = 0.0;
    let frame = (at, origin);
    let mut pieces: Vec<Piece<N>> = Vec::new();
    let to_cell = |s: State<N>| {
        let mut c = s;
        c[0] += at;
        c[1] += 0.5;
        c
    };
    let finish = |status,
                  t,
                  state: State<N>,
                  stats,
                  pieces: Vec<Piece<N>>,
                  marks: Option<Marks<N>>,
                  (met_wave, span): (bool, (f64, f64))| Traced {
        run: Run {
            status,
            t,
            state: to_cell(state),
            stats,
            samples: Vec::new(),
            met_wave,
            extent: span.1 - span.0,
        },
        frame,
        pieces,
        marks: marks.map(|m| m.out).unwrap_or_default(),
    };
    let (t_end, loops) = match goal {
        Goal::Loop => (settings.t_max, true),
        Goal::Until(te) => (te, false),
    };
    let (_, vz) = tracer.velocity_centred(None, origin + state[0], 0.0);
    // A start at a stagnation point (the vortex centre for bulk and core tracers) never moves.
    if loops && (vz.abs() <= 1e-12 || !vz.is_finite()) {
        return finish(
            Status::NoReturn,
            t,
            state,
            stats,
            pieces,
            None,
            (false, (0.0, 0.0)),
        );
    }
    let regions = settings.method.uses_regions() && tracer.wave().is_some();
    let scheme = settings.method.info().scheme;
    let mut watch = Watch {
        place: tracer.place_centred(origin + state[0], 0.0),
        side: 0.0,
        // A run to a fixed time never ends on the midline.
        direction: if loops { vz.signum() } else { f64::NAN },
        prev_t: t,
        prev: state,
        last_t: t,
        last: state,
        stop: None,
        exit: None,
        met_wave: false,
        span: (state[0], state[0]),
        marks: marks.map(|every| Marks::new(every, state)),
    };
    let mut h = 0.0;
    // The loop's end is read off the sign of z - 1/2 at step ends, so no step may span two
    // midline crossings: cap steps at a fifth of the shortest bulk loop, 2√2 W at the centre
    // (half-loops of species tracers that meet the wave are cut shorter by their events).
    let h_limit = 0.2 * 2.0 * std::f64::consts::SQRT_2 * tracer.cell().width;
    let mut h_cap = h_limit;
    let mut retries = 0;
    let mut new_piece = true;
    loop {
        if t >= t_end {
            let status = if loops { Status::NoReturn } else { Status::Ok };
            return finish(
                status,
                t,
                state,
                stats,
                pieces,
                watch.marks.take(),
                watch.seen(),
            );
        }
        if stats.steps >= settings.max_steps {
            return finish(
                Status::MaxSteps,
                t,
                state,
                stats,
                pieces,
                watch.marks.take(),
                watch.seen(),
            );
        }
        let frozen = regions.then_some(watch.place.region);
        let cap = fan_cap(tracer, frozen, origin, &state);
        if new_piece {
            pieces.push(Piece {
                t,
                state,
                frozen,
                h_max: h_limit.min(cap),
            });
            new_piece = false;
        }
        watch.prev_t = t;
        watch.prev = state;
        watch.last_t = t;
        watch.last = state;
        watch.stop = None;
        watch.exit = if regions {
            events::pure_exit(tracer, watch.place.region, origin + state[0], state[1])
        } else {
            None
        };
        let budget = (settings.max_steps - stats.steps).min(u32::MAX as u64) as u32;
        let rhs = Rhs {
            tracer,
            frozen,
            origin,
        };
        if let Some(m) = watch.marks.as_mut() {
            rhs.eval(&state, &mut m.f_last);
        }
        let seg = Segment {
            rhs,
            regions,
            watch: &mut watch,
        };
        let span = Span {
            from: t,
            to: t_end,
            first: h,
            max: settings.max_step(h_cap.min(t_end - t).min(cap)),
        };
        let d = drive(scheme, seg, span, state, settings, budget.max(1), false);
        match d.result {
            Ok(s) => stats += s,
            Err(status) => {
                return finish(
                    status,
                    watch.last_t,
                    watch.last,
                    stats,
                    pieces,
                    watch.marks.take(),
                    watch.seen(),
                );
            }
        }
        let last_step = watch.last_t - watch.prev_t;
        match watch.stop {
            None => {
                let (tt, ss) = (watch.last_t, watch.last);
                if !ss.iter().all(|v| v.is_finite()) {
                    return finish(
                        Status::StepUnderflow,
                        t,
                        state,
                        stats,
                        pieces,
                        watch.marks.take(),
                        watch.seen(),
                    );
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
                let located = match locate::<N, M>(
                    tracer,
                    frozen,
                    origin,
                    crossing,
                    (watch.prev_t, &watch.prev),
                    (watch.last_t, &watch.last),
                    settings,
                    &mut stats,
                ) {
                    Ok(l) => l,
                    Err(s) => {
                        return finish(
                            s,
                            watch.prev_t,
                            watch.prev,
                            stats,
                            pieces,
                            watch.marks.take(),
                            watch.seen(),
                        );
                    }
                };
                if let Some(m) = watch.marks.as_mut() {
                    let mut f = State::<N>::zeros();
                    rhs.eval(&located.state, &mut f);
                    let f0 = m.f_last;
                    m.between(
                        (watch.prev_t, &watch.prev, &f0),
                        (located.t, &located.state, &f),
                    );
                }
                match to {
                    None => {
                        return finish(
                            Status::Ok,
                            located.t,
                            located.state,
                            stats,
                            pieces,
                            watch.marks.take(),
                            watch.seen(),
                        );
                    }
                    Some(to) => {
                        watch.met_wave |= !to.region.is_pure();
                        t = located.t;
                        state = located.state;
                        watch.place = to;
                        h = last_step;
                        h_cap = h_limit;
                        retries = 0;
                        new_piece = true;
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
                        pieces,
                        watch.marks.take(),
                        watch.seen(),
                    );
                }
                t = watch.prev_t;
                state = watch.prev;
                h_cap = (0.25 * last_step).min(h_limit);
                h = h_cap;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracer::Species;
    use crate::wave::{Boundary, Region, Wave};
    use events::{EventForm, Henon};

    /// ode_solvers 0.6.2's Dop853 evaluates its last two stages at the wrong time (`c12`, `c13`
    /// are 0 instead of 1), which is harmless only while no right-hand side reads its independent
    /// variable. This fails if one starts to: the segment, the Hénon system and the plain
    /// right-hand side of the sampler's partial steps.
    #[test]
    fn every_system_handed_to_the_crate_is_autonomous() {
        let w = Wave::solve(1.5, 1.85, 0.7).unwrap();
        for sp in Species::ALL {
            let tracer = Tracer::new(sp, Some(w), w.cell);
            let s = State::<3>::new(0.2, 0.13, 0.4);
            let mut watch = Watch {
                place: tracer.place_centred(s[0], s[1]),
                side: 1.0,
                direction: 1.0,
                prev_t: 0.0,
                prev: s,
                last_t: 0.0,
                last: s,
                stop: None,
                exit: None,
                met_wave: false,
                span: (0.0, 0.0),
                marks: None,
            };
            for frozen in [None, Some(Region::UpperFan)] {
                let rhs = Rhs {
                    tracer: &tracer,
                    frozen,
                    origin: 0.1,
                };
                let mut d0 = State::<3>::zeros();
                rhs.system(0.0, &s, &mut d0);
                let seg = Segment {
                    rhs,
                    regions: true,
                    watch: &mut watch,
                };
                for t in [1.0, -7.5, 1e6] {
                    let (mut d, mut e) = (State::<3>::zeros(), State::<3>::zeros());
                    seg.system(t, &s, &mut d);
                    rhs.system(t, &s, &mut e);
                    assert_eq!(d, d0, "{sp:?} segment depends on t");
                    assert_eq!(e, d0, "{sp:?} sampler's right-hand side depends on t");
                }
            }
            for form in [EventForm::Height, EventForm::Stream] {
                let h = Henon::<4> {
                    tracer: &tracer,
                    frozen: Some(Region::UpperFan),
                    origin: 0.1,
                    crossing: match sp {
                        Species::Bulk => Crossing::Midline,
                        _ => Crossing::Wave(Boundary::ShockBc),
                    },
                    form,
                };
                let e = SVector::<f64, 4>::new(3.0, 0.2, 0.13, 0.4);
                let mut d0 = SVector::<f64, 4>::zeros();
                h.system(0.0, &e, &mut d0);
                assert!(d0.iter().all(|v| v.is_finite() && *v != 0.0), "{d0:?}");
                for g in [0.3, -0.2] {
                    let mut d = SVector::<f64, 4>::zeros();
                    h.system(g, &e, &mut d);
                    assert_eq!(d, d0, "{sp:?} Hénon system depends on g");
                }
            }
        }
    }
}
