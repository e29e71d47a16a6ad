//! The run itself: a tracer stepped segment by segment, each with one frozen formula, watched
//! after every accepted step for the loop's end and for boundaries, which are located and
//! restarted at ([`trace`]).

use super::events::{self, Crossing, Step, locate};
use super::fan_cap::{FAN_ENTRY_CAP, fan_cap, to_fan_centre};
use super::frame::Frame;
use super::method::Scheme;
use super::outcome::{Stats, Status};
use super::pass::OnePass;
use super::projection;
use super::rhs::Rhs;
use super::sampler::Marks;
use super::settings::Settings;
use super::stepper::{Driven, Span, drive, drive_dense_watched};
use super::watch::{Segment, Stop, Watch};
use super::{Goal, Piece, Run, State, Traced};
use crate::tracer::Tracer;
use crate::wave::Region;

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

/// Why [`Tracing::step`] returned, in the manner of diffsol's `OdeSolverStopReason`: the run
/// goes on, or it ended, well or not, at its present `(t, state)`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Stepped {
    On,
    Stopped(Status),
}

/// A run in progress: where it is, what it has cost and what it keeps, stepped from piece to
/// piece by [`Tracing::step`] and closed by [`Tracing::finish`].
struct Tracing<'a, const N: usize, const M: usize> {
    tracer: &'a Tracer,
    settings: &'a Settings,
    /// Where the state is measured from now (see [`origin`] and [`Frame`]).
    frame: Frame,
    /// Whether the run ends at the next midline crossing in the start's own direction.
    loops: bool,
    t_end: f64,
    regions: bool,
    scheme: Scheme,
    /// The longest step ever, and the present cap (shorter while retrying an ambiguous step).
    h_limit: f64,
    h_cap: f64,
    /// The fan cap of the present piece where it began ([`super::fan_cap`]).
    fan_entry: f64,
    /// The first step the next segment tries.
    h: f64,
    retries: u32,
    /// Whether the next segment starts a new piece (at the start or after a boundary).
    new_piece: bool,
    t: f64,
    state: State<N>,
    stats: Stats,
    /// Whether the pieces are kept for samples: a loop measured without them would otherwise
    /// hold one per boundary crossing (seen: two million for small grains chattering across a
    /// boundary 1e-9 W from the wall at rtol 1e-4, over 200 MB).
    keep_pieces: bool,
    pieces: Vec<Piece<N>>,
    /// Where the present piece started and the formula it is frozen in.
    piece_start: (f64, Option<Region>),
    /// The time of each finished piece with its frozen formula ([`Run::residence`]).
    residence: Vec<(Region, f64)>,
    watch: Watch<N>,
    /// The samples the run makes itself, when asked ([`trace_sampled`], [`OnePass`]).
    one_pass: Option<OnePass<N>>,
    /// The level of the species' flux stream function the run keeps ([`projection`]).
    stream: Option<f64>,
}

impl<'a, const N: usize, const M: usize> Tracing<'a, N, M> {
    fn new(
        tracer: &'a Tracer,
        y0: f64,
        settings: &'a Settings,
        goal: Goal,
        marks: Option<f64>,
        keep_pieces: bool,
        unit: f64,
    ) -> Self {
        let fans = tracer.wave().map(|w| [w.xi_a, w.xi_c]);
        let frame = Frame::start(&tracer.cell(), y0, self::origin(tracer, y0), fans, unit);
        let mut start = State::<N>::zeros();
        start[0] = y0;
        start[1] = 0.5;
        let state = frame.of_cell(tracer.cell().width, &start);
        let at_start = frame.point(&tracer.cell(), state[0], state[1]);
        let (t_end, loops) = match goal {
            Goal::Loop => (settings.t_max, true),
            Goal::Until(te) => (te, false),
        };
        let (_, vz) = tracer.velocity_at(None, &at_start);
        // The loop's end is read off the sign of z - 1/2 at step ends, so no step may span two
        // midline crossings: cap steps at a fifth of the shortest bulk loop, 2√2 W at the centre
        // (half-loops of species tracers that meet the wave are cut shorter by their events).
        let h_limit = 0.2 * 2.0 * std::f64::consts::SQRT_2 * tracer.cell().width;
        Tracing {
            tracer,
            settings,
            frame,
            loops,
            t_end,
            regions: settings.method.uses_regions() && tracer.wave().is_some(),
            scheme: settings.method.info().scheme,
            h_limit,
            h_cap: h_limit,
            fan_entry: f64::INFINITY,
            h: 0.0,
            retries: 0,
            new_piece: true,
            t: 0.0,
            state,
            stats: Stats::default(),
            keep_pieces,
            pieces: Vec::new(),
            piece_start: (0.0, None),
            residence: Vec::new(),
            watch: Watch {
                place: tracer.place_at(&at_start),
                side: 0.0,
                // A run to a fixed time never ends on the midline.
                direction: if loops { vz.signum() } else { f64::NAN },
                prev_t: 0.0,
                prev: state,
                last_t: 0.0,
                last: state,
                stop: None,
                exit: None,
                reach: (loops && settings.method.info().adaptive())
                    .then_some((settings.atol, settings.rtol)),
                met_wave: false,
                span: {
                    let y = frame.y_from_home(tracer.cell().width, state[0]);
                    (y, y)
                },
                marks: marks.map(|every| Marks::new(every, start)),
                h_before: 0.0,
            },
            one_pass: None,
            stream: projection::start_level(tracer, settings.method, y0, (&frame, &state)),
        }
    }

    /// Takes the sample at the present time, if it is the next ([`OnePass::take`]).
    fn take_sample(&mut self) {
        let width = self.tracer.cell().width;
        let at_end = self.t >= self.t_end;
        if let Some(p) = self.one_pass.as_mut().filter(|p| p.active()) {
            p.take(self.t, (&self.frame, &self.state), width, at_end);
        }
    }

    /// Whether a loop starts at a stagnation point (the vortex centre for bulk and core
    /// tracers), where it never moves.
    fn stagnant(&self) -> bool {
        let p = self
            .frame
            .point(&self.tracer.cell(), self.state[0], self.state[1]);
        let (_, vz) = self.tracer.velocity_at(None, &p);
        self.loops && (vz.abs() <= 1e-12 || !vz.is_finite())
    }

    /// Ends the run at `(t, state)` with `status`.
    fn stop_at(&mut self, status: Status, (t, state): (f64, State<N>)) -> Stepped {
        self.t = t;
        self.state = state;
        Stepped::Stopped(status)
    }

    /// Integrates one segment with one frozen formula, up to the next event, the end time or
    /// a failure, and handles what stopped it: a located boundary starts a new piece, the loop's
    /// end or the end time ends the run, a step across two boundaries is retried shorter.
    fn step(&mut self) -> Stepped {
        self.take_sample();
        if self.t >= self.t_end {
            let status = if self.loops {
                Status::NoReturn
            } else {
                Status::Ok
            };
            return Stepped::Stopped(status);
        }
        if self.stats.steps >= self.settings.max_steps {
            return Stepped::Stopped(Status::MaxSteps);
        }
        let (tracer, settings, frame) = (self.tracer, self.settings, self.frame);
        let (t, state) = (self.t, self.state);
        let frozen = self.regions.then_some(self.watch.place.region);
        let to_centre = to_fan_centre(tracer, frozen, &frame, &state);
        if self.new_piece {
            self.fan_entry = FAN_ENTRY_CAP * to_centre;
            self.close_piece(t);
            self.piece_start = (t, frozen);
            if self.keep_pieces {
                self.pieces.push(Piece {
                    t,
                    state,
                    frozen,
                    h_max: self.h_limit.min(self.fan_entry),
                    frame,
                });
            }
            self.new_piece = false;
        }
        let (cap, cap_span) = fan_cap(self.fan_entry, to_centre, self.scheme);
        let (to, dense) = match self.one_pass.as_ref().filter(|p| p.active()) {
            Some(p) => p.stretch(t, self.t_end),
            None => (self.t_end, None),
        };
        // A drive held by the fan's cap ends where the cap is taken again ([`fan_cap`]). A run
        // making its samples keeps a dense drive on their grid: it ends at the last sample
        // time before then, or is a plain drive that passes none.
        let limit = t + cap_span;
        let (to, dense) = match dense {
            _ if limit >= to => (to, dense),
            Some(dx) => {
                let t_k = (limit / dx).floor() * dx;
                if t_k - t > 1e-12 * dx {
                    (t_k, Some(dx))
                } else {
                    (limit, None)
                }
            }
            None => (limit, None),
        };
        let watch = &mut self.watch;
        watch.prev_t = t;
        watch.prev = state;
        watch.last_t = t;
        watch.last = state;
        watch.stop = None;
        watch.exit = if self.regions {
            let p0 = frame.point(&tracer.cell(), state[0], state[1]);
            events::pure_exit(tracer, watch.place.region, p0.flow.psi)
                .or_else(|| events::eye_exit(tracer, watch.place, p0.y, p0.flow.psi))
        } else {
            None
        };
        let budget = (settings.max_steps - self.stats.steps).min(u32::MAX as u64) as u32;
        let rhs = Rhs {
            tracer,
            frozen,
            frame,
        };
        if let Some(m) = watch.marks.as_mut() {
            rhs.eval(&state, &mut m.f_last);
        }
        let seg = Segment {
            rhs,
            regions: self.regions,
            watch,
        };
        let span = Span {
            from: t,
            to,
            first: self.h,
            max: settings.max_step(self.h_cap.min(to - t).min(cap)),
        };
        let Driven {
            result,
            evals,
            lost,
            dense,
            ..
        } = match dense {
            Some(dx) => drive_dense_watched(seg, span, state, settings, budget.max(1), dx),
            None => drive(
                self.scheme,
                seg,
                span,
                state,
                settings,
                budget.max(1),
                false,
            ),
        };
        // Where a located crossing cut the drive's last step: (its start, the crossing).
        let mut crossed: Option<((f64, State<N>), f64)> = None;
        let stepped = 'settle: {
            let watch = &mut self.watch;
            let (prev, last) = ((watch.prev_t, watch.prev), (watch.last_t, watch.last));
            match result {
                Ok(s) => self.stats += s,
                Err(status) => {
                    // Failed, the drive's statistics are lost: count what it evaluated, and the
                    // steps of a drive that took all it was given (seen: `max-steps` after "8
                    // steps" for large grains next to A at Λ = 100, whose last drive took two
                    // million).
                    self.stats.rhs_evals += evals;
                    if status == Status::MaxSteps {
                        self.stats.steps += u64::from(budget.max(1));
                    }
                    break 'settle self.stop_at(status, last);
                }
            }
            let last_step = last.0 - prev.0;
            match watch.stop {
                None => {
                    if !last.1.iter().all(|v| v.is_finite()) {
                        break 'settle Stepped::Stopped(Status::StepUnderflow);
                    }
                    (self.t, self.state) = last;
                    // Cut at a sample time ([`OnePass::stretch`]): the next drive starts with the
                    // step before the cut one, as the crate's own estimate costs two
                    // right-hand sides and starts small.
                    if span.to < self.t_end && watch.h_before > 0.0 {
                        self.h = watch.h_before;
                    }
                }
                Some(Stop::LoopEnd) | Some(Stop::Boundary(..)) => {
                    let (crossing, to) = match watch.stop {
                        Some(Stop::Boundary(to, c)) => (c, Some(to)),
                        _ => (Crossing::Midline, None),
                    };
                    self.stats.events += 1;
                    let step = Step {
                        tracer,
                        frozen,
                        frame,
                        crossing,
                        before: (prev.0, &prev.1),
                        after: (last.0, &last.1),
                    };
                    let located = match locate::<N, M>(&step, settings, &mut self.stats) {
                        Ok(l) => l,
                        Err(s) => break 'settle self.stop_at(s, prev),
                    };
                    let watch = &mut self.watch;
                    if let Some(m) = watch.marks.as_mut() {
                        let mut f = State::<N>::zeros();
                        rhs.eval(&located.state, &mut f);
                        let f0 = m.f_last;
                        m.between(
                            &frame,
                            tracer.cell().width,
                            (prev.0, &prev.1, &f0),
                            (located.t, &located.state, &f),
                        );
                    }
                    let Some(to) = to else {
                        break 'settle self.stop_at(Status::Ok, (located.t, located.state));
                    };
                    watch.met_wave |= !to.region.is_pure();
                    watch.place = to;
                    crossed = Some((prev, located.t));
                    let mut state = located.state;
                    if let Some(level) = self.stream {
                        projection::project(tracer, &frame, level, to.region, &mut state);
                    }
                    (self.t, self.state) = (located.t, state);
                    self.h = last_step;
                    self.h_cap = self.h_limit;
                    self.retries = 0;
                    self.new_piece = true;
                }
                Some(Stop::Reframe(next)) => {
                    // A change of origin only: the formula, the place and the step size go on.
                    self.t = last.0;
                    self.state = frame.rebase(tracer.cell().width, &next, &last.1);
                    self.frame = next;
                    self.h = last_step;
                    self.new_piece = true;
                }
                Some(Stop::LeftCell) => break 'settle self.stop_at(Status::LeftCell, last),
                Some(Stop::Ambiguous) => {
                    // Two boundaries in one step (near a fan centre): go back and take shorter steps.
                    self.retries += 1;
                    if self.retries > 40 || last_step <= 1e-14 {
                        break 'settle self.stop_at(Status::StepUnderflow, prev);
                    }
                    (self.t, self.state) = prev;
                    self.h_cap = (0.25 * last_step).min(self.h_limit);
                    self.h = self.h_cap;
                }
            }
            Stepped::On
        };
        let Some(p) = self.one_pass.as_mut() else {
            return stepped;
        };
        if let Some(d) = dense {
            let (x, s) = d.get();
            let cut = crossed.map_or(self.t, |(prev, _)| prev.0);
            p.collect((x, s), (&frame, tracer.cell().width), span.to, lost, cut);
        }
        if let Some((prev, at)) = crossed {
            let piece = Piece {
                t: prev.0,
                state: prev.1,
                frozen,
                h_max: self.h_limit.min(cap),
                frame,
            };
            self.stats += p.sample_cut_step((tracer, settings), piece, at);
        }
        stepped
    }

    /// Counts the present piece's time, up to `end`, in its frozen formula's residence.
    fn close_piece(&mut self, end: f64) {
        if let (t0, Some(region)) = self.piece_start {
            self.residence.push((region, end - t0));
        }
        self.piece_start = (end, None);
    }

    /// The finished run, ended with `status` where it stands, in cell coordinates.
    fn finish(mut self, status: Status) -> Traced<N> {
        self.take_sample();
        let samples = self.one_pass.take().and_then(OnePass::into_stored);
        let state = self.frame.cell_state(self.tracer.cell().width, &self.state);
        let (met_wave, span) = self.watch.seen();
        self.close_piece(self.t);
        let residence = self.residence;
        Traced {
            run: Run {
                status,
                t: self.t,
                state,
                stats: self.stats,
                samples: Vec::new(),
                met_wave,
                extent: span.1 - span.0,
                residence,
            },
            pieces: self.pieces,
            marks: self.watch.marks.map(|m| m.out).unwrap_or_default(),
            samples,
        }
    }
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
    traced::<N, M>(tracer, y0, settings, goal, marks, true, 1.0)
}

/// [`trace`], also making the samples every `dt` in the run's own pass when its method is
/// Dop853's (the others' are made afterwards, [`Traced::sampler`]): each stretch from a sample
/// time on is driven with the crate's continuous output, and a run off the grid (after a
/// located crossing) is driven to the next sample time first.
///
/// The marks, at every `stride`-th sample time, stay the cubic Hermite ones of [`trace`]: the
/// refined surface's added rows have only those, and exact samples beside them made the
/// released line zigzag by the marks' error (its length's error estimate, full rows against
/// every other row, grew twentyfold). A pass whose samples stopped short (a sample out of the
/// cell) or were lost is run again as [`trace`] runs it, and its samples are made afterwards.
pub fn trace_sampled<const N: usize, const M: usize>(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
    goal: Goal,
    (dt, stride): (f64, usize),
) -> Traced<N> {
    let marks = Some(dt * stride as f64);
    let pass = settings.method.info().scheme == Scheme::Dop853
        && matches!(goal, Goal::Until(_))
        && dt > 0.0
        && dt.is_finite()
        && stride > 0;
    // The work of a pass whose samples are made again afterwards: it was done, it counts.
    let mut spent = Stats::default();
    if pass {
        let mut run = Tracing::<N, M>::new(tracer, y0, settings, goal, marks, true, 1.0);
        run.one_pass = Some(OnePass::new(dt, run.t_end));
        let t = go(run);
        if t.samples.as_ref().is_some_and(|s| s.failed.is_none()) {
            return t;
        }
        spent = t.run.stats;
    }
    let mut t = traced::<N, M>(tracer, y0, settings, goal, marks, true, 1.0);
    t.run.stats += spent;
    t
}

/// [`trace`], keeping the pieces for samples only when `keep_pieces`; without them the
/// [`Traced`] has no samples to give. The state is measured from its origin in units of `unit`
/// ([`Frame::start`]).
pub(super) fn traced<const N: usize, const M: usize>(
    tracer: &Tracer,
    y0: f64,
    settings: &Settings,
    goal: Goal,
    marks: Option<f64>,
    keep_pieces: bool,
    unit: f64,
) -> Traced<N> {
    go(Tracing::<N, M>::new(
        tracer,
        y0,
        settings,
        goal,
        marks,
        keep_pieces,
        unit,
    ))
}

/// Steps a run from its start to its end.
fn go<const N: usize, const M: usize>(mut run: Tracing<'_, N, M>) -> Traced<N> {
    assert!(N == 2 || N == 3, "states are (y, z) or (y, z, x)");
    assert_eq!(M, N + 1, "the Hénon state adds time");
    if run.stagnant() {
        // Not a mark either: a stagnant start made none.
        run.watch.marks = None;
        return run.finish(Status::NoReturn);
    }
    loop {
        if let Stepped::Stopped(status) = run.step() {
            return run.finish(status);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracer::Species;
    use crate::wave::{Boundary, Region, Wave};
    use events::{EventForm, Henon};
    use ode_solvers::SVector;
    use ode_solvers::dop_shared::System;

    /// A frame centred 0.1 right of the vortex centre.
    fn test_frame(tracer: &Tracer) -> Frame {
        let at = 0.5 * tracer.cell().width + 0.1;
        Frame::start(&tracer.cell(), at, (at, 0.1), None, 1.0)
    }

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
                reach: None,
                met_wave: false,
                span: (0.0, 0.0),
                marks: None,
                h_before: 0.0,
            };
            for frozen in [None, Some(Region::UpperFan)] {
                let rhs = Rhs {
                    tracer: &tracer,
                    frozen,
                    frame: test_frame(&tracer),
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
                    frame: test_frame(&tracer),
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
